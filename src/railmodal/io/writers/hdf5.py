"""Write recordings as HDF5 (the railmodal layout read by :mod:`railmodal.io.readers.hdf5`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railmodal.io.atomic import atomic_path
from railmodal.io.writers._common import metadata_json, sensitivities
from railmodal.recording import Recording


def write_hdf5(recording: Recording, path: str | Path, *, compression: str | None = None) -> Path:
    """Write ``recording`` to ``path`` atomically.

    Root attributes ``railmodal_format="recording"``, ``format_version=1``,
    ``sample_rate_hz``, ``start_time_s``, ``metadata_json``; dataset ``data``
    (channels × samples, chunked by channel, NaN kept); group ``channels`` with UTF-8
    string datasets ``name``, ``node``, ``direction``, ``unit`` and float ``sensitivity``
    (NaN: unknown).

    Parameters
    ----------
    recording : Recording
        What to write.
    path : str or Path
        Destination.
    compression : str, optional
        The h5py compression filter (``"gzip"``, ``"lzf"``), default none.

    Returns
    -------
    Path
        The written file.
    """
    import h5py

    path = Path(path)
    text = h5py.string_dtype("utf-8")
    with atomic_path(path, suffix=".h5") as tmp, h5py.File(tmp, "w") as handle:
        handle.attrs["railmodal_format"] = "recording"
        handle.attrs["format_version"] = 1
        handle.attrs["sample_rate_hz"] = float(recording.sample_rate_hz)
        handle.attrs["start_time_s"] = float(recording.start_time_s)
        handle.attrs["metadata_json"] = metadata_json(recording)
        chunks = (1, min(recording.n_samples, 1 << 16)) if recording.n_samples else None
        dataset = handle.create_dataset(
            "data", data=recording.data, chunks=chunks, compression=compression
        )
        dataset.attrs["dims"] = "channel, sample"
        group = handle.create_group("channels")
        for key in ("name", "node", "direction", "unit"):
            group.create_dataset(
                key,
                data=np.array([getattr(c, key) for c in recording.channels], dtype=object),
                dtype=text,
            )
        group.create_dataset("sensitivity", data=np.array(sensitivities(recording), dtype=float))
    return path
