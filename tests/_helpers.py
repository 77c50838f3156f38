"""Helpers shared by several test modules (imported as ``from tests._helpers import ...``).

Paths here are computed from this file, never from the working directory, so that a test
finds its data wherever pytest is started from and whichever sub-folder it lives in.
"""

from __future__ import annotations

import contextlib
import io
import os
import sqlite3
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from hypothesis import strategies as st

TESTS_DIR = Path(__file__).resolve().parent
"""The ``tests/`` folder."""
REPO_ROOT = TESTS_DIR.parent
"""The repository clone (or git worktree) the tests belong to."""
SRC_DIR = REPO_ROOT / "src"
"""The ``src/`` folder (for ``PYTHONPATH`` of subprocesses)."""
DATA_DIR = TESTS_DIR / "data"
"""Small test files kept in the repository (``tests/data/``)."""

SHARED_ENV = ("RAILMODAL_SHARED_DIR", "RAILMODAL_SHARED")
"""Environment variables naming the shared data folder, first one set wins
(``RAILMODAL_SHARED`` is the older name, still honoured)."""


def _main_clone(root: Path) -> Path | None:
    """The main clone of a git worktree ``root`` (``None`` when ``root`` is no worktree).

    A worktree's ``.git`` is a file ``gitdir: <main clone>/.git/worktrees/<name>``; it is read
    as text, git is not run.
    """
    dot_git = root / ".git"
    if not dot_git.is_file():
        return None
    try:
        text = dot_git.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        return None
    if not text.startswith("gitdir:"):
        return None
    gitdir = Path(text.removeprefix("gitdir:").strip())
    if not gitdir.is_absolute():
        gitdir = (root / gitdir).resolve()
    parts = gitdir.parts
    if len(parts) >= 3 and parts[-2] == "worktrees" and parts[-3] == ".git":
        return Path(*parts[:-3])
    return None


def shared_dir_candidates(root: Path = REPO_ROOT) -> list[Path]:
    """Where the shared test data (``../shared``) may be, in the order they are tried.

    Parameters
    ----------
    root : pathlib.Path
        The repository clone or worktree.

    Returns
    -------
    list of pathlib.Path
        The folder named by ``RAILMODAL_SHARED_DIR`` (or ``RAILMODAL_SHARED``) alone when
        one is set; otherwise ``shared/`` beside the clone and, for a git worktree,
        ``shared/`` beside its main clone.
    """
    for name in SHARED_ENV:
        value = os.environ.get(name)
        if value:
            return [Path(value)]
    candidates = [root.parent / "shared"]
    main = _main_clone(root)
    if main is not None and main.parent / "shared" not in candidates:
        candidates.append(main.parent / "shared")
    return candidates


def find_shared_dir(root: Path = REPO_ROOT) -> Path | None:
    """The first existing folder of :func:`shared_dir_candidates`, or ``None``."""
    return next((path for path in shared_dir_candidates(root) if path.is_dir()), None)


class CliRun(NamedTuple):
    """Outcome of one in-process run of the ``railmodal`` console entry point."""

    code: int
    """Exit code (0 success, 2 bad input)."""
    out: str
    """What was written to stdout."""
    err: str
    """What was written to stderr."""


def run_cli(args: Iterable[object]) -> CliRun:
    """Run ``railmodal ARGS`` in-process and capture its streams.

    Parameters
    ----------
    args : iterable
        Command-line arguments after ``railmodal``; each is passed through ``str`` (paths).

    Returns
    -------
    CliRun
        Exit code, stdout and stderr; unpacks as ``code, out, err``.
    """
    from railmodal.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
    return CliRun(code, out.getvalue(), err.getvalue())


def one_line_error(err: str) -> bool:
    """Whether ``err`` holds exactly one ``railmodal: error:`` line besides warnings."""
    lines = [
        line
        for line in err.splitlines()
        if line.strip() and not line.startswith("railmodal: warning:")
    ]
    return len(lines) == 1 and lines[0].startswith("railmodal: error:")


# --- corrupted files (fuzz tests of the readers) -------------------------------------------
CORRUPTIONS = st.one_of(
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
    st.tuples(
        st.just("flip"),
        st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), min_size=1, max_size=12),
    ),
    st.tuples(st.just("insert"), st.floats(0.0, 1.0), st.binary(min_size=1, max_size=64)),
    st.tuples(
        st.sampled_from(["insert", "overwrite"]),
        st.floats(0.0, 1.0),
        st.sampled_from(
            [
                b"nan",
                b"NaN ",
                b"-1",
                b"-1\n",
                b"1e308",
                b"1e999",
                b"-1e-320",
                b"99999999999",
                b"\x00",
                b"abc",
                b",",
                b"\n",
                b"\n\n",
                b"    -1\n    58\n",
            ]
        ),
    ),
    st.tuples(st.just("zero"), st.floats(0.0, 1.0), st.integers(1, 64)),
)
"""Hypothesis strategy of one corruption of a file's bytes, for :func:`corrupt`: cut at a
fraction of the length, flip bits at fractions, insert bytes, overwrite with a token, or zero
a run of bytes."""


def corrupt(raw: bytes, how: tuple) -> bytes:
    """Apply one corruption drawn from :data:`CORRUPTIONS` to ``raw``.

    Parameters
    ----------
    raw : bytes
        A valid file's content.
    how : tuple
        ``("truncate", fraction)``, ``("flip", [(fraction, xor mask), ...])``,
        ``("insert", fraction, bytes)``, ``("overwrite", fraction, bytes)`` or
        ``("zero", fraction, count)``; fractions of the length in [0, 1].

    Returns
    -------
    bytes
        The corrupted content.
    """
    n = len(raw)
    kind = how[0]
    if kind == "truncate":
        return raw[: int(how[1] * n)]
    if kind == "flip":
        data = bytearray(raw)
        for where, mask in how[1]:
            data[min(n - 1, int(where * n))] ^= mask
        return bytes(data)
    index = int(how[1] * n)
    if kind == "insert":
        return raw[:index] + how[2] + raw[index:]
    if kind == "overwrite":
        return raw[:index] + how[2] + raw[index + len(how[2]) :]
    if kind == "zero":
        return raw[:index] + b"\x00" * how[2] + raw[index + how[2] :]
    raise ValueError(f"unknown corruption {kind!r}")


# --- batch runs ---------------------------------------------------------------------------
def batch_run_args(manifest: Path, config: Path, store: Path | str, *extra: str) -> list[str]:
    """The arguments of ``railmodal -q batch run MANIFEST --config CONFIG --store STORE EXTRA...``.

    Parameters
    ----------
    manifest, config : pathlib.Path
        The fleet's manifest and its OMA configuration file.
    store : pathlib.Path or str
        The result store (SQLite file or database URL).
    *extra : str
        Further options (``--workers``, ``--block-size``, ...).
    """
    return [
        "-q",
        "batch",
        "run",
        str(manifest),
        "--config",
        str(config),
        "--store",
        str(store),
        *extra,
    ]


def batch_run_command(manifest: Path, config: Path, store: Path | str, *extra: str) -> list[str]:
    """:func:`batch_run_args` as a subprocess command (``python -m railmodal ...``)."""
    return [sys.executable, "-m", "railmodal", *batch_run_args(manifest, config, store, *extra)]


def subprocess_env() -> dict[str, str]:
    """The environment for a ``python -m railmodal`` subprocess: this tree's ``src`` first."""
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": f"{SRC_DIR}{os.pathsep}{path}" if path else str(SRC_DIR)}


def done_windows(store: Path) -> int:
    """Windows with status ``done`` in a SQLite result store (0 while it cannot be read)."""
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT count(*) FROM windows WHERE status = 'done'").fetchone()[0]
    except sqlite3.Error:
        return 0


def write_fleet_inputs(spec, folder: Path, **config) -> tuple[Path, Path, Path]:
    """A synthetic fleet and its fast OMA configuration under ``folder``.

    Parameters
    ----------
    spec : railmodal.batch.synthetic.FleetSpec
        The fleet (vehicles, conditions, days, windows per recording, seed).
    folder : pathlib.Path
        Where the recordings (``data/``) and ``oma.yaml`` are written.
    **config
        Extra keywords of :func:`railmodal.batch.synthetic.fast_config_text`.

    Returns
    -------
    tuple of pathlib.Path
        ``(folder, manifest, config file)``.
    """
    from railmodal.batch.synthetic import fast_config_text, write_fleet

    manifest = write_fleet(spec, folder / "data")
    config_path = folder / "oma.yaml"
    config_path.write_text(fast_config_text(length_s=spec.window_length_s, **config))
    return folder, manifest, config_path
