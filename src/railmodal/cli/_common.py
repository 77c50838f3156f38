"""Helpers shared by the CLI command modules: state, console, progress, tables."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import click

if TYPE_CHECKING:
    from rich.console import Console


@dataclass
class CliState:
    """Global options of one CLI invocation.

    ``messages_to_stderr`` sends summaries and tables to standard error (a document is being
    written to standard output). The rich console is created on first use, so that a command
    that prints no table does not import rich.

    Attributes
    ----------
    quiet : bool
        ``--quiet``: no progress bars, summaries or tables.
    verbose : int
        Count of ``-v`` (1: INFO log records, 2: DEBUG).
    messages_to_stderr : bool
        Send summaries and tables to standard error.
    """

    quiet: bool = False
    verbose: int = 0
    messages_to_stderr: bool = False
    _console: Console | None = field(default=None, init=False, repr=False)

    @property
    def console(self) -> Console:
        """The rich console of the tables (stderr if ``messages_to_stderr``)."""
        if self._console is None:
            from rich.console import Console

            if self.messages_to_stderr:
                self._console = Console(stderr=True, highlight=False)
            else:
                self._console = Console(highlight=False, width=None if sys.stdout.isatty() else 120)
        return self._console

    @property
    def interactive(self) -> bool:
        """True when progress bars should be drawn (a terminal and not ``--quiet``)."""
        return not self.quiet and sys.stderr.isatty()


def state() -> CliState:
    """Return the :class:`CliState` of the running command (a default one outside a context).

    Returns
    -------
    CliState
        The options of the running command.
    """
    ctx = click.get_current_context(silent=True)
    if ctx is not None:
        root = ctx.find_root()
        if isinstance(root.obj, CliState):
            return root.obj
    return CliState()


def echo(message: str = "") -> None:
    """Print a summary line unless ``--quiet``.

    Parameters
    ----------
    message : str, optional
        The line (default: an empty line).
    """
    st = state()
    if not st.quiet:
        click.echo(message, err=st.messages_to_stderr)


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a table with rich (plain text when piped) unless ``--quiet``.

    Parameters
    ----------
    title : str
        Title above the table.
    columns : sequence of str
        Column headers (with units, e.g. ``"f (Hz)"``).
    rows : sequence of sequence
        The cells, one sequence per row, printed with ``str``.
    """
    st = state()
    if st.quiet:
        return
    from rich.table import Table

    table = Table(title=title, show_lines=False)
    for column in columns:
        table.add_column(column, overflow="fold")
    for row in rows:
        table.add_row(*(_fmt(v) for v in row))
    st.console.print(table)


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.6g}"
    return "" if value is None else str(value)


@contextlib.contextmanager
def progress_bar() -> Iterator[Any]:
    """Yield a :class:`railmodal.progress.ProgressCallback` that drives a rich bar.

    On a non-terminal or with ``--quiet`` the callback does nothing.

    Yields
    ------
    ProgressCallback
        The callback to pass to the long-running function.
    """
    st = state()
    if not st.interactive:
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
    )

    tasks: dict[str, Any] = {}
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TaskProgressColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:

        def callback(task: str, done: int, total: int) -> None:
            if task not in tasks:
                tasks[task] = bar.add_task(task, total=total)
            bar.update(tasks[task], completed=done, total=total)

        yield callback
