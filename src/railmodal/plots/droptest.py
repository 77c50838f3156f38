"""PNG figures of simulated drop tests: time histories and motion-mode energy ratios."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from railmodal.io.atomic import atomic_path
from railmodal.vehicle.droptest import DropResponse
from railmodal.vehicle.energy import ModalEnergy

if TYPE_CHECKING:
    from railmodal.vehicle.measured import MeasuredComparison


def _figure(rows: int, cols: int = 1, height: float = 2.4):
    # The object-oriented API renders with Agg without touching pyplot's global backend.
    from matplotlib.figure import Figure

    return Figure(figsize=(9, max(3.0, height * rows)), layout="constrained"), rows, cols


def _save(fig, path: str | os.PathLike[str]) -> None:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")


def plot_time_histories(
    response: DropResponse, path: str | os.PathLike[str], max_time_s: float | None = 4.0
) -> None:
    """Plot the vertical accelerations of the sensors, one axis per body, as PNG.

    Parameters
    ----------
    response : DropResponse
        Simulated drop; its sensor accelerations (m/s²) are drawn over time (s).
    path : str or os.PathLike
        PNG file to write (atomically).
    max_time_s : float or None
        Time span shown after the drop in s; None (or 0) shows all of it.
    """
    groups: dict[str, list[int]] = {}
    for index, sensor in enumerate(response.sensors):
        groups.setdefault(sensor.body, []).append(index)
    fig, _, _ = _figure(len(groups))
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    t = response.time_s
    mask = t <= max_time_s if max_time_s else np.ones_like(t, dtype=bool)
    for ax, (body, indices) in zip(axes, groups.items(), strict=True):
        for i in indices:
            ax.plot(
                t[mask],
                response.sensor_acceleration_m_s2[mask, i],
                lw=0.8,
                label=response.sensors[i].name,
            )
        ax.set_ylabel(f"{body.replace('_', ' ')}\nacc. (m/s²)")
        ax.legend(fontsize=7, ncol=5, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time after the drop (s)")
    fig.suptitle(f"Drop condition ({response.condition.name}): {response.condition.description}")
    _save(fig, path)


def plot_energy_ratios(
    energy: ModalEnergy,
    path: str | os.PathLike[str],
    title: str = "",
    min_share: float = 0.02,
    max_time_s: float | None = 3.0,
) -> None:
    """Plot the motion-mode energy contribution ratios over time as PNG.

    Parameters
    ----------
    energy : ModalEnergy
        Modal energy over time (s) with its ratios (dimensionless, 0–1) per mode.
    path : str or os.PathLike
        PNG file to write (atomically).
    title : str
        Figure title (default: a generic one).
    min_share : float
        Modes whose ratio never reaches this fraction (dimensionless) in the time span
        shown are left out.
    max_time_s : float or None
        Time span shown after the drop in s; None (or 0) shows all of it.
    """
    fig, _, _ = _figure(1, height=4.0)
    ax = fig.subplots()
    t = energy.time_s
    mask = t <= max_time_s if max_time_s else np.ones_like(t, dtype=bool)
    ratio = energy.ratio
    peak = ratio[:, mask].max(axis=1)
    for i in np.argsort(-peak):
        if peak[i] < min_share:
            continue
        ax.plot(t[mask], ratio[i, mask], lw=1.0, label=energy.labels[i])
    ax.set_xlabel("time after the drop (s)")
    ax.set_ylabel("energy contribution ratio (–)")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    ax.set_title(title or "Motion-mode energy contribution ratios")
    _save(fig, path)


def plot_measured_overlay(
    comparison: MeasuredComparison, path: str | os.PathLike[str], max_time_s: float = 4.0
) -> None:
    """Plot measured and simulated motion accelerations after the drop as PNG.

    One panel per motion (the paper's Figure 13 for every tabulated motion).

    Parameters
    ----------
    comparison : railmodal.vehicle.measured.MeasuredComparison
        Measured and simulated motion accelerations (m/s², rad/s²) on a common time base
        (s after the drop), with their agreement per motion.
    path : str or os.PathLike
        PNG file to write (atomically).
    max_time_s : float
        Time span shown after the drop (s).
    """
    motions = [row.motion for row in comparison.rows]
    fig, _, _ = _figure(max(1, len(motions)), height=1.8)
    axes = fig.subplots(max(1, len(motions)), 1, sharex=True, squeeze=False)[:, 0]
    t = comparison.time_s
    mask = t <= max_time_s
    for ax, row in zip(axes, comparison.rows, strict=False):
        unit = "m/s²" if row.motion.endswith("bounce") else "rad/s²"
        ax.plot(t[mask], comparison.measured_motions[row.motion][mask], lw=0.8, label="measured")
        ax.plot(
            t[mask],
            comparison.simulated_motions[row.motion][mask],
            lw=0.8,
            ls="--",
            label="simulated",
        )
        rel = " rel. carbody" if row.motion.startswith("equipment") else ""
        ax.set_ylabel(f"{row.motion}{rel}\n({unit})", fontsize=7)
        ax.set_title(f"ρ = {row.correlation:.3f}, NRMSE = {row.nrmse:.3f}", fontsize=7, loc="right")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time after the drop (s)")
    fig.suptitle(f"Drop condition ({comparison.condition.name}): measured vs simulated")
    _save(fig, path)
