"""Write recordings as NumPy ``.npz`` (the layout read by :mod:`railmodal.io.readers.npz`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railmodal.io.atomic import atomic_write
from railmodal.io.writers._common import metadata_json, sensitivities
from railmodal.recording import Recording


def write_npz(recording: Recording, path: str | Path, *, compress: bool = False) -> Path:
    """Write ``recording`` to ``path`` atomically.

    Arrays: ``data`` (channels × samples, dtype kept; NaN kept as NaN), ``fs`` (Hz),
    ``start_time_s``, ``channels``, ``nodes``, ``directions``, ``units`` (unicode),
    ``sensitivities`` (NaN: unknown) and ``metadata_json``.

    Parameters
    ----------
    recording : Recording
        What to write.
    path : str or Path
        Destination.
    compress : bool
        Use :func:`numpy.savez_compressed`.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    save = np.savez_compressed if compress else np.savez
    with atomic_write(path, "wb") as handle:
        save(
            handle,
            data=recording.data,
            fs=np.float64(recording.sample_rate_hz),
            start_time_s=np.float64(recording.start_time_s),
            channels=np.array([c.name for c in recording.channels], dtype=str),
            nodes=np.array([c.node for c in recording.channels], dtype=str),
            directions=np.array([c.direction for c in recording.channels], dtype=str),
            units=np.array([c.unit for c in recording.channels], dtype=str),
            sensitivities=np.array(sensitivities(recording), dtype=float),
            metadata_json=np.array(metadata_json(recording)),
        )
    return path
