"""Campbell-chart data of a frequency plan: speed axis, order lines, mode bands, crossings.

One function, :func:`campbell_data`, derives everything a Campbell chart shows for one case
of an evaluated :class:`~railmodal.planning.plan.PlanResult`; the renderers
(:func:`railmodal.plots.planning.campbell_figure`, the report's
:func:`railmodal.report.sections.plan_section`) only draw it, so that the PNG and the HTML
chart show the same speeds, lines and conflicts.

Speed axis
    The plan's speed range ``[min, max]`` sampled at ``n_speeds`` equally spaced speeds plus
    every speed of the plan's grid (so each conflict range, computed on that grid, starts
    and ends on a sample). A plan with a single speed is drawn from standstill to that
    speed (at least 1 km/h), with the single speed as the operating range.
Order lines
    Each order ``k`` of each excitation gives ``f_k(v, D)`` from
    :meth:`~railmodal.planning.excitations.Excitation.frequencies_hz`, evaluated at the
    smallest, the selected and the largest wheel diameter of the plan.
Crossings
    For a speed-proportional order of slope ``s_k = df/dv`` at the selected diameter, a
    mode of frequency ``f_n`` is crossed at ``v = f_n / s_k``; for wheel-borne sources this
    is ``v = f_n · π D / k`` (m/s, Eq. 15 of the paper rearranged). Only crossings inside
    the speed axis are listed; a fixed source (slope 0) crosses nothing.

Units: speeds in m/s, frequencies in Hz, diameters in m. The plan is given in km/h, so the
speed axis and the conflict ranges are carried in km/h as well, for display labels only
(the exact values of the plan's grid, not re-converted from m/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "KMH_PER_M_S",
    "CampbellConflict",
    "CampbellCrossing",
    "CampbellData",
    "CampbellLine",
    "CampbellMode",
    "campbell_data",
]

KMH_PER_M_S = 3.6
"""km/h per m/s."""


@dataclass(frozen=True, eq=False)
class CampbellLine:
    """One excitation order on the speed axis.

    Parameters
    ----------
    excitation_index : int
        Index of the excitation in the plan.
    name : str
        Excitation name, e.g. ``"wheel polygon"``.
    order : int
        Harmonic (polygon) order ``k``.
    frequencies_hz : numpy.ndarray
        ``(n_speeds, 3)`` frequencies in Hz at the smallest, the selected and the largest
        wheel diameter (the three columns are equal for a source that does not depend on
        the diameter).
    hz_per_m_s : float
        Slope ``df/dv`` at the selected diameter in Hz per m/s (0 for a fixed source).
    depends_on_diameter : bool
        True if the frequency scales with 1 / wheel diameter.
    first_order : bool
        True for the excitation's first listed order (the one that carries the legend).
    """

    excitation_index: int
    name: str
    order: int
    frequencies_hz: np.ndarray
    hz_per_m_s: float
    depends_on_diameter: bool
    first_order: bool

    @property
    def label(self) -> str:
        """``"<name> <order>"``."""
        return f"{self.name} {self.order}"


@dataclass(frozen=True)
class CampbellMode:
    """A mode drawn as a horizontal line.

    Parameters
    ----------
    label : str
        Mode label.
    frequency_hz : float
        Natural frequency in Hz.
    band_hz : tuple of float or None
        ``(low, high)`` avoid band of the chart's criterion in Hz, None where the criterion
        does not apply to the mode.
    """

    label: str
    frequency_hz: float
    band_hz: tuple[float, float] | None


@dataclass(frozen=True)
class CampbellCrossing:
    """Speed at which an order line meets a mode frequency exactly.

    Parameters
    ----------
    line_index : int
        Index into :attr:`CampbellData.lines`.
    mode_index : int
        Index into :attr:`CampbellData.modes`.
    speed_m_s : float
        Crossing speed in m/s.
    frequency_hz : float
        The mode frequency in Hz.
    """

    line_index: int
    mode_index: int
    speed_m_s: float
    frequency_hz: float


@dataclass(frozen=True)
class CampbellConflict:
    """A conflict range of the plan (an order inside an avoid band).

    Parameters
    ----------
    line_index : int
        Index into :attr:`CampbellData.lines` (equal to the plan's line index).
    speed_from_m_s, speed_to_m_s : float
        Speed range in m/s.
    frequency_from_hz, frequency_to_hz : float
        Excitation frequency at the ends of the range in Hz.
    speed_from_kmh, speed_to_kmh : float
        The same speed range in km/h, for labels.
    """

    line_index: int
    speed_from_m_s: float
    speed_to_m_s: float
    frequency_from_hz: float
    frequency_to_hz: float
    speed_from_kmh: float
    speed_to_kmh: float


@dataclass(frozen=True, eq=False)
class CampbellData:
    """Everything a Campbell chart of one plan case shows.

    Parameters
    ----------
    title : str
        ``"<component> <condition>"`` of the case.
    criterion : str
        Name of the criterion whose bands and conflicts are shown.
    diameters_m : tuple of float
        Smallest, selected and largest wheel diameter in m.
    speeds_m_s : numpy.ndarray
        Speed axis in m/s, increasing, ``(n_speeds,)``.
    speeds_kmh : numpy.ndarray
        The same speeds in km/h (display labels only).
    operating_range_m_s : tuple of float
        The plan's speed range ``(min, max)`` in m/s.
    operating_range_kmh : tuple of float
        The same range in km/h (display labels only).
    single_speed : bool
        True if the plan has one speed only (the axis then starts at standstill).
    lines : tuple of CampbellLine
        Every order of every excitation, in the plan's line order.
    modes : tuple of CampbellMode
        Every mode of the case, increasing in frequency.
    crossings : tuple of CampbellCrossing
        Order-line/mode crossings inside the speed axis, at the selected diameter.
    conflicts : tuple of CampbellConflict
        The plan's conflict ranges of this case, criterion and diameter.
    """

    title: str
    criterion: str
    diameters_m: tuple[float, float, float]
    speeds_m_s: np.ndarray
    speeds_kmh: np.ndarray
    operating_range_m_s: tuple[float, float]
    operating_range_kmh: tuple[float, float]
    single_speed: bool
    lines: tuple[CampbellLine, ...]
    modes: tuple[CampbellMode, ...]
    crossings: tuple[CampbellCrossing, ...]
    conflicts: tuple[CampbellConflict, ...]

    @property
    def marked_speeds_kmh(self) -> tuple[float, float] | None:
        """Speed band in km/h that a chart shades, or None.

        ±0.5 km/h about the speed of a one-speed plan (whose axis starts at standstill);
        None when the axis is the plan's range.
        """
        if not self.single_speed:
            return None
        speed = self.operating_range_kmh[0]
        return (speed - 0.5, speed + 0.5)

    @property
    def selected_diameter_m(self) -> float:
        """Wheel diameter of the drawn lines, crossings and conflicts in m."""
        return self.diameters_m[1]


def campbell_data(
    result: Any,
    case_index: int,
    criterion: str | None = None,
    diameter_m: float | None = None,
    n_speeds: int = 101,
) -> CampbellData:
    """Compute the Campbell-chart data of one case of an evaluated plan.

    Parameters
    ----------
    result : PlanResult
        Evaluated plan (:meth:`railmodal.planning.plan.FrequencyPlan.evaluate`).
    case_index : int
        Index of the case (component and load condition) in the plan.
    criterion : str, optional
        Criterion whose bands and conflicts are shown (default: the case's first).
    diameter_m : float, optional
        Wheel diameter in m; the nearest value of the plan's grid is used (default: the
        largest, i.e. a new wheel).
    n_speeds : int
        Equally spaced speeds of the axis (the plan's grid speeds are added), ≥ 2.

    Returns
    -------
    CampbellData
        The chart's speed axis (km/h), its excitation lines and mode bands (Hz), and the
        conflicts between them.

    Examples
    --------
    >>> import numpy as np
    >>> from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon
    >>> crit = builtin_criteria()["eq11"]
    >>> plan = FrequencyPlan((wheel_polygon([3, 4]),), (PlanCase("frame", "AW0", [40.0],
    ...                      (crit,)),), np.arange(80.0, 161.0, 10.0), [0.84])
    >>> data = campbell_data(plan.evaluate(), 0)
    >>> crossing = data.crossings[0]
    >>> line = data.lines[crossing.line_index]
    >>> bool(np.isclose(crossing.speed_m_s, 40.0 * np.pi * 0.84 / line.order))
    True
    """
    plan = result.plan
    case = plan.cases[case_index]
    names = [k.name for k in case.criteria]
    crit_index = names.index(criterion) if criterion in names else 0
    crit = case.criteria[crit_index]
    diameters = np.asarray(plan.diameters_m, dtype=float)
    d_index = (
        int(np.argmax(diameters))
        if diameter_m is None
        else int(np.argmin(np.abs(diameters - diameter_m)))
    )
    d_sel = float(diameters[d_index])
    d_lo, d_hi = float(diameters.min()), float(diameters.max())
    speeds = np.asarray(plan.speeds_kmh, dtype=float)
    low, top = float(speeds.min()), float(speeds.max())
    single = not top > low
    if single:
        low, top = 0.0, max(top, 1.0)
    v_kmh = np.unique(np.concatenate([np.linspace(low, top, max(int(n_speeds), 2)), speeds]))
    lines: list[CampbellLine] = []
    for position in range(plan.line_excitation.size):
        exc_index = int(plan.line_excitation[position])
        exc = plan.excitations[exc_index]
        order = int(plan.line_order[position])
        k = list(exc.orders).index(order)
        slope = float(exc.hz_per_kmh([d_sel])[k, 0]) * KMH_PER_M_S
        lines.append(
            CampbellLine(
                excitation_index=exc_index,
                name=exc.name,
                order=order,
                frequencies_hz=exc.frequencies_hz(v_kmh, [d_lo, d_sel, d_hi])[k],
                hz_per_m_s=slope,
                depends_on_diameter=exc.depends_on_diameter,
                first_order=order == exc.orders[0],
            )
        )
    banded = set(case.mode_indices(crit).tolist())
    labels = case.labels or tuple(f"mode {i + 1}" for i in range(case.frequencies_hz.size))
    modes = []
    for i, f0 in enumerate(case.frequencies_hz):
        lo, hi = crit.lower_factor * f0, crit.upper_factor * f0
        band = (float(lo), float(hi)) if i in banded and lo <= f0 <= hi else None
        modes.append(CampbellMode(str(labels[i]), float(f0), band))
    v_m_s = v_kmh / KMH_PER_M_S
    crossings = []
    for line_index, line in enumerate(lines):
        if line.hz_per_m_s <= 0:
            continue
        for mode_index, mode in enumerate(modes):
            speed = mode.frequency_hz / line.hz_per_m_s
            if v_m_s[0] <= speed <= v_m_s[-1]:
                crossings.append(CampbellCrossing(line_index, mode_index, speed, mode.frequency_hz))
    c = result.conflicts
    chosen = np.nonzero(
        (c.case_index == case_index)
        & (c.criterion_index == crit_index)
        & (c.diameter_index == d_index)
    )[0]
    conflicts = tuple(
        CampbellConflict(
            line_index=int(c.line_index[k]),
            speed_from_m_s=float(c.speed_from_kmh[k]) / KMH_PER_M_S,
            speed_to_m_s=float(c.speed_to_kmh[k]) / KMH_PER_M_S,
            frequency_from_hz=float(c.frequency_from_hz[k]),
            frequency_to_hz=float(c.frequency_to_hz[k]),
            speed_from_kmh=float(c.speed_from_kmh[k]),
            speed_to_kmh=float(c.speed_to_kmh[k]),
        )
        for k in chosen
    )
    return CampbellData(
        title=f"{case.component} {case.condition}".strip(),
        criterion=crit.name,
        diameters_m=(d_lo, d_sel, d_hi),
        speeds_m_s=v_m_s,
        speeds_kmh=v_kmh,
        operating_range_m_s=(float(speeds.min()) / KMH_PER_M_S, float(speeds.max()) / KMH_PER_M_S),
        operating_range_kmh=(float(speeds.min()), float(speeds.max())),
        single_speed=single,
        lines=tuple(lines),
        modes=tuple(modes),
        crossings=tuple(crossings),
        conflicts=conflicts,
    )
