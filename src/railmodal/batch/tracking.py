"""Mode tracking across windows, trend tables and drift alarms (pure: arrays in, tables out).

Tracking
--------
Windows are grouped by (vehicle, bogie, load condition) and walked in time order. Each
*track* follows one physical mode: its reference frequency is the median of its latest
``reference_windows`` members and its reference shape the latest member's shape. A mode of
the next window may join a track when ``|f − f_ref| / f_ref ≤ frequency_tolerance`` and
``MAC(φ, φ_ref) ≥ min_mac`` (MAC over the channels both have; skipped when a track has no
shape yet); the assignment minimises ``|Δf|/(f_ref·tol) + (1 − MAC)`` over all pairs
(Hungarian algorithm), one mode per track per window. A mode that joins no track starts a
new one. Tracks present in fewer than ``min_track_fraction`` of the group's windows are
dropped; the others are numbered 1, 2, … by increasing median frequency, so that "mode 1" is
the lowest mode tracked in that group.

Trends
------
One row per track and recording: median, standard deviation and count of the frequencies of
the recording's windows, median damping ratio; and a least-squares slope of frequency
against time.

Alarms
------
A forbidden band of *mode* frequencies ``[a, b]`` (Hz) comes either from a fixed excitation
band (``a, b`` = the band) or from an excitation line at frequency ``e`` and an isolation
criterion ``lower ≤ e/f_n ≤ upper`` of a frequency plan (``a = e/upper``, ``b = e/lower``,
at the recording's speed and wheel diameter). The *margin* of a mode at ``f`` is
``100 · max(a − f, f − b) / f`` percent: positive outside the band, ≤ 0 inside. A track's
level is ``alarm`` when its latest frequency (median of the last ``baseline_windows``
windows) is inside a band or has drifted by ``max_drift_percent`` or more from its baseline
(median of the first ``baseline_windows``); ``warning`` when its margin is below
``warn_margin_percent`` and has shrunk by at least ``closing_percent`` percentage points
since the baseline (it drifts toward the band); else ``ok``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linear_sum_assignment

from railmodal.batch.config import AlarmConfig, TrackingConfig

if TYPE_CHECKING:
    from railmodal.planning.criteria import IsolationCriterion
    from railmodal.planning.plan import FrequencyPlan

GroupKey = tuple[str, str, str]
"""(vehicle, bogie, condition)."""


@dataclass(frozen=True)
class WindowModes:
    """The modes of one stored window with its context.

    Attributes
    ----------
    window_id : int
        Catalogue id.
    path : str
        Recording file.
    window_index : int
        Window number within the recording.
    vehicle, bogie, condition, wheel_state : str
        Context of the recording.
    speed_kmh, wheel_diameter_m : float or None
        Running speed (km/h) and wheel diameter (m).
    time : datetime or None
        Start time of the window (recording timestamp + window offset).
    frequencies_hz, damping_ratios : numpy.ndarray
        Modes sorted by frequency, ``(n_modes,)`` (Hz, dimensionless).
    shapes : numpy.ndarray
        Complex shapes ``(n_channels, n_modes)``.
    channels : tuple of str
        Channel names of the shape rows.
    """

    window_id: int
    path: str
    window_index: int
    vehicle: str
    bogie: str
    condition: str
    wheel_state: str
    speed_kmh: float | None
    wheel_diameter_m: float | None
    time: datetime | None
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    channels: tuple[str, ...]

    @property
    def group(self) -> GroupKey:
        """(vehicle, bogie, condition)."""
        return (self.vehicle, self.bogie, self.condition)


@dataclass(frozen=True)
class TrackPoint:
    """One member of a track: a mode of one window.

    Attributes
    ----------
    window : WindowModes
        The window.
    mode_index : int
        Index of the mode in the window (by frequency).
    frequency_hz, damping_ratio : float
        The mode's frequency (Hz) and damping ratio.
    mac : float
        MAC with the track's reference shape when it joined (NaN: no reference shape).
    """

    window: WindowModes
    mode_index: int
    frequency_hz: float
    damping_ratio: float
    mac: float


@dataclass(frozen=True)
class Track:
    """A mode followed through the windows of one group.

    Attributes
    ----------
    group : (str, str, str)
        (vehicle, bogie, condition).
    number : int
        1-based mode number in the group, by increasing median frequency.
    points : tuple of TrackPoint
        Members in time order.
    n_windows : int
        Windows of the group (the track is in ``len(points)`` of them).
    """

    group: GroupKey
    number: int
    points: tuple[TrackPoint, ...]
    n_windows: int

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Member frequencies (Hz) in time order."""
        return np.array([p.frequency_hz for p in self.points])

    @property
    def damping_ratios(self) -> np.ndarray:
        """Member damping ratios in time order."""
        return np.array([p.damping_ratio for p in self.points])

    @property
    def median_frequency_hz(self) -> float:
        """Median member frequency (Hz)."""
        return float(np.median(self.frequencies_hz))


def _mac(a: np.ndarray, b: np.ndarray) -> float:
    num = abs(np.vdot(a, b)) ** 2
    den = float(np.vdot(a, a).real * np.vdot(b, b).real)
    return float(num / den) if den > 0 else math.nan


def _common(
    shape: np.ndarray, names: tuple[str, ...], ref: np.ndarray, ref_names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray]:
    if names == ref_names:
        return shape, ref
    index = {n: i for i, n in enumerate(ref_names)}
    rows = [(i, index[n]) for i, n in enumerate(names) if n in index]
    if not rows:
        return np.zeros(0), np.zeros(0)
    a, b = zip(*rows, strict=True)
    return shape[list(a)], ref[list(b)]


@dataclass
class _Open:
    frequencies: list[float]
    shape: np.ndarray | None
    channels: tuple[str, ...]
    points: list[TrackPoint] = field(default_factory=list)


def track_group(windows: Sequence[WindowModes], settings: TrackingConfig) -> list[Track]:
    """Track the modes of one group's windows (given in time order).

    Parameters
    ----------
    windows : sequence of WindowModes
        Windows of one (vehicle, bogie, condition), in time order.
    settings : TrackingConfig
        Tolerances (relative frequency, MAC) and track rules.

    Returns
    -------
    list of Track
        Numbered 1… by increasing median frequency.
    """
    if not windows:
        return []
    tol, min_mac = settings.frequency_tolerance, settings.min_mac
    tracks: list[_Open] = [
        _Open([float(f)], None, ()) for f in settings.reference_frequencies_hz or ()
    ]
    big = 1e6
    for window in windows:
        n_modes = len(window.frequencies_hz)
        if n_modes == 0:
            continue
        cost = np.full((len(tracks), n_modes), big)
        macs = np.full((len(tracks), n_modes), math.nan)
        for t, track in enumerate(tracks):
            ref = float(np.median(track.frequencies[-settings.reference_windows :]))
            for m in range(n_modes):
                rel = abs(window.frequencies_hz[m] - ref) / ref
                if rel > tol:
                    continue
                mac = math.nan
                if track.shape is not None and window.shapes.size:
                    a, b = _common(
                        window.shapes[:, m], window.channels, track.shape, track.channels
                    )
                    mac = _mac(a, b) if a.size else math.nan
                    if not math.isnan(mac) and mac < min_mac:
                        continue
                macs[t, m] = mac
                cost[t, m] = rel / tol + (0.0 if math.isnan(mac) else 1.0 - mac)
        joined = set()
        if tracks:
            rows, cols = linear_sum_assignment(cost)
            for t, m in zip(rows, cols, strict=True):
                if cost[t, m] >= big:
                    continue
                joined.add(int(m))
                _join(tracks[t], window, int(m), float(macs[t, m]))
        for m in range(n_modes):
            if m not in joined:
                track = _Open([], None, ())
                _join(track, window, m, math.nan)
                tracks.append(track)
    n = len(windows)
    kept = [t for t in tracks if t.points and len(t.points) >= settings.min_track_fraction * n]
    kept.sort(key=lambda t: float(np.median([p.frequency_hz for p in t.points])))
    return [Track(windows[0].group, i + 1, tuple(t.points), n) for i, t in enumerate(kept)]


def _join(track: _Open, window: WindowModes, m: int, mac: float) -> None:
    frequency = float(window.frequencies_hz[m])
    if not track.points and track.frequencies:
        track.frequencies.clear()
    track.frequencies.append(frequency)
    if window.shapes.size:
        track.shape = window.shapes[:, m]
        track.channels = window.channels
    track.points.append(TrackPoint(window, m, frequency, float(window.damping_ratios[m]), mac))


def _time_key(window: WindowModes) -> tuple:
    stamp = window.time.timestamp() if window.time is not None else math.inf
    return (stamp, window.path, window.window_index)


def track_modes(
    windows: Sequence[WindowModes], settings: TrackingConfig
) -> dict[GroupKey, list[Track]]:
    """Track the modes of every (vehicle, bogie, condition) group.

    Parameters
    ----------
    windows : sequence of WindowModes
        Windows of any groups, each with its modes (Hz, damping ratios, shapes).
    settings : TrackingConfig
        Tolerances (relative frequency, MAC) and track rules.

    Returns
    -------
    dict of GroupKey to list of Track
        Per group, its tracks (see :func:`track_group`).
    """
    groups: dict[GroupKey, list[WindowModes]] = {}
    for window in windows:
        groups.setdefault(window.group, []).append(window)
    return {
        key: track_group(sorted(members, key=_time_key), settings)
        for key, members in sorted(groups.items())
    }


# ---------------------------------------------------------------------------------------
# trends
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TrendRow:
    """A track's statistics over one recording.

    Attributes
    ----------
    vehicle, bogie, condition : str
        Group.
    mode : int
        Track number.
    path : str
        Recording.
    time : datetime or None
        Time of the recording's first window.
    speed_kmh : float or None
        Running speed (km/h).
    n_windows : int
        Windows of the recording in which the mode was found.
    frequency_hz, frequency_std_hz : float
        Median and sample standard deviation (0 for one window) of the frequencies (Hz).
    damping_ratio : float
        Median damping ratio.
    """

    vehicle: str
    bogie: str
    condition: str
    mode: int
    path: str
    time: datetime | None
    speed_kmh: float | None
    n_windows: int
    frequency_hz: float
    frequency_std_hz: float
    damping_ratio: float


def trend_rows(track: Track) -> list[TrendRow]:
    """Return one :class:`TrendRow` per recording of a track, in time order.

    Parameters
    ----------
    track : Track
        One tracked mode.

    Returns
    -------
    list of TrendRow
        Per recording: time, window count, median frequency (Hz), its spread (Hz) and
        the median damping ratio.
    """
    by_path: dict[str, list[TrackPoint]] = {}
    for point in track.points:
        by_path.setdefault(point.window.path, []).append(point)
    rows = []
    for path, points in by_path.items():
        f = np.array([p.frequency_hz for p in points])
        first = points[0].window
        rows.append(
            TrendRow(
                *track.group,
                track.number,
                path,
                first.time,
                first.speed_kmh,
                len(points),
                float(np.median(f)),
                float(np.std(f, ddof=1)) if f.size > 1 else 0.0,
                float(np.median([p.damping_ratio for p in points])),
            )
        )
    return rows


def slope_hz_per_day(track: Track) -> float:
    """Fit the least-squares slope of member frequency against time.

    Parameters
    ----------
    track : Track
        One tracked mode.

    Returns
    -------
    float
        Slope in Hz per day; NaN if a member has no time or all times are equal.
    """
    times = [p.window.time for p in track.points]
    stamps = [t.timestamp() for t in times if t is not None]
    if len(stamps) < len(times):
        return math.nan
    days = np.array(stamps) / 86400.0
    if np.ptp(days) <= 0:
        return math.nan
    slope, _ = np.polyfit(days - days[0], track.frequencies_hz, 1)
    return float(slope)


# ---------------------------------------------------------------------------------------
# alarms
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ForbiddenBand:
    """Mode frequencies to avoid, ``[low_hz, high_hz]``, and where they come from.

    Attributes
    ----------
    low_hz, high_hz : float
        Band edges in Hz.
    label : str
        Where the band comes from (fixed band, or excitation, order and criterion).
    """

    low_hz: float
    high_hz: float
    label: str


def forbidden_bands(
    alarms: AlarmConfig,
    plan: FrequencyPlan | None,
    mode_number: int,
    speed_kmh: float | None,
    diameter_m: float | None,
) -> list[ForbiddenBand]:
    """Forbidden mode-frequency bands for one mode at one speed and wheel diameter.

    Parameters
    ----------
    alarms : AlarmConfig
        Fixed bands and criteria names.
    plan : FrequencyPlan, optional
        Excitations, diameters and criteria (from a plan file).
    mode_number : int
        Track number (a criterion for the ``first`` mode only applies to mode 1).
    speed_kmh : float, optional
        Running speed (km/h); plan lines are skipped without one.
    diameter_m : float, optional
        Wheel diameter (m); the plan's diameters when None.

    Returns
    -------
    list of ForbiddenBand
        The fixed bands, then the plan's bands at this speed (Hz).
    """
    bands = [
        ForbiddenBand(float(lo), float(hi), f"band {lo:g}–{hi:g} Hz")
        for lo, hi in alarms.avoid_bands_hz
    ]
    if plan is None or speed_kmh is None:
        return bands
    criteria: dict[str, IsolationCriterion] = {}
    for case in plan.cases:
        for case_criterion in case.criteria:
            criteria.setdefault(case_criterion.name, case_criterion)
    names = alarms.criteria or list(criteria)
    diameters = [diameter_m] if diameter_m else list(plan.diameters_m)
    for excitation in plan.excitations:
        lines = excitation.frequencies_hz([speed_kmh], diameters)[:, 0, :]
        for k, order in enumerate(excitation.orders):
            for name in names:
                criterion = criteria.get(name)
                if criterion is None or (criterion.modes == "first" and mode_number != 1):
                    continue
                for e in lines[k]:
                    if e > 0:
                        bands.append(
                            ForbiddenBand(
                                float(e / criterion.upper_factor),
                                float(e / criterion.lower_factor),
                                f"{excitation.name} {order} {e:.1f} Hz {criterion.name}",
                            )
                        )
    return bands


def margin_percent(frequency_hz: float, band: ForbiddenBand) -> float:
    """Return the margin ``100 · max(a − f, f − b) / f`` of a frequency to a band.

    Parameters
    ----------
    frequency_hz : float
        Mode frequency ``f`` in Hz.
    band : ForbiddenBand
        The band ``[a, b]`` in Hz.

    Returns
    -------
    float
        Margin in %: > 0 outside the band, ≤ 0 inside.
    """
    return 100.0 * max(band.low_hz - frequency_hz, frequency_hz - band.high_hz) / frequency_hz


@dataclass(frozen=True)
class DriftStatus:
    """Drift and band margin of one track.

    Attributes
    ----------
    vehicle, bogie, condition : str
        Group.
    mode : int
        Track number.
    n_windows : int
        Members of the track.
    baseline_hz, latest_hz : float
        Median frequency of the first / last ``baseline_windows`` members (Hz).
    drift_percent : float
        ``100 · (latest − baseline) / baseline``.
    slope_hz_per_day : float
        Least-squares trend (Hz/day).
    baseline_margin_percent, margin_percent : float
        Smallest margin to a forbidden band at the baseline / latest frequency (percent of
        the frequency; inf without bands).
    nearest_band : str
        Label of the band of the latest smallest margin.
    level : {"ok", "warning", "alarm"}
        See module notes.
    reasons : tuple of str
        Why the level is not ``ok``.
    """

    vehicle: str
    bogie: str
    condition: str
    mode: int
    n_windows: int
    baseline_hz: float
    latest_hz: float
    drift_percent: float
    slope_hz_per_day: float
    baseline_margin_percent: float
    margin_percent: float
    nearest_band: str
    level: str
    reasons: tuple[str, ...]


def _smallest_margin(frequency: float, bands: Sequence[ForbiddenBand]) -> tuple[float, str]:
    best, label = math.inf, ""
    for band in bands:
        margin = margin_percent(frequency, band)
        if margin < best:
            best, label = margin, band.label
    return best, label


def drift_status(
    track: Track, tracking: TrackingConfig, alarms: AlarmConfig, plan: FrequencyPlan | None = None
) -> DriftStatus:
    """Compute the drift, margins and alarm level of one track (see module notes).

    Parameters
    ----------
    track : Track
        One tracked mode.
    tracking : TrackingConfig
        Tracking settings (``baseline_windows``).
    alarms : AlarmConfig
        Drift and margin thresholds and fixed bands.
    plan : FrequencyPlan, optional
        The frequency plan whose excitations give further bands.

    Returns
    -------
    DriftStatus
        Baseline and latest frequency (Hz), drift (%), slope (Hz/day), margins (%) and
        the alarm level with its reasons.
    """
    f = track.frequencies_hz
    k = tracking.baseline_windows
    baseline, latest = float(np.median(f[:k])), float(np.median(f[-k:]))
    first, last = track.points[0].window, track.points[-1].window
    base_bands = forbidden_bands(
        alarms, plan, track.number, first.speed_kmh, first.wheel_diameter_m
    )
    last_bands = forbidden_bands(alarms, plan, track.number, last.speed_kmh, last.wheel_diameter_m)
    base_margin, _ = _smallest_margin(baseline, base_bands)
    margin, label = _smallest_margin(latest, last_bands)
    drift = 100.0 * (latest - baseline) / baseline
    reasons = []
    level = "ok"
    if margin <= 0:
        reasons.append(f"in {label}")
    if abs(drift) >= alarms.max_drift_percent:
        reasons.append(f"drift {drift:+.2f} %")
    if reasons:
        level = "alarm"
    elif margin < alarms.warn_margin_percent and base_margin - margin >= alarms.closing_percent:
        level = "warning"
        reasons.append(f"closing on {label}")
    return DriftStatus(
        *track.group,
        track.number,
        len(track.points),
        baseline,
        latest,
        drift,
        slope_hz_per_day(track),
        base_margin,
        margin,
        label,
        level,
        tuple(reasons),
    )
