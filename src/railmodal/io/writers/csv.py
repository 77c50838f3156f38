"""Write recordings as CSV (the layout read by :mod:`railmodal.io.readers.csv`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from railmodal.io.atomic import atomic_write
from railmodal.recording import Recording


def write_csv(recording: Recording, path: str | Path, *, block_samples: int = 65536) -> Path:
    """Write ``recording`` as CSV with a time column, atomically.

    Comment lines carry ``sample_rate_hz``, ``start_time_s`` and per-column ``nodes``,
    ``directions``, ``sensitivities``; the header is ``time [s],name [unit],...``. Values
    are written with 17 significant digits (float64 round-trips exactly), NaN as ``nan``.

    Parameters
    ----------
    recording : Recording
        What to write. Channel names must not contain ``,`` ``[`` or ``(``.
    path : str or Path
        Destination.
    block_samples : int
        Samples formatted per block (memory bound).

    Returns
    -------
    Path
        The written file.
    """
    from railmodal.errors import InputError

    for c in recording.channels:
        if any(ch in c.name for ch in ",[(\n"):
            raise InputError(
                "channel names written to CSV must not contain ',', '[', '(' or newlines",
                field=f"channel {c.name}",
            )
    path = Path(path)

    def sens(c):
        return (
            "" if c.sensitivity is None or not math.isfinite(c.sensitivity) else repr(c.sensitivity)
        )

    digits = "%.17g"
    with atomic_write(path, "w", newline="") as handle:
        handle.write(f"# sample_rate_hz: {recording.sample_rate_hz!r}\n")
        handle.write(f"# start_time_s: {recording.start_time_s!r}\n")
        handle.write("# nodes: ," + ",".join(c.node for c in recording.channels) + "\n")
        handle.write("# directions: ," + ",".join(c.direction for c in recording.channels) + "\n")
        handle.write("# sensitivities: ," + ",".join(sens(c) for c in recording.channels) + "\n")
        for key, value in recording.metadata.items():
            if isinstance(value, str | int | float) and key not in ("source_file", "source_format"):
                if "\n" not in str(value) and key.isidentifier():
                    handle.write(f"# {key}: {value}\n")
        names = [f"{c.name} [{c.unit}]" if c.unit else c.name for c in recording.channels]
        handle.write(",".join(["time [s]", *names]) + "\n")
        fmt = ",".join(["%.17g"] + [digits] * recording.n_channels)
        for first in range(0, recording.n_samples, block_samples):
            last = min(recording.n_samples, first + block_samples)
            times = recording.start_time_s + np.arange(first, last) / recording.sample_rate_hz
            block = np.column_stack([times, recording.data[:, first:last].T.astype(np.float64)])
            np.savetxt(handle, block, fmt=fmt)
    return path
