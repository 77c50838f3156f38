"""Multi-channel time recordings: :class:`Recording` and its :class:`Channel` table.

Samples are stored as a float array ``data`` of shape ``(n_channels, n_samples)`` in each
channel's physical ``unit`` (for accelerometers normally ``"m/s^2"``), uniformly sampled at
``sample_rate_hz``. Directions are strings ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``, ``"+z"``,
``"-z"`` in the measured structure's frame (x forward along the track, y to the left,
z up), or ``""`` when unknown.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from railmodal.errors import InputError

DIRECTIONS = ("+x", "-x", "+y", "-y", "+z", "-z", "")
"""Accepted channel directions (empty string: unknown)."""


@dataclass(frozen=True)
class Channel:
    """One channel of a recording.

    Parameters
    ----------
    name : str
        Unique channel name.
    node : str
        Node or location identifier (sensor position), ``""`` if unknown.
    direction : str
        One of :data:`DIRECTIONS`.
    unit : str
        Physical unit of the samples, e.g. ``"m/s^2"``, ``"g"``, ``"m"``; ``""`` if unknown.
    sensitivity : float, optional
        Transducer sensitivity in V per unit, where known.
    """

    name: str
    node: str = ""
    direction: str = ""
    unit: str = ""
    sensitivity: float | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise InputError("channel name must not be empty", field="channels.name")
        if self.direction not in DIRECTIONS:
            raise InputError(
                f"direction {self.direction!r} of channel {self.name!r} is not one of "
                f"{', '.join(d for d in DIRECTIONS if d)}",
                field="channels.direction",
            )


@dataclass(frozen=True, eq=False)
class Recording:
    """Uniformly sampled multi-channel recording.

    Parameters
    ----------
    data : numpy.ndarray
        Samples, ``(n_channels, n_samples)``, in each channel's unit. Stored as float64
        (float32 is kept as is to save memory).
    sample_rate_hz : float
        Sampling rate in Hz (> 0).
    channels : sequence of Channel, optional
        Channel table; default names ``ch1 … chN``.
    start_time_s : float
        Time of the first sample in s (relative to ``metadata['start_datetime']`` if any).
    metadata : mapping
        Free context: vehicle, load condition (``"AW0"``…), wheel state, speed_kmh, source
        file...
    """

    data: np.ndarray
    sample_rate_hz: float
    channels: tuple[Channel, ...] = ()
    start_time_s: float = 0.0
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.dtype not in (np.float32, np.float64):
            data = data.astype(np.float64)
        if data.ndim == 1:
            data = data[None, :]
        if data.ndim != 2:
            raise InputError(
                f"expected a 2-D array (channels × samples), got {data.ndim} dimensions",
                field="data",
            )
        object.__setattr__(self, "data", data)
        rate = float(self.sample_rate_hz)
        if not math.isfinite(rate) or rate <= 0:
            raise InputError(f"must be a positive rate in Hz, got {rate!r}", field="sample_rate_hz")
        object.__setattr__(self, "sample_rate_hz", rate)
        channels = tuple(self.channels) or tuple(
            Channel(f"ch{i + 1}") for i in range(data.shape[0])
        )
        if len(channels) != data.shape[0]:
            raise InputError(
                f"{len(channels)} channel descriptions for {data.shape[0]} data rows",
                field="channels",
            )
        names = [c.name for c in channels]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InputError(f"duplicate channel names {duplicates}", field="channels.name")
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "metadata", dict(self.metadata))

    # -- sizes -------------------------------------------------------------------------
    @property
    def n_channels(self) -> int:
        """Number of channels."""
        return int(self.data.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return int(self.data.shape[1])

    @property
    def duration_s(self) -> float:
        """Length in s (``n_samples / sample_rate_hz``)."""
        return self.n_samples / self.sample_rate_hz

    @property
    def channel_names(self) -> list[str]:
        """Channel names in row order."""
        return [c.name for c in self.channels]

    @property
    def time_s(self) -> np.ndarray:
        """Sample times in s, ``(n_samples,)``."""
        return self.start_time_s + np.arange(self.n_samples) / self.sample_rate_hz

    # -- selection ---------------------------------------------------------------------
    def channel_index(self, names: Iterable[str | int]) -> list[int]:
        """Row indices of channels given by name or 0-based index."""
        lookup = {c.name: i for i, c in enumerate(self.channels)}
        rows = []
        for item in names:
            if isinstance(item, int | np.integer):
                if not 0 <= int(item) < self.n_channels:
                    raise InputError(
                        f"channel index {item} outside 0..{self.n_channels - 1}",
                        field="channels",
                    )
                rows.append(int(item))
            elif item in lookup:
                rows.append(lookup[item])
            else:
                raise InputError(
                    f"no channel named {item!r} (have {', '.join(lookup)})", field="channels"
                )
        return rows

    def select(self, names: Sequence[str | int]) -> Recording:
        """Recording restricted to the given channels (a view where numpy allows)."""
        rows = self.channel_index(names)
        return replace(
            self, data=self.data[rows], channels=tuple(self.channels[i] for i in rows)
        )

    def slice_time(self, start_s: float | None = None, stop_s: float | None = None) -> Recording:
        """Recording restricted to ``start_s ≤ t < stop_s`` (absolute times in s; a view)."""
        first = 0 if start_s is None else round((start_s - self.start_time_s) * self.sample_rate_hz)
        last = (
            self.n_samples
            if stop_s is None
            else round((stop_s - self.start_time_s) * self.sample_rate_hz)
        )
        first, last = max(0, first), min(self.n_samples, last)
        if last <= first:
            raise InputError(
                f"time window {start_s}:{stop_s} s holds no sample of a recording spanning "
                f"{self.start_time_s}–{self.start_time_s + self.duration_s} s",
                field="segment",
            )
        return replace(
            self,
            data=self.data[:, first:last],
            start_time_s=self.start_time_s + first / self.sample_rate_hz,
        )
