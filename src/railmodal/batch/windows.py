"""Recordings cut into analysis windows, and the reading of recordings for the batch.

Windows are numbered from 0 in time order. Window ``k`` of a recording with ``n`` samples at
``fs`` Hz covers samples ``[k·hop, k·hop + length)`` with ``length = round(length_s · fs)``
and ``hop = max(1, round(length · (1 − overlap)))``; a trailing partial window is kept
when it holds at least ``min_length_fraction · length`` samples.

Recordings are read with :func:`railmodal.io.readers.read_recording` when that module is
installed, else from NPZ files (``data`` channels × samples, ``fs`` in Hz, optional
``channels`` names). Metadata keys stored as scalars in an NPZ (``vehicle``, ``bogie``,
``condition``, ``speed_kmh``, ``timestamp``, ``wheel_state``, ``wheel_diameter_m``) are
merged into ``Recording.metadata`` in both cases.
"""

from __future__ import annotations

import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.batch.config import WindowConfig
from railmodal.errors import InputError
from railmodal.recording import Channel, Recording

METADATA_KEYS = (
    "vehicle", "bogie", "condition", "speed_kmh", "timestamp", "wheel_state",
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
            f"a window of {config.length_s} s at {sample_rate_hz:g} Hz holds fewer than 16 "
            "samples", field="windows.length_s",
        )
    hop = max(1, round(length * (1.0 - config.overlap)))
    minimum = max(16, int(np.ceil(config.min_length_fraction * length)))
    windows = []
    start = 0
    while n_samples - start >= minimum:
        windows.append(Window(len(windows), start, min(start + length, n_samples)))
        start += hop
    return windows


def _scalar(value: np.ndarray) -> Any:
    item = value.item() if value.ndim == 0 or value.size == 1 else value.tolist()
    return item.decode() if isinstance(item, bytes) else item


def _npz_metadata(archive: Any) -> dict[str, Any]:
    return {key: _scalar(archive[key]) for key in METADATA_KEYS if key in archive.files}


def _npz_rate(archive: Any, source: Path) -> float:
    for key in ("fs", "sample_rate_hz"):
        if key in archive.files:
            return float(np.asarray(archive[key]).reshape(-1)[0])
    raise InputError("NPZ recording has no 'fs' (sample rate in Hz)", source=source, field="fs")


def _npz_names(archive: Any, n_channels: int, source: Path) -> tuple[str, ...]:
    if "channels" not in archive.files:
        return tuple(f"ch{i + 1}" for i in range(n_channels))
    names = tuple(str(v) for v in np.asarray(archive["channels"]).reshape(-1))
    if len(names) != n_channels:
        raise InputError(f"{len(names)} channel names for {n_channels} data rows",
                         source=source, field="channels")
    return names


def _open_npz(source: Path) -> Any:
    try:
        return np.load(source, allow_pickle=False)
    except FileNotFoundError:
        raise InputError("file does not exist", source=source) from None
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise InputError(f"not a readable NPZ file: {exc}", source=source) from None


def _npz_data_shape(source: Path) -> tuple[int, ...]:
    """Shape of the ``data`` member read from its header only (no samples loaded)."""
    with zipfile.ZipFile(source) as archive, archive.open("data.npy") as member:
        version = np.lib.format.read_magic(member)
        reader = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                  else np.lib.format.read_array_header_2_0)
        shape, _, _ = reader(member)
    return tuple(shape)


def probe_recording(path: str | Path) -> RecordingInfo:
    """Sample rate, length, channel names and metadata of a recording.

    NPZ files are probed from their headers; other formats are read in full.

    Raises
    ------
    InputError
        The file is missing or not a readable recording.
    """
    source = Path(path)
    if source.suffix.lower() == ".npz":
        with _open_npz(source) as archive:
            if "data" not in archive.files:
                raise InputError("NPZ recording has no 'data' array", source=source,
                                 field="data")
            try:
                shape = _npz_data_shape(source)
            except (KeyError, ValueError, zipfile.BadZipFile) as exc:
                raise InputError(f"cannot read the 'data' header: {exc}", source=source,
                                 field="data") from None
            if len(shape) == 1:
                shape = (1, shape[0])
            if len(shape) != 2:
                raise InputError(f"'data' must be channels × samples, got shape {shape}",
                                 source=source, field="data")
            return RecordingInfo(
                _npz_rate(archive, source), int(shape[1]),
                _npz_names(archive, int(shape[0]), source), _npz_metadata(archive),
            )
    recording = load_recording(source)
    return RecordingInfo(recording.sample_rate_hz, recording.n_samples,
                         tuple(recording.channel_names), dict(recording.metadata))


def _read_npz(source: Path) -> Recording:
    with _open_npz(source) as archive:
        if "data" not in archive.files:
            raise InputError("NPZ recording has no 'data' array", source=source, field="data")
        data = np.asarray(archive["data"])
        if data.ndim == 1:
            data = data[None, :]
        names = _npz_names(archive, data.shape[0], source)
        return Recording(
            data=data, sample_rate_hz=_npz_rate(archive, source),
            channels=tuple(Channel(name) for name in names),
            metadata={"source": str(source), **_npz_metadata(archive)},
        )


def load_recording(path: str | Path, channels: Sequence[str] | None = None) -> Recording:
    """Read a recording (all formats of :mod:`railmodal.io.readers`, or NPZ without it).

    Parameters
    ----------
    path : str or Path
        The file.
    channels : sequence of str, optional
        Channels to keep, by name, in this order.

    Raises
    ------
    InputError
        Missing file, unreadable content or an unknown channel name.
    """
    source = Path(path)
    try:
        from railmodal.io.readers import read_recording
    except ImportError:
        read_recording = None
    if read_recording is None:
        if source.suffix.lower() != ".npz":
            raise InputError("only .npz recordings can be read without railmodal.io.readers",
                             source=source)
        recording = _read_npz(source)
    else:
        recording = read_recording(source, check=False)
        if source.suffix.lower() == ".npz":
            with _open_npz(source) as archive:
                extra = _npz_metadata(archive)
            recording = Recording(recording.data, recording.sample_rate_hz,
                                  recording.channels, recording.start_time_s,
                                  {**recording.metadata, **extra})
    if channels:
        try:
            recording = recording.select(list(channels))
        except InputError as exc:
            raise InputError(exc.detail, source=source, field="channels") from None
    return recording
