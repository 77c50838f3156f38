"""Figures of a free-decay identification: time histories and spectra with picked peaks
(PNG, matplotlib Agg backend imported inside the functions). The ERA stabilization diagram
is drawn by :func:`railmodal.plots.stabilization.plot_stabilization`, like OMA's."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from railmodal.identify.fft_peaks import SpectrumPeaks
from railmodal.io.atomic import atomic_path
from railmodal.modal import ModeSet


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(figure, path: str | os.PathLike[str]) -> Path:
    target = Path(path)
    with atomic_path(target, suffix=".png") as temporary:
        figure.savefig(temporary, dpi=120, format="png")
    _pyplot().close(figure)
    return target


def plot_time_histories(
    path: str | os.PathLike[str],
    data: ArrayLike,
    sample_rate_hz: float,
    channel_names: Sequence[str] | None = None,
    *,
    start_time_s: float = 0.0,
    analysis_start_s: float | None = None,
    unit: str = "m/s²",
    max_channels: int = 12,
    title: str = "Free decay",
) -> Path:
    """Plot the time histories of the channels, one axis each (at most ``max_channels``).

    Parameters
    ----------
    path : path-like
        PNG file to write (atomically).
    data : array_like
        Samples ``(n_channels, n_samples)`` in ``unit``.
    sample_rate_hz : float
        Sampling rate in Hz.
    channel_names : sequence of str, optional
        Axis labels.
    start_time_s : float
        Time of the first sample in s.
    analysis_start_s : float, optional
        Start of the identification window in s, drawn as a dashed line.
    unit : str
        Unit label of the samples.
    max_channels : int
        Channels drawn.
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        The PNG file written.
    """
    plt = _pyplot()
    samples = np.atleast_2d(np.asarray(data, dtype=float))[:max_channels]
    names = list(channel_names or [f"ch{i + 1}" for i in range(samples.shape[0])])
    time = start_time_s + np.arange(samples.shape[1]) / sample_rate_hz
    figure, axes = plt.subplots(
        samples.shape[0],
        1,
        sharex=True,
        figsize=(9, 1.3 + 1.1 * samples.shape[0]),
        squeeze=False,
    )
    for row, axis in enumerate(axes[:, 0]):
        axis.plot(time, samples[row], lw=0.7)
        axis.set_ylabel(f"{names[row]}\n[{unit}]", fontsize=8)
        if analysis_start_s is not None:
            axis.axvline(analysis_start_s, color="k", ls="--", lw=0.8)
        axis.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    figure.suptitle(title)
    figure.tight_layout()
    return _save(figure, path)


def plot_spectrum_peaks(
    path: str | os.PathLike[str],
    peaks: SpectrumPeaks,
    parametric: ModeSet | None = None,
    *,
    title: str = "Spectrum of the free decay",
) -> Path:
    """Plot the combined FFT spectrum with the picked peaks (and ERA damped frequencies).

    Parameters
    ----------
    path : path-like
        PNG file to write (atomically).
    peaks : SpectrumPeaks
        Result of :func:`railmodal.identify.fft_peaks.fft_peak_frequencies`.
    parametric : ModeSet, optional
        ERA modes, drawn as vertical lines at their damped frequencies.
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        The PNG file written.
    """
    plt = _pyplot()
    spectrum = peaks.spectrum
    low, high = peaks.settings["fmin_hz"], peaks.settings["fmax_hz"]
    band = (spectrum.frequency_hz >= low) & (spectrum.frequency_hz <= high)
    figure, axis = plt.subplots(figsize=(9, 4.5))
    freq = spectrum.frequency_hz[band]
    power = spectrum.combined_power[band]
    axis.semilogy(freq, power, lw=0.9, label="combined normalised power")
    if len(peaks):
        values = np.interp(peaks.frequency_hz, spectrum.frequency_hz, spectrum.combined_power)
        axis.semilogy(peaks.frequency_hz, values, "v", color="C3", label="FFT peaks")
        for f, v in zip(peaks.frequency_hz, values, strict=True):
            axis.annotate(
                f"{f:.3f}",
                (f, v),
                textcoords="offset points",
                xytext=(0, 6),
                ha="center",
                fontsize=7,
            )
    if parametric is not None:
        for index, mode in enumerate(parametric):
            axis.axvline(
                mode.damped_frequency_hz,
                color="C2",
                lw=0.8,
                ls="--",
                label="ERA damped frequencies" if index == 0 else None,
            )
    axis.set_xlabel("frequency [Hz]")
    axis.set_ylabel("power (per-channel normalised, summed)")
    axis.set_xlim(low, high)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    axis.set_title(title)
    figure.tight_layout()
    return _save(figure, path)
