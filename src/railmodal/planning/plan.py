"""The frequency plan: components' modes against excitations over speed and wheel diameter.

A :class:`FrequencyPlan` holds excitations (:mod:`railmodal.planning.excitations`), a
speed grid (km/h), a wheel-diameter grid (m) and *cases* — one component (bogie frame,
motor, gearbox, carbody, …) in one load condition (AW0, AW3, …) with its mode
frequencies and the criteria (:mod:`railmodal.planning.criteria`) that apply to it.
:meth:`FrequencyPlan.evaluate` checks every excitation order, speed, diameter, mode and
criterion in one vectorized pass and returns a :class:`PlanResult`.

Orderings
---------
Check arrays have shape ``(n_lines, n_speeds, n_diameters, n_modes)`` where a *line* is
one order of one excitation, lines follow the excitations in plan order and their orders
in the given order, speeds and diameters keep the plan order, and modes are the case's
modes sorted by frequency (only the first for a ``modes="first"`` criterion). Exported
rows run case → criterion → line → speed → diameter → mode.

Conflict speed ranges
---------------------
All excitation frequencies are linear in speed, ``f = s·v`` (``s`` in Hz per km/h, 0 for a
fixed source), so the speeds at which an order enters and leaves a forbidden band
``[lower·f_n, upper·f_n]`` are exact: ``v = lower·f_n / s`` and ``upper·f_n / s``. A
conflict is that interval intersected with the plan's speed range
``[min(speeds), max(speeds)]``, for each diameter of the grid. The edges themselves
violate the criterion (closed interval), as in the paper's strict inequalities.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.planning.criteria import IsolationCriterion
from railmodal.planning.excitations import Excitation

__all__ = [
    "CheckBlock",
    "Conflicts",
    "FrequencyPlan",
    "PlanCase",
    "PlanResult",
    "Verdict",
    "merge_intervals",
]


@dataclass(frozen=True, eq=False)
class PlanCase:
    """One component in one load condition.

    Attributes
    ----------
    component : str
        Component name, e.g. ``"bogie frame"``.
    condition : str
        Load or maintenance condition, e.g. ``"AW0"`` (may be empty).
    frequencies_hz : numpy.ndarray
        Mode frequencies (Hz, > 0), sorted ascending on construction.
    criteria : tuple of IsolationCriterion
        Criteria that apply to this component.
    labels : tuple of str
        Mode labels in the same (sorted) order.
    source : str
        Where the modes came from (file name, ``"plan"``, ``"command line"``).
    """

    component: str
    condition: str
    frequencies_hz: np.ndarray
    criteria: tuple[IsolationCriterion, ...]
    labels: tuple[str, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        freqs = np.asarray(self.frequencies_hz, dtype=float).reshape(-1)
        where = f"components.{self.component}" + (f".{self.condition}" if self.condition else "")
        if freqs.size == 0:
            raise InputError("needs at least one mode frequency", field=where)
        if not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
            bad = freqs[~(np.isfinite(freqs) & (freqs > 0))][0]
            raise InputError(
                f"mode frequencies must be finite and > 0 Hz, got {float(bad):g} Hz "
                "(select a frequency range to drop rigid-body modes)",
                field=where,
            )
        labels = tuple(self.labels) if self.labels else ("",) * freqs.size
        if len(labels) != freqs.size:
            raise InputError(f"{len(labels)} labels for {freqs.size} modes", field=where)
        if not self.criteria:
            raise InputError("needs at least one criterion", field=where)
        order = np.argsort(freqs, kind="stable")
        object.__setattr__(self, "frequencies_hz", freqs[order])
        object.__setattr__(self, "labels", tuple(labels[i] for i in order))
        object.__setattr__(self, "criteria", tuple(self.criteria))

    def mode_indices(self, criterion: IsolationCriterion) -> np.ndarray:
        """Return the indices (into the sorted modes) a criterion applies to.

        Parameters
        ----------
        criterion : IsolationCriterion
            The criterion (its ``modes`` scope: ``"first"`` or ``"all"``).

        Returns
        -------
        numpy.ndarray
            Mode indices, ascending.
        """
        n = 1 if criterion.modes == "first" else self.frequencies_hz.size
        return np.arange(n)


@dataclass(frozen=True, eq=False)
class CheckBlock:
    """Checks of one case against one criterion over the whole grid.

    Attributes
    ----------
    case_index : int
        Index of the case in :attr:`PlanResult.cases`.
    criterion : IsolationCriterion
        The criterion checked.
    mode_indices : numpy.ndarray
        Modes checked (indices into the case's sorted modes), shape ``(n_modes,)``.
    ratio : numpy.ndarray
        λ = f / f_n, shape ``(n_lines, n_speeds, n_diameters, n_modes)``.
    margin_percent : numpy.ndarray
        Signed margin (% of f_n), same shape; > 0 passes.
    """

    case_index: int
    criterion: IsolationCriterion
    mode_indices: np.ndarray
    ratio: np.ndarray
    margin_percent: np.ndarray

    @property
    def passed(self) -> np.ndarray:
        """True where the check passes (margin > 0)."""
        return self.margin_percent > 0


@dataclass(frozen=True, eq=False)
class Conflicts:
    """Speed ranges over which an excitation order violates a criterion for a mode.

    All arrays have shape ``(n_conflicts,)``; see the module notes for how the ranges are
    computed. Rows are ordered case → criterion → line → diameter → mode.

    Attributes
    ----------
    case_index, criterion_index, line_index, diameter_index, mode_index : numpy.ndarray
        Integer indices (criterion within the case's criteria, mode within the case's
        sorted modes).
    speed_from_kmh, speed_to_kmh : numpy.ndarray
        Speed range of the conflict (km/h), within the plan's speed range.
    frequency_from_hz, frequency_to_hz : numpy.ndarray
        Excitation frequency range over that speed range (Hz).
    worst_margin_percent : numpy.ndarray
        Most negative margin reached in the range (% of f_n).
    """

    case_index: np.ndarray
    criterion_index: np.ndarray
    line_index: np.ndarray
    diameter_index: np.ndarray
    mode_index: np.ndarray
    speed_from_kmh: np.ndarray
    speed_to_kmh: np.ndarray
    frequency_from_hz: np.ndarray
    frequency_to_hz: np.ndarray
    worst_margin_percent: np.ndarray

    def __len__(self) -> int:
        return int(self.case_index.size)


@dataclass(frozen=True)
class Verdict:
    """Summary of one excitation order against one case and criterion.

    Attributes
    ----------
    case_index : int
        Index of the case.
    line_index : int
        Index of the excitation line.
    criterion : str
        Criterion name.
    passed : bool
        True if no speed, diameter and mode of the grid violates the criterion and no
        conflict range exists.
    worst_margin_percent : float
        Smallest margin over the grid (% of mode frequency; negative if violated).
    speed_ranges_kmh : tuple of (float, float)
        Merged conflict speed ranges over all diameters and modes (km/h).
    modes_hz : tuple of float
        Frequencies of the modes in conflict (Hz).
    """

    case_index: int
    line_index: int
    criterion: str
    passed: bool
    worst_margin_percent: float
    speed_ranges_kmh: tuple[tuple[float, float], ...]
    modes_hz: tuple[float, ...]


def merge_intervals(intervals: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """Merge overlapping or touching closed intervals.

    Parameters
    ----------
    intervals : sequence of (float, float)
        Closed intervals ``(low, high)`` (e.g. speed ranges in km/h).

    Returns
    -------
    list of (float, float)
        The merged intervals, sorted by their lower end.
    """
    merged: list[list[float]] = []
    for lo, hi in sorted(intervals):
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(a, b) for a, b in merged]


@dataclass(frozen=True, eq=False)
class FrequencyPlan:
    """Excitations, a speed × diameter grid and the cases to check.

    Parameters
    ----------
    excitations : sequence of Excitation
        Excitation sources, each with its orders.
    cases : sequence of PlanCase
        Components in their load conditions.
    speeds_kmh : array_like
        Running speeds (km/h, ≥ 0).
    diameters_m : array_like
        Wheel rolling diameters (m, > 0), e.g. new to fully worn.
    title : str
        Title shown in tables and charts.
    """

    excitations: tuple[Excitation, ...]
    cases: tuple[PlanCase, ...]
    speeds_kmh: np.ndarray
    diameters_m: np.ndarray
    title: str = ""

    def __post_init__(self) -> None:
        speeds = np.atleast_1d(np.asarray(self.speeds_kmh, dtype=float)).reshape(-1)
        diameters = np.atleast_1d(np.asarray(self.diameters_m, dtype=float)).reshape(-1)
        if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds < 0):
            raise InputError("speeds must be finite and ≥ 0 km/h", field="speed_kmh")
        if diameters.size == 0 or not np.all(np.isfinite(diameters)) or np.any(diameters <= 0):
            raise InputError("wheel diameters must be finite and > 0 m", field="diameter_m")
        if not self.excitations:
            raise InputError("needs at least one excitation", field="excitations")
        if not self.cases:
            raise InputError("needs at least one component with modes", field="components")
        object.__setattr__(self, "speeds_kmh", speeds)
        object.__setattr__(self, "diameters_m", diameters)
        object.__setattr__(self, "excitations", tuple(self.excitations))
        object.__setattr__(self, "cases", tuple(self.cases))

    @property
    def line_excitation(self) -> np.ndarray:
        """Excitation index of every line, shape ``(n_lines,)``."""
        return np.concatenate([np.full(len(e.orders), i) for i, e in enumerate(self.excitations)])

    @property
    def line_order(self) -> np.ndarray:
        """Order (harmonic number) of every line, shape ``(n_lines,)``."""
        return np.concatenate([np.asarray(e.orders) for e in self.excitations])

    def line_frequencies_hz(self) -> np.ndarray:
        """Return the excitation frequency of every line over the grid.

        Returns
        -------
        numpy.ndarray
            Frequencies in Hz, shape ``(n_lines, n_speeds, n_diameters)``.
        """
        return np.concatenate(
            [e.frequencies_hz(self.speeds_kmh, self.diameters_m) for e in self.excitations]
        )

    def line_slopes_hz_per_kmh(self) -> np.ndarray:
        """Return the slope df/dv of every line.

        Returns
        -------
        numpy.ndarray
            Hz per km/h, shape ``(n_lines, n_diameters)``.
        """
        return np.concatenate([e.hz_per_kmh(self.diameters_m) for e in self.excitations])

    def evaluate(self) -> PlanResult:
        """Check every line, speed, diameter, mode and criterion (vectorized).

        Returns
        -------
        PlanResult
            Checks, conflicts and summaries.

        Examples
        --------
        The bogie-frame frequency-matching paper's worked example at AW3: first frame mode
        46.158 Hz, wheel-polygon orders 3 to 5 at 100 km/h on 0.84 m wheels, Eq. 11. The
        paper prints the polygon frequencies 31.59, 42.10 and 52.63 Hz (Eq. 15), and finds
        orders 4 and 5 in conflict and order 3 clear:

        >>> from railmodal.planning import builtin_criteria, wheel_polygon
        >>> plan = FrequencyPlan(
        ...     (wheel_polygon(range(3, 6)),),
        ...     (PlanCase("bogie frame", "AW3", [46.158], (builtin_criteria()["eq11"],)),),
        ...     speeds_kmh=[100.0], diameters_m=[0.84])
        >>> [round(float(f), 2) for f in plan.line_frequencies_hz()[:, 0, 0]]
        [31.58, 42.1, 52.63]
        >>> result = plan.evaluate()
        >>> {int(plan.line_order[v.line_index]): v.passed for v in result.verdicts()}
        {3: True, 4: False, 5: False}
        """
        frequencies = self.line_frequencies_hz()
        slopes = self.line_slopes_hz_per_kmh()
        v_min, v_max = float(self.speeds_kmh.min()), float(self.speeds_kmh.max())
        blocks: list[CheckBlock] = []
        parts: list[dict[str, np.ndarray]] = []
        for case_index, case in enumerate(self.cases):
            for criterion_index, criterion in enumerate(case.criteria):
                modes = case.mode_indices(criterion)
                f_modes = case.frequencies_hz[modes]
                # λ = f / f_n broadcast over (line, speed, diameter, mode)
                ratio = frequencies[..., None] / f_modes
                margin = 100.0 * np.maximum(
                    criterion.lower_factor - ratio, ratio - criterion.upper_factor
                )
                blocks.append(CheckBlock(case_index, criterion, modes, ratio, margin))
                parts.append(
                    _conflicts(
                        slopes,
                        frequencies,
                        f_modes,
                        modes,
                        criterion,
                        v_min,
                        v_max,
                        case_index,
                        criterion_index,
                    )
                )
        keys = (
            "case_index",
            "criterion_index",
            "line_index",
            "diameter_index",
            "mode_index",
            "speed_from_kmh",
            "speed_to_kmh",
            "frequency_from_hz",
            "frequency_to_hz",
            "worst_margin_percent",
        )
        conflicts = Conflicts(**{k: np.concatenate([p[k] for p in parts]) for k in keys})
        return PlanResult(
            plan=self, line_frequencies_hz=frequencies, blocks=tuple(blocks), conflicts=conflicts
        )


def _conflicts(
    slopes, frequencies, f_modes, modes, criterion, v_min, v_max, case_index, criterion_index
) -> dict[str, np.ndarray]:
    """Exact conflict speed ranges for one case and criterion (see module notes)."""
    lo_hz = criterion.lower_factor * f_modes  # (n_modes,)
    hi_hz = criterion.upper_factor * f_modes
    s = slopes[:, :, None]  # (n_lines, n_diameters, 1)
    moving = s > 0
    safe = np.where(moving, s, 1.0)
    enter = np.where(moving, lo_hz / safe, -np.inf)
    leave = np.where(moving, hi_hz / safe, np.inf)
    v_from = np.maximum(enter, v_min)
    v_to = np.minimum(leave, v_max)
    exists = v_from <= v_to
    # fixed sources: their frequency is the same at every speed
    fixed_f = frequencies[:, 0, :][:, :, None]
    fixed_hit = (fixed_f >= lo_hz) & (fixed_f <= hi_hz)
    exists = np.where(moving, exists, fixed_hit)
    line, diam, mode = np.nonzero(exists)
    vf, vt = v_from[line, diam, mode], v_to[line, diam, mode]
    slope = slopes[line, diam]
    f_fixed = frequencies[line, 0, diam]
    f_from = np.where(slope > 0, slope * vf, f_fixed)
    f_to = np.where(slope > 0, slope * vt, f_fixed)
    # worst margin: λ closest to the band centre within [f_from, f_to] / f_n
    fn = f_modes[mode]
    centre = 0.5 * (criterion.lower_factor + criterion.upper_factor)
    lam = np.clip(centre, f_from / fn, f_to / fn)
    worst = 100.0 * np.maximum(criterion.lower_factor - lam, lam - criterion.upper_factor)
    n = line.size
    return {
        "case_index": np.full(n, case_index),
        "criterion_index": np.full(n, criterion_index),
        "line_index": line,
        "diameter_index": diam,
        "mode_index": modes[mode],
        "speed_from_kmh": vf,
        "speed_to_kmh": vt,
        "frequency_from_hz": f_from,
        "frequency_to_hz": f_to,
        "worst_margin_percent": worst,
    }


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Result of :meth:`FrequencyPlan.evaluate`.

    Attributes
    ----------
    plan : FrequencyPlan
        The evaluated plan.
    line_frequencies_hz : numpy.ndarray
        Excitation frequencies (Hz), ``(n_lines, n_speeds, n_diameters)``.
    blocks : tuple of CheckBlock
        One per case and criterion, in case → criterion order.
    conflicts : Conflicts
        Exact conflict speed ranges.
    """

    plan: FrequencyPlan
    line_frequencies_hz: np.ndarray
    blocks: tuple[CheckBlock, ...]
    conflicts: Conflicts
    _cache: dict = field(default_factory=dict, repr=False, init=False)

    @property
    def cases(self) -> tuple[PlanCase, ...]:
        """The plan's cases."""
        return self.plan.cases

    @property
    def n_checks(self) -> int:
        """Number of checks (rows of the check table)."""
        return int(sum(b.margin_percent.size for b in self.blocks))

    @property
    def n_failed(self) -> int:
        """Number of failed checks."""
        return int(sum(np.count_nonzero(~b.passed) for b in self.blocks))

    def line_name(self, line_index: int) -> tuple[str, int]:
        """Return the excitation name and order of a line.

        Parameters
        ----------
        line_index : int
            Index of the line (plan order).

        Returns
        -------
        tuple of (str, int)
            Excitation name and order.
        """
        exc = self.plan.excitations[int(self.plan.line_excitation[line_index])]
        return exc.name, int(self.plan.line_order[line_index])

    # -- rows --------------------------------------------------------------------------
    def check_rows(self) -> Iterator[dict[str, Any]]:
        """Yield one dict per check, case → criterion → line → speed → diameter → mode.

        Yields
        ------
        dict
            Keys ``excitation, order, speed_kmh, diameter_m, frequency_hz (Hz), component,
            condition, mode, mode_label, mode_frequency_hz (Hz), criterion, ratio, passed,
            margin_percent (%)`` (``mode`` is 1-based in frequency order).
        """
        plan = self.plan
        names = [self.line_name(i) for i in range(self.line_frequencies_hz.shape[0])]
        speeds = plan.speeds_kmh.tolist()
        diameters = plan.diameters_m.tolist()
        freq = self.line_frequencies_hz.tolist()
        for block in self.blocks:
            case = plan.cases[block.case_index]
            n_l, n_s, n_d, n_m = block.ratio.shape
            modes = block.mode_indices.tolist()
            f_modes = case.frequencies_hz[block.mode_indices].tolist()
            ratio = block.ratio.tolist()
            margin = block.margin_percent.tolist()
            for li in range(n_l):
                exc, order = names[li]
                for si in range(n_s):
                    for di in range(n_d):
                        r_row = ratio[li][si][di]
                        m_row = margin[li][si][di]
                        for mi in range(n_m):
                            yield {
                                "excitation": exc,
                                "order": order,
                                "speed_kmh": speeds[si],
                                "diameter_m": diameters[di],
                                "frequency_hz": freq[li][si][di],
                                "component": case.component,
                                "condition": case.condition,
                                "mode": modes[mi] + 1,
                                "mode_label": case.labels[modes[mi]],
                                "mode_frequency_hz": f_modes[mi],
                                "criterion": block.criterion.name,
                                "ratio": r_row[mi],
                                "passed": m_row[mi] > 0,
                                "margin_percent": m_row[mi],
                            }

    def conflict_rows(self) -> list[dict[str, Any]]:
        """Return one dict per conflict range (see :class:`Conflicts`).

        Returns
        -------
        list of dict
            The conflict's case, criterion, mode, line and speed range (km/h).
        """
        c = self.conflicts
        rows = []
        for k in range(len(c)):
            case = self.cases[int(c.case_index[k])]
            criterion = case.criteria[int(c.criterion_index[k])]
            mode = int(c.mode_index[k])
            exc, order = self.line_name(int(c.line_index[k]))
            f_n = float(case.frequencies_hz[mode])
            rows.append(
                {
                    "excitation": exc,
                    "order": order,
                    "diameter_m": float(self.plan.diameters_m[int(c.diameter_index[k])]),
                    "component": case.component,
                    "condition": case.condition,
                    "mode": mode + 1,
                    "mode_label": case.labels[mode],
                    "mode_frequency_hz": f_n,
                    "criterion": criterion.name,
                    "band_hz": [criterion.lower_factor * f_n, criterion.upper_factor * f_n],
                    "speed_from_kmh": float(c.speed_from_kmh[k]),
                    "speed_to_kmh": float(c.speed_to_kmh[k]),
                    "frequency_from_hz": float(c.frequency_from_hz[k]),
                    "frequency_to_hz": float(c.frequency_to_hz[k]),
                    "worst_margin_percent": float(c.worst_margin_percent[k]),
                }
            )
        return rows

    def verdicts(self) -> list[Verdict]:
        """Return one :class:`Verdict` per case × criterion × line (case-major order).

        Returns
        -------
        list of Verdict
            Pass/fail with the conflicting speed ranges (km/h) and modes.
        """
        if "verdicts" in self._cache:
            return self._cache["verdicts"]
        c = self.conflicts
        ranges: dict[tuple[int, int, int], list[tuple[float, float]]] = {}
        modes_hit: dict[tuple[int, int, int], set[int]] = {}
        for k in range(len(c)):
            key = (int(c.case_index[k]), int(c.criterion_index[k]), int(c.line_index[k]))
            ranges.setdefault(key, []).append(
                (float(c.speed_from_kmh[k]), float(c.speed_to_kmh[k]))
            )
            modes_hit.setdefault(key, set()).add(int(c.mode_index[k]))
        out = []
        for block in self.blocks:
            case = self.cases[block.case_index]
            criterion_index = case.criteria.index(block.criterion)
            worst = block.margin_percent.min(axis=(1, 2, 3))
            for line in range(block.ratio.shape[0]):
                key = (block.case_index, criterion_index, line)
                merged = tuple(merge_intervals(ranges.get(key, [])))
                hit = tuple(float(case.frequencies_hz[m]) for m in sorted(modes_hit.get(key, ())))
                out.append(
                    Verdict(
                        case_index=block.case_index,
                        line_index=line,
                        criterion=block.criterion.name,
                        passed=bool(worst[line] > 0) and not merged,
                        worst_margin_percent=float(worst[line]),
                        speed_ranges_kmh=merged,
                        modes_hz=hit,
                    )
                )
        self._cache["verdicts"] = out
        return out

    def to_dict(self, include_checks: bool = True) -> dict[str, Any]:
        """Return the plan result as a JSON-serialisable document.

        Parameters
        ----------
        include_checks : bool
            Include the (possibly long) table of every check.

        Returns
        -------
        dict
            Inputs, ``checks`` (if asked), ``conflicts`` and ``verdicts``.
        """
        plan = self.plan
        criteria: dict[str, dict] = {}
        for case in plan.cases:
            for criterion in case.criteria:
                criteria.setdefault(criterion.name, criterion.to_dict())
        verdicts = []
        for v in self.verdicts():
            case = self.cases[v.case_index]
            exc, order = self.line_name(v.line_index)
            verdicts.append(
                {
                    "component": case.component,
                    "condition": case.condition,
                    "excitation": exc,
                    "order": order,
                    "criterion": v.criterion,
                    "passed": v.passed,
                    "worst_margin_percent": v.worst_margin_percent,
                    "conflict_speed_ranges_kmh": [list(r) for r in v.speed_ranges_kmh],
                    "conflict_modes_hz": list(v.modes_hz),
                }
            )
        document: dict[str, Any] = {
            "kind": "railmodal.frequency_plan",
            "schema_version": "1.0",
            "title": plan.title,
            "speeds_kmh": plan.speeds_kmh.tolist(),
            "diameters_m": plan.diameters_m.tolist(),
            "excitations": [e.to_dict() for e in plan.excitations],
            "criteria": list(criteria.values()),
            "components": [
                {
                    "component": c.component,
                    "condition": c.condition,
                    "source": c.source,
                    "modes": [
                        {"mode": i + 1, "label": lab, "frequency_hz": float(f)}
                        for i, (f, lab) in enumerate(zip(c.frequencies_hz, c.labels, strict=True))
                    ],
                    "criteria": [k.name for k in c.criteria],
                }
                for c in plan.cases
            ],
            "summary": {
                "checks": self.n_checks,
                "failed": self.n_failed,
                "conflicts": len(self.conflicts),
            },
            "verdicts": verdicts,
            "conflicts": self.conflict_rows(),
        }
        if include_checks:
            document["checks"] = list(self.check_rows())
        return document
