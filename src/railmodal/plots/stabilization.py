"""Stabilization diagram as a PNG: poles by model order over the spectrum sum."""

from __future__ import annotations

import os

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
    title: str = "Stabilization diagram",
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
) -> None:
    """Write the stabilization diagram to a PNG file (atomically).

    Poles are drawn at (frequency in Hz, model order) with one marker per status (see
    :class:`railmodal.oma.stabilization.PoleStatus`); poles failing the hard criteria are
    not drawn. The sum of the spectra is drawn in dB on a second axis, selected modes as
    vertical lines and flagged harmonics as dashed lines.

    Parameters
    ----------
    diagram : StabilizationDiagram
        Classified poles and spectrum.
    path : path-like
        Output PNG file.
    selection : Selection, optional
        Modes and harmonics to mark.
    title : str
        Figure title.
    fmin_hz, fmax_hz : float, optional
        Frequency axis limits in Hz.
    """
    from matplotlib.figure import Figure  # no pyplot: no backend or global state touched

    fig = Figure(figsize=(10, 6), dpi=110)
    ax = fig.add_subplot(111)
    poles = diagram.poles
    freq, orders = poles.frequencies_hz, poles.orders
    for status, (marker, colour) in _STYLE.items():
        mask = (diagram.status == status) & diagram.hard_ok
        ax.scatter(freq[mask], orders[mask], s=14 if status == PoleStatus.STABLE else 9,
                   marker=marker, c=colour, label=f"{status.label} ({int(mask.sum())})",
                   linewidths=0.8)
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
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
