"""Per-window mode shapes in Parquet files (pyarrow), written atomically.

One file holds a block of windows of one recording, in long form: one row per (window,
mode, channel) with columns ``window_index`` (int32), ``mode_index`` (int16, the mode's
rank by frequency in its window), ``channel`` (string) and ``real``/``imag`` (float64, the
complex shape component, dimensionless, normalised as the OMA returned it).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from railmodal._optional import require
from railmodal.io.atomic import atomic_path


def write_shapes(path: Path, blocks: Sequence[tuple[int, np.ndarray, Sequence[str]]]) -> None:
    """Write ``(window index, shapes (n_channels × n_modes), channel names)`` atomically.

    Parameters
    ----------
    path : Path
        Destination ``.parquet`` file (its folder is created).
    blocks : sequence of (int, numpy.ndarray, sequence of str)
        One entry per window.
    """
    pa = require("pyarrow", "batch", "the per-window shape files (Parquet)")
    pq = require("pyarrow.parquet", "batch", "the per-window shape files (Parquet)")

    window, mode, channel, real, imag = [], [], [], [], []
    for index, shapes, names in blocks:
        shapes = np.asarray(shapes, dtype=complex).reshape(len(names), -1)
        n_ch, n_modes = shapes.shape
        window.append(np.full(n_ch * n_modes, index, dtype=np.int32))
        mode.append(np.repeat(np.arange(n_modes, dtype=np.int16), n_ch))
        channel.extend(list(names) * n_modes)
        flat = shapes.T.reshape(-1)
        real.append(flat.real)
        imag.append(flat.imag)

    def cat(parts: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0, dtype)

    table = pa.table(
        {
            "window_index": pa.array(cat(window, np.int32)),
            "mode_index": pa.array(cat(mode, np.int16)),
            "channel": pa.array(channel, type=pa.string()),
            "real": pa.array(cat(real, np.float64)),
            "imag": pa.array(cat(imag, np.float64)),
        }
    )
    with atomic_path(path, suffix=".parquet.tmp") as tmp:
        pq.write_table(table, tmp, compression="zstd")
        with open(tmp, "rb") as handle:
            import os

            os.fsync(handle.fileno())


def read_shapes(path: Path) -> dict[int, tuple[np.ndarray, tuple[str, ...]]]:
    """Read the shapes of every window in a block file.

    Parameters
    ----------
    path : pathlib.Path
        The block's shapes file.

    Returns
    -------
    dict of int to (numpy.ndarray, tuple of str)
        Window index → complex shapes ``(n_channels × n_modes)`` and channel names.
    """
    pq = require("pyarrow.parquet", "batch", "the per-window shape files (Parquet)")
    table = pq.read_table(path)
    window = table.column("window_index").to_numpy()
    mode = table.column("mode_index").to_numpy()
    channel = np.asarray(table.column("channel").to_pylist(), dtype=object)
    values = table.column("real").to_numpy() + 1j * table.column("imag").to_numpy()
    out: dict[int, tuple[np.ndarray, tuple[str, ...]]] = {}
    for index in np.unique(window):
        rows = window == index
        modes = mode[rows]
        n_modes = int(modes.max()) + 1
        names = tuple(channel[rows][modes == 0])
        out[int(index)] = (values[rows].reshape(n_modes, len(names)).T.copy(), names)
    return out
