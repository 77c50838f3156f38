"""Pair modes across conditions (load cases, before/after reprofiling) and tabulate changes.

Two mode sets are paired by an optimal one-to-one assignment (Hungarian algorithm) that
minimises ``(1 − MAC) + |Δf| / (f̄ · frequency_scale)`` over the common channels, admitting
only pairs with ``MAC ≥ min_mac`` and ``|Δf| / f ≤ max_frequency_change``. Changes are in
percent of the baseline: ``100 (f_B − f_A) / f_A`` and ``100 (ζ_B − ζ_A) / ζ_A``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from railmodal.modal import ModeSet


@dataclass(frozen=True)
class ModePair:
    """One paired mode of a baseline and a compared condition.

    Parameters
    ----------
    index_a, index_b : int
        Mode indices in the baseline and compared sets.
    frequency_a_hz, frequency_b_hz : float
        Frequencies in Hz.
    damping_a, damping_b : float
        Damping ratios.
    mac : float
        MAC of the shapes over the common channels.
    frequency_change_percent, damping_change_percent : float
        Changes relative to the baseline in %.
    """

    index_a: int
    index_b: int
    frequency_a_hz: float
    frequency_b_hz: float
    damping_a: float
    damping_b: float
    mac: float
    frequency_change_percent: float
    damping_change_percent: float


def pair_modes(
    baseline: ModeSet,
    other: ModeSet,
    min_mac: float = 0.6,
    max_frequency_change: float = 0.2,
    frequency_scale: float = 0.05,
) -> list[ModePair]:
    """Pair the modes of ``other`` with those of ``baseline``.

    Parameters
    ----------
    baseline, other : ModeSet
        Mode sets sharing (some) coordinate names; MAC uses the common ones.
    min_mac : float
        Minimum MAC for a pair.
    max_frequency_change : float
        Maximum relative frequency difference for a pair (0.2 = 20 %).
    frequency_scale : float
        Relative frequency difference weighted like one unit of ``1 − MAC``.

    Returns
    -------
    list of ModePair
        Sorted by baseline frequency; unpaired modes are left out.
    """
    if len(baseline) == 0 or len(other) == 0:
        return []
    mac = baseline.mac(other)
    fa = baseline.frequencies_hz[:, None]
    fb = other.frequencies_hz[None, :]
    rel = np.abs(fb - fa) / np.maximum(fa, 1e-12)
    cost = (1 - mac) + rel / frequency_scale
    allowed = (mac >= min_mac) & (rel <= max_frequency_change)
    cost = np.where(allowed, cost, 1e6)
    rows, cols = linear_sum_assignment(cost)
    pairs = []
    for i, j in zip(rows, cols, strict=True):
        if not allowed[i, j]:
            continue
        a, b = baseline[int(i)], other[int(j)]
        pairs.append(
            ModePair(
                int(i),
                int(j),
                a.frequency_hz,
                b.frequency_hz,
                a.damping_ratio,
                b.damping_ratio,
                float(mac[i, j]),
                100 * (b.frequency_hz - a.frequency_hz) / a.frequency_hz,
                100 * (b.damping_ratio - a.damping_ratio) / a.damping_ratio
                if a.damping_ratio
                else float("nan"),
            )
        )
    pairs.sort(key=lambda p: p.frequency_a_hz)
    return pairs


def comparison_table(
    sets: Sequence[ModeSet], names: Sequence[str], **pair_options: float
) -> tuple[list[str], list[list[object]]]:
    """Table of every baseline mode (first set) across the other conditions.

    Parameters
    ----------
    sets : sequence of ModeSet
        The first is the baseline.
    names : sequence of str
        Condition names (same length as ``sets``).
    **pair_options
        Passed to :func:`pair_modes`.

    Returns
    -------
    columns : list of str
        ``mode``, ``f <baseline> [Hz]``, then per other condition ``f <name> [Hz]``,
        ``Δf <name> [%]``, ``MAC <name>``.
    rows : list of list
        One row per baseline mode; ``None`` where a condition has no paired mode.
    """
    baseline = sets[0]
    columns = ["mode", f"f {names[0]} [Hz]", f"ζ {names[0]} [%]"]
    lookups = []
    for name, other in zip(names[1:], sets[1:], strict=True):
        columns += [f"f {name} [Hz]", f"Δf {name} [%]", f"ζ {name} [%]", f"MAC {name}"]
        lookups.append({p.index_a: p for p in pair_modes(baseline, other, **pair_options)})
    rows: list[list[object]] = []
    for index, mode in enumerate(baseline):
        row: list[object] = [index + 1, mode.frequency_hz, 100 * mode.damping_ratio]
        for lookup in lookups:
            pair = lookup.get(index)
            row += (
                [pair.frequency_b_hz, pair.frequency_change_percent, 100 * pair.damping_b, pair.mac]
                if pair
                else [None, None, None, None]
            )
        rows.append(row)
    return columns, rows
