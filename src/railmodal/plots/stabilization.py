"""Stabilization diagram as a PNG: poles by model order (over the spectrum sum).

One function for both kinds of :class:`~railmodal.oma.stabilization.StabilizationDiagram`:
an OMA diagram (PolyMAX, SSI-cov) is one panel with a marker per
:class:`~railmodal.oma.stabilization.PoleStatus`; an ERA diagram (``band_index`` set) is one
panel per analysis band with its damped frequencies, stable poles and identified modes.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from railmodal.io.atomic import atomic_path
from railmodal.oma.selection import Selection
from railmodal.oma.stabilization import PoleStatus, StabilizationDiagram

_STYLE = {  # marker and colour of each pole class (the classes are defined in PoleStatus)
    PoleStatus.NEW: ("o", "#bbbbbb"),
    PoleStatus.FREQUENCY: ("x", "#8c6bb1"),
    PoleStatus.DAMPING: ("d", "#2b8cbe"),
    PoleStatus.VECTOR: ("v", "#41ab5d"),
    PoleStatus.STABLE: ("+", "#d7301f"),
}


def plot_stabilization(
    diagram: StabilizationDiagram,
    path: str | os.PathLike[str],
    selection: Selection | None = None,
    title: str | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
) -> Path:
    """Write the stabilization diagram to a PNG file (atomically).

    OMA diagram: poles are drawn at (frequency in Hz, model order) with one marker per
    status (see :class:`railmodal.oma.stabilization.PoleStatus`); poles failing the hard
    criteria are not drawn. The sum of the spectra is drawn in dB on a second axis,
    selected modes as vertical lines and flagged harmonics as dashed lines.

    ERA diagram (``diagram.band_index`` set): one panel per analysis band
    (``diagram.poles.metadata["bands_hz"]``) over 0–1.2 × the band's upper limit, damped
    frequency in Hz against model order; unstable poles grey, stable ones open circles,
    the poles of identified modes red; real decays are not drawn.

    Parameters
    ----------
    diagram : StabilizationDiagram
        Classified poles (and spectrum).
    path : path-like
        Output PNG file.
    selection : Selection, optional
        Modes and harmonics to mark (OMA).
    title : str, optional
        Figure title (default ``"Stabilization diagram"``, ``"ERA stabilization"`` for ERA).
    fmin_hz, fmax_hz : float, optional
        Frequency axis limits in Hz (OMA).

    Returns
    -------
    Path
        The file written.
    """
    from matplotlib.figure import Figure  # no pyplot: no backend or global state touched

    if diagram.band_index is not None:
        fig = _era_figure(diagram, "ERA stabilization" if title is None else title)
    else:
        fig = Figure(figsize=(10, 6), dpi=110)
        _draw_oma(
            fig,
            diagram,
            selection,
            "Stabilization diagram" if title is None else title,
            fmin_hz,
            fmax_hz,
        )
    target = Path(path)
    with atomic_path(target, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=fig.dpi)
    return target


def _draw_oma(
    fig,
    diagram: StabilizationDiagram,
    selection: Selection | None,
    title: str,
    fmin_hz: float | None,
    fmax_hz: float | None,
) -> None:
    ax = fig.add_subplot(111)
    poles = diagram.poles
    freq, orders = poles.frequencies_hz, poles.orders
    for status, (marker, colour) in _STYLE.items():
        mask = (diagram.status == status) & diagram.hard_ok
        ax.scatter(
            freq[mask],
            orders[mask],
            s=14 if status == PoleStatus.STABLE else 9,
            marker=marker,
            c=colour,
            label=f"{status.label} ({int(mask.sum())})",
            linewidths=0.8,
        )
    ax.set_xlabel("Frequency [Hz]")
    ax.set_ylabel("Model order")
    ax.set_title(title)
    if diagram.spectrum.size:
        twin = ax.twinx()
        level = 10 * np.log10(np.maximum(diagram.spectrum, 1e-300))
        twin.plot(diagram.spectrum_frequencies_hz, level, color="#444444", lw=0.8)
        twin.set_ylabel("Spectrum sum [dB]")
    if selection is not None:
        for mode in selection.modes:
            ax.axvline(mode.frequency_hz, color="#d7301f", lw=0.6, alpha=0.6)
        for harmonic in selection.harmonics:
            ax.axvline(harmonic.frequency_hz, color="#000000", lw=0.8, ls="--", alpha=0.7)
    lo = fmin_hz if fmin_hz is not None else (freq.min() if freq.size else 0.0)
    hi = fmax_hz if fmax_hz is not None else (freq.max() if freq.size else 1.0)
    ax.set_xlim(lo, hi)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    fig.tight_layout()


def _era_figure(diagram: StabilizationDiagram, title: str):
    from matplotlib.figure import Figure

    bands = diagram.poles.metadata["bands_hz"]
    band_index = np.asarray(diagram.band_index)
    n_poles = band_index.size
    mode_index = np.full(n_poles, -1) if diagram.mode_index is None else diagram.mode_index
    fig = Figure(figsize=(5 * len(bands), 4.5), dpi=120)
    axes = fig.subplots(1, len(bands), squeeze=False)
    frequency = diagram.damped_frequencies_hz
    order = diagram.poles.orders
    stable_status = diagram.status != PoleStatus.NEW
    for index, (low, high) in enumerate(bands):
        axis = axes[0, index]
        sel = (band_index == index) & (frequency <= high * 1.2) & ~diagram.real
        unstable = sel & ~stable_status
        stable = sel & stable_status & (mode_index < 0)
        chosen = sel & (mode_index >= 0)
        axis.plot(frequency[unstable], order[unstable], ".", color="0.7", ms=3, label="pole")
        axis.plot(
            frequency[stable], order[stable], "o", mfc="none", color="C0", ms=4, label="stable"
        )
        axis.plot(frequency[chosen], order[chosen], "o", color="C3", ms=4, label="identified mode")
        axis.axvspan(low, high, color="C2", alpha=0.06)
        axis.set_xlim(0, high * 1.2)
        axis.set_xlabel("damped frequency [Hz]")
        axis.set_ylabel("model order")
        axis.set_title(f"band {low:.3g}–{high:.3g} Hz")
        axis.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
