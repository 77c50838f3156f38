"""Progress reporting hook for long computations.

Core functions that take long accept ``progress: ProgressCallback | None``. They call it
as ``progress(task, done, total)`` and never print. The CLI turns the calls into a rich
progress bar on a terminal (silent with ``--quiet`` or when output is piped).
"""

from __future__ import annotations

from typing import Protocol


class ProgressCallback(Protocol):
    """Callable ``(task: str, done: int, total: int) -> None``.

    ``task`` names the computation (``"eigensolve"``, ``"tracking"``...), ``done`` the
    steps finished of ``total``.

    Parameters
    ----------
    *args, **kwargs
        Not used: a protocol describes the callbacks and is not instantiated itself.
    """

    def __call__(self, task: str, done: int, total: int) -> None:
        """Report that ``done`` of ``total`` steps of ``task`` are finished.

        Parameters
        ----------
        task : str
            Name of the computation.
        done : int
            Steps finished.
        total : int
            Steps in all.
        """


def report(progress: ProgressCallback | None, task: str, done: int, total: int) -> None:
    """Call ``progress`` if given.

    Parameters
    ----------
    progress : ProgressCallback or None
        The callback; None does nothing.
    task : str
        Name of the computation.
    done : int
        Steps finished.
    total : int
        Steps in all.
    """
    if progress is not None:
        progress(task, done, total)
