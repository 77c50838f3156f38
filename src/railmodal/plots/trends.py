"""Trend chart of one tracked mode of one vehicle: frequency against time per load condition.

Every window's frequency is a small dot, each recording's median a larger marker with the
standard deviation as error bar, one colour per load condition (AW0 … AW3). The forbidden
mode-frequency bands at the latest recording's speed (fixed bands and the plan's criteria)
are shaded and labelled. matplotlib is imported inside the functions (Agg canvas, no
pyplot state).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from railmodal.io.atomic import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["save_trend_chart", "trend_figure"]


def trend_figure(
    tracks: Sequence[Any], bands: Mapping[str, Sequence[Any]] | None = None, title: str = ""
) -> Figure:
    """Build the trend chart.

    Parameters
    ----------
    tracks : sequence of Track
        One :class:`~railmodal.batch.tracking.Track` per load condition (same vehicle and
        mode number).
    bands : mapping of str to sequence of ForbiddenBand, optional
        Forbidden bands to shade, by load condition; each band has ``low_hz`` and
        ``high_hz`` in Hz and a ``label``.
    title : str
        Figure title (none when empty).

    Returns
    -------
    matplotlib.figure.Figure
        The chart on an Agg canvas: time (or window number, when a window has no time) on
        x, frequency in Hz on y.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from railmodal.batch.tracking import trend_rows

    fig = Figure(figsize=(9, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    shown_labels: set[str] = set()
    for i, track in enumerate(tracks):
        colour = colours[i % len(colours)]
        condition = track.group[2] or "?"
        times = [p.window.time for p in track.points]
        use_time = all(t is not None for t in times)
        x = times if use_time else list(range(len(track.points)))
        ax.plot(x, track.frequencies_hz, ".", ms=3, alpha=0.35, color=colour)
        rows = trend_rows(track)
        rx: list[Any] = (
            [r.time for r in rows]
            if use_time
            else [
                next(j for j, p in enumerate(track.points) if p.window.path == r.path) for r in rows
            ]
        )
        ax.errorbar(
            rx,
            [r.frequency_hz for r in rows],
            yerr=[r.frequency_std_hz for r in rows],
            fmt="o-",
            ms=5,
            lw=1,
            capsize=2,
            color=colour,
            label=f"{condition}: mode {track.number} (recording median ± std)",
        )
        for band in (bands or {}).get(track.group[2], ()):
            key = f"{band.low_hz:.3f}-{band.high_hz:.3f}"
            if key in shown_labels:
                continue
            shown_labels.add(key)
            ax.axhspan(band.low_hz, band.high_hz, color=colour, alpha=0.12, lw=0)
            ax.text(
                0.995,
                band.high_hz,
                f" {band.label} ({condition})",
                ha="right",
                va="bottom",
                fontsize=7,
                color=colour,
                transform=ax.get_yaxis_transform(),
            )
    if tracks:
        lo = min(float(t.frequencies_hz.min()) for t in tracks)
        hi = max(float(t.frequencies_hz.max()) for t in tracks)
        pad = 0.05 * max(hi - lo, 0.02 * hi)
        ax.set_ylim(lo - 4 * pad, hi + 4 * pad)
    ax.set_xlabel(
        "time"
        if tracks and all(p.window.time is not None for t in tracks for p in t.points)
        else "window"
    )
    ax.set_ylabel("frequency (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title)
    fig.autofmt_xdate()
    return fig


def save_trend_chart(
    tracks: Sequence[Any],
    path: str | os.PathLike[str],
    bands: Mapping[str, Sequence[Any]] | None = None,
    title: str = "",
    dpi: int = 120,
) -> None:
    """Draw :func:`trend_figure` and write it atomically as PNG.

    Parameters
    ----------
    tracks : sequence of Track
        One :class:`~railmodal.batch.tracking.Track` per load condition (same vehicle and
        mode number).
    path : str or os.PathLike
        Output PNG file.
    bands : mapping of str to sequence of ForbiddenBand, optional
        Forbidden bands to shade, by load condition (``low_hz``, ``high_hz`` in Hz).
    title : str
        Figure title (none when empty).
    dpi : int
        Resolution of the PNG in dots per inch.
    """
    fig = trend_figure(tracks, bands, title)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
