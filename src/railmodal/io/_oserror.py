"""The one wording of file-access failures shared by every reader of the package."""

from __future__ import annotations

import os
from pathlib import Path

from railmodal.errors import InputError


def file_access_message(exc: OSError) -> str:
    """Return the one-line message for an :class:`OSError` met while opening a file.

    Parameters
    ----------
    exc : OSError
        The error raised by ``open``, :meth:`pathlib.Path.read_text` or a reader library.

    Returns
    -------
    str
        ``"file does not exist"``, ``"is a folder, expected a file"``, ``"permission
        denied"``, or for any other :class:`OSError` ``"cannot read file: <reason>"``.
    """
    if isinstance(exc, FileNotFoundError):
        return "file does not exist"
    if isinstance(exc, IsADirectoryError):
        return "is a folder, expected a file"
    if isinstance(exc, PermissionError):
        return "permission denied"
    return f"cannot read file: {exc.strerror or exc}"


def read_text_file(path: str | os.PathLike[str], expected: str = "") -> str:
    """Return the UTF-8 text of a file, or raise one :class:`InputError` naming it.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.
    expected : str, optional
        What the file should hold, appended to the not-UTF-8 message (e.g. ``"JSON"``).

    Returns
    -------
    str
        The file's text.

    Raises
    ------
    InputError
        The file is missing, a folder, unreadable, or not UTF-8 text.
    """
    source = Path(path)
    try:
        return source.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        tail = f" (expected {expected})" if expected else ""
        raise InputError(f"not a UTF-8 text file{tail}", source=source) from None
    except OSError as exc:
        raise InputError(file_access_message(exc), source=source) from None
