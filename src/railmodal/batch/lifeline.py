"""Tie the helper processes of a batch run to the life of its driver.

A driver killed with SIGKILL cannot clean up, so its helpers must notice by themselves:

* on Linux every helper asks the kernel for SIGKILL when its parent dies
  (``prctl(PR_SET_PDEATHSIG, SIGKILL)``): the fork server (a child of the driver) through
  :mod:`railmodal.batch.forkserver_preload`, the pool workers (children of the fork server,
  or of the driver with the ``spawn`` method) in their initializer;
* everywhere, each worker also runs a watchdog thread that exits the process once the
  driver's process id no longer runs (or its parent changed), polled every second;
* the resource tracker of :mod:`multiprocessing` exits by itself once every process
  holding its pipe (the driver, the fork server, the workers) is gone.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

_PR_SET_PDEATHSIG = 1


def die_with_parent() -> bool:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux only).

    Returns
    -------
    bool
        True if the request was accepted; False elsewhere (then rely on the watchdog).
    """
    if not sys.platform.startswith("linux"):
        return False
    parent = os.getppid()
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)
    return True


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def start_watchdog(driver_pid: int, interval_s: float = 1.0) -> threading.Thread:
    """Exit this process (``os._exit(1)``) once ``driver_pid`` stops running.

    Parameters
    ----------
    driver_pid : int
        Process id of the batch driver.
    interval_s : float
        Polling interval in s.

    Returns
    -------
    threading.Thread
        The started daemon thread that polls the driver.
    """
    parent = os.getppid()

    def watch() -> None:
        stop = threading.Event()
        while not stop.wait(interval_s):
            if not _running(driver_pid) or os.getppid() != parent:
                with contextlib.suppress(Exception):
                    sys.stderr.flush()
                os._exit(1)

    thread = threading.Thread(target=watch, name="railmodal-driver-watchdog", daemon=True)
    thread.start()
    return thread


def worker_initializer(driver_pid: int) -> None:
    """Initialize a pool worker: die with the parent, watch the driver, one BLAS thread.

    Parameters
    ----------
    driver_pid : int
        Process id of the batch driver.
    """
    from railmodal.batch.runner import pin_blas_threads

    die_with_parent()
    start_watchdog(driver_pid)
    pin_blas_threads()
