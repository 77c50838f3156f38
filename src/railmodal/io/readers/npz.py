"""NumPy ``.npz`` recordings.

Layout (written by :func:`railmodal.io.writers.write_npz`): ``data`` ``(n_channels,
n_samples)`` float, ``fs`` (Hz) — or ``sample_rate_hz``/``dt``/``time`` — and optionally
``channels`` (names), ``nodes``, ``directions``, ``units``, ``sensitivities`` (NaN: unknown),
``start_time_s`` and ``metadata_json``. Pickled objects are refused.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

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
