"""Helpers shared by the writers."""

from __future__ import annotations

import json
import math
from typing import Any

from railmodal.recording import Recording


def metadata_json(recording: Recording) -> str:
    """The JSON-serialisable part of the metadata, as a JSON text (others dropped)."""
    out: dict[str, Any] = {}
    for key, value in recording.metadata.items():
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            continue
        out[key] = value
    return json.dumps(out, sort_keys=True)


def sensitivities(recording: Recording) -> list[float]:
    """Per-channel sensitivity, NaN where unknown (never 0)."""
    return [math.nan if c.sensitivity is None else float(c.sensitivity) for c in recording.channels]
