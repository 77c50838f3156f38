"""Progress reporting hook for long computations.

Core functions that take long accept ``progress: ProgressCallback | None``. They call it
as ``progress(task, done, total)`` and never print. The CLI turns the calls into a rich
progress bar on a terminal (silent with ``--quiet`` or when output is piped).
"""

from __future__ import annotations

from typing import Protocol


class ProgressCallback(Protocol):
    """Callable ``(task: str, done: int, total: int) -> None``."""

    def __call__(self, task: str, done: int, total: int) -> None: ...


def report(progress: ProgressCallback | None, task: str, done: int, total: int) -> None:
    """Call ``progress`` if given."""
    if progress is not None:
        progress(task, done, total)
