"""Helpers shared by the writers."""

from __future__ import annotations

import json
import math
from typing import Any

from railmodal.recording import Recording


def metadata_json(recording: Recording) -> str:
    """Return the JSON-serialisable part of the metadata, as a JSON text (others dropped).

    Parameters
    ----------
    recording : Recording
        The recording.

    Returns
    -------
    str
        JSON object text of the metadata entries JSON can hold.
    """
    out: dict[str, Any] = {}
    for key, value in recording.metadata.items():
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            continue
        out[key] = value
    return json.dumps(out, sort_keys=True)


def sensitivities(recording: Recording) -> list[float]:
    """Return the per-channel sensitivity, NaN where unknown (never 0).

    Parameters
    ----------
    recording : Recording
        The recording.

    Returns
    -------
    list of float
        One sensitivity per channel, in the channel's unit per V; NaN where unknown.
    """
    return [math.nan if c.sensitivity is None else float(c.sensitivity) for c in recording.channels]
