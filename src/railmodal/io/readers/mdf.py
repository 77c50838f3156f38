"""ASAM MDF (v3/v4) recordings through asammdf (optional extra ``mdf``, LGPL).

Every non-master channel with samples becomes a channel; all must share one time base
(evenly spaced, checked). Channel names repeated across groups (common in MDF) are made
unique as ``name (2)``...; ``metadata["mdf_locations"]`` keeps each channel's
``(group, index)``. The unit comes from the channel's conversion/unit, and railmodal writes
``node=..; direction=..; sensitivity=..`` into the channel comment, read back here.
"""

from __future__ import annotations

import contextlib
import gc
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.checks import check_layout
from railmodal.errors import InputError
from railmodal.io.readers._common import (
    LogCollector,
    as_text,
    build_channels,
    library_logs,
    rate_from_time,
    reading,
    unique_names,
)
from railmodal.recording import Recording


def _comment_fields(comment: str) -> dict[str, str]:
    out = {}
    for part in comment.replace("\n", ";").split(";"):
        if "=" in part:
            key, value = part.split("=", 1)
            out[key.strip().lower()] = value.strip()
    return out


@contextlib.contextmanager
def _quiet_asammdf_finalizers() -> Iterator[LogCollector]:
    """Silence the ``__del__`` errors of half-built asammdf objects (after a failed open).

    asammdf's ``MDF4.__del__`` raises ``AttributeError`` when its constructor failed; Python
    would print that as "Exception ignored in ..." with a traceback. Only those are dropped;
    the previous hook is restored on exit. asammdf's own log handler is replaced by a
    collector for the same time.
    """
    previous = sys.unraisablehook

    def hook(unraisable: sys.UnraisableHookArgs) -> None:
        owner = getattr(unraisable.object, "__qualname__", "") or ""
        module = getattr(unraisable.object, "__module__", "") or ""
        if module.startswith("asammdf") or owner.startswith("MDF"):
            return
        previous(unraisable)

    sys.unraisablehook = hook
    try:
        # asammdf logs parse errors through its own stderr handler: collect them instead
        with library_logs("asammdf") as collector:
            yield collector
    finally:
        gc.collect()
        sys.unraisablehook = previous


def _check_group_sizes(mdf: Any, path: Path) -> None:
    """Refuse channel groups whose declared record size cannot be in the file.

    A corrupt size field otherwise makes asammdf loop over gigabytes that do not exist.
    """
    file_size = path.stat().st_size
    for index, group in enumerate(mdf.groups):
        cg = group.channel_group
        record = int(getattr(cg, "samples_byte_nr", 0) or 0) + int(
            getattr(cg, "invalidation_bytes_nr", 0) or 0
        )
        cycles = int(getattr(cg, "cycles_nr", 0) or 0)
        blocks = getattr(group, "data_blocks", None) or []
        available = sum(int(getattr(b, "original_size", 0) or 0) for b in blocks)
        declared = record * cycles
        # 1100: above the best zlib ratio, so even compressed data cannot be that large
        if declared > 1100 * file_size or (blocks and cycles and record > available):
            raise InputError(
                f"channel group {index} declares {cycles} records of {record} bytes, the data "
                f"blocks hold {available} bytes (corrupt or truncated file)",
                source=path,
            )


def _load_signals(
    mdf_class: Any, path: Path, channels: Sequence[str | int] | None
) -> tuple[list[tuple[str, int, int]], list[str], list[int], list[Any]]:
    """Open the file, list data channels, decode the selected ones, close the file."""
    mdf = mdf_class(path)
    try:
        _check_group_sizes(mdf, path)
        entries = []
        for group_index, group in enumerate(mdf.groups):
            master = mdf.masters_db.get(group_index)
            for channel_index, channel in enumerate(group.channels):
                if channel_index == master or getattr(channel, "channel_type", 0) in (2, 3):
                    continue
                entries.append((channel.name, group_index, channel_index))
        if not entries:
            raise InputError("holds no data channel", source=path)
        names = unique_names([e[0] for e in entries])
        lookup = {n: i for i, n in enumerate(names)}
        if channels is None:
            rows = list(range(len(entries)))
        else:
            rows = []
            for item in channels:
                if isinstance(item, int | np.integer) and 0 <= int(item) < len(entries):
                    rows.append(int(item))
                elif item in lookup:
                    rows.append(lookup[item])
                else:
                    raise InputError(
                        f"no channel {item!r} (have {', '.join(names)})",
                        source=path,
                        field="channels",
                    )
        signals = []
        for i in rows:
            name, group_index, channel_index = entries[i]
            signals.append(mdf.get(name, group=group_index, index=channel_index))
    finally:
        mdf.close()
    return entries, names, rows, signals


def read_mdf(
    path: str | Path,
    *,
    channels: Sequence[str | int] | None = None,
) -> Recording:
    """Read an MDF file.

    Parameters
    ----------
    path : str or Path
        ``.mf4``/``.mdf``/``.dat`` file.
    channels : sequence of str or int, optional
        Channels to read (only these are decoded).

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).

    Raises
    ------
    InputError
        asammdf missing, unreadable file, no data channel, uneven or differing time bases.
    """
    from railmodal._optional import require

    MDF = require("asammdf", "mdf", "reading MDF", source=path).MDF
    path = Path(path)
    failure: InputError | None = None
    with _quiet_asammdf_finalizers() as log:
        try:
            with reading(path, "MDF"):
                entries, names, rows, signals = _load_signals(MDF, path, channels)
        except InputError as exc:
            # a fresh error without the original traceback, so that the half-built asammdf
            # objects it references are freed while their finalizer errors are silenced
            detail = exc.detail
            if log.messages and "asammdf:" not in detail:
                detail += f"; asammdf: {log.messages[0][:120]}"
            failure = InputError(detail, source=exc.source, field=exc.field)
    if failure is not None:
        raise failure
    selected = [names[i] for i in rows]
    rates = []
    for name, sig in zip(selected, signals, strict=True):
        if np.asarray(sig.samples).dtype.kind not in "fiub":
            raise InputError(
                f"holds {np.asarray(sig.samples).dtype} samples, expected numbers",
                source=path,
                field=f"channel {name}",
            )
        rates.append(
            rate_from_time(sig.timestamps, path, f"channel {name} time")
            if len(sig.timestamps) > 1
            else None
        )
    rate = check_layout(selected, [len(s.samples) for s in signals], rates, path)
    starts = [float(s.timestamps[0]) for s in signals]
    step = 1.0 / rate
    for name, start in zip(selected, starts, strict=True):
        if abs(start - starts[0]) > 0.5 * step:
            raise InputError(
                f"starts at {start:.9g} s but channel {selected[0]!r} at {starts[0]:.9g} s "
                "(different time bases)",
                source=path,
                field=f"channel {name}",
            )
    fields = [_comment_fields(as_text(getattr(s, "comment", "") or "")) for s in signals]
    table = build_channels(
        selected,
        nodes=[f.get("node", "") for f in fields],
        directions=[f.get("direction", "") for f in fields],
        units=[as_text(s.unit or "") for s in signals],
        sensitivities=[f.get("sensitivity") for f in fields],
        source=path,
    )
    dtypes = {np.asarray(s.samples).dtype for s in signals}
    dtype = np.float32 if dtypes == {np.dtype(np.float32)} else np.float64
    data = np.empty((len(signals), len(signals[0].samples)), dtype=dtype)
    for k, sig in enumerate(signals):
        data[k] = sig.samples
    metadata: dict[str, Any] = {
        "source_file": str(path),
        "source_format": "mdf",
        "mdf_locations": {names[i]: [entries[i][1], entries[i][2]] for i in rows},
    }
    return Recording(
        data=data, sample_rate_hz=rate, channels=table, start_time_s=starts[0], metadata=metadata
    )
