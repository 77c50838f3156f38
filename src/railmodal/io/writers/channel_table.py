"""Write a channel table (``name, node, direction, unit, sensitivity``) as CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from railmodal.io.atomic import atomic_write_text
from railmodal.recording import Recording


def write_channel_table(recording: Recording, path: str | Path) -> Path:
    """Write the channel table of ``recording`` (read back by ``read_recording``'s sidecar).

    Parameters
    ----------
    recording : Recording
        Source of the table.
    path : str or Path
        Destination, conventionally ``<recording file>.channels.csv``.

    Returns
    -------
    Path
        The written file.
    """
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["name", "node", "direction", "unit", "sensitivity"])
    for c in recording.channels:
        writer.writerow(
            [
                c.name,
                c.node,
                c.direction,
                c.unit,
                "" if c.sensitivity is None else repr(c.sensitivity),
            ]
        )
    atomic_write_text(path, buffer.getvalue())
    return Path(path)
