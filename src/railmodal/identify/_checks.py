"""Argument checks shared by the free-decay identification methods."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from railmodal.errors import InputError


def as_channels(data: ArrayLike, min_samples: int) -> np.ndarray:
    """Return the samples as a finite float array ``(n_channels, n_samples)``.

    Parameters
    ----------
    data : array_like of float
        Samples in the units of the measurement, ``(n_channels, n_samples)`` or, for one
        channel, ``(n_samples,)``.
    min_samples : int
        Fewest samples per channel accepted.

    Returns
    -------
    numpy.ndarray
        The samples as float, 2-D (a 1-D input becomes one channel).

    Raises
    ------
    InputError
        If ``data`` is not 1-D or 2-D, has fewer than ``min_samples`` samples, or holds NaN
        or infinite values (field ``data``).
    """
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
    """Return ``value`` as a finite float greater than 0.

    Parameters
    ----------
    value : float
        The number to check, in the units of the argument it is.
    name : str
        Name of that argument, used as the error's field.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    InputError
        If ``value`` is not finite or not greater than 0 (field ``name``).
    """
    number = float(value)
    if not math.isfinite(number) or number <= 0:
        raise InputError(f"must be a positive number, got {value!r}", field=name)
    return number
