"""Delimited-text recordings (CSV, TSV, whitespace).

Layout::

    # sample_rate_hz: 1024          <- optional "# key: value" lines (any metadata)
    # nodes: ,12,12,14              <- optional per-column rows: nodes, directions,
    # directions: ,+z,+y,+z            sensitivities (same delimiter, aligned with columns)
    time [s],a12z [m/s^2],a12y [g],a14z [m/s^2]
    0.0,0.012,-0.004,0.101
    ...

The header row names the columns; a unit may follow a name in ``[...]`` or ``(...)``.
A row of units right under the header (no number in it) is also understood. A first
column called ``time``/``t``/``time_s``/``zeit`` (any unit suffix) gives the rate and the
start time; it must be evenly spaced. Without it, the rate comes from a
``sample_rate_hz``/``fs`` comment or the ``sample_rate_hz=`` argument. The delimiter is
detected (``,`` ``;`` tab or blanks); with ``;`` a decimal comma is accepted. Empty cells
and ``nan`` are read as NaN and reported by the checks, never replaced.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.io.readers._common import (
    build_channels,
    optional_float,
    printed_resolution,
    reading,
)
from railmodal.io.readers._common import time_rate as time_rate_from
from railmodal.recording import Recording

_UNIT_IN_NAME = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\])]*)[\])]\s*$")
_TIME_NAMES = {"time", "t", "time_s", "zeit", "temps", "tiempo", "x_time"}
_RATE_KEYS = ("sample_rate_hz", "fs", "sample_rate", "sampling_rate", "rate_hz")
_PER_COLUMN = {
    "nodes": "nodes",
    "directions": "directions",
    "sensitivities": "sensitivities",
    "units": "units",
}


def _split(line: str, delimiter: str | None) -> list[str]:
    if delimiter is None:
        return line.split()
    return [cell.strip().strip('"') for cell in line.split(delimiter)]


def _detect_delimiter(line: str) -> str | None:
    counts = {d: line.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] > 0 else None


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return cell.strip() == ""
    return True


def _parse_cells(
    cells: list[list[str]],
    line_numbers: list[int],
    header: list[str],
    decimal_comma: bool,
    path: Path,
) -> np.ndarray:
    """Numbers of a table of text cells (empty → NaN), naming the first bad cell."""
    table = np.asarray(cells, dtype=str)
    if decimal_comma:
        table = np.char.replace(table, ",", ".")
    table = np.where(np.char.strip(table) == "", "nan", table)
    try:
        return table.astype(np.float64)
    except ValueError:
        pass
    for r, row in enumerate(table):
        for c, cell in enumerate(row):
            try:
                float(cell)
            except ValueError:
                raise InputError(
                    f"line {line_numbers[r]}: {cell[:30]!r} is not a number",
                    source=path,
                    field=f"column {header[c]}",
                ) from None
    raise InputError("holds cells that are not numbers", source=path)  # pragma: no cover


def read_csv(
    path: str | Path,
    *,
    sample_rate_hz: float | None = None,
    channels: Sequence[str | int] | None = None,
) -> Recording:
    """Read a delimited-text recording.

    Parameters
    ----------
    path : str or Path
        The file (UTF-8, or Latin-1 as a fallback).
    sample_rate_hz : float, optional
        Rate in Hz when the file has neither a time column nor a rate comment.
    channels : sequence of str or int, optional
        Channels to keep.

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).

    Raises
    ------
    InputError
        Empty file, rows of different length, text in a numeric field (naming the line and
        column), uneven time column, no rate.
    """
    path = Path(path)
    with reading(path, "CSV"):
        raw = path.read_bytes()
    if not raw.strip():
        raise InputError("file is empty", source=path)
    if b"\x00" in raw[:4096]:
        raise InputError("is a binary file, not delimited text", source=path)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    lines = text.splitlines()
    comments: dict[str, str] = {}
    index = 0
    while index < len(lines) and (
        not lines[index].strip() or lines[index].lstrip().startswith("#")
    ):
        body = lines[index].lstrip()[1:].strip()
        if ":" in body or "=" in body:
            key, value = re.split(r"\s*[:=]\s*", body, maxsplit=1)
            comments[key.strip().lower()] = value.strip()
        index += 1
    if index >= len(lines):
        raise InputError("holds no header or data rows", source=path)
    header_line = lines[index]
    delimiter = _detect_delimiter(header_line)
    header = _split(header_line, delimiter)
    decimal_comma = delimiter == ";"
    start_data = index + 1
    has_header = not all(_is_number(c) and c for c in header)
    if not has_header:
        header = [f"ch{i + 1}" for i in range(len(header))]
        start_data = index
    n_columns = len(header)
    units_row = None
    if has_header and start_data < len(lines):
        candidate = _split(lines[start_data], delimiter)
        if len(candidate) == n_columns and not any(
            _is_number(c.replace(",", ".") if decimal_comma else c) and c for c in candidate
        ):
            units_row = candidate
            start_data += 1
    rows = [line for line in lines[start_data:] if line.strip()]
    if not rows:
        raise InputError("holds a header but no data rows", source=path)
    cells: list[list[str]] = []
    line_numbers: list[int] = []
    data_lines: list[str] = []
    for offset, line in enumerate(lines[start_data:]):
        if not line.strip():
            continue
        parts = _split(line, delimiter)
        if len(parts) != n_columns:
            raise InputError(
                f"line {start_data + offset + 1} has {len(parts)} fields, the header has "
                f"{n_columns}",
                source=path,
            )
        cells.append(parts)
        data_lines.append(line)
        line_numbers.append(start_data + offset + 1)
    values = None
    if not decimal_comma:
        try:  # fast C parser; the careful path below finds the offending cell
            values = np.loadtxt(
                data_lines, delimiter=delimiter, ndmin=2, dtype=np.float64, quotechar='"'
            )
        except ValueError:
            values = None
        if values is not None and values.shape != (len(cells), n_columns):
            values = None
    if values is None:
        values = _parse_cells(cells, line_numbers, header, decimal_comma, path)
    names, units = [], []
    for c, name in enumerate(header):
        match = _UNIT_IN_NAME.match(name)
        unit = ""
        if match and match.group("unit").strip():
            name, unit = match.group("name").strip(), match.group("unit").strip()
        if units_row is not None and units_row[c].strip():
            unit = units_row[c].strip().strip("[]()")
        names.append(name)
        units.append(unit)
    time_column = None
    if has_header and names and names[0].strip().lower() in _TIME_NAMES:
        time_column = 0
    rate = None
    for key in _RATE_KEYS:
        if key in comments:
            rate = optional_float(comments[key])
            if rate is None or rate <= 0:
                raise InputError(
                    f"comment {key} = {comments[key]!r} is not a positive rate in Hz",
                    source=path,
                )
            break
    start = optional_float(comments.get("start_time_s")) or 0.0
    rate_note = ""
    if time_column is not None:
        time_rate, estimated = time_rate_from(
            values[:, 0], path, f"column {header[0]}", printed_resolution([row[0] for row in cells])
        )
        if estimated:
            rate_note = (
                f"sample rate {time_rate:.9g} Hz estimated from the time column "
                "(its steps vary only by the printed rounding)"
            )
        if rate is not None and abs(time_rate - rate) > 1e-6 * rate:
            raise InputError(
                f"time column gives {time_rate:g} Hz but the header says {rate:g} Hz",
                source=path,
            )
        rate = rate or time_rate
        start = float(values[0, 0])
    if rate is None:
        rate = sample_rate_hz
    elif sample_rate_hz is not None and abs(rate - sample_rate_hz) > 1e-9 * rate:
        raise InputError(f"file says {rate:g} Hz but {sample_rate_hz:g} Hz was given", source=path)
    if rate is None:
        raise InputError(
            "no time column and no sample_rate_hz comment; give the rate (--rate)", source=path
        )
    first_data = 1 if time_column is not None else 0
    n_data = n_columns - first_data
    if n_data < 1:
        raise InputError("holds a time column but no data column", source=path)

    def per_column(key: str) -> list[str] | None:
        if key not in comments:
            return None
        parts = _split(comments[key], delimiter)
        if len(parts) == n_columns:
            parts = parts[first_data:]
        if len(parts) != n_data:
            raise InputError(
                f"comment row has {len(parts)} entries for {n_data} channels",
                source=path,
                field=key,
            )
        return parts

    comment_units = per_column("units")
    built = build_channels(
        names[first_data:],
        nodes=per_column("nodes"),
        directions=per_column("directions"),
        units=comment_units or units[first_data:],
        sensitivities=per_column("sensitivities"),
        source=path,
    )
    metadata: dict[str, Any] = {
        k: v for k, v in comments.items() if k not in (*_RATE_KEYS, "start_time_s", *_PER_COLUMN)
    }
    metadata.update({"source_file": str(path), "source_format": "csv"})
    if rate_note:
        metadata["sample_rate_estimated"] = True
        metadata["sample_rate_note"] = rate_note
    recording = Recording(
        data=np.ascontiguousarray(values[:, first_data:].T),
        sample_rate_hz=rate,
        channels=built,
        start_time_s=start,
        metadata=metadata,
    )
    return recording if channels is None else recording.select(list(channels))
