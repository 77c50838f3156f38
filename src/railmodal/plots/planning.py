"""Campbell-style chart of a frequency plan (speed on x, frequency on y).

Excitation orders are drawn as lines through the origin (their frequency is proportional
to speed; a fixed source is horizontal), shaded between the smallest and largest wheel
diameter when the plan has several. Every mode is a horizontal line with the forbidden
band of the chosen criterion shaded; the conflict speed ranges are drawn as thick red
segments on the excitation lines. One panel per component and load condition, side by
side. matplotlib is imported inside the functions (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from railmodal.io.atomic import atomic_path

__all__ = ["campbell_figure", "save_campbell_chart"]


def campbell_figure(result: Any, criterion: str | None = None, diameter_m: float | None = None,
                    title: str = ""):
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
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    plan = result.plan
    cases = plan.cases
    n = len(cases)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(5.2 * ncols, 4.4 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    speeds = plan.speeds_kmh
    v = np.linspace(0.0, float(speeds.max()), 200) if speeds.max() > 0 else np.array([0.0, 1.0])
    d_index = (int(np.argmax(plan.diameters_m)) if diameter_m is None
               else int(np.argmin(np.abs(plan.diameters_m - diameter_m))))
    d_sel = float(plan.diameters_m[d_index])
    d_lo, d_hi = float(plan.diameters_m.min()), float(plan.diameters_m.max())
    conflicts = result.conflicts
    line_exc = plan.line_excitation
    line_ord = plan.line_order
    colors = ["tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan",
              "tab:pink", "tab:gray"]

    for case_index, (ax, case) in enumerate(zip(axes, cases, strict=False)):
        names = [k.name for k in case.criteria]
        name = criterion if criterion in names else names[0]
        crit_index = names.index(name)
        crit = case.criteria[crit_index]
        modes = case.frequencies_hz[case.mode_indices(crit)]
        y_top = float(max(modes.max() * crit.upper_factor * 1.35, 10.0))
        for f_n in case.frequencies_hz:
            ax.axhline(f_n, color="black", lw=0.8, alpha=0.6)
        for f_n in modes:
            ax.axhspan(crit.lower_factor * f_n, crit.upper_factor * f_n, color="tab:orange",
                       alpha=0.18, lw=0)
        for line in range(line_exc.size):
            exc = plan.excitations[int(line_exc[line])]
            color = colors[int(line_exc[line]) % len(colors)]
            f = exc.frequencies_hz(v, [d_lo, d_sel, d_hi])[list(exc.orders).index(
                int(line_ord[line]))]
            if d_hi > d_lo and exc.depends_on_diameter:
                ax.fill_between(v, f[:, 0], f[:, 2], color=color, alpha=0.12, lw=0)
            first = int(line_ord[line]) == exc.orders[0]
            ax.plot(v, f[:, 1], color=color, lw=1.0, label=exc.name if first else None)
            y_end = float(f[-1, 1])
            if y_end < y_top:
                ax.annotate(str(int(line_ord[line])), (v[-1], y_end), fontsize=7,
                            color=color, xytext=(2, 0), textcoords="offset points",
                            va="center", clip_on=True)
        sel = ((conflicts.case_index == case_index) & (conflicts.criterion_index == crit_index)
               & (conflicts.diameter_index == d_index))
        for k in np.nonzero(sel)[0]:
            ax.plot([conflicts.speed_from_kmh[k], conflicts.speed_to_kmh[k]],
                    [conflicts.frequency_from_hz[k], conflicts.frequency_to_hz[k]],
                    color="red", lw=3.5, solid_capstyle="butt")
        ax.axvspan(float(speeds.min()), float(speeds.max()), color="gray", alpha=0.08, lw=0)
        ax.set_xlim(0.0, float(v[-1]) * 1.08)
        ax.set_ylim(0.0, y_top)
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("frequency (Hz)")
        label = f"{case.component} {case.condition}".strip()
        ax.set_title(f"{label}: {name} (D = {d_sel:g} m)", fontsize=9)
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    for ax in axes[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig


def save_campbell_chart(result: Any, path: str | os.PathLike[str], criterion: str | None = None,
                        diameter_m: float | None = None, title: str = "", dpi: int = 130) -> None:
    """Draw :func:`campbell_figure` and write it atomically as PNG.

    Parameters
    ----------
    result : PlanResult
        Evaluated plan.
    path : path-like
        Output file (``.png``).
    criterion, diameter_m, title
        As in :func:`campbell_figure`.
    dpi : int
        Resolution (dots per inch).
    """
    fig = campbell_figure(result, criterion=criterion, diameter_m=diameter_m, title=title)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
