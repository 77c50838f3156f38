"""JSON and CSV files of modal results (:class:`~railmodal.modal.ModeSet`)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from railmodal.errors import InputError
from railmodal.io._oserror import read_text_file
from railmodal.io.atomic import atomic_write_text
from railmodal.modal import ModeSet, ShapeLayout, jsonable, rows_to_csv

__all__ = [
    "json_text",
    "read_json",
    "read_modeset",
    "rows_to_csv",
    "write_json",
    "write_modeset_csv",
    "write_modeset_json",
]


def json_text(document: Any) -> str:
    """Return the JSON text of ``document`` as railmodal writes it (NaN as null).

    Parameters
    ----------
    document : object
        Mappings, sequences, numbers, strings, numpy values (see
        :func:`railmodal.modal.jsonable`).

    Returns
    -------
    str
        JSON text indented by two spaces (no trailing newline).
    """
    return json.dumps(jsonable(document), indent=2, allow_nan=False, ensure_ascii=False)


def write_json(path: str | os.PathLike[str], document: Any) -> None:
    """Write a JSON document atomically (see :func:`json_text`).

    Parameters
    ----------
    path : str or os.PathLike
        Destination (``"-"`` writes to standard output).
    document : object
        What to write.
    """
    atomic_write_text(path, json_text(document) + "\n")


def write_modeset_json(
    path: str | os.PathLike[str],
    modes: ModeSet,
    shape_layout: ShapeLayout = "mapping",
    **extra: Any,
) -> None:
    """Write a mode set as JSON (see :meth:`ModeSet.to_dict`); ``extra`` keys are added.

    Parameters
    ----------
    path : str or os.PathLike
        Destination.
    modes : ModeSet
        The modes (frequencies in Hz, damping ratios as fractions).
    shape_layout : {"mapping", "list"}, optional
        Shape layout (see :meth:`ModeSet.to_dict`).
    **extra : object
        Further top-level keys of the document.
    """
    document = modes.to_dict(shape_layout=shape_layout)
    document.update(extra)
    write_json(path, document)


def write_modeset_csv(
    path: str | os.PathLike[str], modes: ModeSet, include_shapes: bool = True
) -> None:
    """Write a mode set as CSV, one row per mode.

    Parameters
    ----------
    path : str or os.PathLike
        Destination.
    modes : ModeSet
        The modes (see :meth:`ModeSet.to_csv` for the columns and units).
    include_shapes : bool, optional
        Append the shape columns (default True).
    """
    atomic_write_text(path, modes.to_csv(include_shapes=include_shapes))


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a JSON file; raise :class:`InputError` naming the file on any problem.

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file (UTF-8).

    Returns
    -------
    object
        The parsed document.

    Raises
    ------
    InputError
        Missing, unreadable, not UTF-8, or not valid JSON.
    """
    source = Path(path)
    text = read_text_file(source, "JSON")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", source=source
        ) from None


def read_modeset(path: str | os.PathLike[str]) -> ModeSet:
    """Read a mode set written by :func:`write_modeset_json` (or any tool's same layout).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    ModeSet
        The modes (frequencies in Hz, damping ratios as fractions, complex shapes).

    Raises
    ------
    InputError
        Not a readable mode-set document (the message names the file and the field).
    """
    return ModeSet.from_dict(read_json(path), source_name=str(path))
