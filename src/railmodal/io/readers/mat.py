"""MATLAB ``.mat`` recordings: v4/v5/v7 through :func:`scipy.io.loadmat`, v7.3 through h5py.

Variables read (the same names as the NPZ layout): ``data`` — ``(n_channels, n_samples)``
or ``(n_samples, n_channels)``, decided by the number of channel names or, without names,
by taking the longer dimension as time —, ``fs`` (or ``sample_rate_hz``, ``dt``, a
``time`` vector), and optionally ``channels`` (cell array of names), ``nodes``,
``directions``, ``units``, ``sensitivities``, ``start_time_s``. A struct variable holding
these fields (e.g. ``rec.data``, ``rec.fs``) is accepted when it is the only variable.

A v7.3 file is HDF5 with MATLAB's column-major order: arrays appear transposed to h5py
and are transposed back; ``char`` arrays (UTF-16 code units) and cell arrays (object
references) are decoded.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.io.readers._common import reading, recording_from_variables
from railmodal.recording import Recording

MAT73_SIGNATURE = b"MATLAB 7.3 MAT-file"


def is_mat73(head: bytes) -> bool:
    """Return True if ``head`` is a MATLAB v7.3 (HDF5) header.

    Parameters
    ----------
    head : bytes
        The first ≥ 128 bytes of a file.

    Returns
    -------
    bool
        True if it is a MATLAB v7.3 (HDF5-based) header.
    """
    return head.startswith(MAT73_SIGNATURE) or (
        head.startswith(b"MATLAB")
        and len(head) >= 128
        and head[124:126] in (b"\x00\x02", b"\x02\x00")
    )


def _mat73_value(handle: Any, node: Any) -> Any:
    import h5py

    if isinstance(node, h5py.Group):
        return {k: _mat73_value(handle, v) for k, v in node.items() if not k.startswith("#")}
    matlab_class = node.attrs.get("MATLAB_class", b"")
    matlab_class = matlab_class.decode() if isinstance(matlab_class, bytes) else str(matlab_class)
    if node.attrs.get("MATLAB_empty", 0):
        return "" if matlab_class == "char" else np.empty(0)
    raw = node[()]
    if matlab_class == "char":
        codes = np.asarray(raw, dtype=np.uint16).T
        rows = codes.reshape(1, -1) if codes.ndim == 1 else codes
        texts = ["".join(chr(c) for c in row).rstrip("\x00") for row in rows]
        return texts[0] if len(texts) == 1 else texts
    if matlab_class == "cell":
        refs = np.asarray(raw).T.reshape(-1)
        return [_mat73_value(handle, handle[ref]) for ref in refs]
    array = np.asarray(raw)
    if array.ndim >= 2:
        array = array.T
    if array.ndim == 2 and 1 in array.shape and matlab_class != "":
        array = array.reshape(-1) if array.size != 1 else array.reshape(())
    return array


def _load_mat73(path: Path) -> dict[str, Any]:
    import h5py

    from railmodal.io.readers.hdf5_probe import probe_hdf5

    probe_hdf5(path)  # a corrupt HDF5 header can hang the library: walk it in bounded time
    with h5py.File(path, "r") as handle:
        return {
            key: _mat73_value(handle, handle[key])
            for key in handle.keys()
            if not key.startswith("#")
        }


def _load_mat5(path: Path) -> dict[str, Any]:
    from scipy.io import loadmat

    raw = loadmat(path, squeeze_me=True, chars_as_strings=True, simplify_cells=True)
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def read_mat(
    path: str | Path,
    *,
    sample_rate_hz: float | None = None,
    channels: Sequence[str | int] | None = None,
) -> Recording:
    """Read a MATLAB file (v5/v7 or v7.3).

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
        ``metadata["mat_version"]`` is ``"5"`` or ``"7.3"``.
    """
    path = Path(path)
    with reading(path, "MAT"):
        with open(path, "rb") as handle:
            head = handle.read(128)
        if not head:
            raise InputError("file is empty", source=path)
        version = "7.3" if is_mat73(head) else "5"
        variables = _load_mat73(path) if version == "7.3" else _load_mat5(path)
    if len(variables) == 1:
        only = next(iter(variables.values()))
        if isinstance(only, dict):
            variables = only
    variables = {
        k: np.asarray(v) if isinstance(v, int | float) else v for k, v in variables.items()
    }
    recording = recording_from_variables(
        variables, path, orientation="auto", sample_rate_hz=sample_rate_hz, source_format="mat"
    )
    recording = recording.with_metadata(mat_version=version)
    return recording if channels is None else recording.select(list(channels))
