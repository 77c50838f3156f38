"""HDF5 recordings (h5py).

Two layouts are read:

1. railmodal's own (written by :func:`railmodal.io.writers.write_hdf5`): root attributes
   ``railmodal_format = "recording"``, ``sample_rate_hz``, ``start_time_s``,
   ``metadata_json``; dataset ``data`` ``(n_channels, n_samples)``; group ``channels`` with
   string datasets ``name``, ``node``, ``direction``, ``unit`` and float ``sensitivity``
   (NaN: unknown). Other files with a 2-D ``data`` dataset and a rate attribute (``fs``,
   ``sample_rate_hz``, ``dt``...) on it or on the root are read the same way.
2. one 1-D dataset per channel in a group (``group=`` option, default: the root or the
   only group holding 1-D datasets), each with optional attributes ``unit``, ``node``,
   ``direction``, ``sensitivity`` and a rate attribute on the dataset or the group.

Only the selected channels' rows are read from disk. The file's structure is first walked in a
child process with a time limit (:func:`~railmodal.io.readers.hdf5_probe.probe_hdf5`), because a
corrupt header can hang the HDF5 library.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.checks import check_layout
from railmodal.errors import InputError
from railmodal.io.readers._common import (
    INTERVAL_KEYS,
    RATE_KEYS,
    as_text,
    build_channels,
    optional_float,
    reading,
)
from railmodal.io.readers.hdf5_probe import probe_hdf5
from railmodal.recording import Recording


def _attr_rate(attrs: Any) -> float | None:
    for key in RATE_KEYS:
        if key in attrs:
            return optional_float(np.asarray(attrs[key]).reshape(-1)[0])
    for key in INTERVAL_KEYS:
        if key in attrs:
            dt = optional_float(np.asarray(attrs[key]).reshape(-1)[0])
            return None if not dt or dt <= 0 else 1.0 / dt
    return None


def _strings(dataset: Any) -> list[str]:
    return [as_text(v) for v in np.asarray(dataset[()]).reshape(-1)]


def _select_rows(
    names: Sequence[str], channels: Sequence[str | int] | None, source: Any
) -> list[int]:
    if channels is None:
        return list(range(len(names)))
    lookup = {n: i for i, n in enumerate(names)}
    rows = []
    for item in channels:
        if isinstance(item, int | np.integer) and 0 <= int(item) < len(names):
            rows.append(int(item))
        elif item in lookup:
            rows.append(lookup[item])
        else:
            raise InputError(
                f"no channel {item!r} (have {', '.join(names)})", source=source, field="channels"
            )
    return rows


def _read_rows(dataset: Any, rows: list[int]) -> np.ndarray:
    """Read the given rows of a 2-D dataset one at a time (no full-size temporary)."""
    dtype = dataset.dtype if dataset.dtype in (np.float32, np.float64) else np.float64
    out = np.empty((len(rows), dataset.shape[1]), dtype=dtype)
    for k, row in enumerate(rows):
        out[k] = dataset[row, :]
    return out


def read_hdf5(
    path: str | Path,
    *,
    sample_rate_hz: float | None = None,
    channels: Sequence[str | int] | None = None,
    group: str | None = None,
) -> Recording:
    """Read an HDF5 recording (see the module description for the layouts).

    Parameters
    ----------
    path : str or Path
        The file.
    sample_rate_hz : float, optional
        Rate in Hz if the file stores none.
    channels : sequence of str or int, optional
        Channels to keep (only these are read).
    group : str, optional
        Group holding one dataset per channel (layout 2).

    Returns
    -------
    Recording
        The recording (samples in the channels' units, times in s).
    """
    import h5py

    probe_hdf5(path)
    with reading(path, "HDF5"), h5py.File(path, "r") as handle:
        root = handle if group is None else handle.get(group)
        if root is None:
            raise InputError(f"no group {group!r}", source=path, field="group")
        if "data" in root and isinstance(root["data"], h5py.Dataset) and root["data"].ndim == 2:
            return _read_matrix_layout(handle, root, path, sample_rate_hz, channels)
        return _read_channel_datasets(root, path, sample_rate_hz, channels)


def _read_matrix_layout(
    handle: Any, root: Any, path: Any, sample_rate_hz: float | None, channels: Any
) -> Recording:
    dataset = root["data"]
    if dataset.dtype.kind not in "fiu":
        raise InputError(f"holds {dataset.dtype}, expected numbers", source=path, field="data")
    n_channels, n_samples = dataset.shape
    if n_channels == 0 or n_samples == 0:
        raise InputError("holds no sample", source=path, field="data")
    rate = _attr_rate(root.attrs) or _attr_rate(dataset.attrs) or sample_rate_hz
    if rate is None:
        raise InputError(
            "no sampling rate attribute (sample_rate_hz, fs, dt); give one", source=path
        )
    table = root.get("channels")

    def column(key: str) -> list[str] | None:
        if table is None or key not in table:
            return None
        values = _strings(table[key])
        if len(values) != n_channels:
            raise InputError(
                f"{len(values)} entries for {n_channels} channels",
                source=path,
                field=f"channels/{key}",
            )
        return values

    names = column("name") or [f"ch{i + 1}" for i in range(n_channels)]
    sensitivities = None
    if table is not None and "sensitivity" in table:
        sensitivities = list(np.asarray(table["sensitivity"][()], dtype=float).reshape(-1))
    built = build_channels(
        names,
        nodes=column("node"),
        directions=column("direction"),
        units=column("unit"),
        sensitivities=sensitivities,
        source=path,
    )
    rows = _select_rows([c.name for c in built], channels, path)
    data = _read_rows(dataset, rows)
    metadata: dict[str, Any] = {}
    if "metadata_json" in root.attrs:
        try:
            loaded = json.loads(as_text(root.attrs["metadata_json"]))
        except ValueError:
            raise InputError(
                "attribute is not valid JSON", source=path, field="metadata_json"
            ) from None
        if isinstance(loaded, dict):
            metadata.update(loaded)
    metadata.update({"source_file": str(path), "source_format": "hdf5"})
    start = optional_float(root.attrs.get("start_time_s", 0.0)) or 0.0
    return Recording(
        data=data,
        sample_rate_hz=float(rate),
        channels=tuple(built[i] for i in rows),
        start_time_s=start,
        metadata=metadata,
    )


def _read_channel_datasets(
    root: Any, path: Any, sample_rate_hz: float | None, channels: Any
) -> Recording:
    import h5py

    def datasets_of(group: Any) -> list[tuple[str, Any]]:
        return [
            (k, v)
            for k, v in group.items()
            if isinstance(v, h5py.Dataset) and v.ndim == 1 and v.dtype.kind in "fiu" and v.size > 0
        ]

    found = datasets_of(root)
    group = root
    if not found:
        groups = [v for v in root.values() if isinstance(v, h5py.Group) and datasets_of(v)]
        if len(groups) != 1:
            raise InputError(
                "no 'data' matrix and no single group of 1-D channel datasets "
                f"({len(groups)} candidate groups; choose one with group=...)",
                source=path,
            )
        group = groups[0]
        found = datasets_of(group)
    names = [name for name, _ in found]
    rates = [_attr_rate(ds.attrs) or _attr_rate(group.attrs) or sample_rate_hz for _, ds in found]
    rate = check_layout(names, [ds.shape[0] for _, ds in found], rates, path)

    def attr(ds: Any, *keys: str) -> str:
        for key in keys:
            if key in ds.attrs:
                return as_text(np.asarray(ds.attrs[key]).reshape(-1)[0])
        return ""

    built = build_channels(
        names,
        nodes=[attr(ds, "node") for _, ds in found],
        directions=[attr(ds, "direction") for _, ds in found],
        units=[attr(ds, "unit", "units", "unit_string") for _, ds in found],
        sensitivities=[attr(ds, "sensitivity") for _, ds in found],
        source=path,
    )
    rows = _select_rows(names, channels, path)
    dtypes = [found[i][1].dtype for i in rows]
    dtype = np.float32 if all(d == np.float32 for d in dtypes) else np.float64
    data = np.empty((len(rows), found[0][1].shape[0]), dtype=dtype)
    for k, i in enumerate(rows):
        data[k] = found[i][1][()]
    return Recording(
        data=data,
        sample_rate_hz=rate,
        channels=tuple(built[i] for i in rows),
        metadata={"source_file": str(path), "source_format": "hdf5", "hdf5_group": group.name},
    )
