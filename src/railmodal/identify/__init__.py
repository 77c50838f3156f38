"""Identification of modes from free decays (drop tests, impact or release tests).

- :func:`fft_peak_frequencies` — the drop-test paper's FFT peak picking;
- :func:`era_free_decay` / :func:`era_modes` with :class:`EraSettings` — ERA with
  stabilization over model orders, sub-band cascade and least-squares refinement:
  frequency, damping and shape (stabilization as
  :class:`railmodal.oma.stabilization.StabilizationDiagram`, as for OMA);
- :func:`identify_free_decay` — both on one recording window;
  :func:`compare_with_reference` — errors against reference (e.g. eigen) modes.
"""

from railmodal.identify.era import (
    EraResult,
    EraSettings,
    decimated_free_decay,
    era_free_decay,
    era_modes,
)
from railmodal.identify.fft_peaks import (
    Spectrum,
    SpectrumPeaks,
    amplitude_spectrum,
    fft_peak_frequencies,
)
from railmodal.identify.free_decay import (
    FreeDecayIdentification,
    ModeComparison,
    compare_with_reference,
    identify_free_decay,
)

__all__ = [
    "EraResult",
    "EraSettings",
    "FreeDecayIdentification",
    "ModeComparison",
    "Spectrum",
    "SpectrumPeaks",
    "amplitude_spectrum",
    "compare_with_reference",
    "decimated_free_decay",
    "era_free_decay",
    "era_modes",
    "fft_peak_frequencies",
    "identify_free_decay",
]
