"""Readers of recorded test data: one module per file format, one entry point.

:func:`read_recording` infers the format from the file's first bytes (magic numbers of
NPZ/zip, HDF5, MATLAB, TDMS, MDF, WAV; the ``-1`` delimiter of UFF) and, for text without
a signature, from the suffix; it reads, applies a channel-table file beside the recording
if there is one, runs :func:`railmodal.checks.check_recording` and raises
:class:`~railmodal.errors.InputError` on fatal problems. Warnings stay in
``recording.checks``.

===========  ====================================  ===========================
format       suffixes                              module
===========  ====================================  ===========================
``npz``      .npz                                  :mod:`.npz`
``csv``      .csv .tsv .txt .asc .dat (text)       :mod:`.csv`
``hdf5``     .h5 .hdf5 .hdf                        :mod:`.hdf5`
``mat``      .mat (v5/v7 and v7.3)                 :mod:`.mat`
``uff``      .uff .unv .uf .bunv                   :mod:`.uff`
``tdms``     .tdms                                 :mod:`.tdms`
``mdf``      .mf4 .mdf .dat (binary)               :mod:`.mdf` (extra ``mdf``)
``wav``      .wav                                  :mod:`.wav`
===========  ====================================  ===========================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from railmodal.checks import check_recording
from railmodal.errors import InputError
from railmodal.io.readers._common import (
    SIDECAR_SUFFIX,
    build_channels,
    one_line,
    read_channel_table,
)
from railmodal.recording import Recording

FORMATS = ("npz", "csv", "hdf5", "mat", "uff", "tdms", "mdf", "wav")
"""Format names accepted by :func:`read_recording`."""

SUFFIXES = {
    ".npz": "npz",
    ".csv": "csv",
    ".tsv": "csv",
    ".txt": "csv",
    ".asc": "csv",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
    ".hdf": "hdf5",
    ".he5": "hdf5",
    ".mat": "mat",
    ".uff": "uff",
    ".unv": "uff",
    ".uf": "uff",
    ".bunv": "uff",
    ".tdms": "tdms",
    ".mf4": "mdf",
    ".mdf": "mdf",
    ".wav": "wav",
}

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def detect_format(path: str | Path) -> str:
    """Format name of a recording file, from its content first and its suffix second.

    Parameters
    ----------
    path : str or Path
        The file; its first 4 KiB are read.

    Returns
    -------
    str
        One of :data:`FORMATS`.

    Raises
    ------
    InputError
        File missing, empty, or neither content nor suffix tells the format.
    """
    path = Path(path)
    if not path.exists():
        raise InputError("file does not exist", source=path)
    if path.is_dir():
        raise InputError("is a folder, expected a file", source=path)
    try:
        with open(path, "rb") as handle:
            head = handle.read(4096)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=path) from None
    if not head.strip():
        raise InputError("file is empty", source=path)
    suffix = path.suffix.lower()
    if head.startswith(b"PK\x03\x04") or head.startswith(b"PK\x05\x06"):
        return "npz"
    if head.startswith(b"MATLAB"):
        return "mat"
    if head.startswith(_HDF5_SIGNATURE) or head[512:520] == _HDF5_SIGNATURE:
        return "mat" if suffix == ".mat" else "hdf5"
    if head.startswith(b"TDSm"):
        return "tdms"
    if head[:8] in (b"MDF     ", b"UnFinMF "):
        return "mdf"
    if head.startswith(b"RIFF") and head[8:12] == b"WAVE":
        return "wav"
    first = next((line.strip() for line in head.splitlines() if line.strip()), b"")
    if first == b"-1":
        return "uff"
    if suffix in SUFFIXES:
        return SUFFIXES[suffix]
    if suffix == ".dat":
        return "csv" if b"\x00" not in head else "mdf"
    if b"\x00" not in head:
        return "csv"
    raise InputError(
        f"cannot tell the file format (suffix {suffix or 'none'!r}, unknown content); "
        f"give one of {', '.join(FORMATS)}",
        source=path,
    )


def _reader(fmt: str) -> Any:
    if fmt == "npz":
        from railmodal.io.readers.npz import read_npz

        return read_npz
    if fmt == "csv":
        from railmodal.io.readers.csv import read_csv

        return read_csv
    if fmt == "hdf5":
        from railmodal.io.readers.hdf5 import read_hdf5

        return read_hdf5
    if fmt == "mat":
        from railmodal.io.readers.mat import read_mat

        return read_mat
    if fmt == "uff":
        from railmodal.io.readers.uff import read_uff

        return read_uff
    if fmt == "tdms":
        from railmodal.io.readers.tdms import read_tdms

        return read_tdms
    if fmt == "mdf":
        from railmodal.io.readers.mdf import read_mdf

        return read_mdf
    if fmt == "wav":
        from railmodal.io.readers.wav import read_wav

        return read_wav
    raise InputError(f"unknown format {fmt!r}; use one of {', '.join(FORMATS)}", field="format")


def _apply_channel_table(recording: Recording, table_path: Path) -> Recording:
    rows = read_channel_table(table_path)
    if len(rows) != recording.n_channels:
        raise InputError(f"{len(rows)} rows for {recording.n_channels} channels", source=table_path)
    channels = build_channels(
        [r.get("name", "") or c.name for r, c in zip(rows, recording.channels, strict=True)],
        nodes=[r.get("node", "") or c.node for r, c in zip(rows, recording.channels, strict=True)],
        directions=[
            r.get("direction", "") or c.direction
            for r, c in zip(rows, recording.channels, strict=True)
        ],
        units=[r.get("unit", "") or c.unit for r, c in zip(rows, recording.channels, strict=True)],
        sensitivities=[
            r.get("sensitivity") or c.sensitivity
            for r, c in zip(rows, recording.channels, strict=True)
        ],
        source=table_path,
    )
    return replace(
        recording,
        channels=channels,
        metadata={**recording.metadata, "channel_table": str(table_path)},
    )


def read_recording(
    path: str | Path,
    format: str | None = None,
    channels: Sequence[str | int] | None = None,
    *,
    sample_rate_hz: float | None = None,
    channel_table: str | Path | None = None,
    check: bool = True,
    **options: Any,
) -> Recording:
    """Read a recording from any supported format, check it and return it.

    Parameters
    ----------
    path : str or Path
        The file.
    format : str, optional
        One of :data:`FORMATS`; inferred from content and suffix when omitted.
    channels : sequence of str or int, optional
        Channels to keep, by name or 0-based index (readers of TDMS, HDF5 and MDF load
        only these). Names refer to the channel table after ``channel_table`` is applied.
    sample_rate_hz : float, optional
        Rate in Hz for files that store none (CSV without time column, NPZ/MAT without
        ``fs``); an error if the file stores a different one. Ignored by formats that always
        store a rate (UFF, WAV, MDF).
    channel_table : str or Path, optional
        CSV with columns ``name, node, direction, unit, sensitivity`` (one row per channel in
        file order) overriding the file's own table; empty cells keep the file's value. By
        default ``<path>.channels.csv`` is used when it exists.
    check : bool
        Run :func:`railmodal.checks.check_recording`; fatal findings raise, warnings are
        stored in ``recording.checks``.
    **options
        Format-specific options (``group=`` for TDMS and HDF5, ``progress=`` for TDMS).

    Returns
    -------
    Recording
        ``metadata["source_file"]`` and ``metadata["source_format"]`` are set.

    Raises
    ------
    InputError
        A malformed file (message names the file, the record/line/channel and what was
        expected) or a fatal check (non-finite samples ...).

    Examples
    --------
    >>> rec = read_recording("run12.uff")                       # doctest: +SKIP
    >>> rec.checks.warnings                                      # doctest: +SKIP
    """
    try:
        return _read_recording(
            Path(path), format, channels, sample_rate_hz, channel_table, check, options
        )
    except InputError as exc:
        # text taken from a damaged file may hold newlines or control characters
        detail, field = one_line(exc.detail), one_line(exc.field, 120)
        if detail == exc.detail and field == exc.field:
            raise
        raise InputError(detail or "", source=exc.source, field=field) from None


def _read_recording(
    path: Path,
    format: str | None,
    channels: Sequence[str | int] | None,
    sample_rate_hz: float | None,
    channel_table: str | Path | None,
    check: bool,
    options: dict[str, Any],
) -> Recording:
    fmt = detect_format(path) if format is None else str(format).lower()
    if fmt not in FORMATS:
        raise InputError(f"unknown format {fmt!r}; use one of {', '.join(FORMATS)}", field="format")
    if not path.exists():
        raise InputError("file does not exist", source=path)
    reader = _reader(fmt)
    kwargs: dict[str, Any] = dict(options)
    if fmt in ("npz", "csv", "hdf5", "mat", "tdms") and sample_rate_hz is not None:
        kwargs["sample_rate_hz"] = sample_rate_hz
    table_path = Path(channel_table) if channel_table is not None else None
    if table_path is None:
        sidecar = path.with_name(path.name + SIDECAR_SUFFIX)
        table_path = sidecar if sidecar.exists() else None
    import inspect  # lazy: only when needed (CLI start-up)

    accepted = inspect.signature(reader).parameters
    unknown = sorted(set(kwargs) - set(accepted))
    if unknown:
        raise InputError(
            f"option(s) {', '.join(unknown)} not understood by the {fmt} reader "
            f"(it takes {', '.join(k for k in accepted if k != 'path')})",
            source=path,
        )
    if table_path is None and channels is not None:
        recording = reader(path, channels=list(channels), **kwargs)
    else:
        recording = reader(path, **kwargs)
    if table_path is not None:
        recording = _apply_channel_table(recording, table_path)
        if channels is not None:
            recording = recording.select(list(channels))
    if check:
        report = check_recording(recording, source=path)
        report.raise_if_fatal()
        recording = replace(recording, checks=report)
    return recording


__all__ = ["FORMATS", "detect_format", "read_recording"]
