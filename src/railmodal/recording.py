"""Multi-channel time recordings: :class:`Recording` and its :class:`Channel` table.

Samples are stored as a float array ``data`` of shape ``(n_channels, n_samples)`` in each
channel's physical ``unit`` (for accelerometers normally ``"m/s^2"``), uniformly sampled at
``sample_rate_hz``. Directions are strings ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``, ``"+z"``,
``"-z"`` in the measured structure's frame (x forward along the track, y to the left,
z up), or ``""`` when unknown.

Row ``i`` of ``data`` belongs to ``channels[i]``; sample ``k`` is taken at
``start_time_s + k / sample_rate_hz`` seconds. Selections (:meth:`Recording.select`,
:meth:`Recording.slice_time`) return views, the preparation methods (:meth:`Recording.detrended`,
:meth:`Recording.filtered`, :meth:`Recording.decimated`, :meth:`Recording.resampled`,
:meth:`Recording.converted`) new recordings; nothing is modified in place.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from railmodal.errors import InputError
from railmodal.units import Unit, conversion_factor, parse_unit

if TYPE_CHECKING:  # pragma: no cover
    from railmodal.check_report import CheckReport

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
        if self.sensitivity is not None and not math.isfinite(self.sensitivity):
            object.__setattr__(self, "sensitivity", None)

    @property
    def unit_info(self) -> Unit | None:
        """The parsed :class:`~railmodal.units.Unit` of the channel (``None`` if unknown)."""
        return parse_unit(self.unit)

    @property
    def quantity(self) -> str:
        """Measured quantity (``"acceleration"``, ...) or ``""`` if the unit is unknown."""
        info = self.unit_info
        return "" if info is None else info.quantity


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
    checks : CheckReport, optional
        Result of :func:`railmodal.checks.check_recording` run by the reader on exactly
        these samples (warnings that did not stop the read). Derived recordings (selection,
        slicing, filtering) carry ``None``: run the checks again if needed.
    """

    data: np.ndarray
    sample_rate_hz: float
    channels: tuple[Channel, ...] = ()
    start_time_s: float = 0.0
    metadata: Mapping[str, Any] = field(default_factory=dict)
    checks: CheckReport | None = field(default=None, compare=False, repr=False)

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
        """Return the row indices of channels given by name or 0-based index.

        Parameters
        ----------
        names : iterable of str or int
            Channel names, or row indices ``0 … n_channels − 1``.

        Returns
        -------
        list of int
            Row indices into ``data``, in the order given.

        Raises
        ------
        InputError
            For an unknown name or an index out of range.
        """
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
        """Return the recording restricted to the given channels, in the given order.

        Parameters
        ----------
        names : sequence of str or int
            Channel names or 0-based row indices (see :meth:`channel_index`).

        Returns
        -------
        Recording
            The chosen channels (rows copied), same rate and start time; ``checks`` is None.
        """
        rows = self.channel_index(names)
        return replace(
            self,
            data=self.data[rows],
            channels=tuple(self.channels[i] for i in rows),
            checks=None,
        )

    def slice_time(self, start_s: float | None = None, stop_s: float | None = None) -> Recording:
        """Return the recording restricted to ``start_s ≤ t < stop_s`` (absolute times in s).

        Parameters
        ----------
        start_s : float, optional
            First time kept, in s on the recording's clock (default: the start).
        stop_s : float, optional
            Time in s before which the slice ends (default: the end).

        Returns
        -------
        Recording
            The samples with ``start_s ≤ t < stop_s``, sharing memory with this one; its
            ``start_time_s`` is the time of its first sample.
        """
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
        return self._samples(first, last)

    def slice_samples(self, first: int, last: int) -> Recording:
        """Return the recording restricted to samples ``first ≤ k < last`` (0-based; a view).

        Parameters
        ----------
        first : int
            First sample kept (0-based).
        last : int
            Sample before which the slice ends.

        Returns
        -------
        Recording
            The samples ``first ≤ k < last``, sharing memory with this one; its
            ``start_time_s`` is the time of sample ``first`` in s.
        """
        first, last = max(0, int(first)), min(self.n_samples, int(last))
        if last <= first:
            raise InputError(
                f"sample window {first}:{last} is empty (recording has {self.n_samples})",
                field="segment",
            )
        return self._samples(first, last)

    def _samples(self, first: int, last: int) -> Recording:
        """Samples ``first ≤ k < last`` (a valid, non-empty range) as a view, unchecked."""
        return replace(
            self,
            data=self.data[:, first:last],
            start_time_s=self.start_time_s + first / self.sample_rate_hz,
            checks=None,
        )

    # -- channel table ----------------------------------------------------------------
    def channel_table(self) -> list[dict[str, Any]]:
        """Return one dict per channel: ``name, node, direction, unit, quantity, sensitivity``.

        Returns
        -------
        list of dict
            Per channel: ``name``, ``node``, ``direction``, ``unit``, ``quantity`` and
            ``sensitivity`` (in the channel's unit per V, or None).
        """
        return [
            {
                "name": c.name,
                "node": c.node,
                "direction": c.direction,
                "unit": c.unit,
                "quantity": c.quantity,
                "sensitivity": c.sensitivity,
            }
            for c in self.channels
        ]

    def with_metadata(self, **items: Any) -> Recording:
        """Return a copy with ``metadata`` updated by ``items`` (samples shared).

        Parameters
        ----------
        **items : object
            Metadata keys and values to add or replace.

        Returns
        -------
        Recording
            A copy sharing the samples, with the updated ``metadata``.
        """
        return replace(self, metadata={**self.metadata, **items})

    # -- preparation ------------------------------------------------------------------
    def converted(self, unit: str, channels: Sequence[str | int] | None = None) -> Recording:
        """Return a copy with the given channels (default: all of the same quantity) in ``unit``.

        Parameters
        ----------
        unit : str
            Target unit, e.g. ``"m/s^2"`` or ``"g"`` (see :mod:`railmodal.units`).
        channels : sequence of str or int, optional
            Channels to convert. By default every channel whose unit measures the same
            quantity as ``unit``; the others are left as they are.

        Returns
        -------
        Recording
            A copy with the converted samples and units; ``checks`` is None.

        Raises
        ------
        InputError
            If an explicitly named channel has an unknown or incompatible unit.
        """
        target = parse_unit(unit)
        if target is None:
            raise InputError(f"unknown unit {unit!r}", field="unit")
        if channels is None:
            rows = [i for i, c in enumerate(self.channels) if c.quantity == target.quantity]
        else:
            rows = self.channel_index(channels)
        data = self.data.copy()
        new_channels = list(self.channels)
        for i in rows:
            ch = self.channels[i]
            try:
                factor = conversion_factor(ch.unit, target.symbol)
            except InputError as exc:
                raise InputError(exc.detail, field=f"channels.{ch.name}.unit") from None
            if factor != 1.0:
                data[i] *= data.dtype.type(factor)
            sensitivity = None if ch.sensitivity is None else ch.sensitivity / factor
            new_channels[i] = replace(ch, unit=target.symbol, sensitivity=sensitivity)
        return replace(self, data=data, channels=tuple(new_channels), checks=None)

    def detrended(self, kind: str = "linear") -> Recording:
        """Return a copy with the mean or the best-fit line removed from every channel.

        Parameters
        ----------
        kind : {"linear", "constant"}
            ``"constant"`` removes the mean, ``"linear"`` the least-squares line.

        Returns
        -------
        Recording
            A copy with the trend removed (same unit); ``checks`` is None.
        """
        from railmodal.signal.preprocess import detrend

        return replace(self, data=detrend(self.data, kind=kind), checks=None)

    def filtered(
        self,
        kind: str,
        cutoff_hz: float | tuple[float, float],
        order: int = 4,
    ) -> Recording:
        """Return a zero-phase Butterworth filtered copy.

        Parameters
        ----------
        kind : {"lowpass", "highpass", "bandpass", "bandstop"}
            Filter type.
        cutoff_hz : float or (float, float)
            Cut-off frequency in Hz, two for band filters.
        order : int
            One-pass Butterworth order (the forward–backward pass doubles it).

        Returns
        -------
        Recording
            The filtered copy (same unit, rate and length); ``checks`` is None. See
            :func:`railmodal.signal.preprocess.filter_zero_phase`.
        """
        from railmodal.signal.preprocess import filter_zero_phase

        data = filter_zero_phase(self.data, self.sample_rate_hz, kind, cutoff_hz, order=order)
        return replace(self, data=data, checks=None)

    def decimated(self, factor: int) -> Recording:
        """Return an anti-aliased copy at ``sample_rate_hz / factor``.

        Parameters
        ----------
        factor : int
            Integer decimation factor ≥ 1 (see :func:`railmodal.signal.preprocess.decimate`).

        Returns
        -------
        Recording
            The decimated copy at ``sample_rate_hz / factor`` Hz; ``checks`` is None.
        """
        from railmodal.signal.preprocess import decimate

        data = decimate(self.data, int(factor))
        return replace(
            self, data=data, sample_rate_hz=self.sample_rate_hz / int(factor), checks=None
        )

    def resampled(self, sample_rate_hz: float) -> Recording:
        """Return a copy resampled to a new rate (polyphase, anti-aliased).

        Parameters
        ----------
        sample_rate_hz : float
            Wanted rate in Hz; the rate reached (a rational multiple of the current one, see
            :func:`railmodal.signal.preprocess.resample`) is stored.

        Returns
        -------
        Recording
            The resampled copy at the rate reached, in Hz; ``checks`` is None.
        """
        from railmodal.signal.preprocess import resample

        data, rate = resample(self.data, self.sample_rate_hz, sample_rate_hz)
        return replace(self, data=data, sample_rate_hz=rate, checks=None)

    # -- conversions ------------------------------------------------------------------
    def to_xarray(self) -> Any:
        """The recording as an :class:`xarray.DataArray` (dims ``channel``, ``time``).

        Channel attributes become coordinates along ``channel`` (``node``, ``direction``,
        ``unit``, ``sensitivity``); ``time`` is in s; ``sample_rate_hz`` and the metadata
        are attributes. Requires the optional package ``xarray``.

        Returns
        -------
        xarray.DataArray
            The samples with dims ``("channel", "time")``, channel coordinates and attributes.

        Raises
        ------
        ImportError
            If xarray is not installed (a :class:`~railmodal._optional.MissingDependencyError`
            naming ``pip install 'railmodal[xarray]'``).
        """
        from railmodal._optional import require

        xr = require("xarray", "xarray", "Recording.to_xarray")
        sensitivity = [np.nan if c.sensitivity is None else c.sensitivity for c in self.channels]
        attrs: dict[str, str | int | float] = {
            "sample_rate_hz": self.sample_rate_hz,
            "start_time_s": self.start_time_s,
        }
        attrs.update({k: v for k, v in self.metadata.items() if isinstance(v, str | int | float)})
        return xr.DataArray(
            self.data,
            dims=("channel", "time"),
            coords={
                "channel": self.channel_names,
                "time": ("time", self.time_s, {"units": "s"}),
                "node": ("channel", [c.node for c in self.channels]),
                "direction": ("channel", [c.direction for c in self.channels]),
                "unit": ("channel", [c.unit for c in self.channels]),
                "sensitivity": ("channel", sensitivity),
            },
            attrs=attrs,
            name="samples",
        )
