"""Recordings cut into analysis windows, and the reading of recordings for the batch.

Windows are numbered from 0 in time order. Window ``k`` of a recording with ``n`` samples at
``fs`` Hz covers samples ``[k·hop, k·hop + length)`` with ``length = round(length_s · fs)``
and ``hop = max(1, round(length · (1 − overlap)))``; a trailing partial window is kept
when it holds at least ``min_length_fraction · length`` samples.

Recordings are read with :func:`railmodal.io.readers.read_recording`; NPZ files are probed
from their headers (:func:`railmodal.io.readers.npz.probe_npz`). Metadata keys stored as
scalars in an NPZ (``vehicle``, ``bogie``, ``condition``, ``speed_kmh``, ``timestamp``,
``wheel_state``, ``wheel_diameter_m``) are merged into ``Recording.metadata``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.batch.config import WindowConfig
from railmodal.errors import InputError
from railmodal.io.readers import read_recording
from railmodal.io.readers.npz import npz_scalars, probe_npz
from railmodal.recording import Recording

METADATA_KEYS = (
    "vehicle",
    "bogie",
    "condition",
    "speed_kmh",
    "timestamp",
    "wheel_state",
    "wheel_diameter_m",
)
"""Scalar metadata keys read from NPZ recordings."""


@dataclass(frozen=True)
class Window:
    """One analysis window of a recording.

    Attributes
    ----------
    index : int
        Window number within its recording (0-based, time order).
    start_sample, stop_sample : int
        Sample range ``[start, stop)``.
    """

    index: int
    start_sample: int
    stop_sample: int

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return self.stop_sample - self.start_sample


@dataclass(frozen=True)
class RecordingInfo:
    """What the batch needs to know of a recording before reading its samples.

    Attributes
    ----------
    sample_rate_hz : float
        Sampling rate in Hz.
    n_samples : int
        Samples per channel.
    channel_names : tuple of str
        Channel names in row order.
    metadata : dict
        Scalar metadata found in the file (see :data:`METADATA_KEYS`).
    """

    sample_rate_hz: float
    n_samples: int
    channel_names: tuple[str, ...]
    metadata: dict[str, Any] = field(default_factory=dict)


def plan_windows(n_samples: int, sample_rate_hz: float, config: WindowConfig) -> list[Window]:
    """Cut ``n_samples`` samples at ``sample_rate_hz`` Hz into windows.

    Parameters
    ----------
    n_samples : int
        Length of the recording in samples.
    sample_rate_hz : float
        Sampling rate in Hz.
    config : WindowConfig
        Window length (s), overlap (fraction) and trailing-window rule.

    Returns
    -------
    list of Window
        In time order; empty when the recording is shorter than one window.
    """
    length = round(config.length_s * sample_rate_hz)
    if length < 16:
        raise InputError(
            f"a window of {config.length_s} s at {sample_rate_hz:g} Hz holds fewer than 16 samples",
            field="windows.length_s",
        )
    hop = max(1, round(length * (1.0 - config.overlap)))
    minimum = max(16, int(np.ceil(config.min_length_fraction * length)))
    windows: list[Window] = []
    start = 0
    while n_samples - start >= minimum:
        windows.append(Window(len(windows), start, min(start + length, n_samples)))
        start += hop
    return windows


def probe_recording(path: str | Path) -> RecordingInfo:
    """Return the sample rate, length, channel names and metadata of a recording.

    NPZ files are probed from their headers; other formats are read in full.

    Parameters
    ----------
    path : str or Path
        The recording file.

    Returns
    -------
    RecordingInfo
        Sample rate in Hz, samples per channel, channel names and metadata.

    Raises
    ------
    InputError
        The file is missing or not a readable recording.
    """
    source = Path(path)
    if source.suffix.lower() == ".npz":
        return RecordingInfo(*probe_npz(source, METADATA_KEYS))
    recording = load_recording(source)
    return RecordingInfo(
        recording.sample_rate_hz,
        recording.n_samples,
        tuple(recording.channel_names),
        dict(recording.metadata),
    )


def load_recording(path: str | Path, channels: Sequence[str] | None = None) -> Recording:
    """Read a recording (any format of :func:`railmodal.io.readers.read_recording`).

    Parameters
    ----------
    path : str or Path
        The file.
    channels : sequence of str, optional
        Channels to keep, by name, in this order.

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).

    Raises
    ------
    InputError
        Missing file, unreadable content or an unknown channel name.
    """
    source = Path(path)
    recording = read_recording(source, check=False)
    if source.suffix.lower() == ".npz":
        extra = npz_scalars(source, METADATA_KEYS)
        recording = Recording(
            recording.data,
            recording.sample_rate_hz,
            recording.channels,
            recording.start_time_s,
            {**recording.metadata, **extra},
        )
    if channels:
        try:
            recording = recording.select(list(channels))
        except InputError as exc:
            raise InputError(exc.detail, source=source, field="channels") from None
    return recording
