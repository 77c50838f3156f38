"""Exception types of railmodal.

Every error caused by the user's input derives from :class:`InputError`; the CLI prints
its message as a single line and exits with code 2. Messages name the file and/or field
and say what was expected.
"""

from __future__ import annotations

from pathlib import Path


class RailmodalError(Exception):
    """Base class of all railmodal errors."""


class InputError(RailmodalError, ValueError):
    """Bad user input: a malformed file, an invalid field, an impossible value.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    source : str or Path, optional
        The file (or other source) the bad input came from; prefixed to the message.
    field : str, optional
        The field, channel or key that is wrong; prefixed to the message.
    """

    def __init__(
        self, message: str, *, source: str | Path | None = None, field: str | None = None
    ) -> None:
        self.source = None if source is None else _printable(str(source))
        self.field = None if field is None else _printable(str(field))
        message = _printable(message)
        self.detail = message
        parts = []
        if self.source:
            parts.append(self.source)
        if self.field:
            parts.append(f"field '{self.field}'")
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)


def _printable(text: str) -> str:
    """``text`` on one line: line breaks and other control characters escaped."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in text)


class NumericalError(RailmodalError, ArithmeticError):
    """A computation could not proceed (singular matrix, no convergence, ...)."""
