"""NumPy ``.npz`` recordings.

Layout (written by :func:`railmodal.io.writers.write_npz`): ``data`` ``(n_channels,
n_samples)`` float, ``fs`` (Hz) — or ``sample_rate_hz``/``dt``/``time`` — and optionally
``channels`` (names), ``nodes``, ``directions``, ``units``, ``sensitivities`` (NaN: unknown),
``start_time_s`` and ``metadata_json``. Pickled objects are refused.
"""

from __future__ import annotations

import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.io.readers._common import reading, recording_from_variables
from railmodal.recording import Recording


def read_npz(
    path: str | Path,
    *,
    sample_rate_hz: float | None = None,
    channels: Sequence[str | int] | None = None,
) -> Recording:
    """Read an ``.npz`` recording.

    Parameters
    ----------
    path : str or Path
        The file.
    sample_rate_hz : float, optional
        Rate in Hz if the file stores none.
    channels : sequence of str or int, optional
        Channels to keep.

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).

    Raises
    ------
    InputError
        Not a zip/npz file, pickled content, no ``data`` array, no rate, bad channel table.
    """
    with reading(path, "NPZ"):
        with np.load(path, allow_pickle=False) as archive:
            if not hasattr(archive, "files"):
                raise InputError("is a single .npy array, expected an .npz archive", source=path)
            variables = {}
            for key in archive.files:
                try:
                    variables[key] = archive[key]
                except ValueError as exc:
                    if "pickle" in str(exc).lower():
                        raise InputError(
                            "holds pickled objects; refusing to load them", source=path, field=key
                        ) from None
                    raise
    recording = recording_from_variables(
        variables, path, sample_rate_hz=sample_rate_hz, source_format="npz"
    )
    return recording if channels is None else recording.select(list(channels))


def _scalar(value: np.ndarray) -> Any:
    item = value.item() if value.ndim == 0 or value.size == 1 else value.tolist()
    return item.decode() if isinstance(item, bytes) else item


def _npz_metadata(archive: Any, keys: Sequence[str]) -> dict[str, Any]:
    return {key: _scalar(archive[key]) for key in keys if key in archive.files}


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
        raise InputError(
            f"{len(names)} channel names for {n_channels} data rows",
            source=source,
            field="channels",
        )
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
        reader = (
            np.lib.format.read_array_header_1_0
            if version == (1, 0)
            else np.lib.format.read_array_header_2_0
        )
        shape, _, _ = reader(member)
    return tuple(shape)


def npz_scalars(path: str | Path, keys: Sequence[str]) -> dict[str, Any]:
    """Return the members of an NPZ file named in ``keys`` that it holds, as Python values.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.
    keys : sequence of str
        Member names to return where present (others are ignored).

    Returns
    -------
    dict
        Member name → Python scalar or list, for the keys present.

    Raises
    ------
    InputError
        Missing or unreadable file.
    """
    with _open_npz(Path(path)) as archive:
        return _npz_metadata(archive, keys)


def probe_npz(
    path: str | Path, metadata_keys: Sequence[str] = ()
) -> tuple[float, int, tuple[str, ...], dict[str, Any]]:
    """Return the rate, length, channel names and metadata of an NPZ recording.

    They are read from the array headers (no samples loaded).

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file (``data`` channels × samples, ``fs`` or ``sample_rate_hz`` in Hz,
        optional ``channels``); names default to ``ch1``, ``ch2``, ...
    metadata_keys : sequence of str
        Scalar members to return as metadata (see :func:`npz_scalars`).

    Returns
    -------
    sample_rate_hz : float
        Sampling rate in Hz.
    n_samples : int
        Samples per channel.
    channels : tuple of str
        Channel names.
    metadata : dict
        The members named in ``metadata_keys`` that the file holds.

    Raises
    ------
    InputError
        Missing or unreadable file, no ``data`` or ``fs``/``sample_rate_hz`` member, ``data``
        not channels × samples, or a channel-name count that differs from the rows.
    """
    source = Path(path)
    with _open_npz(source) as archive:
        if "data" not in archive.files:
            raise InputError("NPZ recording has no 'data' array", source=source, field="data")
        try:
            shape = _npz_data_shape(source)
        except (KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise InputError(
                f"cannot read the 'data' header: {exc}", source=source, field="data"
            ) from None
        if len(shape) == 1:
            shape = (1, shape[0])
        if len(shape) != 2:
            raise InputError(
                f"'data' must be channels × samples, got shape {shape}",
                source=source,
                field="data",
            )
        return (
            _npz_rate(archive, source),
            int(shape[1]),
            _npz_names(archive, int(shape[0]), source),
            _npz_metadata(archive, metadata_keys),
        )
