"""Vibration transmissibility of a single-degree-of-freedom system and the avoid-band
derived from it (bogie-frame frequency-matching paper, Eq. 12–14).

Conventions
-----------
``frequency_ratio`` is λ = f / f₀: excitation frequency over the modal (undamped natural)
frequency, both in Hz. ``damping_ratio`` ζ is the viscous damping ratio (fraction of
critical, dimensionless: 0.05 means 5 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from railmodal.errors import InputError

__all__ = ["AvoidBand", "avoid_band", "transmissibility"]


def transmissibility(frequency_ratio: np.ndarray | float, damping_ratio: np.ndarray | float):
    """Return the transmissibility η of a viscously damped SDOF isolator (Eq. 12).

    ``η = sqrt((1 + 4ζ²λ²) / ((1 − λ²)² + 4ζ²λ²))`` — the same for force transmission
    (active isolation) and base-motion transmission (passive isolation).

    Parameters
    ----------
    frequency_ratio : array_like
        Frequency ratio λ = f / f₀ (dimensionless, ≥ 0).
    damping_ratio : array_like
        Damping ratio ζ (dimensionless, > 0 for a finite value at λ = 1); broadcast against
        ``frequency_ratio``.

    Returns
    -------
    numpy.ndarray or float
        Transmissibility η (dimensionless); ``inf`` at λ = 1 for ζ = 0.
    """
    lam = np.asarray(frequency_ratio, dtype=float)
    zeta = np.asarray(damping_ratio, dtype=float)
    damping_term = 4.0 * zeta**2 * lam**2
    with np.errstate(divide="ignore"):
        eta = np.sqrt((1.0 + damping_term) / ((1.0 - lam**2) ** 2 + damping_term))
    return float(eta) if eta.ndim == 0 else eta


@dataclass(frozen=True)
class AvoidBand:
    """The band of frequency ratios where damping still matters (Eq. 13–14).

    Inside ``lower_ratio < λ < upper_ratio`` the transmissibilities for the lightest and
    the heaviest expected damping differ by more than ``threshold`` (relative to the
    heavily damped one), i.e. the response depends on a damping value nobody controls:
    excitations must be kept out of this band.

    Attributes
    ----------
    lower_ratio : float
        Lower edge λ₁ (dimensionless, < 1).
    upper_ratio : float
        Upper edge λ₂ (dimensionless, between 1 and √2).
    damping_low : float
        Lightest damping ratio considered (dimensionless).
    damping_high : float
        Heaviest damping ratio considered (dimensionless).
    threshold : float
        Relative difference of transmissibility that defines the edges (dimensionless,
        0.03 for 3 %).
    """

    lower_ratio: float
    upper_ratio: float
    damping_low: float
    damping_high: float
    threshold: float

    def contains(self, frequency_ratio: np.ndarray | float) -> np.ndarray:
        """Tell where a frequency ratio lies inside the band (the excitation must avoid it).

        Parameters
        ----------
        frequency_ratio : float or numpy.ndarray
            Frequency ratio λ = f / f₀ (dimensionless).

        Returns
        -------
        numpy.ndarray
            True where ``lower_ratio < λ < upper_ratio``.
        """
        lam = np.asarray(frequency_ratio, dtype=float)
        return (lam > self.lower_ratio) & (lam < self.upper_ratio)


def _excess(lam: float, damping_low: float, damping_high: float, threshold: float) -> float:
    """η_low − η_high − threshold·η_high: positive inside the band (Eq. 13)."""
    eta_low = transmissibility(lam, damping_low)
    eta_high = transmissibility(lam, damping_high)
    return eta_low - eta_high - threshold * eta_high


def avoid_band(
    damping_low: float = 0.001, damping_high: float = 0.05, threshold: float = 0.03
) -> AvoidBand:
    """Compute the Eq. 13 band from two damping ratios and a relative threshold.

    Solves ``η(λ, ζ_low) − η(λ, ζ_high) = threshold · η(λ, ζ_high)`` (Eq. 12 in Eq. 13)
    on either side of resonance. With the paper's ζ = 0.1 % and 5 % and a 3 % threshold
    this gives 0.8267 < λ < 1.1975, which the paper rounds to 0.82–1.20 (Eq. 14).

    Parameters
    ----------
    damping_low : float
        Lightest damping ratio (dimensionless, > 0), 0.001 in the paper.
    damping_high : float
        Heaviest damping ratio (dimensionless, > ``damping_low`` and < 1/√2), 0.05 in the
        paper.
    threshold : float
        Relative transmissibility difference (dimensionless, > 0), 0.03 in the paper.

    Returns
    -------
    AvoidBand
        The band edges and the parameters that produced them.

    Raises
    ------
    InputError
        If the parameters are out of range (then no band exists).

    Notes
    -----
    Below resonance the difference grows monotonically from 0 (λ = 0) to its peak at
    λ = 1; above resonance it falls and changes sign before λ = √2, where every η is 1
    (beyond √2 more damping transmits more). Each edge is therefore bracketed on
    (0, 1) and (1, √2) and found with Brent's method to 1e-12.
    """
    for name, value in (
        ("damping_low", damping_low),
        ("damping_high", damping_high),
        ("threshold", threshold),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"must be a number > 0, got {value!r}", field=name)
    if not damping_low < damping_high:
        raise InputError(
            f"must be greater than damping_low ({damping_low}), got {damping_high}",
            field="damping_high",
        )
    if damping_high >= 1 / math.sqrt(2):
        raise InputError(
            f"must be below 1/√2 ≈ 0.707 (no resonance peak above), got {damping_high}",
            field="damping_high",
        )
    args = (damping_low, damping_high, threshold)
    if _excess(1.0, *args) <= 0:
        raise InputError(
            f"a {threshold:g} threshold is never exceeded between ζ = {damping_low:g} and "
            f"{damping_high:g}: no band to avoid",
            field="threshold",
        )
    tiny = 1e-9
    lower = brentq(_excess, tiny, 1.0, args=args, xtol=1e-12)
    upper = brentq(_excess, 1.0, math.sqrt(2.0), args=args, xtol=1e-12)
    return AvoidBand(
        lower_ratio=float(lower),
        upper_ratio=float(upper),
        damping_low=float(damping_low),
        damping_high=float(damping_high),
        threshold=float(threshold),
    )
