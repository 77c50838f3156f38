"""WAV recordings (PCM 8/16/24/32-bit integers or 32/64-bit floats, one column per channel).

Integer samples are scaled to full scale ``[-1, 1)`` (unit ``""``: the calibration is not in
the file); float samples are kept as written. Channel names, nodes, directions, units and
sensitivities can be given in a channel-table file ``<name>.wav.channels.csv`` beside it
(see :func:`railmodal.io.readers.read_recording`). WAV carries no start time (0 s).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.io import wavfile

from railmodal.errors import InputError
from railmodal.io.readers._common import reading
from railmodal.recording import Recording


def read_wav(path: str | Path, *, channels: Sequence[str | int] | None = None) -> Recording:
    """Read a WAV file.

    Parameters
    ----------
    path : str or Path
        The file.
    channels : sequence of str or int, optional
        Channels to keep (``ch1``... or indices).

    Returns
    -------
    Recording
        ``metadata["wav_full_scale"]`` is the integer full scale (``None`` for float data);
        ``metadata["wav_notes"]`` lists scipy's remarks (skipped chunks ...).
    """
    with reading(path, "WAV"), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", wavfile.WavFileWarning)
        rate, samples = wavfile.read(path, mmap=False)
    notes = [str(w.message) for w in caught]
    samples = np.asarray(samples)
    if samples.size == 0:
        raise InputError("holds no sample", source=path)
    full_scale = None
    if samples.dtype.kind in "iu":
        if samples.dtype == np.uint8:
            data = (samples.astype(np.float32) - 128.0) / 128.0
            full_scale = 128
        else:
            full_scale = 2 ** (8 * samples.dtype.itemsize - 1)
            data = samples.astype(np.float64) / full_scale
    else:
        data = samples
    data = data.T if data.ndim == 2 else data[None, :]
    metadata: dict = {}
    promised = _promised_frames(path, samples.itemsize * data.shape[0])
    if promised is not None and promised > data.shape[1]:
        metadata["reader_warning"] = (
            f"truncated file: the header promises {promised} frames, the file holds "
            f"{data.shape[1]}; read the {data.shape[1]} frames present"
        )
        metadata["wav_promised_frames"] = promised
    recording = Recording(
        data=np.ascontiguousarray(data),
        sample_rate_hz=float(rate),
        metadata={
            "source_file": str(path),
            "source_format": "wav",
            "wav_full_scale": full_scale,
            "wav_notes": notes,
            **metadata,
        },
    )
    return recording if channels is None else recording.select(list(channels))


def _promised_frames(path: str | Path, frame_bytes: int) -> int | None:
    """Frames the ``data`` chunk header of a RIFF/WAVE file announces (None if unknown)."""
    import struct

    try:
        with open(path, "rb") as handle:
            head = handle.read(12)
            if len(head) < 12 or head[:4] not in (b"RIFF", b"RIFX") or head[8:12] != b"WAVE":
                return None
            order = "<" if head[:4] == b"RIFF" else ">"
            for _ in range(64):  # chunks before "data" (fmt, LIST, fact ...)
                chunk = handle.read(8)
                if len(chunk) < 8:
                    return None
                size = struct.unpack(f"{order}I", chunk[4:8])[0]
                if chunk[:4] == b"data":
                    return size // frame_bytes if frame_bytes > 0 else None
                handle.seek(size + (size & 1), 1)
    except OSError:
        return None
    return None
