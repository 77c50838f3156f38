"""Writers of recordings (NPZ, HDF5, UFF 58/58b, CSV) and modal results (UFF 55/15/2411/82).

:func:`write_recording` picks the format from ``format`` or the suffix. Every file is
written atomically; NaN samples are written as NaN in every format, never as 0. JSON and
CSV of mode sets are in :mod:`railmodal.io.results`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from railmodal.errors import InputError
from railmodal.io.writers.channel_table import write_channel_table
from railmodal.io.writers.csv import write_csv
from railmodal.io.writers.hdf5 import write_hdf5
from railmodal.io.writers.npz import write_npz
from railmodal.io.writers.uff import write_modeset_uff, write_uff58
from railmodal.recording import Recording

WRITE_FORMATS: dict[str, Callable[..., Path]] = {
    "npz": write_npz,
    "hdf5": write_hdf5,
    "uff": write_uff58,
    "csv": write_csv,
}
"""Recording formats that can be written."""

_SUFFIXES = {
    ".npz": "npz",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
    ".hdf": "hdf5",
    ".uff": "uff",
    ".unv": "uff",
    ".csv": "csv",
}


def output_format(path: str | Path, format: str | None = None) -> str:
    """Return the recording format for ``path``: ``format`` if given, else from the suffix.

    Parameters
    ----------
    path : str or Path
        The destination file.
    format : str, optional
        One of :data:`WRITE_FORMATS` (default: from the suffix of ``path``).

    Returns
    -------
    str
        The format name, a key of :data:`WRITE_FORMATS`.

    Raises
    ------
    InputError
        Unknown format or suffix.
    """
    path = Path(path)
    fmt = format or _SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        raise InputError(
            f"cannot tell the output format from {path.suffix or 'no suffix'!r}; use one of "
            f"{', '.join(WRITE_FORMATS)} (suffixes {', '.join(_SUFFIXES)})",
            source=path,
        )
    if fmt not in WRITE_FORMATS:
        raise InputError(
            f"cannot write {fmt!r}; use one of {', '.join(WRITE_FORMATS)}", field="format"
        )
    return fmt


def write_recording(
    recording: Recording, path: str | Path, format: str | None = None, **options: Any
) -> Path:
    """Write a recording; the format comes from ``format`` or the suffix of ``path``.

    Parameters
    ----------
    recording : Recording
        What to write.
    path : str or Path
        Destination (replaced atomically).
    format : {"npz", "hdf5", "uff", "csv"}, optional
        Output format.
    **options
        Passed to the writer (``binary=False`` for ASCII UFF 58, ``compress=True`` for NPZ).

    Returns
    -------
    Path
        The written file.
    """
    fmt = output_format(path, format)
    return WRITE_FORMATS[fmt](recording, Path(path), **options)


__all__ = [
    "WRITE_FORMATS",
    "output_format",
    "write_channel_table",
    "write_csv",
    "write_hdf5",
    "write_modeset_uff",
    "write_npz",
    "write_recording",
    "write_uff58",
]
