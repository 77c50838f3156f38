"""NI TDMS recordings (npTDMS), read lazily.

The file is opened with :meth:`nptdms.TdmsFile.open` (metadata only) and each selected
channel is read straight into its row of a pre-allocated array, so the peak memory is the
recording itself plus one channel. Channels with data in all groups are used (``group=``
restricts to one group); names are the channel names, or ``group/channel`` when a name is
repeated in several groups.

Channel properties: the rate from ``wf_increment`` (s), the start from ``wf_start_offset``
(s; ``wf_start_time`` goes to ``metadata["start_datetime"]``), the unit from
``unit_string`` (or ``NI_UnitDescription``, ``unit``), and railmodal's own ``node``,
``direction`` and ``sensitivity`` properties. Scaled (raw integer) channels are returned
scaled, as float64. Float32 channels stay float32.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.checks import check_layout
from railmodal.errors import InputError
from railmodal.io.readers._common import (
    as_text,
    build_channels,
    library_logs,
    optional_float,
    reading,
)
from railmodal.progress import ProgressCallback, report
from railmodal.recording import Recording


def _prop(channel: Any, *keys: str) -> Any:
    for key in keys:
        if key in channel.properties:
            return channel.properties[key]
    return None


_TRUNCATION_HINTS = ("less data than expected", "not a multiple of the chunk size")


def _truncated(messages: list[str]) -> bool:
    return any(hint in m for m in messages for hint in _TRUNCATION_HINTS)


def read_tdms(
    path: str | Path,
    *,
    sample_rate_hz: float | None = None,
    channels: Sequence[str | int] | None = None,
    group: str | None = None,
    progress: ProgressCallback | None = None,
) -> Recording:
    """Read a TDMS file lazily.

    Parameters
    ----------
    path : str or Path
        The ``.tdms`` file (a ``.tdms_index`` beside it is used if present).
    sample_rate_hz : float, optional
        Rate in Hz for channels without ``wf_increment``.
    channels : sequence of str or int, optional
        Channels to read (only these are loaded).
    group : str, optional
        Read only this group.
    progress : ProgressCallback, optional
        Called as ``progress("read TDMS", done, total)`` per channel.

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).
    """
    from nptdms import TdmsFile

    path = Path(path)
    with reading(path, "TDMS"), library_logs("nptdms") as log, TdmsFile.open(path) as tdms:
        if _truncated(log.messages):
            raise InputError(
                "TDMS file is truncated: its last segment holds less data than declared",
                source=path,
            )
        groups = tdms.groups()
        if group is not None:
            groups = [g for g in groups if g.name == group]
            if not groups:
                raise InputError(
                    f"no group {group!r} (have {', '.join(g.name for g in tdms.groups())})",
                    source=path,
                    field="group",
                )
        # channels with data, and waveform channels that should have some
        found = [
            (g, c)
            for g in groups
            for c in g.channels()
            if len(c) > 0 or "wf_increment" in c.properties
        ]
        if not found:
            raise InputError("holds no channel with data", source=path)
        plain = [c.name for _, c in found]
        names = [f"{g.name}/{c.name}" if plain.count(c.name) > 1 else c.name for g, c in found]
        rates = []
        for _, c in found:
            dt = optional_float(_prop(c, "wf_increment"))
            rates.append(1.0 / dt if dt and dt > 0 else sample_rate_hz)
        rate = check_layout(names, [len(c) for _, c in found], rates, path)
        table = build_channels(
            names,
            nodes=[as_text(_prop(c, "node", "railmodal_node") or "") for _, c in found],
            directions=[
                as_text(_prop(c, "direction", "railmodal_direction") or "") for _, c in found
            ],
            units=[
                as_text(_prop(c, "unit_string", "NI_UnitDescription", "unit") or "")
                for _, c in found
            ],
            sensitivities=[_prop(c, "sensitivity") for _, c in found],
            source=path,
        )
        lookup = {ch.name: i for i, ch in enumerate(table)}
        if channels is None:
            rows = list(range(len(found)))
        else:
            rows = []
            for item in channels:
                if isinstance(item, int | np.integer) and 0 <= int(item) < len(found):
                    rows.append(int(item))
                elif item in lookup:
                    rows.append(lookup[item])
                else:
                    raise InputError(
                        f"no channel {item!r} (have {', '.join(lookup)})",
                        source=path,
                        field="channels",
                    )
        raw_dtypes = {found[i][1].dtype for i in rows}
        scaled = any(
            "NI_Scaling_Status" in found[i][1].properties
            and found[i][1].properties["NI_Scaling_Status"] == "unscaled"
            for i in rows
        )
        dtype = np.float32 if raw_dtypes == {np.dtype(np.float32)} and not scaled else np.float64
        n_samples = len(found[rows[0]][1])
        data = np.empty((len(rows), n_samples), dtype=dtype)
        for k, i in enumerate(rows):
            channel = found[i][1]
            data[k] = channel[:]
            report(progress, "read TDMS", k + 1, len(rows))
        if _truncated(log.messages):
            raise InputError(
                "TDMS file is truncated: its last segment holds less data than declared",
                source=path,
            )
        first = found[rows[0]][1]
        start = optional_float(_prop(first, "wf_start_offset")) or 0.0
        metadata: dict[str, Any] = {"source_file": str(path), "source_format": "tdms"}
        start_time = _prop(first, "wf_start_time")
        if start_time is not None:
            metadata["start_datetime"] = str(start_time)
        for key, value in tdms.properties.items():
            if isinstance(value, str | int | float) and key not in metadata:
                metadata[f"tdms.{key}"] = value
    return Recording(
        data=data,
        sample_rate_hz=rate,
        channels=tuple(table[i] for i in rows),
        start_time_s=start,
        metadata=metadata,
    )
