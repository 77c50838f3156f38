"""Argument checks shared by the free-decay identification methods."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from railmodal.errors import InputError


def as_channels(data: ArrayLike, min_samples: int) -> np.ndarray:
    """Samples as a finite float array ``(n_channels, n_samples)``; 1-D is one channel."""
    samples = np.asarray(data, dtype=float)
    if samples.ndim == 1:
        samples = samples[None, :]
    if samples.ndim != 2 or samples.shape[1] < min_samples:
        raise InputError(
            f"expected (n_channels, n_samples) with at least {min_samples} samples, "
            f"got {samples.shape}",
            field="data",
        )
    if not np.all(np.isfinite(samples)):
        raise InputError("contains NaN or infinite samples", field="data")
    return samples


def positive(value: float, name: str) -> float:
    """``value`` as a finite float > 0, else :class:`InputError` naming ``name``."""
    number = float(value)
    if not math.isfinite(number) or number <= 0:
        raise InputError(f"must be a positive number, got {value!r}", field=name)
    return number
