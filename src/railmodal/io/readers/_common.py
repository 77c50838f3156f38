"""Helpers shared by the format readers: error wrapping, channel-table normalisation."""

from __future__ import annotations

import contextlib
import csv
import logging
import math
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from railmodal.errors import InputError
from railmodal.io._oserror import file_access_message
from railmodal.recording import DIRECTIONS, Channel
from railmodal.units import canonical_unit

_DIRECTION_RE = re.compile(r"^\s*([+-]?)\s*([xyzXYZ])\s*([+-]?)\s*$")


@contextlib.contextmanager
def reading(path: str | Path, what: str) -> Iterator[None]:
    """Turn any unexpected exception of a third-party parser into one :class:`InputError`.

    ``InputError`` passes through unchanged and ``KeyboardInterrupt`` is not caught. A
    ``MemoryError`` (typically a corrupt size field) becomes an ``InputError`` saying so;
    everything else becomes ``"<path>: not a readable <what> file (<reason>)"``.

    Parameters
    ----------
    path : str or Path
        The file being read, named in the message.
    what : str
        The format, for the message (e.g. ``"UFF"``).

    Yields
    ------
    None
        Control, with the exceptions of the block translated.

    Raises
    ------
    InputError
        For any exception of the block except :class:`KeyboardInterrupt`.
    """
    try:
        yield
    except InputError:
        raise
    except MemoryError:
        raise InputError(
            f"cannot be loaded as {what}: it declares more data than fits in memory "
            "(corrupt header, or too large a file)",
            source=path,
        ) from None
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        raise InputError(file_access_message(exc), source=path) from None
    except Exception as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if len(reason) > 160:
            reason = reason[:157] + "..."
        raise InputError(f"not a readable {what} file ({reason})", source=path) from None


def one_line(text: str | None, limit: int = 300) -> str | None:
    """Return ``text`` with control characters escaped and cut to ``limit`` characters.

    Parameters
    ----------
    text : str or None
        The text, e.g. a header field of a file.
    limit : int, optional
        Most characters kept (default 300); a longer text ends in ``"..."``.

    Returns
    -------
    str or None
        The printable text, or None for None.
    """
    if text is None:
        return None
    cleaned = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in str(text))
    return cleaned if len(cleaned) <= limit else cleaned[: limit - 3] + "..."


def normalise_direction(text: Any) -> str | None:
    """Return the direction ``"+x".."-z"`` from ``"x"``, ``"+X"``, ``"X-"``, ``"-y"``.

    ``""`` for a blank; ``None`` for a text that is not a translational direction (e.g.
    ``"RX"``).

    Parameters
    ----------
    text : object
        The direction as stored (str, bytes or None).

    Returns
    -------
    str or None
        One of ``+x -x +y -y +z -z``, ``""`` for a blank or scalar direction, None when not
        understood.
    """
    if text is None:
        return ""
    s = str(text).strip()
    if s in ("", "0", "NONE", "none", "scalar", "Scalar"):
        return ""
    match = _DIRECTION_RE.match(s)
    if not match:
        return None
    sign = match.group(1) or match.group(3) or "+"
    result = f"{sign}{match.group(2).lower()}"
    return result if result in DIRECTIONS else None


def unique_names(names: Sequence[str]) -> list[str]:
    """Return the names made unique by appending ``" (2)"``, ``" (3)"`` ... to repeats.

    Parameters
    ----------
    names : sequence of str
        Channel names as stored.

    Returns
    -------
    list of str
        The names stripped, blanks replaced by ``ch1``, ``ch2`` ..., repeats numbered.
    """
    seen: dict[str, int] = {}
    out = []
    for index, raw in enumerate(names):
        name = str(raw).strip() or f"ch{index + 1}"
        if name in seen:
            seen[name] += 1
            candidate = f"{name} ({seen[name]})"
            while candidate in seen:
                seen[name] += 1
                candidate = f"{name} ({seen[name]})"
            name = candidate
        seen.setdefault(name, 1)
        out.append(name)
    return out


def optional_float(value: Any) -> float | None:
    """Return ``float(value)``, or ``None`` for blanks, NaN and unparsable text.

    Parameters
    ----------
    value : object
        A number, numeric text or bytes, or a blank.

    Returns
    -------
    float or None
        The finite number, or None.
    """
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if isinstance(value, str) and not value.strip():
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def as_text(value: Any) -> str:
    """Return bytes / numpy strings decoded to ``str`` (UTF-8, then Latin-1).

    Parameters
    ----------
    value : object
        Bytes, a numpy string, any object or None.

    Returns
    -------
    str
        The text; ``""`` for None.
    """
    if isinstance(value, bytes):
        try:
            return value.decode("utf-8")
        except UnicodeDecodeError:
            return value.decode("latin-1")
    return "" if value is None else str(value)


def build_channels(
    names: Sequence[str],
    *,
    nodes: Sequence[Any] | None = None,
    directions: Sequence[Any] | None = None,
    units: Sequence[Any] | None = None,
    sensitivities: Sequence[Any] | None = None,
    source: str | Path | None = None,
) -> tuple[Channel, ...]:
    """Return the channel table from parallel lists (any may be ``None``), validated.

    Parameters
    ----------
    names : sequence of str
        Channel names (made unique by :func:`unique_names`).
    nodes : sequence, optional
        Node (measurement point) per channel.
    directions : sequence, optional
        Direction per channel (see :func:`normalise_direction`).
    units : sequence, optional
        Unit per channel, e.g. ``"m/s^2"`` (made canonical).
    sensitivities : sequence, optional
        Sensitivity per channel, in the channel's unit per V (blank: unknown).
    source : str or Path, optional
        The file, named in errors.

    Returns
    -------
    tuple of Channel
        One channel per name.

    Raises
    ------
    InputError
        If a list has the wrong length or a direction is not understood.
    """
    n = len(names)
    lists = {
        "nodes": nodes,
        "directions": directions,
        "units": units,
        "sensitivities": sensitivities,
    }
    for key, values in lists.items():
        if values is not None and len(values) != n:
            raise InputError(f"{len(values)} entries for {n} channels", source=source, field=key)
    final_names = unique_names([as_text(v) for v in names])
    channels = []
    for i, name in enumerate(final_names):
        direction_text = as_text(directions[i]) if directions is not None else ""
        direction = normalise_direction(direction_text)
        if direction is None:
            raise InputError(
                f"direction {direction_text!r} is not one of +x, -x, +y, -y, +z, -z",
                source=source,
                field=f"channel {name}",
            )
        channels.append(
            Channel(
                name=name,
                node=as_text(nodes[i]).strip() if nodes is not None else "",
                direction=direction,
                unit=canonical_unit(as_text(units[i])) if units is not None else "",
                sensitivity=optional_float(sensitivities[i]) if sensitivities is not None else None,
            )
        )
    return tuple(channels)


SIDECAR_SUFFIX = ".channels.csv"
"""Suffix of a channel-table file beside a recording (``run1.wav.channels.csv``)."""


def read_channel_table(path: str | Path) -> list[dict[str, str]]:
    """Read a channel table CSV (columns ``name, node, direction, unit, sensitivity``).

    Parameters
    ----------
    path : str or Path
        The CSV file (UTF-8, a byte-order mark is allowed).

    Returns
    -------
    list of dict
        One dict per row with the columns present (all text).
    """
    path = Path(path)
    with reading(path, "channel table"):
        text = path.read_text(encoding="utf-8-sig")
        rows = list(csv.DictReader(line for line in text.splitlines() if line.strip()))
    if not rows:
        raise InputError("channel table has no rows", source=path)
    if "name" not in rows[0]:
        raise InputError(
            "channel table needs a 'name' column (and optionally node, direction, unit, "
            "sensitivity)",
            source=path,
        )
    return rows


# -- files holding named arrays (NPZ, MAT, HDF5) -------------------------------------------

DATA_KEYS = ("data", "signals", "samples", "acc", "x")
RATE_KEYS = ("sample_rate_hz", "fs", "Fs", "FS", "sample_rate", "sampling_rate", "srate", "rate")
INTERVAL_KEYS = ("dt", "sample_interval_s", "time_increment", "wf_increment")
TIME_KEYS = ("time_s", "time", "t")
NAME_KEYS = ("channels", "channel_names", "names", "labels")
NODE_KEYS = ("nodes", "node", "channel_nodes")
DIRECTION_KEYS = ("directions", "direction", "channel_directions")
UNIT_KEYS = ("units", "unit", "channel_units")
SENSITIVITY_KEYS = ("sensitivities", "sensitivity", "channel_sensitivities")
START_KEYS = ("start_time_s", "t0", "start_time")


def _first(variables: dict[str, Any], keys: Sequence[str]) -> tuple[str | None, Any]:
    for key in keys:
        if key in variables:
            return key, variables[key]
    return None, None


def _text_list(value: Any, n: int | None = None) -> list[str] | None:
    import numpy as np

    if value is None:
        return None
    if isinstance(value, str | bytes):
        items = [value]
    else:
        array = np.asarray(value, dtype=object).reshape(-1)
        items = list(array)
    out = [as_text(v).strip() for v in items]
    return out


def _scalar(value: Any, key: str | None, source: str | Path | None) -> float:
    import numpy as np

    array = np.asarray(value)
    if array.size != 1:
        raise InputError(f"expected one number, got {array.size} values", source=source, field=key)
    try:
        return float(array.reshape(-1)[0])
    except (TypeError, ValueError):
        raise InputError(
            f"expected a number, got {as_text(array.reshape(-1)[0])!r}", source=source, field=key
        ) from None


def recording_from_variables(
    variables: dict[str, Any],
    source: str | Path,
    *,
    orientation: str = "channels_first",
    sample_rate_hz: float | None = None,
    source_format: str = "",
) -> Any:
    """Build a :class:`Recording` from named arrays (``data``, ``fs``, ``channels`` ...).

    Parameters
    ----------
    variables : dict
        Name → value as loaded from the file.
    source : str or Path
        The file (for messages).
    orientation : {"channels_first", "auto"}
        ``data`` is ``(n_channels, n_samples)``; ``"auto"`` also accepts
        ``(n_samples, n_channels)``, decided by the number of channel names or, without
        names, by taking the longer dimension as time.
    sample_rate_hz : float, optional
        Rate to use when the file stores none (an error if it stores a different one).
    source_format : str
        Format name stored in ``metadata["source_format"]``.

    Returns
    -------
    Recording
        The recording, with the channel fields, start time and metadata the file stores.
    """
    import json

    import numpy as np

    from railmodal.recording import Recording

    data_key, data = _first(variables, DATA_KEYS)
    if data is None:
        numeric = [
            k
            for k, v in variables.items()
            if isinstance(v, np.ndarray)
            and v.dtype.kind in "fiu"
            and v.ndim in (1, 2)
            and v.size > 1
            and k not in TIME_KEYS
        ]
        if len(numeric) != 1:
            raise InputError(
                "no 'data' array (channels × samples); found "
                + (", ".join(sorted(variables)) or "nothing"),
                source=source,
            )
        data_key, data = numeric[0], variables[numeric[0]]
    data = np.asarray(data)
    if data.dtype.kind not in "fiu" or data.dtype.kind == "c":
        raise InputError(
            f"holds {data.dtype} values, expected real numbers", source=source, field=data_key
        )
    if data.ndim == 1:
        data = data[None, :]
    if data.ndim != 2:
        raise InputError(
            f"has {data.ndim} dimensions, expected 2 (channels × samples)",
            source=source,
            field=data_key,
        )
    names = _text_list(_first(variables, NAME_KEYS)[1])
    if orientation == "auto":
        if names is not None and len(names) == data.shape[1] and len(names) != data.shape[0]:
            data = data.T
        elif names is None and data.shape[0] > data.shape[1]:
            data = data.T
    elif names is not None and len(names) == data.shape[1] and len(names) != data.shape[0]:
        data = data.T
    n_channels, n_samples = data.shape
    if n_samples == 0 or n_channels == 0:
        raise InputError("holds no sample", source=source, field=data_key)
    rate = None
    key, value = _first(variables, RATE_KEYS)
    if value is not None:
        rate = _scalar(value, key, source)
    else:
        key, value = _first(variables, INTERVAL_KEYS)
        if value is not None:
            interval = _scalar(value, key, source)
            if not interval > 0:
                raise InputError(f"must be > 0 s, got {interval!r}", source=source, field=key)
            rate = 1.0 / interval
        else:
            key, value = _first(variables, TIME_KEYS)
            if value is not None:
                rate = rate_from_time(np.asarray(value, dtype=float).reshape(-1), source, key)
    if rate is None:
        rate = sample_rate_hz
    elif sample_rate_hz is not None and abs(rate - sample_rate_hz) > 1e-9 * rate:
        raise InputError(
            f"file says {rate:g} Hz but {sample_rate_hz:g} Hz was given", source=source, field=key
        )
    if rate is None:
        raise InputError(
            "no sampling rate stored (fs, sample_rate_hz, dt or a time vector); give one",
            source=source,
        )
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"sampling rate {rate!r} is not a positive number", source=source)
    start = 0.0
    key, value = _first(variables, START_KEYS)
    if value is not None:
        start = _scalar(value, key, source)
    else:
        _tkey, tvalue = _first(variables, TIME_KEYS)
        if tvalue is not None and np.asarray(tvalue).size:
            start = float(np.asarray(tvalue, dtype=float).reshape(-1)[0])
    channels = build_channels(
        names if names is not None else [f"ch{i + 1}" for i in range(n_channels)],
        nodes=_text_list(_first(variables, NODE_KEYS)[1]),
        directions=_text_list(_first(variables, DIRECTION_KEYS)[1]),
        units=_text_list(_first(variables, UNIT_KEYS)[1]),
        sensitivities=_text_list(_first(variables, SENSITIVITY_KEYS)[1]),
        source=source,
    )
    metadata: dict[str, Any] = {}
    if "metadata_json" in variables:
        try:
            loaded = json.loads(as_text(np.asarray(variables["metadata_json"]).reshape(-1)[0]))
        except (ValueError, IndexError):
            raise InputError("is not valid JSON", source=source, field="metadata_json") from None
        if isinstance(loaded, dict):
            metadata.update(loaded)
    metadata.update({"source_file": str(source), "source_format": source_format})
    if len(channels) != n_channels:
        raise InputError(
            f"{len(channels)} channel names for {n_channels} data rows",
            source=source,
            field="channels",
        )
    return Recording(
        data=data, sample_rate_hz=rate, channels=channels, start_time_s=start, metadata=metadata
    )


def printed_resolution(texts: Any) -> Any:
    """Rounding of printed numbers: half a unit of the last significant digit.

    Exports such as spreadsheets print a fixed number of significant digits and drop
    trailing zeros (``%g``), so the column's largest count of significant digits ``N``
    applies to every value: the resolution of ``t`` is ``0.5 · 10^(⌊log10 |t|⌋ − N + 1)``
    (``"12.3457"`` among 6-digit values → 5e-5 s; ``"0.3"`` → 5e-7 s). Zero is exact.

    Parameters
    ----------
    texts : sequence of str
        Numbers as printed (``"1.5"``, ``"1.23457e+01"``, ``"12,5"``).

    Returns
    -------
    numpy.ndarray
        Rounding resolution of each value (0 for zero or unreadable text).
    """
    import numpy as np

    digits = []
    values = []
    for text in texts:
        body = str(text).strip().strip('"').lower().replace(",", ".")
        mantissa = body.partition("e")[0].lstrip("+-")
        significant = mantissa.replace(".", "").lstrip("0")
        digits.append(len(significant))
        try:
            values.append(abs(float(body)))
        except ValueError:
            values.append(0.0)
    n = max(digits, default=0)
    out = np.zeros(len(values))
    if n == 0:
        return out
    v = np.asarray(values)
    nonzero = v > 0
    out[nonzero] = 0.5 * 10.0 ** (np.floor(np.log10(v[nonzero])) - n + 1)
    return out


def rate_from_time(
    time_s: Any, source: str | Path | None, key: str | None = "time", resolution_s: Any = None
) -> float:
    """Return the sampling rate in Hz from a time vector in s; it must be evenly spaced.

    Parameters
    ----------
    time_s : array_like
        Times in s.
    source : str or Path or None
        File named in errors.
    key : str
        Field named in errors.
    resolution_s : array_like, optional
        Rounding of each time as printed (:func:`printed_resolution`): a deviation from
        the uniform grid within it is the printing, not the sampling. The rate is then
        estimated by a least-squares fit of the times (see :func:`time_rate`).

    Returns
    -------
    float
        Sampling rate in Hz.

    Raises
    ------
    InputError
        Fewer than two times, non-increasing or uneven steps (more than 1 % of a step
        beyond the printed resolution).
    """
    return time_rate(time_s, source, key, resolution_s)[0]


def time_rate(
    time_s: Any, source: str | Path | None, key: str | None = "time", resolution_s: Any = None
) -> tuple[float, bool]:
    """Return the sampling rate like :func:`rate_from_time`, and whether it was estimated.

    Parameters
    ----------
    time_s : array_like
        Times in s.
    source : str or Path or None
        File named in errors.
    key : str or None
        Field named in errors.
    resolution_s : array_like, optional
        Rounding of each time as printed, in s (see :func:`rate_from_time`).

    Returns
    -------
    rate_hz : float
        Sampling rate in Hz.
    estimated : bool
        True when the times deviate from a uniform grid by more than 1 % of a step but
        within their printed resolution: the rate is the least-squares slope.
    """
    import numpy as np

    t = np.asarray(time_s, dtype=float).reshape(-1)
    if t.size < 2:
        raise InputError("needs at least two time values to give a rate", source=source, field=key)
    if not np.all(np.isfinite(t)):
        raise InputError("time values must be finite", source=source, field=key)
    span = t[-1] - t[0]
    if not span > 0:
        raise InputError("time values do not increase", source=source, field=key)
    step = span / (t.size - 1)
    index = np.arange(t.size)
    offsets = np.abs(t - (t[0] + step * index))
    estimated = False
    if np.max(offsets) > 0.01 * step + 1e-12 and resolution_s is not None:
        resolution = np.broadcast_to(np.asarray(resolution_s, dtype=float), t.shape)
        slope, intercept = np.polyfit(index.astype(float), t, 1)
        residual = np.abs(t - (intercept + slope * index))
        # each time within its own rounding (both ends rounded too) of a uniform grid,
        # and the rounding small against a step (else the times cannot give the rate)
        if (
            slope > 0
            and 4.0 * float(np.max(resolution)) <= slope
            and np.all(residual <= 0.01 * slope + 2.0 * resolution + 1e-12)
        ):
            step, estimated = float(slope), True
            offsets = np.zeros_like(offsets)
    deviation = np.max(offsets)
    if deviation > 0.01 * step + 1e-12:
        worst = int(np.argmax(np.abs(np.diff(t) - step)))
        raise InputError(
            f"time is not evenly sampled (step near sample {worst + 1} differs from "
            f"{step:.6g} s); resample to a constant rate",
            source=source,
            field=key,
        )
    rate = 1.0 / step
    rounded = round(rate, 3)
    return float(rounded if abs(rounded - rate) <= 1e-6 * rate else rate), estimated


class LogCollector(logging.Handler):
    """Keeps the messages a third-party library logs while it reads a file."""

    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        """Keep the message of one log record.

        Parameters
        ----------
        record : logging.LogRecord
            The record logged by the library.
        """
        self.messages.append(record.getMessage())


@contextlib.contextmanager
def library_logs(prefix: str) -> Iterator[LogCollector]:
    """Collect a library's log records instead of letting its own handlers print them.

    Some readers (npTDMS, asammdf) attach stderr handlers to their loggers. For the duration
    of the block every existing logger named ``prefix`` or ``prefix.*`` sends its records to
    one :class:`LogCollector` only; handlers and propagation are restored afterwards.

    Parameters
    ----------
    prefix : str
        Logger name of the library, e.g. ``"nptdms"``.

    Yields
    ------
    LogCollector
        The handler that holds the messages of the block.
    """
    names = [prefix] + [
        name for name in logging.root.manager.loggerDict if name.startswith(prefix + ".")
    ]
    collector = LogCollector()
    saved = []
    for name in names:
        logger = logging.getLogger(name)
        saved.append((logger, list(logger.handlers), logger.propagate))
        logger.handlers = [collector]
        logger.propagate = False
    try:
        yield collector
    finally:
        for logger, handlers, propagate in saved:
            logger.handlers = handlers
            logger.propagate = propagate
