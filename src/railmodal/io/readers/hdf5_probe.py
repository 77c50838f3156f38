"""Bounded-time structural check of an HDF5 file, run in a child process.

A corrupt HDF5 header can send the HDF5 C library into an endless loop (seen: reading a root
attribute whose dataspace message was damaged spins at 100 % CPU forever). Such a loop holds
h5py's global lock, so no thread and no signal handler can interrupt it. Before the reader
touches a file in the user's process, :func:`probe_hdf5` therefore walks the whole structure
(every group, every attribute, every small dataset, the first and last element of every large
one) in a separate Python process with a wall-clock limit; a file that does not finish in time
is refused as corrupt.

Run as ``python -m railmodal.io.readers.hdf5_probe FILE``: exit 0 when the walk finished, 3
with a one-line reason on standard error when h5py raised.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from railmodal.errors import InputError

#: Wall-clock limit of the structural walk (s), plus this much per MB of file.
PROBE_BASE_TIMEOUT_S = 20.0
PROBE_TIMEOUT_S_PER_MB = 0.05
#: Datasets at most this many bytes are read whole by the walk (B).
SMALL_DATASET_BYTES = 1 << 20


def _walk(path: str) -> None:
    """Touch every object of the file; raises whatever h5py raises."""
    import h5py
    import numpy as np

    with h5py.File(path, "r") as handle:
        seen: list = []

        def visit(_name: str, obj) -> None:
            seen.append(obj)

        for key in handle.attrs:
            np.asarray(handle.attrs[key])
        handle.visititems(visit)
        for obj in seen:
            for key in obj.attrs:
                np.asarray(obj.attrs[key])
            if isinstance(obj, h5py.Dataset):
                if obj.size == 0:
                    continue
                if obj.dtype.itemsize * obj.size <= SMALL_DATASET_BYTES:
                    obj[()]
                elif obj.ndim >= 1:
                    first = (0,) * obj.ndim
                    last = tuple(n - 1 for n in obj.shape)
                    obj[first]
                    obj[last]


def probe_hdf5(path: str | Path, *, timeout_s: float | None = None) -> None:
    """Refuse, in bounded time, an HDF5 file whose structure cannot be walked.

    Parameters
    ----------
    path : str or Path
        The file.
    timeout_s : float, optional
        Wall-clock limit (s); default :data:`PROBE_BASE_TIMEOUT_S` plus
        :data:`PROBE_TIMEOUT_S_PER_MB` per MB of file.

    Raises
    ------
    InputError
        When the walk raised, crashed or did not finish in time.
    """
    path = Path(path)
    try:
        size_mb = path.stat().st_size / 1e6
    except OSError:
        return  # the reader itself reports a missing or unreadable file
    limit = (
        timeout_s
        if timeout_s is not None
        else PROBE_BASE_TIMEOUT_S + PROBE_TIMEOUT_S_PER_MB * size_mb
    )
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    try:
        done = subprocess.run(
            [sys.executable, "-m", "railmodal.io.readers.hdf5_probe", str(path)],
            capture_output=True,
            text=True,
            timeout=limit,
            env=env,
            check=False,
        )
    except subprocess.TimeoutExpired:
        raise InputError(
            f"not a readable HDF5 file (its structure could not be read within {limit:.0f} s: "
            "corrupt header)",
            source=path,
        ) from None
    if done.returncode == 0:
        return
    lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
    reason = lines[-1] if lines else f"the HDF5 library stopped with code {done.returncode}"
    if len(reason) > 160:
        reason = reason[:157] + "..."
    raise InputError(f"not a readable HDF5 file ({reason})", source=path)


def main(argv: list[str] | None = None) -> int:
    """Run the child process that probes one HDF5 file (its entry point).

    Walk the HDF5 file named by the one argument; a crash of the HDF5 library kills only
    this process.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``): one file name.

    Returns
    -------
    int
        Exit code: 0 readable, 2 usage error, 3 an error (printed as one line on stderr).
    """
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m railmodal.io.readers.hdf5_probe FILE", file=sys.stderr)
        return 2
    try:
        _walk(args[0])
    except Exception as exc:  # reported to the parent as one line
        text = str(exc).strip().splitlines()
        print(text[0] if text else type(exc).__name__, file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
