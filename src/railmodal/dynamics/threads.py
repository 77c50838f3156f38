"""Scoped single-threaded BLAS for small-matrix loops.

The integrators' step maps (3·n_dof ≤ ~40) and ERA's Hankel matrices (~200 × 800) are
small: a multi-threaded BLAS spends more on waking and synchronising threads than it saves,
by a factor of 2–10 on a busy 2-core machine. :func:`blas_threads` limits the BLAS thread
pool for the duration of a ``with`` block and restores it afterwards (no global change
outlives the call; the controller is created on first use, not at import).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

_controller = None


@contextlib.contextmanager
def blas_threads(limit: int | None = 1) -> Iterator[None]:
    """Limit the BLAS thread pools to ``limit`` threads inside the block.

    Parameters
    ----------
    limit : int or None
        Threads; None leaves the pools alone.

    Yields
    ------
    None
        Control, with the limit in force until the block ends.
    """
    global _controller
    if limit is None:
        yield
        return
    from threadpoolctl import ThreadpoolController  # a required dependency of railmodal

    if _controller is None:
        _controller = ThreadpoolController()
    with _controller.limit(limits=int(limit), user_api="blas"):
        yield


def single_threaded_blas(function):
    """Wrap ``function`` so that it runs inside ``blas_threads(1)`` (a decorator).

    Parameters
    ----------
    function : callable
        The function to wrap.

    Returns
    -------
    callable
        The wrapped function, with the same signature and docstring.
    """
    import functools

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with blas_threads(1):
            return function(*args, **kwargs)

    return wrapper
