"""Universal File Format (UFF/UNV) time histories: dataset 58 (ASCII) and 58b (binary).

A UFF file is a sequence of data sets, each framed by lines holding only ``-1``. The line
after the opening delimiter gives the data-set number; ``58b`` adds the byte order, the
floating-point format, the number of ASCII header lines (11) and the byte count of the
binary block that follows them. Every 58 record holds one function (here: one channel);
the records of a file become the channels of one :class:`~railmodal.recording.Recording`.

This parser is written for the dialects found in real exports (Simcenter Testlab, DASP,
HBM catman, LMS, ARTeMIS, pyuff):

- CR/LF line ends, trailing blanks, short last data lines, stray newlines after a 58b block;
- a ``-1`` inside a header field (only a line holding nothing but ``-1`` is a delimiter);
- Fortran ``D`` exponents, three-digit exponents and fields that touch (``1.0E+00-2.0E+00``);
- UTF-8 or Latin-1 text in the ID and unit lines (``m/s²``);
- ``NaN`` written as text (railmodal writes NaN, never 0);
- 58b blocks declared larger than their data, big- or little-endian.

Channel names come from the response entity name, else the first ID line, else
``node+direction``; the node from the response node number (or a ``12+Z`` style entity
name); the direction from the response direction code (1..3 → +x..+z, −1..−3 → −x..−z).
The sampling rate is ``1 / abscissa increment``, snapped to the round rate the printed
increment stands for (``9.76562E-04`` → 1024 Hz).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railmodal.checks import check_layout
from railmodal.errors import InputError
from railmodal.io.readers._common import as_text, build_channels, normalise_direction, reading
from railmodal.recording import Recording

#: Direction codes of UFF records (1..3 translations, 4..6 rotations; negative: reversed).
DIRECTION_FROM_CODE = {1: "+x", 2: "+y", 3: "+z", -1: "-x", -2: "-y", -3: "-z"}
CODE_FROM_DIRECTION = {v: k for k, v in DIRECTION_FROM_CODE.items()}

#: Ordinate data types: code -> (numpy base type, complex?)
ORDINATE_TYPES = {2: ("f4", False), 4: ("f8", False), 5: ("f4", True), 6: ("f8", True)}

#: Function types of record 6 (subset used in messages).
FUNCTION_TYPES = {
    0: "general or unknown",
    1: "time response",
    2: "auto spectrum",
    3: "cross spectrum",
    4: "frequency response function",
    5: "transmissibility",
    6: "coherence",
    7: "auto correlation",
    8: "cross correlation",
    9: "power spectral density",
    10: "energy spectral density",
    11: "probability density function",
    12: "spectrum",
}

#: SI unit assumed from the ordinate specific data type when the unit label is blank.
UNIT_FROM_SPEC_TYPE = {8: "m", 9: "N", 11: "m/s", 12: "m/s^2", 13: "N", 15: "Pa", 21: "Pa"}

_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[EeDd][-+]?\d+)?|[-+]?(?:nan|inf)", re.I)


@dataclass(frozen=True)
class UffBlock:
    """One data set of a UFF file, split but not interpreted.

    Parameters
    ----------
    index : int
        0-based position in the file.
    dataset : int
        Data-set number (58, 55, 15, ...).
    binary : bool
        True for a ``b`` data set (58b).
    header : bytes
        The data-set number line.
    lines : list of bytes
        ASCII lines after the number line (the 11 header lines only for 58b).
    first_line : int
        1-based line number of ``lines[0]`` in the file (binary blocks count as no line).
    payload : memoryview or None
        Binary block of a ``b`` data set (a view into the file's bytes).
    """

    index: int
    dataset: int
    binary: bool
    header: bytes
    lines: list[bytes]
    first_line: int
    payload: memoryview | None = None


def _split_lines_until_delimiter(
    buf: bytes, pos: int, line_no: int
) -> tuple[list[bytes], int, int, bool]:
    """Lines from ``pos`` up to the next delimiter line; returns (lines, pos, line_no, found)."""
    lines: list[bytes] = []
    n = len(buf)
    while pos < n:
        end = buf.find(b"\n", pos)
        if end < 0:
            end = n
        line = buf[pos:end].rstrip(b"\r")
        pos = end + 1
        line_no += 1
        if line.strip() == b"-1":
            return lines, pos, line_no, True
        lines.append(line)
    return lines, pos, line_no, False


def iter_blocks(buf: bytes, source: str | Path) -> Iterator[UffBlock]:
    """Split a UFF file's bytes into :class:`UffBlock` objects.

    Parameters
    ----------
    buf : bytes
        The whole file.
    source : str or Path
        File name used in the messages.

    Yields
    ------
    UffBlock
        One data set of the file, in file order.

    Raises
    ------
    InputError
        Empty file, text before the first delimiter, a data set without number or end
        delimiter, a 58b block shorter than declared.
    """
    n = len(buf)
    pos, line_no, index = 0, 0, 0
    if re.search(rb"\S", buf) is None:
        raise InputError("file is empty", source=source)
    while True:
        # skip blank lines, expect a delimiter
        while pos < n:
            end = buf.find(b"\n", pos)
            end = n if end < 0 else end
            line = buf[pos:end].strip()
            if line:
                break
            pos = end + 1
            line_no += 1
        if pos >= n:
            return
        end = buf.find(b"\n", pos)
        end = n if end < 0 else end
        line = buf[pos:end].strip()
        if line != b"-1":
            what = "the first data set" if index == 0 else f"data set {index + 1}"
            raise InputError(
                f"line {line_no + 1}: expected the UFF delimiter '-1' before {what}, found "
                f"{as_text(line[:40])!r} (not a universal file?)",
                source=source,
            )
        pos, line_no = end + 1, line_no + 1
        if pos >= n:
            return  # a trailing lone delimiter: tolerated
        end = buf.find(b"\n", pos)
        end = n if end < 0 else end
        header = buf[pos:end].rstrip(b"\r")
        pos, line_no = end + 1, line_no + 1
        tokens = header.split()
        if not tokens:
            raise InputError(f"line {line_no}: data-set number missing after '-1'", source=source)
        number = tokens[0].decode("latin-1")
        binary = number.lower().endswith("b")
        try:
            dataset = int(number[:-1] if binary else number)
        except ValueError:
            raise InputError(
                f"line {line_no}: {number!r} is not a data-set number", source=source
            ) from None
        if binary:
            if dataset != 58:
                raise InputError(
                    f"line {line_no}: binary data set {number} is not supported (only 58b)",
                    source=source,
                )
            try:
                n_ascii = int(tokens[3])
                n_bytes = int(tokens[4])
            except (IndexError, ValueError):
                raise InputError(
                    f"line {line_no}: malformed 58b header {as_text(header.strip())!r} "
                    "(expected byte order, format, header lines, byte count)",
                    source=source,
                ) from None
            lines = []
            start_line = line_no + 1
            for _ in range(n_ascii):
                if pos >= n:
                    raise InputError(
                        f"58b record {index + 1} (line {start_line}): file ends inside the "
                        f"{n_ascii}-line header",
                        source=source,
                    )
                end = buf.find(b"\n", pos)
                end = n if end < 0 else end
                lines.append(buf[pos:end].rstrip(b"\r"))
                pos, line_no = end + 1, line_no + 1
            if n_bytes < 0 or pos + n_bytes > n:
                raise InputError(
                    f"58b record {index + 1} (line {start_line}) is cut: it declares "
                    f"{n_bytes} bytes of data, the file holds {max(0, n - pos)} more",
                    source=source,
                )
            payload = memoryview(buf)[pos : pos + n_bytes]  # no copy of the samples
            pos += n_bytes
            # tolerate stray newlines / blanks before the closing delimiter
            rest, pos, line_no, found = _split_lines_until_delimiter(buf, pos, line_no)
            if not found:
                raise InputError(
                    f"58b record {index + 1}: closing '-1' delimiter missing (file cut?)",
                    source=source,
                )
            if any(r.strip() for r in rest):
                raise InputError(
                    f"58b record {index + 1}: {sum(len(r) for r in rest)} unexpected bytes "
                    "between the binary block and the closing '-1' (wrong byte count?)",
                    source=source,
                )
            yield UffBlock(index, dataset, True, header, lines, start_line, payload)
        else:
            start_line = line_no + 1
            lines, pos, line_no, found = _split_lines_until_delimiter(buf, pos, line_no)
            if not found:
                raise InputError(
                    f"data set {dataset} starting at line {start_line - 1}: closing '-1' "
                    "delimiter missing (file cut?)",
                    source=source,
                )
            yield UffBlock(index, dataset, False, header, lines, start_line)
        index += 1


def parse_numbers(
    lines: Sequence[bytes], first_line: int, source: str | Path, where: str
) -> tuple[np.ndarray, list[bytes]]:
    """Parse whitespace-separated (or touching) Fortran numbers; ``D`` exponents allowed.

    Parameters
    ----------
    lines : sequence of bytes
        Text lines holding only numbers.
    first_line : int
        1-based line number of ``lines[0]`` in the file (for messages).
    source : str or Path
        File name used in the messages.
    where : str
        Record description used as the error's field (``"record 3 (58)"``).

    Returns
    -------
    values : numpy.ndarray
        The values (float64) in file order.
    tokens : list of bytes
        The tokens as written (to count printed digits).

    Raises
    ------
    InputError
        Naming the line and the text that is not a number.
    """
    joined = b" ".join(lines).replace(b"D", b"E").replace(b"d", b"e")
    tokens = joined.split()
    try:
        return np.asarray(tokens).astype(np.float64) if tokens else np.empty(0), tokens
    except ValueError:
        pass
    out: list[bytes] = []
    for offset, line in enumerate(lines):
        for written in line.split():
            token = written.replace(b"D", b"E").replace(b"d", b"e")
            parts = _NUMBER.findall(token)
            if not parts or b"".join(parts) != token:
                raise InputError(  # quote the text as written, not as normalised
                    f"line {first_line + offset}: {as_text(written[:30])!r} is not a number",
                    source=source,
                    field=where,
                )
            out.extend(parts)
    return np.asarray(out).astype(np.float64), out


def _int(text: bytes, what: str, line_no: int, source: str | Path, where: str) -> int:
    try:
        return int(text.strip() or b"0")
    except ValueError:
        raise InputError(
            f"line {line_no}: {what} {as_text(text.strip())!r} is not an integer",
            source=source,
            field=where,
        ) from None


@dataclass(frozen=True)
class Uff58Record:
    """One function (data set 58 / 58b), decoded.

    Parameters
    ----------
    index : int
        Position of the data set in the file (0-based).
    id_lines : tuple of str
        The five ID lines (record 1–5).
    function_type : int
        Record 6 function type (1: time response, 4: FRF, ... see :data:`FUNCTION_TYPES`).
    response_entity : str
        Response entity name (10 characters in the standard).
    response_node : int
        Response node number.
    response_direction : int
        Response direction code (1..3 = +x..+z, negative reversed, 4..6 rotations, 0
        scalar).
    reference_entity : str
        Reference entity name.
    reference_node : int
        Reference node number.
    reference_direction : int
        Reference direction code (as ``response_direction``).
    ordinate_type : int
        2/4 real single/double, 5/6 complex single/double.
    n_points : int
        Declared number of points.
    even : bool
        Evenly spaced abscissa.
    abscissa_min, abscissa_increment : float
        First abscissa value and spacing (s for time data).
    abscissa_increment_digits : int
        Significant digits the increment was printed with (for snapping the rate).
    abscissa_spec_type : int
        Specific data type of the abscissa (17: time, 18: frequency).
    abscissa_unit : str
        Abscissa unit label (``"s"`` for time data).
    ordinate_spec_type : int
        Specific data type of the ordinate (12: acceleration ...).
    ordinate_label : str
        Ordinate label.
    ordinate_unit : str
        Ordinate unit label.
    values : numpy.ndarray
        Ordinate values (float or complex), ``(n_points,)``; for 58b real data a read-only
        view into the file's bytes.
    abscissa : numpy.ndarray or None
        Abscissa values of an unevenly spaced record.
    binary : bool
        Read from a 58b data set.
    """

    index: int
    id_lines: tuple[str, ...]
    function_type: int
    response_entity: str
    response_node: int
    response_direction: int
    reference_entity: str
    reference_node: int
    reference_direction: int
    ordinate_type: int
    n_points: int
    even: bool
    abscissa_min: float
    abscissa_increment: float
    abscissa_increment_digits: int
    abscissa_spec_type: int
    abscissa_unit: str
    ordinate_spec_type: int
    ordinate_label: str
    ordinate_unit: str
    values: np.ndarray = field(repr=False)
    abscissa: np.ndarray | None = field(default=None, repr=False)
    binary: bool = False


def _entity_fields(line: str) -> tuple[str, int, int, str, int, int]:
    """Parse the entity part of record 6 (fixed columns, else tokens from the right)."""
    try:
        return (
            line[31:41].strip(),
            int(line[41:51] or 0),
            int(line[51:55] or 0),
            line[56:66].strip(),
            int(line[66:76] or 0),
            int(line[76:80] or 0),
        )
    except ValueError:
        pass
    match = re.match(
        r"^\s*-?\d+\s+-?\d+\s+-?\d+\s+-?\d+\s+(.*?)\s+(-?\d+)\s+(-?\d+)\s+(.*?)\s+(-?\d+)\s+(-?\d+)\s*$",
        line,
    )
    if not match:
        raise ValueError(line)
    g = match.groups()
    return g[0], int(g[1]), int(g[2]), g[3], int(g[4]), int(g[5])


def _digits(token: bytes) -> int:
    mantissa = re.split(rb"[EeDd]", token.strip().lstrip(b"+-"))[0]
    digits = mantissa.replace(b".", b"").lstrip(b"0")
    return max(1, len(digits))


def snap_rate(increment_s: float, digits: int) -> float:
    """Sampling rate ``1/increment`` snapped to the roundest rate the printed value allows.

    Parameters
    ----------
    increment_s : float
        Abscissa increment as read, in s.
    digits : int
        Significant digits it was printed with.

    Returns
    -------
    float
        Rate in Hz.
    """
    rate = 1.0 / increment_s
    tolerance = 0.5 * 10.0 ** (1 - digits) * 1.01
    for decimals in range(0, 7):
        candidate = round(rate, decimals)
        if candidate > 0 and abs(candidate * increment_s - 1.0) <= tolerance:
            return float(candidate)
    return rate


def decode_record58(block: UffBlock, source: str | Path) -> Uff58Record:
    """Decode a 58/58b :class:`UffBlock`.

    Parameters
    ----------
    block : UffBlock
        A data set 58 split by :func:`iter_blocks`.
    source : str or Path
        File name used in the messages.

    Returns
    -------
    Uff58Record
        The header fields and the values (ordinate in its unit, abscissa in s or Hz).

    Raises
    ------
    InputError
        Missing header lines, non-integer fields, text in numeric fields, fewer (or more)
        values than declared, unsupported ordinate or floating-point formats.
    """
    where = f"record {block.index + 1} (58{'b' if block.binary else ''})"
    lines = block.lines
    if len(lines) < 11:
        raise InputError(
            f"has {len(lines)} header lines, a 58 record needs 11", source=source, field=where
        )
    text = [as_text(line) for line in lines[:11]]
    ln = block.first_line
    id_lines = tuple("" if t.strip() == "NONE" else t.strip() for t in text[:5])
    rec6 = text[5]
    try:
        function_type = int(rec6[0:5] or 0)
        ent = _entity_fields(rec6.ljust(80))
    except ValueError:
        raise InputError(
            f"line {ln + 5}: record 6 {rec6.strip()!r} is not 'function type, ..., entity, "
            "node, direction'",
            source=source,
            field=where,
        ) from None
    numbers7, tokens7 = parse_numbers([lines[6]], ln + 6, source, where)
    if numbers7.size < 5:
        raise InputError(
            f"line {ln + 6}: record 7 needs data type, points, spacing, minimum and "
            f"increment, found {numbers7.size} numbers",
            source=source,
            field=where,
        )
    ordinate_type = int(numbers7[0])
    n_points = int(numbers7[1])
    even = int(numbers7[2]) == 1
    abscissa_min, increment = float(numbers7[3]), float(numbers7[4])
    if n_points < 0 or numbers7[1] != n_points:
        raise InputError(
            f"line {ln + 6}: number of points {numbers7[1]!r} is not a count",
            source=source,
            field=where,
        )

    def axis(line: str, line_no: int) -> tuple[int, str, str]:
        spec = _int(line[0:10].encode(), "specific data type", line_no, source, where)
        return spec, line[26:46].strip(), line[47:].strip()

    abscissa_spec, _, abscissa_unit = axis(text[7], ln + 7)
    ordinate_spec, ordinate_label, ordinate_unit = axis(text[8], ln + 8)
    if ordinate_type not in ORDINATE_TYPES:
        raise InputError(
            f"line {ln + 6}: ordinate data type {ordinate_type} is not 2, 4, 5 or 6 "
            "(real/complex, single/double)",
            source=source,
            field=where,
        )
    base, is_complex = ORDINATE_TYPES[ordinate_type]
    per_point = (2 if is_complex else 1) + (0 if even else 1)
    expected = n_points * per_point
    if block.binary:
        header_tokens = block.header.split()
        try:
            byte_order = int(header_tokens[1])
            fp_format = int(header_tokens[2])
        except (IndexError, ValueError):
            raise InputError(
                "58b header lacks byte order and floating-point format", source=source, field=where
            ) from None
        if fp_format != 2:
            raise InputError(
                f"floating-point format {fp_format} is not supported (only 2: IEEE 754)",
                source=source,
                field=where,
            )
        if byte_order not in (1, 2):
            raise InputError(
                f"byte order {byte_order} is not 1 (little endian) or 2 (big endian)",
                source=source,
                field=where,
            )
        dtype = np.dtype(("<" if byte_order == 1 else ">") + base)
        payload = block.payload or b""
        needed = expected * dtype.itemsize
        if len(payload) < needed:
            raise InputError(
                f"declares {n_points} points ({needed} bytes) but its binary block holds "
                f"{len(payload)} bytes",
                source=source,
                field=where,
            )
        raw = np.frombuffer(payload, dtype=dtype, count=expected)
        if not dtype.isnative:
            raw = raw.astype(dtype.newbyteorder("="))
    else:
        raw, _ = parse_numbers(lines[11:], ln + 11, source, where)
        if raw.size != expected:
            raise InputError(
                f"declares {n_points} points ({expected} numbers) but holds {raw.size} "
                f"({'truncated file?' if raw.size < expected else 'extra numbers'})",
                source=source,
                field=where,
            )
        # ASCII values stay float64: the printed decimals are closer to it than to float32
    if per_point == 1:
        abscissa, values = None, raw  # evenly spaced real data: no copy
    else:
        matrix = raw.reshape(n_points, per_point)
        abscissa = None if even else matrix[:, 0].astype(np.float64)
        body = matrix[:, 0 if even else 1 :]
        values = body[:, 0] + 1j * body[:, 1] if is_complex else body[:, 0].copy()
    return Uff58Record(
        index=block.index,
        id_lines=id_lines,
        function_type=function_type,
        response_entity="" if ent[0] == "NONE" else ent[0],
        response_node=ent[1],
        response_direction=ent[2],
        reference_entity="" if ent[3] == "NONE" else ent[3],
        reference_node=ent[4],
        reference_direction=ent[5],
        ordinate_type=ordinate_type,
        n_points=n_points,
        even=even,
        abscissa_min=abscissa_min,
        abscissa_increment=increment,
        abscissa_increment_digits=_digits(tokens7[4]) if len(tokens7) > 4 else 6,
        abscissa_spec_type=abscissa_spec,
        abscissa_unit="" if abscissa_unit == "NONE" else abscissa_unit,
        ordinate_spec_type=ordinate_spec,
        ordinate_label="" if ordinate_label == "NONE" else ordinate_label,
        ordinate_unit="" if ordinate_unit == "NONE" else ordinate_unit,
        values=values,
        abscissa=abscissa,
        binary=block.binary,
    )


def read_uff_bytes(path: str | Path) -> bytes:
    """Return the bytes of the file at ``path`` (one read).

    Parameters
    ----------
    path : str or Path
        The UFF file.

    Returns
    -------
    bytes
        Its content.

    Raises
    ------
    InputError
        Missing, a folder, or unreadable.
    """
    with reading(path, "UFF"):
        return Path(path).read_bytes()


def read_uff58_records(path: str | Path) -> tuple[list[Uff58Record], dict[int, int]]:
    """All 58/58b records of a UFF file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    records : list of Uff58Record
        In file order.
    other_datasets : dict
        Data-set number → count of the other data sets in the file (skipped).
    """
    buf = read_uff_bytes(path)
    records: list[Uff58Record] = []
    others: dict[int, int] = {}
    with reading(path, "UFF"):
        for block in iter_blocks(buf, path):
            if block.dataset == 58:
                records.append(decode_record58(block, path))
            else:
                others[block.dataset] = others.get(block.dataset, 0) + 1
    return records, others


_ENTITY_NODE_DIR = re.compile(r"^\s*(?P<node>[^:+\-\s][^:\s]*?)\s*:?\s*(?P<dir>[+-][XYZxyz])\s*$")


def _channel_fields(record: Uff58Record) -> tuple[str, str, str, dict]:
    """Node text, direction and unit of a record, plus notes."""
    notes: dict = {}
    node = str(record.response_node) if record.response_node else ""
    direction = DIRECTION_FROM_CODE.get(record.response_direction, "")
    if abs(record.response_direction) in (4, 5, 6):
        notes["rotation_code"] = record.response_direction
    match = _ENTITY_NODE_DIR.match(record.response_entity)
    if match:
        node = node or match.group("node")
        if not direction and "rotation_code" not in notes:
            direction = normalise_direction(match.group("dir")) or ""
    unit = record.ordinate_unit
    if not unit:
        unit = UNIT_FROM_SPEC_TYPE.get(record.ordinate_spec_type, "")
        if unit:
            notes["unit_from_spec_type"] = record.ordinate_spec_type
    return node, direction, unit, notes


def _railmodal_fields(record: Uff58Record) -> dict[str, str]:
    """``key=value`` pairs railmodal writes into ID lines 4 and 5."""
    out = {}
    for line in record.id_lines[3:5]:
        for part in line.split(";"):
            if "=" in part:
                key, value = part.split("=", 1)
                out[key.strip()] = value.strip()
    return out


def _pick_names(records: Sequence[Uff58Record]) -> list[str]:
    written_by_us = all(r.id_lines[1].startswith("railmodal") for r in records)
    candidates = []
    if written_by_us:
        candidates.append([r.id_lines[0] for r in records])
    candidates.append([r.response_entity for r in records])
    candidates.append([r.id_lines[0] for r in records])
    candidates.append(
        [
            f"{r.response_node}{DIRECTION_FROM_CODE.get(r.response_direction, '')}"
            if r.response_node
            else ""
            for r in records
        ]
    )
    for names in candidates:
        if all(names) and len(set(names)) == len(names):
            return names
    for names in candidates:
        if all(names):
            return names
    return [f"ch{i + 1}" for i in range(len(records))]


def read_uff(
    path: str | Path,
    *,
    channels: Sequence[str | int] | None = None,
) -> Recording:
    """Read the time histories (58/58b, function type 1 or 0) of a UFF file.

    Parameters
    ----------
    path : str or Path
        ``.uff``/``.unv`` file.
    channels : sequence of str or int, optional
        Channels to keep (names or 0-based indices), default all.

    Returns
    -------
    Recording
        One channel per time record, in file order; ``metadata["uff"]`` lists the ID
        lines of the first record and the skipped data sets.

    Raises
    ------
    InputError
        Malformed file (see :func:`iter_blocks`, :func:`decode_record58`), no time record,
        records of different length or rate, unevenly sampled records, complex data.
    """
    records, others = read_uff58_records(path)
    time_records = [
        r for r in records if r.function_type in (0, 1) and r.abscissa_spec_type in (0, 17)
    ]
    if not time_records:
        found = ", ".join(
            f"{FUNCTION_TYPES.get(r.function_type, f'type {r.function_type}')}" for r in records
        )
        sets = ", ".join(f"{k}×{v}" for k, v in sorted(others.items()))
        raise InputError(
            "holds no time-history record (data set 58, function type 1); found "
            + (found or "no data set 58")
            + (f"; other data sets {sets}" if sets else ""),
            source=path,
        )
    for r in time_records:
        if np.iscomplexobj(r.values):
            raise InputError(
                "is complex; a time history must be real",
                source=path,
                field=f"record {r.index + 1}",
            )
    names = _pick_names(time_records)
    rates: list[float | None] = []
    for r in time_records:
        if r.even:
            rates.append(
                snap_rate(r.abscissa_increment, r.abscissa_increment_digits)
                if r.abscissa_increment > 0
                else None
            )
        else:
            x = r.abscissa if r.abscissa is not None else np.empty(0)
            steps = np.diff(x)
            if x.size < 2 or np.any(steps <= 0) or np.ptp(steps) > 1e-6 * np.mean(steps):
                raise InputError(
                    "abscissa is not evenly spaced; resample it to a constant rate first",
                    source=path,
                    field=f"record {r.index + 1}",
                )
            rates.append(float((x.size - 1) / (x[-1] - x[0])))
    rate = check_layout(names, [r.n_points for r in time_records], rates, path)
    for name, r in zip(names, time_records, strict=True):
        if abs(r.abscissa_min - time_records[0].abscissa_min) > 0.5 / rate:
            raise InputError(
                f"starts at {r.abscissa_min:.9g} s but channel {names[0]!r} at "
                f"{time_records[0].abscissa_min:.9g} s (records not synchronous)",
                source=path,
                field=f"channel {name}",
            )
    node_dirs = [_channel_fields(r) for r in time_records]
    written_by_us = all(r.id_lines[1].startswith("railmodal") for r in time_records)
    ours = [_railmodal_fields(r) if written_by_us else {} for r in time_records]
    nodes = [o.get("node", nd[0]) for o, nd in zip(ours, node_dirs, strict=True)]
    directions = [o.get("direction", nd[1]) for o, nd in zip(ours, node_dirs, strict=True)]
    table = build_channels(
        names,
        nodes=nodes,
        directions=directions,
        units=[nd[2] for nd in node_dirs],
        sensitivities=[o.get("sensitivity") for o in ours],
        source=path,
    )
    keep = list(range(len(time_records)))
    if channels is not None:
        lookup = {c.name: i for i, c in enumerate(table)}
        keep = []
        for item in channels:
            if isinstance(item, int | np.integer) and 0 <= int(item) < len(table):
                keep.append(int(item))
            elif item in lookup:
                keep.append(lookup[item])
            else:
                raise InputError(
                    f"no channel {item!r} (have {', '.join(lookup)})", source=path, field="channels"
                )
    dtype = np.result_type(*[time_records[i].values.dtype for i in keep])
    data = np.empty((len(keep), time_records[0].n_points), dtype=dtype)
    for row, i in enumerate(keep):
        data[row] = time_records[i].values
    first = time_records[0]
    metadata = {
        "source_file": str(path),
        "source_format": "uff",
        "uff": {
            "id_lines": list(first.id_lines),
            "binary": first.binary,
            "other_datasets": {str(k): v for k, v in sorted(others.items())},
            "skipped_58_records": len(records) - len(time_records),
            "notes": {table[i].name: node_dirs[i][3] for i in keep if node_dirs[i][3]},
        },
    }
    return Recording(
        data=data,
        sample_rate_hz=rate,
        channels=tuple(table[i] for i in keep),
        start_time_s=first.abscissa_min,
        metadata=metadata,
    )
