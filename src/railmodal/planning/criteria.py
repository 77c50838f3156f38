"""Frequency-isolation criteria of the bogie-frame frequency-matching paper (Eq. 9–11, 14).

Every criterion forbids a band of frequency ratios around each mode it applies to:
an excitation at frequency ``f`` *violates* it for the mode at ``f_n`` when

    lower_factor ≤ λ ≤ upper_factor,   λ = f / f_n,

and *passes* when ``λ < lower_factor`` or ``λ > upper_factor`` (the paper's strict
inequalities: a frequency exactly on an edge violates).

- Eq. 9 (half-power, single-DOF system): ``f < 0.7 f_n`` or ``f > 1.414 f_n``; applies to
  the one (first) mode of the system.
- Eq. 10 (half-power, multi-DOF system): ``f < 0.7 f_1`` or ``1.414 f_n < f < 0.7 f_{n+1}``.
- Eq. 11 (high-frequency local structures): the same with 0.85 and 1.15.
- Eq. 14 (transmissibility): ``f < λ₁ f_0`` or ``f > λ₂ f_0`` with λ₁, λ₂ from Eq. 13
  (:func:`railmodal.planning.transmissibility.avoid_band`).

For modes sorted by frequency, the windows of Eq. 10/11 (below the first mode, between
``upper·f_n`` and ``lower·f_{n+1}``, and — our reading, the paper stops at the last mode
it lists — above ``upper·f_N``) are exactly the complement of the union of the per-mode
bands ``[lower·f_n, upper·f_n]``. So a criterion is checked mode by mode, and the sequence
passes only if every mode passes; :func:`sequence_passes` implements the windows literally
and is used to verify that equivalence.

The *margin* of a check is the signed distance from λ to the nearest band edge in percent
of the mode frequency, ``100 · max(lower − λ, λ − upper)``: positive when the check passes
(how far the excitation may move towards the mode), negative when it fails (how far it
must move out), zero on an edge (fails).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from railmodal.errors import InputError
from railmodal.planning.transmissibility import AvoidBand, avoid_band

__all__ = [
    "BUILTIN_CRITERIA",
    "IsolationCriterion",
    "band_criterion",
    "builtin_criteria",
    "check_margins",
    "resolve_criteria",
    "sequence_passes",
    "transmissibility_criterion",
]

ModeScope = Literal["all", "first"]


@dataclass(frozen=True)
class IsolationCriterion:
    """A forbidden band ``lower_factor ≤ f/f_n ≤ upper_factor`` around modes.

    Attributes
    ----------
    name : str
        Name used in plans and tables, e.g. ``"eq11"``.
    lower_factor : float
        Lower edge of the forbidden band as a ratio to the mode frequency
        (dimensionless, 0 < lower_factor < 1).
    upper_factor : float
        Upper edge (dimensionless, > 1).
    modes : {"all", "first"}
        ``"all"``: every mode of the component (Eq. 10, 11, 14); ``"first"``: only its
        lowest mode (Eq. 9, a single-DOF description).
    equation : str
        Where it comes from, e.g. ``"Eq. 11"``.
    description : str
        One line for tables.
    band : AvoidBand or None
        For a transmissibility criterion, the Eq. 13 solution it was built from.
    """

    name: str
    lower_factor: float
    upper_factor: float
    modes: ModeScope = "all"
    equation: str = ""
    description: str = ""
    band: AvoidBand | None = None

    def __post_init__(self) -> None:
        lo, hi = self.lower_factor, self.upper_factor
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < 1 < hi):
            raise InputError(
                f"needs 0 < lower_factor < 1 < upper_factor, got {lo!r} and {hi!r}",
                field=f"criteria.{self.name}",
            )
        if self.modes not in ("all", "first"):
            raise InputError(
                f"modes must be 'all' or 'first', got {self.modes!r}",
                field=f"criteria.{self.name}.modes",
            )

    def forbidden_band_hz(self, mode_frequency_hz: np.ndarray | float) -> np.ndarray:
        """Return the forbidden excitation band ``[lower·f_n, upper·f_n]``.

        Parameters
        ----------
        mode_frequency_hz : float or numpy.ndarray
            Mode frequency (or frequencies) ``f_n`` in Hz.

        Returns
        -------
        numpy.ndarray
            Band edges in Hz, shape ``(..., 2)``.
        """
        f = np.asarray(mode_frequency_hz, dtype=float)
        return np.stack([self.lower_factor * f, self.upper_factor * f], axis=-1)

    def margins_percent(self, frequency_ratio: np.ndarray) -> np.ndarray:
        """Return the signed margins in percent of the mode frequency (module notes).

        Parameters
        ----------
        frequency_ratio : numpy.ndarray
            Frequency ratio λ = f / f_n (dimensionless).

        Returns
        -------
        numpy.ndarray
            Margins (%), same shape; a check passes where the margin is > 0.
        """
        return check_margins(frequency_ratio, self.lower_factor, self.upper_factor)

    def to_dict(self) -> dict:
        """Return a JSON-serialisable description.

        Returns
        -------
        dict
            Name, equation, description, band factors, mode scope and, for an Eq. 13
            criterion, its damping ratios and threshold.
        """
        out = {
            "name": self.name,
            "equation": self.equation,
            "description": self.description,
            "lower_factor": self.lower_factor,
            "upper_factor": self.upper_factor,
            "modes": self.modes,
        }
        if self.band is not None:
            out.update(
                damping_low=self.band.damping_low,
                damping_high=self.band.damping_high,
                threshold=self.band.threshold,
            )
        return out


def check_margins(frequency_ratio: np.ndarray, lower_factor: float, upper_factor: float):
    """Signed margins ``100·max(lower − λ, λ − upper)`` in percent of the mode frequency.

    Parameters
    ----------
    frequency_ratio : array_like
        Frequency ratio λ = f / f_n (dimensionless).
    lower_factor, upper_factor : float
        Band edges (dimensionless).

    Returns
    -------
    numpy.ndarray
        Margins (%); a check passes where the margin is > 0.
    """
    lam = np.asarray(frequency_ratio, dtype=float)
    return 100.0 * np.maximum(lower_factor - lam, lam - upper_factor)


def sequence_passes(
    frequency_hz: np.ndarray | float,
    mode_frequencies_hz,
    lower_factor: float,
    upper_factor: float,
) -> np.ndarray:
    """Eq. 10/11 evaluated literally on a sequence of modes.

    ``f < lower·f_1``, or ``upper·f_n < f < lower·f_{n+1}`` for some n, or (our reading
    for the last listed mode) ``f > upper·f_N``.

    Parameters
    ----------
    frequency_hz : array_like
        Excitation frequencies (Hz).
    mode_frequencies_hz : array_like
        Mode frequencies of the system (Hz, > 0; sorted here).
    lower_factor, upper_factor : float
        0.7 and 1.414 for Eq. 10; 0.85 and 1.15 for Eq. 11.

    Returns
    -------
    numpy.ndarray of bool
        True where the excitation is isolated from the whole sequence.
    """
    f = np.asarray(frequency_hz, dtype=float)
    modes = np.sort(np.asarray(mode_frequencies_hz, dtype=float).reshape(-1))
    ok = f < lower_factor * modes[0]
    for f_n, f_next in itertools.pairwise(modes):
        ok |= (f > upper_factor * f_n) & (f < lower_factor * f_next)
    ok |= f > upper_factor * modes[-1]
    return ok


def band_criterion(
    name: str,
    lower_factor: float,
    upper_factor: float,
    modes: ModeScope = "all",
    equation: str = "",
    description: str = "",
) -> IsolationCriterion:
    """Build a criterion with explicit band factors (Eq. 9, 10, 11 or a user rule).

    Parameters
    ----------
    name : str
        Criterion name.
    lower_factor, upper_factor : float
        Forbidden band ``lower·f_n … upper·f_n`` (dimensionless factors).
    modes : {"all", "first"}
        Modes the criterion applies to.
    equation : str
        Equation it implements, for tables (e.g. ``"Eq. 11"``).
    description : str
        One line for tables; default ``"avoid lower–upper × f_n"``.

    Returns
    -------
    IsolationCriterion
        The criterion.
    """
    return IsolationCriterion(
        name=name,
        lower_factor=float(lower_factor),
        upper_factor=float(upper_factor),
        modes=modes,
        equation=equation,
        description=description or f"avoid {lower_factor:g}–{upper_factor:g} × f_n",
    )


def transmissibility_criterion(
    name: str = "eq14",
    damping_low: float = 0.001,
    damping_high: float = 0.05,
    threshold: float = 0.03,
    modes: ModeScope = "all",
) -> IsolationCriterion:
    """The Eq. 14 criterion with its band computed from Eq. 12–13.

    Parameters
    ----------
    name : str
        Criterion name.
    damping_low, damping_high : float
        Damping ratios bounding the structure's expected damping (dimensionless).
    threshold : float
        Relative transmissibility difference defining the band (dimensionless).
    modes : {"all", "first"}
        Modes the criterion applies to.

    Returns
    -------
    IsolationCriterion
        The criterion, with its Eq. 13 band.
    """
    band = avoid_band(damping_low, damping_high, threshold)
    return IsolationCriterion(
        name=name,
        lower_factor=band.lower_ratio,
        upper_factor=band.upper_ratio,
        modes=modes,
        equation="Eq. 13–14",
        description=(
            f"transmissibility band {band.lower_ratio:.4f}–{band.upper_ratio:.4f} × f_0 "
            f"(ζ {damping_low:g}–{damping_high:g}, {threshold:g})"
        ),
        band=band,
    )


def builtin_criteria() -> dict[str, IsolationCriterion]:
    """Return the paper's criteria by name.

    Returns
    -------
    dict of str to IsolationCriterion
        ``eq9``, ``eq10``, ``eq11`` and ``eq14``.
    """
    return {
        "eq9": band_criterion(
            "eq9", 0.7, 1.414, "first", "Eq. 9", "half-power, single mode: avoid 0.7–1.414 × f_1"
        ),
        "eq10": band_criterion(
            "eq10", 0.7, 1.414, "all", "Eq. 10", "half-power, mode sequence: avoid 0.7–1.414 × f_n"
        ),
        "eq11": band_criterion(
            "eq11", 0.85, 1.15, "all", "Eq. 11", "local structures: avoid 0.85–1.15 × f_n"
        ),
        "eq14": transmissibility_criterion("eq14"),
    }


BUILTIN_CRITERIA: tuple[str, ...] = ("eq9", "eq10", "eq11", "eq14")
"""Names of the built-in criteria."""


def resolve_criteria(
    names,
    defined: Mapping[str, IsolationCriterion],
    field: str = "criteria",
) -> tuple[IsolationCriterion, ...]:
    """Look criteria up by name.

    Parameters
    ----------
    names : iterable of str
        Criterion names.
    defined : mapping of str to IsolationCriterion
        The criteria known by name.
    field : str
        Field named in the error message.

    Returns
    -------
    tuple of IsolationCriterion
        The criteria, in the order of ``names``.

    Raises
    ------
    InputError
        A name is not in ``defined`` (the message names ``field.index``).
    """
    out = []
    for index, name in enumerate(names):
        if name not in defined:
            known = ", ".join(sorted(defined))
            raise InputError(
                f"unknown criterion {name!r} (known: {known})", field=f"{field}.{index}"
            )
        out.append(defined[name])
    return tuple(out)
