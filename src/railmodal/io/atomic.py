"""The one output writer: a file is either the complete new content or untouched.

Every file railmodal writes goes through :func:`atomic_write` (an open file object) or
:func:`atomic_path` (a path for libraries that write files themselves). Both

1. check the target first (:func:`check_output_target`): an empty name, an existing
   folder, a missing or unwritable folder, a socket, or a read-only file is refused with
   one :class:`~railmodal.errors.InputError` line before anything is computed or written;
2. write regular files through a temporary file in the target's folder, flushed, fsync'ed
   and moved over the target with :func:`os.replace` (atomic on POSIX and Windows);
3. follow a symbolic link to its target, so the link stays a link and its target gets the
   content (a dangling link creates its target);
4. write FIFOs and character/block devices (``/dev/null``, a named pipe) directly, and ``-``
   to standard output, each only once the content is complete (it is staged in a temporary
   file in the system's temporary folder first);
5. remove the temporary file on any exception, on ``KeyboardInterrupt`` and on SIGTERM /
   SIGHUP (a handler is installed while the default action would kill the process), and
6. remove stale temporary files of the same target left by a killed process (their name
   holds the host and the process id; a file of a process that no longer runs, or older
   than a week, is stale) before writing.

Temporary files are named ``.<name>.rmtmp-<host>-<pid>-<random><suffix>``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import os
import re
import shutil
import signal
import stat
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Literal

from railmodal.errors import InputError

TEMP_TAG = "rmtmp"
"""Marker in the name of every temporary file this module creates."""

STALE_AGE_S = 7 * 24 * 3600.0
"""Age (s) after which a temporary file of this naming is stale whatever its process."""

_LEGACY_AGE_S = 24 * 3600.0
"""Age (s) after which a temporary file of the older ``.<name>.XXXXXXXX.tmp`` naming is stale."""

_MAX_NAME = 120
"""Characters of the target's name kept in a temporary name (file names are ≤ 255 bytes)."""

TargetKind = Literal["file", "stdout", "special"]


@dataclasses.dataclass(frozen=True)
class OutputTarget:
    """A checked output destination.

    Attributes
    ----------
    given : str
        The path as the user gave it (for messages).
    kind : {"file", "stdout", "special"}
        A regular file (replaced atomically), standard output (``-``), or a FIFO /
        device written directly.
    path : Path or None
        The real destination: symbolic links resolved; ``None`` for standard output.
    """

    given: str
    kind: TargetKind
    path: Path | None


def _host_tag() -> str:
    """Six hex digits identifying this host in temporary names."""
    import hashlib
    import socket  # lazy: only when needed (CLI start-up)

    return hashlib.sha1(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:6]


def check_output_target(path: str | os.PathLike[str], probe: bool = True) -> OutputTarget:
    """Check that ``path`` can be written, creating its folder if needed.

    Parameters
    ----------
    path : str or path-like
        The destination; ``"-"`` means standard output.
    probe : bool
        Also create and remove a file in the folder (what :func:`os.access` cannot tell:
        read-only file systems, root, network shares). The writers skip it: their own
        temporary file is the probe.

    Returns
    -------
    OutputTarget
        What will be written and how.

    Raises
    ------
    InputError
        Empty name, a folder, a socket, a read-only file, a folder that cannot be created
        or written, or a symbolic-link loop.
    """
    given = os.fspath(path)
    if isinstance(given, bytes):
        given = os.fsdecode(given)
    if not given.strip():
        raise InputError("empty output file name; expected a file path or '-' for stdout")
    if given == "-":
        return OutputTarget(given, "stdout", None)
    if "\x00" in given:
        raise InputError("the file name contains a NUL character", source=repr(given)[1:-1])
    if given.endswith(("/", os.sep)):
        raise InputError("names a folder; expected a file name", source=given)
    real = Path(os.path.realpath(given))
    try:
        info = os.stat(real)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise InputError(f"cannot use as output: {_reason(exc)}", source=given) from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise InputError("is a folder; expected a file name", source=given)
        if stat.S_ISSOCK(info.st_mode):
            raise InputError("is a socket; expected a file name", source=given)
        if stat.S_ISFIFO(info.st_mode) or stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
            if not os.access(real, os.W_OK):
                raise InputError("cannot write: permission denied", source=given)
            return OutputTarget(given, "special", real)
        if not os.access(real, os.W_OK):
            raise InputError("the file is read-only; not replacing it", source=given)
    _check_folder(real.parent, given, probe)
    return OutputTarget(given, "file", real)


def _check_folder(folder: Path, given: str, probe: bool = True) -> None:
    """Create ``folder`` if missing and check that files can be created in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InputError(
            f"cannot create the output folder {folder}: a file of that name exists",
            source=given,
        ) from None
    except OSError as exc:
        raise InputError(
            f"cannot create the output folder {folder}: {_reason(exc)}", source=given
        ) from None
    if not folder.is_dir():
        raise InputError(f"the output folder {folder} is not a folder", source=given)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write to the folder {folder}: permission denied", source=given)
    if not probe:
        return
    probe_file = _temp_name(folder, "probe", ".tmp")
    try:
        os.close(os.open(probe_file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except OSError as exc:
        raise InputError(
            f"cannot write to the folder {folder}: {_reason(exc)}", source=given
        ) from None
    with contextlib.suppress(OSError):
        os.unlink(probe_file)


def prepare_output_dir(path: str | os.PathLike[str]) -> Path:
    """Create an output folder (for options such as ``--plots DIR``) and check it is writable.

    Parameters
    ----------
    path : str or path-like
        The folder.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    InputError
        Empty name, an existing non-folder of that name, or a folder that cannot be created
        or written.
    """
    given = os.fspath(path)
    if isinstance(given, bytes):
        given = os.fsdecode(given)
    if not given.strip():
        raise InputError("empty output folder name; expected a folder path")
    if "\x00" in given:
        raise InputError("the folder name contains a NUL character", source=repr(given)[1:-1])
    folder = Path(given)
    if folder.exists() and not folder.is_dir():
        raise InputError("is a file; expected a folder", source=given)
    _check_folder(folder, given)
    return folder


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


# --- temporary files: naming, registry, signals, pruning ------------------------------------

_LIVE: dict[str, int] = {}
"""Temporary files being written: path -> process id that created it."""
_LOCK = threading.Lock()
_HANDLED: set[int] = set()


def _register(path: str) -> None:
    with _LOCK:
        _LIVE[path] = os.getpid()
    _install_signal_handlers()


def _unregister(path: str) -> None:
    with _LOCK:
        _LIVE.pop(path, None)


def _remove_live_temporaries() -> None:
    """Unlink this process's temporary files (called from the signal handler)."""
    pid = os.getpid()
    for name, owner in list(_LIVE.items()):
        if owner == pid:
            with contextlib.suppress(OSError):
                os.unlink(name)


def _on_fatal_signal(signum: int, frame: object) -> None:
    """Remove temporary files, then die of the signal as the default action would."""
    _remove_live_temporaries()
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _install_signal_handlers() -> None:
    """Catch SIGTERM/SIGHUP/SIGINT whose action is the default (process death).

    Only in the main thread; a handler someone else installed (or ``SIG_IGN``) is left
    alone. Python's own SIGINT handler raises ``KeyboardInterrupt``, which the writers'
    ``except`` clauses already handle.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    for name in ("SIGTERM", "SIGHUP", "SIGINT"):
        signum = getattr(signal, name, None)
        if signum is None or signum in _HANDLED:
            continue
        with contextlib.suppress(ValueError, OSError):
            if signal.getsignal(signum) is signal.SIG_DFL:
                signal.signal(signum, _on_fatal_signal)
                _HANDLED.add(signum)


def _temp_name(folder: Path, target_name: str, suffix: str) -> Path:
    import secrets  # lazy: only when needed (CLI start-up)

    token = secrets.token_hex(4)
    head = target_name[:_MAX_NAME]
    return folder / f".{head}.{TEMP_TAG}-{_host_tag()}-{os.getpid()}-{token}{suffix}"


def _pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def prune_stale_temporaries(target: str | os.PathLike[str]) -> list[Path]:
    """Remove temporary files of ``target`` left behind by processes that were killed.

    Parameters
    ----------
    target : path-like
        The final file whose temporaries (same folder) are looked for.

    Returns
    -------
    list of Path
        The files removed.
    """
    target = Path(target)
    folder = target.parent
    head = target.name[:_MAX_NAME]
    ours = re.compile(
        rf"^\.{re.escape(head)}\.{TEMP_TAG}-(?P<host>[0-9a-f]{{6}})-(?P<pid>\d+)-[0-9a-f]{{8}}"
    )
    legacy = re.compile(
        rf"^\.({re.escape(target.name)}\.[a-z0-9_]{{8}}\.tmp|"
        rf"{re.escape(target.stem)}\.[a-z0-9_]{{8}}{re.escape(target.suffix)})$"
    )
    now = time.time()
    host = _host_tag()
    removed: list[Path] = []
    try:
        candidates = list(folder.glob(f".{glob_escape(head)}*"))
        if target.stem != target.name:
            candidates += list(folder.glob(f".{glob_escape(target.stem)}.*"))
    except OSError:
        return removed
    for candidate in set(candidates):
        name = candidate.name
        try:
            age = now - candidate.lstat().st_mtime
        except OSError:
            continue
        match = ours.match(name)
        stale = False
        if match:
            pid = int(match["pid"])
            mine = match["host"] == host
            stale = age > STALE_AGE_S or (mine and pid != os.getpid() and not _pid_running(pid))
        elif legacy.match(name):
            stale = age > _LEGACY_AGE_S
        if stale and candidate.is_file() and not candidate.is_symlink():
            with contextlib.suppress(OSError):
                candidate.unlink()
                removed.append(candidate)
    return removed


def glob_escape(text: str) -> str:
    """Return ``text`` with its glob metacharacters escaped.

    Parameters
    ----------
    text : str
        A file name or part of one.

    Returns
    -------
    str
        ``text`` with ``*``, ``?`` and ``[`` wrapped in brackets, so that a glob matches it
        literally.
    """
    return re.sub(r"([*?\[])", r"[\1]", text)


def _copy_to(source: str, target: OutputTarget) -> None:
    """Copy a finished temporary file to standard output or a FIFO/device."""
    with open(source, "rb") as handle:
        if target.kind == "stdout":
            out = sys.stdout.buffer if hasattr(sys.stdout, "buffer") else None
            if out is None:  # a text-only stream (some test runners)
                sys.stdout.write(handle.read().decode("utf-8", "replace"))
                sys.stdout.flush()
                return
            sys.stdout.flush()
            shutil.copyfileobj(handle, out)
            out.flush()
            return
        assert target.path is not None
        with open(target.path, "wb") as out_file:
            shutil.copyfileobj(handle, out_file)


def _as_input_error(exc: OSError, target: OutputTarget) -> InputError:
    return InputError(f"cannot write: {_reason(exc)}", source=target.given)


_WRITE_ERRNOS = {
    errno.ENOSPC,
    errno.EDQUOT,
    errno.EROFS,
    errno.EACCES,
    errno.EPERM,
    errno.EFBIG,
    errno.EPIPE,
    errno.EIO,
}


@contextlib.contextmanager
def _staged(target: OutputTarget, suffix: str) -> Iterator[Path]:
    """A fresh temporary path (not created) that replaces/copies to ``target`` on success."""
    if target.kind == "file":
        assert target.path is not None
        prune_stale_temporaries(target.path)
        folder, name = target.path.parent, target.path.name
    else:
        import tempfile  # lazy: only when needed (CLI start-up)

        folder, name = Path(tempfile.gettempdir()), "railmodal-output"
    tmp = _temp_name(folder, name, suffix)
    _register(str(tmp))
    try:
        yield tmp
        if target.kind == "file":
            assert target.path is not None
            with contextlib.suppress(OSError):
                if target.path.exists():
                    os.chmod(tmp, stat.S_IMODE(os.stat(target.path).st_mode))
            os.replace(tmp, target.path)
        else:
            _copy_to(str(tmp), target)
    except OSError as exc:
        if exc.errno in _WRITE_ERRNOS or isinstance(exc, PermissionError):
            raise _as_input_error(exc, target) from None
        raise
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _unregister(str(tmp))


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """Open a temporary file that replaces (or is copied to) ``path`` when the block exits.

    Parameters
    ----------
    path : path-like
        Final destination (see the module description: folders are created, links
        followed, ``-`` is standard output, FIFOs and devices are written directly).
    mode : str
        ``"w"`` (text, UTF-8 by default) or ``"wb"``.
    **open_kwargs
        Passed to :func:`open` (``encoding``, ``newline``...).

    Yields
    ------
    file object
        The temporary file to write to.

    Raises
    ------
    InputError
        The target cannot be written (checked before the block runs).
    """
    target = check_output_target(path, probe=False)
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
    with _staged(target, ".tmp") as tmp:
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except OSError as exc:
            raise _as_input_error(exc, target) from None
        with open(fd, mode, **open_kwargs) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path (an empty file) for libraries that write files themselves.

    The file written there is moved over ``path`` (or copied to standard output / a FIFO)
    when the block exits cleanly, removed otherwise.

    Parameters
    ----------
    path : path-like
        Final destination.
    suffix : str
        Suffix of the temporary name (some writers choose the format by suffix); the
        target's suffix by default.

    Yields
    ------
    Path
        The temporary file to write (in the target's folder).

    Raises
    ------
    InputError
        The target cannot be written (checked before the block runs).
    """
    target = check_output_target(path, probe=False)
    default_suffix = Path(target.given).suffix if target.kind != "stdout" else ""
    with _staged(target, suffix or default_suffix) as tmp:
        try:  # create it now, so that a folder refusing new files is reported as such
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except OSError as exc:
            raise _as_input_error(exc, target) from None
        yield tmp


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; ``"-"`` or a FIFO receive the text as a stream.
    text : str
        The content.

    Raises
    ------
    InputError
        The target cannot be written.
    """
    with atomic_write(path, "w", newline="") as handle:
        handle.write(text)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; ``"-"`` or a FIFO receive the bytes as a stream.
    data : bytes
        The content.

    Raises
    ------
    InputError
        The target cannot be written.
    """
    with atomic_write(path, "wb") as handle:
        handle.write(data)
