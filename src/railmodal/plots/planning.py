"""Campbell-style chart of a frequency plan (speed on x, frequency on y).

The chart data come from :func:`railmodal.planning.campbell.campbell_data` (the same as the
HTML report's chart): the speed axis spans the plan's speed range (a single speed: from
standstill). Excitation orders are drawn as lines (their frequency is proportional
to speed; a fixed source is horizontal), shaded between the smallest and largest wheel
diameter when the plan has several. Every mode is a horizontal line with the forbidden
band of the chosen criterion shaded; the conflict speed ranges are drawn as thick red
segments on the excitation lines. One panel per component and load condition, side by
side. matplotlib is imported inside the functions (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from railmodal.io.atomic import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["campbell_figure", "save_campbell_chart"]


def campbell_figure(
    result: Any, criterion: str | None = None, diameter_m: float | None = None, title: str = ""
) -> Figure:
    """Build the Campbell chart of a :class:`~railmodal.planning.plan.PlanResult`.

    Parameters
    ----------
    result : PlanResult
        Evaluated plan.
    criterion : str, optional
        Criterion whose bands and conflicts are drawn (default: each case's first).
    diameter_m : float, optional
        Wheel diameter (m) of the drawn lines and conflicts; the nearest grid value is
        used (default: the largest, i.e. a new wheel). The whole diameter range is
        shaded around each line.
    title : str
        Figure title (none when empty).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per plan case on an Agg canvas: speed in km/h on x, frequency in Hz on
        y.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from railmodal.planning.campbell import campbell_data

    n = len(result.plan.cases)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(5.2 * ncols, 4.4 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    colors = [
        "tab:blue",
        "tab:green",
        "tab:purple",
        "tab:brown",
        "tab:olive",
        "tab:cyan",
        "tab:pink",
        "tab:gray",
    ]

    for case_index, ax in enumerate(axes[:n]):
        data = campbell_data(result, case_index, criterion, diameter_m)
        v = data.speeds_kmh  # drawn in km/h
        banded = [mode.band_hz for mode in data.modes if mode.band_hz is not None]
        top_band = max((high for _, high in banded), default=0.0)
        y_top = float(max(top_band * 1.35, 10.0))
        for mode in data.modes:
            ax.axhline(mode.frequency_hz, color="black", lw=0.8, alpha=0.6)
        for low, high in banded:
            ax.axhspan(low, high, color="tab:orange", alpha=0.18, lw=0)
        d_lo, _, d_hi = data.diameters_m
        for line in data.lines:
            color = colors[line.excitation_index % len(colors)]
            f = line.frequencies_hz
            if d_hi > d_lo and line.depends_on_diameter:
                ax.fill_between(v, f[:, 0], f[:, 2], color=color, alpha=0.12, lw=0)
            ax.plot(v, f[:, 1], color=color, lw=1.0, label=line.name if line.first_order else None)
            y_end = float(f[-1, 1])
            if y_end < y_top:
                ax.annotate(
                    str(line.order),
                    (v[-1], y_end),
                    fontsize=7,
                    color=color,
                    xytext=(2, 0),
                    textcoords="offset points",
                    va="center",
                    clip_on=True,
                )
        for conflict in data.conflicts:
            ax.plot(
                [conflict.speed_from_kmh, conflict.speed_to_kmh],
                [conflict.frequency_from_hz, conflict.frequency_to_hz],
                color="red",
                lw=3.5,
                solid_capstyle="butt",
            )
        if data.marked_speeds_kmh is not None:
            ax.axvspan(*data.marked_speeds_kmh, color="gray", alpha=0.08, lw=0)
        ax.set_xlim(float(v[0]), float(v[-1]) + 0.08 * float(v[-1] - v[0]))
        ax.set_ylim(0.0, y_top)
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("frequency (Hz)")
        ax.set_title(
            f"{data.title}: {data.criterion} (D = {data.selected_diameter_m:g} m)", fontsize=9
        )
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    for ax in axes[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig


def save_campbell_chart(
    result: Any,
    path: str | os.PathLike[str],
    criterion: str | None = None,
    diameter_m: float | None = None,
    title: str = "",
    dpi: int = 130,
) -> None:
    """Draw :func:`campbell_figure` and write it atomically as PNG.

    Parameters
    ----------
    result : PlanResult
        Evaluated plan.
    path : str or os.PathLike
        Output file (``.png``).
    criterion : str, optional
        Criterion whose bands and conflicts are drawn (default: each case's first).
    diameter_m : float, optional
        Wheel diameter (m) of the drawn lines and conflicts, as in
        :func:`campbell_figure` (default: the largest).
    title : str
        Figure title (none when empty).
    dpi : int
        Resolution (dots per inch).
    """
    fig = campbell_figure(result, criterion=criterion, diameter_m=diameter_m, title=title)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
