"""Frequencies, damping ratios and shapes from free decays: ERA with a stability check.

The multi-channel free decay ``y_k`` (``n_channels``) of a linear system started from an
unknown state is ``y_k = C A^k x_0``: a sequence of Markov parameters with one "input".
The Eigensystem Realization Algorithm (Juang & Pappa, J. Guidance 8(5), 1985) builds the
block Hankel matrices ``H0 = [y_{i+j}]`` and ``H1 = [y_{i+j+1}]`` (``i`` the block row,
``j`` the column), factorizes ``H0 = U Σ Vᵀ`` and, for model order ``n``, realizes

    A_n = Σ_n^{-1/2} U_nᵀ H1 V_n Σ_n^{-1/2},   C_n = U_n[first block] Σ_n^{1/2}.

Each eigenvalue ``λ`` of ``A_n`` gives a continuous-time pole ``s = ln(λ)/Δt``
(``Δt`` the analysis sampling interval) and a residue vector over the channels.

Robustness for heavily damped low-frequency modes (carbody, ζ ≈ 0.1–0.3, 0.8–1.4 Hz) that
are weak in accelerations next to 7–14 Hz bogie and equipment modes:

- the analysis window is low-pass filtered *causally* (8th-order Butterworth, from rest)
  and decimated to about ``oversampling × fmax_hz``. A causal filter keeps the poles of a
  free decay and only adds its own known poles, which are fitted as fixed nuisance terms;
  a zero-phase filter would instead distort the first cycles, where most of a heavily
  damped mode's signal is;
- the band is split into sub-bands (default: ratio ≤ 12 each, so 0.3–20 Hz gives
  0.3–2.4 Hz and 2.4–20 Hz). The highest band is identified first; the fitted
  contributions of its modes above the next band (and of the filter) are subtracted and
  the remainder is decimated further by block means (an FIR without transient, whose
  known gain is divided out of the residues) for the next band, where the weak
  low-frequency modes now dominate;
- every channel is scaled to unit RMS before the Hankel matrix is formed;
- poles are computed for every order ``2, 4, …, max_order`` from one SVD and kept only if
  they are *stable* — found again at the next lower order within
  ``stability_frequency_tol`` (relative) in frequency and ``stability_damping_tol``
  (relative) in damping — in at least ``min_stable_fraction`` of the orders; stable poles
  are clustered over the orders and each cluster gives one mode;
- modes carrying less than ``min_energy_share`` of their band's signal energy are dropped,
  and modes of a lower band also if they carry less than 1 % of that of the whole signal
  (so that noise left after the subtraction is not reported);
- real (non-oscillating) poles — overdamped modes — are kept as nuisance terms of the
  fit (never reported), with a looser stability tolerance;
- optionally (default) all poles of a band are refined together by a nonlinear
  least-squares fit of damped sinusoids to all channels (variable projection: the
  amplitudes are solved linearly for given poles), which also gives standard deviations
  of the frequencies and damping ratios. The refinement is rejected if a mode would move
  further than twice the stability tolerances.

Conventions: a mode's shape is the complex residue of the (unscaled) free decay at the
analysis start, ``y_c(t) = Re(shape_c · e^{s t})`` for ``t`` from the analysis start,
in the channels' unit; poles and modal values as in :mod:`railmodal.modal`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from numpy.typing import ArrayLike

from railmodal.dynamics.threads import blas_threads
from railmodal.errors import InputError, NumericalError
from railmodal.identify._checks import as_channels, positive
from railmodal.modal import Mode, ModeSet, pole_to_modal
from railmodal.oma.poles import PoleSet
from railmodal.oma.stabilization import PoleStatus, StabilizationDiagram
from railmodal.progress import ProgressCallback, report


@dataclass(frozen=True, eq=False)
class EraResult:
    """Result of :func:`era_free_decay`.

    Parameters
    ----------
    modes : ModeSet
        Identified modes in increasing frequency; coordinates are the channel names.
        ``Mode.extra`` holds ``energy_share`` (energy the mode alone carries in the band's
        RMS-scaled signals over their energy; above 1 for close modes that partly cancel
        in some channel), ``stable_orders`` (number of orders it was stable at),
        ``refined`` (bool), ``band_hz`` (its analysis band, Hz), and, with refinement,
        ``damped_frequency_std_hz`` (Hz) and ``damping_ratio_std`` (standard deviations
        from the fit's Jacobian; NaN without refinement).
    stabilization : StabilizationDiagram
        All poles of all orders and bands (``poles.method == "era"``; status
        ``PoleStatus.DAMPING`` where the pole is matched at the next lower order within
        the frequency and damping tolerances, else ``NEW``; ``mode_index`` and
        ``band_index`` set; ``poles.metadata`` holds :attr:`settings`).
    analysis_rates_hz : tuple of float
        Sampling rate after decimation of each band, in Hz.
    fit_residuals : tuple of float
        Per band, RMS of the residual of the fitted model over the RMS of the (scaled)
        signals.
    settings : dict
        Parameters used, each key naming its unit.
    """

    modes: ModeSet
    stabilization: StabilizationDiagram
    analysis_rates_hz: tuple[float, ...]
    fit_residuals: tuple[float, ...]
    settings: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class DecimatedDecay:
    """A free-decay window prepared for identification.

    Parameters
    ----------
    samples : numpy.ndarray
        Filtered, decimated samples ``(n_channels, n_analysis)`` in the input unit; the
        first sample is at the window start.
    rate_hz : float
        Their sampling rate in Hz.
    filter_poles : numpy.ndarray
        Continuous-time poles (rad/s, upper half plane and real) of the anti-alias filter.
    factor : int
        Decimation factor.
    filter_sections : numpy.ndarray, optional
        The filter's second-order sections (:func:`scipy.signal.sosfilt` layout) at the
        input rate; None when not filtered.
    input_rate_hz : float, optional
        Sampling rate before decimation in Hz.
    """

    samples: np.ndarray
    rate_hz: float
    filter_poles: np.ndarray
    factor: int
    filter_sections: np.ndarray | None = None
    input_rate_hz: float | None = None

    def gain(self, poles: np.ndarray) -> np.ndarray:
        """Return the complex gain ``H(e^{sΔt})`` of the filter on a free decay ``e^{st}``.

        A mode's residue in :attr:`samples` is ``H(s)`` times its residue in the input.

        Parameters
        ----------
        poles : numpy.ndarray
            Continuous-time poles ``s`` in rad/s, any shape.

        Returns
        -------
        numpy.ndarray
            Complex gain (dimensionless) per pole, shape of ``poles``; all ones when the
            window was not filtered.
        """
        poles = np.asarray(poles, dtype=complex)
        if self.filter_sections is None:
            return np.ones(poles.shape, dtype=complex)
        z_inv = np.exp(-poles / self.input_rate_hz)
        total = np.ones(poles.shape, dtype=complex)
        for b0, b1, b2, _, a1, a2 in self.filter_sections:
            total *= (b0 + b1 * z_inv + b2 * z_inv**2) / (1 + a1 * z_inv + a2 * z_inv**2)
        return total


@dataclass(frozen=True)
class EraSettings:
    """Settings of :func:`era_free_decay`, validated on construction.

    Parameters
    ----------
    start_s : float
        Start of the free decay in s from the first sample (skip the impact transient).
        Earlier samples are only used to settle the anti-alias filter. Default 0.
    stop_s : float, optional
        End of the analysed window in s from the first sample (default: the end).
    fmin_hz, fmax_hz : float
        Band of interest in Hz: the damped frequencies of reported modes lie inside
        (default 0.3–20 Hz; ``fmax_hz`` must also be ≤ 0.4 × the sampling rate, checked
        against the data).
    bands_hz : tuple of (float, float), optional
        Sub-bands ``(low_hz, high_hz)`` in Hz analysed separately, each decimated to about
        ``oversampling × high_hz``. Default: ``[fmin_hz, fmax_hz]`` split geometrically
        into bands no wider than a ratio of 12 (two bands for 0.3–20 Hz, split at 2.4 Hz),
        so that weak low-frequency modes are not swamped by stronger high-frequency ones
        in the accelerations.
    max_order : int
        Largest model order per band (2 per mode; an odd value is rounded down to even),
        ≥ 2, default 40.
    block_rows : int, optional
        Block rows of the Hankel matrix; default from the band's lowest frequency, the
        order and the number of channels.
    oversampling : float
        Analysis rate as a multiple of the band's upper frequency (dimensionless, ≥ 2.5,
        default 4; no decimation if the recording is not faster than that).
    max_damping_ratio : float
        Poles with a larger damping ratio (fraction of critical) are discarded
        (default 0.6).
    stability_frequency_tol : float
        Relative frequency tolerance for a pole to count as stable between successive
        orders (dimensionless, default 0.01 = 1 %).
    stability_damping_tol : float
        Relative damping tolerance, likewise (default 0.1 = 10 %).
    min_stable_fraction : float
        Fraction of the orders (0–1] at which a mode must be stable (default 0.3).
    min_energy_share : float
        Modes with a smaller share (dimensionless, ≥ 0) of the fitted signal energy of
        their band are dropped (default 0.005 = 0.5 %).
    refine : bool
        Refine by nonlinear least squares (default True).

    Raises
    ------
    InputError
        A value outside its range, naming the field.
    """

    start_s: float = 0.0
    stop_s: float | None = None
    fmin_hz: float = 0.3
    fmax_hz: float = 20.0
    bands_hz: tuple[tuple[float, float], ...] | None = None
    max_order: int = 40
    block_rows: int | None = None
    oversampling: float = 4.0
    max_damping_ratio: float = 0.6
    stability_frequency_tol: float = 0.01
    stability_damping_tol: float = 0.1
    min_stable_fraction: float = 0.3
    min_energy_share: float = 0.005
    refine: bool = True

    def __post_init__(self) -> None:
        if self.bands_hz is not None:
            object.__setattr__(self, "bands_hz", tuple(tuple(b) for b in self.bands_hz))
        if not (math.isfinite(self.start_s) and self.start_s >= 0):
            raise InputError(f"must be ≥ 0 s, got {self.start_s!r}", field="start_s")
        if self.stop_s is not None and not self.stop_s > self.start_s:
            raise InputError(
                f"must be after start_s = {self.start_s!r} s, got {self.stop_s!r}", field="stop_s"
            )
        if not (
            math.isfinite(self.fmin_hz)
            and math.isfinite(self.fmax_hz)
            and 0 <= self.fmin_hz < self.fmax_hz
        ):
            raise InputError(
                f"need 0 ≤ fmin_hz < fmax_hz, got {self.fmin_hz!r}–{self.fmax_hz!r} Hz",
                field="fmax_hz",
            )
        if self.max_order < 2 or int(self.max_order) != self.max_order:
            raise InputError(f"must be an integer ≥ 2, got {self.max_order!r}", field="max_order")
        if not self.oversampling >= 2.5:
            raise InputError(f"must be ≥ 2.5, got {self.oversampling!r}", field="oversampling")
        for name in ("max_damping_ratio", "stability_frequency_tol", "stability_damping_tol"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"must be > 0, got {value!r}", field=name)
        if not 0 < self.min_stable_fraction <= 1:
            raise InputError(
                f"must be in (0, 1], got {self.min_stable_fraction!r}", field="min_stable_fraction"
            )
        if not (math.isfinite(self.min_energy_share) and self.min_energy_share >= 0):
            raise InputError(
                f"must be ≥ 0, got {self.min_energy_share!r}", field="min_energy_share"
            )

    def to_dict(
        self, bands_hz: Sequence[tuple[float, float]], analysis_rates_hz: Sequence[float]
    ) -> dict[str, Any]:
        """Return the settings as recorded in :attr:`EraResult.settings`.

        Parameters
        ----------
        bands_hz : sequence of (float, float)
            The bands analysed (Hz), after the default split.
        analysis_rates_hz : sequence of float
            Sampling rate of each band after decimation (Hz).

        Returns
        -------
        dict
            JSON-ready settings; each key names its unit (``start_s``, ``fmax_hz``, ...).
        """
        return {
            "method": "era",
            "start_s": float(self.start_s),
            "stop_s": None if self.stop_s is None else float(self.stop_s),
            "fmin_hz": float(self.fmin_hz),
            "fmax_hz": float(self.fmax_hz),
            "bands_hz": [[float(lo), float(hi)] for lo, hi in bands_hz],
            "analysis_rates_hz": [float(r) for r in analysis_rates_hz],
            "max_order": int(self.max_order) // 2 * 2,
            "block_rows": self.block_rows,
            "oversampling": float(self.oversampling),
            "max_damping_ratio": float(self.max_damping_ratio),
            "stability_frequency_tol": float(self.stability_frequency_tol),
            "stability_damping_tol": float(self.stability_damping_tol),
            "min_stable_fraction": float(self.min_stable_fraction),
            "min_energy_share": float(self.min_energy_share),
            "refine": bool(self.refine),
        }


def _settings(settings: EraSettings | None, options: dict[str, Any]) -> EraSettings:
    """``settings`` (default :class:`EraSettings`) with the keyword ``options`` applied."""
    unknown = sorted(set(options) - {f.name for f in fields(EraSettings)})
    if unknown:
        raise TypeError(
            f"era_free_decay() got unknown settings {unknown}; the settings are "
            "the fields of EraSettings"
        )
    base = settings if settings is not None else EraSettings()
    return replace(base, **options) if options else base


def era_modes(
    data: ArrayLike, sample_rate_hz: float, settings: EraSettings | None = None, **options: Any
) -> ModeSet:
    """Return only the modes that :func:`era_free_decay` identifies.

    Parameters
    ----------
    data : array_like
        Samples ``(n_channels, n_samples)``, e.g. accelerations in m/s²; a 1-D array is
        one channel.
    sample_rate_hz : float
        Sampling rate in Hz.
    settings : EraSettings, optional
        Settings (default :class:`EraSettings`).
    **options
        Fields of :class:`EraSettings` given one by one; they replace those of
        ``settings``.

    Returns
    -------
    ModeSet
        :attr:`EraResult.modes` of :func:`era_free_decay`.
    """
    return era_free_decay(data, sample_rate_hz, settings, **options).modes


def era_free_decay(
    data: ArrayLike,
    sample_rate_hz: float,
    settings: EraSettings | None = None,
    *,
    channel_names: Sequence[str] | None = None,
    progress: ProgressCallback | None = None,
    blas_thread_limit: int | None = 1,
    **options: Any,
) -> EraResult:
    """Identify the modes of a multi-channel free decay with ERA.

    Parameters
    ----------
    data : array_like
        Samples ``(n_channels, n_samples)``, e.g. accelerations in m/s²; a 1-D array is
        one channel. May include the samples before the free decay (see
        :attr:`EraSettings.start_s`).
    sample_rate_hz : float
        Sampling rate in Hz.
    settings : EraSettings, optional
        Window, band, model orders, stability tolerances and refinement (default
        :class:`EraSettings`).
    channel_names : sequence of str, optional
        One name per channel (the coordinates of the result); default ``ch1 …``.
    progress : ProgressCallback, optional
        Called as ``progress("ERA", done, total)`` once per band.
    blas_thread_limit : int or None
        BLAS threads during the call (default 1, faster for these small matrices; see
        :mod:`railmodal.dynamics.threads`); None leaves the thread pools alone.
    **options
        Fields of :class:`EraSettings` given one by one (``fmax_hz=20.0``); they replace
        those of ``settings``.

    Returns
    -------
    EraResult
        The identified modes (frequencies in Hz, damping ratios, complex shapes per
        channel), the stabilization diagram, the analysis rate (Hz) and fit residual per
        band, and the settings used.

    Raises
    ------
    InputError
        If the samples, the sampling rate or a setting is invalid (the field is named).
    TypeError
        If ``options`` holds a name that is not a field of :class:`EraSettings`.

    Examples
    --------
    A single-degree-of-freedom free decay, ``y(t) = e^{−ζω_n t} cos(ω_d t)`` with
    ``f_n = 2 Hz`` and ``ζ = 2 %``, sampled at 100 Hz for 20 s; ERA finds that pole:

    >>> import numpy as np
    >>> f_n, zeta, rate = 2.0, 0.02, 100.0
    >>> omega_n = 2 * np.pi * f_n
    >>> t = np.arange(2000) / rate
    >>> y = np.exp(-zeta * omega_n * t) * np.cos(omega_n * np.sqrt(1 - zeta**2) * t)
    >>> result = era_free_decay(y, rate, EraSettings(fmin_hz=0.5, fmax_hz=10.0))
    >>> mode = result.modes[0]
    >>> len(result.modes)
    1
    >>> bool(abs(mode.frequency_hz - f_n) < 1e-6 and abs(mode.damping_ratio - zeta) < 1e-6)
    True
    """
    settings = _settings(settings, options)
    with blas_threads(blas_thread_limit):
        return _era_free_decay(data, sample_rate_hz, settings, channel_names, progress)


def _era_free_decay(
    data: ArrayLike,
    sample_rate_hz: float,
    settings: EraSettings,
    channel_names: Sequence[str] | None,
    progress: ProgressCallback | None,
) -> EraResult:
    """Body of :func:`era_free_decay`."""
    start_s, stop_s = settings.start_s, settings.stop_s
    fmin_hz, fmax_hz = settings.fmin_hz, settings.fmax_hz
    oversampling = settings.oversampling
    samples = _as_channels(data)
    rate = _positive(sample_rate_hz, "sample_rate_hz")
    names = _channel_names(channel_names, samples.shape[0])
    _check_band(fmin_hz, fmax_hz, rate)
    bands = _bands(settings.bands_hz, fmin_hz, fmax_hz, rate)
    min_energy_share = float(settings.min_energy_share)
    found: list[dict[str, Any]] = []
    diagnostics = []
    rates: list[float] = []
    residuals: list[float] = []
    top = decimated_free_decay(
        samples,
        rate,
        fmax_hz=bands[-1][1],
        start_s=start_s,
        stop_s=stop_s,
        oversampling=oversampling,
    )
    top_time = np.arange(top.samples.shape[1]) / top.rate_hz
    top_power = np.maximum(np.mean(top.samples**2, axis=1), np.finfo(float).tiny)
    remaining = top.samples.copy()
    # highest band first; each lower band analyses what the higher modes leave over
    for step, band_index in enumerate(reversed(range(len(bands)))):
        report(progress, "ERA", step, len(bands))
        low, high = bands[band_index]
        if step == 0:
            analysed, analysis_rate, fixed, factor = top.samples, top.rate_hz, top.filter_poles, 1
        else:
            factor = max(1, int(top.rate_hz // (oversampling * high)))
            analysed = _block_mean(remaining, factor)
            analysis_rate, fixed = top.rate_hz / factor, np.zeros(0, complex)
        band = _identify_band(
            analysed,
            analysis_rate,
            fixed,
            low,
            high,
            max_order=int(settings.max_order) // 2 * 2,
            block_rows=settings.block_rows,
            max_damping_ratio=float(settings.max_damping_ratio),
            tol_f=float(settings.stability_frequency_tol),
            tol_zeta=float(settings.stability_damping_tol),
            min_stable_fraction=float(settings.min_stable_fraction),
            min_energy_share=min_energy_share,
            refine=bool(settings.refine),
        )
        if step > 0:
            # energy left for this band relative to the top band's (RMS-scaled channels):
            # a mode of a lower band must also carry 1 % of min_energy_share of the whole
            # signal, so that what is left after the subtraction (noise, small misfits)
            # is not reported as modes
            ratio = float(np.mean(np.mean(analysed**2, axis=1) / top_power))
            band["modes"] = [
                m for m in band["modes"] if m["share"] * ratio >= 0.01 * min_energy_share
            ]
        # residues referred to the top band's time base (block means scale them) ...
        gain = _block_mean_gain(band["poles"], factor, top.rate_hz)
        all_residues = band["residues"] / gain[None, :]
        # ... and to the unfiltered signal (the causal filter scales each by H(s))
        unfiltered = all_residues / top.gain(band["poles"])[None, :]
        for mode in band["modes"]:
            mode["residue"] = unfiltered[:, mode["cluster"]]
            mode["band"] = band_index
        found.extend(band["modes"])
        if band_index > 0:
            above = band["poles"].imag / (2 * np.pi) > bands[band_index - 1][1] * 1.1
            remaining -= _contributions(top_time, band["poles"][above], all_residues[:, above])
            if fixed.size:
                remaining -= _contributions(top_time, fixed, band["fixed_residues"])
            # real decays (overdamped modes) too: they belong to no band
            decays = band["decays"].astype(complex)
            decay_gain = _block_mean_gain(decays, factor, top.rate_hz)
            remaining -= _contributions(
                top_time, decays, band["decay_amplitudes"] / decay_gain[None, :]
            )
        stab = band["stabilization"]
        stab["band"] = np.full(stab["order"].size, band_index)
        diagnostics.append(stab)
        rates.append(analysis_rate)
        residuals.append(band["residual"])
    rates.reverse()
    residuals.reverse()
    diagnostics.reverse()
    report(progress, "ERA", len(bands), len(bands))
    chosen = _merge_bands(found, bands, settings.stability_frequency_tol)
    chosen.sort(key=lambda m: m["pole"].imag)
    modes = []
    for mode in chosen:
        fn, fd, zeta = pole_to_modal(complex(mode["pole"]))
        modes.append(
            Mode(
                frequency_hz=fn,
                damping_ratio=zeta,
                damped_frequency_hz=fd,
                shape=mode["residue"],
                extra={
                    "energy_share": float(mode["share"]),
                    "stable_orders": int(mode["count"]),
                    "refined": bool(mode["refined"]),
                    "damped_frequency_std_hz": float(mode["std_fd"]),
                    "damping_ratio_std": float(mode["std_zeta"]),
                    "band_hz": [float(b) for b in bands[mode["band"]]],
                },
            )
        )
    stab_all = {key: np.concatenate([d[key] for d in diagnostics]) for key in diagnostics[0]}
    mode_index = np.full(stab_all["order"].size, -1)
    for new, mode in enumerate(chosen):
        members = (stab_all["band"] == mode["band"]) & (
            stab_all["cluster"] == mode["stabilization_cluster"]
        )
        mode_index[members] = new
    settings_used = settings.to_dict(bands, rates)
    return EraResult(
        modes=ModeSet(
            modes=tuple(modes),
            coordinates=tuple(names),
            source="era free decay",
            metadata=settings_used,
        ),
        stabilization=_era_diagram(stab_all, mode_index, settings_used),
        analysis_rates_hz=tuple(rates),
        fit_residuals=tuple(residuals),
        settings=settings_used,
    )


def _era_diagram(
    stab: dict[str, np.ndarray], mode_index: np.ndarray, settings: dict[str, Any]
) -> StabilizationDiagram:
    """The poles of all orders and bands as the common stabilization type."""
    n = stab["order"].size
    status = np.where(stab["stable"], int(PoleStatus.DAMPING), int(PoleStatus.NEW))
    no_shape = np.full(n, np.nan)
    return StabilizationDiagram(
        poles=PoleSet(
            stab["order"],
            stab["pole"],
            np.zeros((n, 0), complex),
            np.zeros((n, 0), complex),
            "era",
            dict(settings),
        ),
        status=status,
        hard_ok=np.ones(n, dtype=bool),
        mpc=no_shape,
        mpd_deg=no_shape.copy(),
        criteria=None,
        spectrum_frequencies_hz=np.zeros(0),
        spectrum=np.zeros(0),
        mode_index=mode_index,
        band_index=stab["band"],
    )


def _identify_band(
    analysed: np.ndarray,
    analysis_rate: float,
    fixed: np.ndarray,
    low: float,
    high: float,
    *,
    max_order: int,
    block_rows: int | None,
    max_damping_ratio: float,
    tol_f: float,
    tol_zeta: float,
    min_stable_fraction: float,
    min_energy_share: float,
    refine: bool,
) -> dict[str, Any]:
    """ERA, stabilization and refinement on one decimated band.

    Every stable pole below the Nyquist frequency enters the fitted model (modes outside
    the band too), and so do the anti-alias filter's known poles (fixed, never reported);
    only the modes inside the band (with a 10 % margin for the merge of bands) and damped
    less than ``max_damping_ratio`` are returned.
    """
    n_channels, n_samples = analysed.shape
    scale = np.sqrt(np.mean(analysed**2, axis=1))
    # channels at round-off level (e.g. a sensor on a node line) would only add noise
    live = scale > 1e-8 * max(float(scale.max()), np.finfo(float).tiny)
    if not live.any():
        raise InputError("all channels are zero in the analysed window", field="data")
    scaled = analysed[live] / scale[live, None]
    rows = _block_rows(block_rows, int(live.sum()), max_order, analysis_rate, low, n_samples)
    h0, h1 = _hankel_pair(scaled, rows)
    u, sigma, vt = _leading_singular_triplets(h0, max_order)
    # a few orders beyond the numerical rank (noise-free data) let the true poles show
    # stability; more would only add spurious poles
    rank = int(np.sum(sigma > sigma[0] * 1e-7))
    order_cap = min(max_order, rank + 6, int(np.sum(sigma > 0))) // 2 * 2
    if order_cap < 2:
        raise NumericalError("the free decay has rank < 2; no mode can be identified")
    poles_by_order = _poles_by_order(
        u[:, :order_cap],
        sigma[:order_cap],
        vt[:order_cap],
        h1,
        order_cap,
        analysis_rate,
        n_samples,
    )
    nyquist = analysis_rate / 2
    physical = [
        p[
            (p["fd"] > 0)
            & (p["fd"] < 0.95 * nyquist)
            & (p["zeta"] > 0)
            & ((p["zeta"] < 1) | p["real"])
        ]
        for p in poles_by_order
    ]
    clusters, stab = _stable_clusters(
        physical,
        tol_f,
        tol_zeta,
        min_stable_fraction,
        min_energy_share,
        signal_energy=float(np.sum(scaled**2)),
    )
    time = np.arange(n_samples) / analysis_rate
    clusters = [c for c in clusters if not _matches_any(c["pole"], fixed, tol_f, tol_zeta)]
    # real (overdamped or filter-transient) poles: fitted as nuisance terms, never reported
    decays = np.array([c["pole"].real for c in clusters if c["real"]], dtype=float)
    clusters = [c for c in clusters if not c["real"]]
    poles = np.array([c["pole"] for c in clusters], dtype=complex)
    reportable = np.array(
        [
            low / 1.1 <= p.imag / (2 * np.pi) <= high * 1.1
            and 0 < -p.real / abs(p) < max_damping_ratio
            for p in poles
        ],
        dtype=bool,
    )
    refined = np.zeros(poles.size, dtype=bool)
    std_fd = np.full(poles.size, math.nan)
    std_zeta = np.full(poles.size, math.nan)
    # the fit needs only the part of the record that still holds signal: drop a tail
    # carrying less than 1e-10 of the energy (a noise-free decay that has died out)
    tail = np.cumsum(np.sum(scaled[:, ::-1] ** 2, axis=0))[::-1]
    n_fit = max(int(np.sum(tail > 1e-10 * tail[0])), min(n_samples, 4 * rows + 16))
    fit_signal, fit_time = scaled[:, :n_fit], time[:n_fit]

    def refine_poles(poles: np.ndarray, reportable: np.ndarray):
        return _refine(
            fit_signal,
            fit_time,
            poles,
            decays,
            fixed,
            reportable,
            tol_f,
            tol_zeta,
            max_damping_ratio,
        )

    if refine and reportable.any():
        poles, decays, refined, std_fd, std_zeta = refine_poles(poles, reportable)
        heavy = np.array([-p.real / abs(p) >= max_damping_ratio for p in poles], dtype=bool)
        if not refined.any() and heavy.any():
            # spurious, very heavily damped noise poles can derail the fit: retry without
            keep = ~heavy
            clusters = [c for c, k in zip(clusters, keep, strict=True) if k]
            poles, reportable = poles[keep], reportable[keep]
            poles, decays, refined, std_fd, std_zeta = refine_poles(poles, reportable)
    residues_scaled, fixed_scaled, decay_scaled, residual = _fit_residues(
        scaled, time, poles, fixed, decays
    )
    decay_amplitudes = np.zeros((n_channels, decays.size))
    decay_amplitudes[live] = decay_scaled * scale[live, None]
    residues = np.zeros((n_channels, poles.size), dtype=complex)
    residues[live] = residues_scaled * scale[live, None]
    fixed_residues = np.zeros((n_channels, fixed.size), dtype=complex)
    fixed_residues[live] = fixed_scaled * scale[live, None]
    # share of the (scaled) signal energy that each mode alone carries
    energy = _mode_energies(residues_scaled, poles, time)
    share = energy / max(float(np.sum(scaled**2)), np.finfo(float).tiny)
    modes = [
        {
            "pole": poles[i],
            "share": share[i],
            "count": clusters[i]["count"],
            "refined": refined[i],
            "std_fd": std_fd[i],
            "std_zeta": std_zeta[i],
            "cluster": i,
            "stabilization_cluster": clusters[i]["index"],
        }
        for i in range(poles.size)
        if reportable[i] and share[i] >= min_energy_share
    ]
    return {
        "modes": modes,
        "poles": poles,
        "residues": residues,
        "fixed_residues": fixed_residues,
        "decays": decays,
        "decay_amplitudes": decay_amplitudes,
        "stabilization": stab,
        "residual": residual,
    }


def _block_mean(samples: np.ndarray, factor: int) -> np.ndarray:
    """Means of consecutive blocks of ``factor`` samples (an FIR decimator without
    transient: each output uses only samples of the window)."""
    if factor == 1:
        return samples
    n_blocks = samples.shape[1] // factor
    return samples[:, : n_blocks * factor].reshape(samples.shape[0], n_blocks, factor).mean(2)


def _block_mean_gain(poles: np.ndarray, factor: int, rate: float) -> np.ndarray:
    """Gain ``(1/f) Σ_{i<f} e^{s i Δt}`` of the block mean on ``e^{st}`` (1 if f = 1)."""
    if factor == 1:
        return np.ones(poles.size, dtype=complex)
    steps = np.arange(factor) / rate
    return np.exp(np.outer(poles, steps)).mean(axis=1)


def _contributions(time: np.ndarray, poles: np.ndarray, residues: np.ndarray) -> np.ndarray:
    """``Re Σ_m R_cm e^{s_m t}``, shape ``(n_channels, n_t)``."""
    if poles.size == 0:
        return np.zeros((residues.shape[0], time.size))
    return np.real(residues @ np.exp(np.outer(poles, time)))


def _matches_any(pole: complex, others: np.ndarray, tol_f: float, tol_zeta: float) -> bool:
    """True if ``pole`` is within the stability tolerances of one of ``others``."""
    for other in others:
        if abs(other) == 0:
            continue
        if (
            abs(abs(pole) - abs(other)) < 3 * tol_f * abs(other)
            and abs(-pole.real / abs(pole) + other.real / abs(other)) < 3 * tol_zeta
        ):
            return True
    return False


def _bands(
    bands_hz: Sequence[tuple[float, float]] | None,
    fmin_hz: float,
    fmax_hz: float,
    rate: float,
) -> list[tuple[float, float]]:
    """Analysis sub-bands: given, or a geometric split with ratio ≤ 12 per band."""
    if bands_hz is None:
        low = max(fmin_hz, fmax_hz / 1000.0)
        count = max(1, math.ceil(math.log(fmax_hz / low) / math.log(12.0)))
        edges = np.geomspace(low, fmax_hz, count + 1)
        edges[0] = fmin_hz
        return [(float(a), float(b)) for a, b in itertools.pairwise(edges)]
    bands = []
    for item in bands_hz:
        try:
            low, high = (float(v) for v in item)
        except (TypeError, ValueError):
            raise InputError(
                f"expected (low_hz, high_hz) pairs, got {item!r}", field="bands_hz"
            ) from None
        if not 0 <= low < high <= 0.4 * rate:
            raise InputError(
                f"band {low:g}–{high:g} Hz must satisfy 0 ≤ low < high ≤ 0.4 × the "
                f"sampling rate ({0.4 * rate:g} Hz)",
                field="bands_hz",
            )
        bands.append((low, high))
    if not bands:
        raise InputError("needs at least one band", field="bands_hz")
    return sorted(bands)


def _merge_bands(
    found: list[dict[str, Any]], bands: list[tuple[float, float]], tol_f: float
) -> list[dict[str, Any]]:
    """One entry per physical mode: modes seen in two bands are kept from the band that
    contains their frequency (the larger stable count breaks ties); modes outside every
    band are dropped."""

    def inside(mode: dict[str, Any]) -> bool:
        low, high = bands[mode["band"]]
        return low <= mode["pole"].imag / (2 * np.pi) <= high

    ranked = sorted(found, key=lambda m: (not inside(m), -m["count"]))
    chosen: list[dict[str, Any]] = []
    for mode in ranked:
        fd = mode["pole"].imag / (2 * np.pi)
        low_all, high_all = bands[0][0], bands[-1][1]
        if not low_all <= fd <= high_all:
            continue
        duplicate = any(
            other["band"] != mode["band"]
            and abs(other["pole"].imag / (2 * np.pi) - fd) < 3 * tol_f * fd
            for other in chosen
        )
        if duplicate:
            continue
        if not inside(mode) and len(bands) == 1:
            continue
        chosen.append(mode)
    return chosen


def decimated_free_decay(
    data: ArrayLike,
    sample_rate_hz: float,
    *,
    fmax_hz: float,
    start_s: float = 0.0,
    stop_s: float | None = None,
    oversampling: float = 4.0,
) -> DecimatedDecay:
    """Cut, low-pass filter and decimate a free decay for identification.

    The window ``[start_s, stop_s)`` is filtered *causally* from rest with an 8th-order
    Butterworth low-pass at 0.8 × the new Nyquist frequency and then decimated. A causal
    filter leaves the poles of a free decay unchanged (each mode's residue is multiplied
    by the filter's gain at the pole) and adds only its own, known poles, which the
    identification models as nuisance terms and never reports — unlike a zero-phase
    filter, whose edge transient at the window start would distort exactly the first
    cycles of a heavily damped mode, where most of its signal is.

    Parameters
    ----------
    data : array_like
        Samples ``(n_channels, n_samples)``.
    sample_rate_hz : float
        Sampling rate in Hz.
    fmax_hz : float
        Highest frequency of interest in Hz.
    start_s, stop_s : float
        Window in s from the first sample.
    oversampling : float
        Target rate as a multiple of ``fmax_hz`` (≥ 2.5).

    Returns
    -------
    DecimatedDecay
        The filtered, decimated window with its rate (Hz), the filter's poles (rad/s) and
        sections, and the decimation factor.

    Raises
    ------
    InputError
        If the samples or the sampling rate are invalid, or ``oversampling`` < 2.5.
    """
    samples = _as_channels(data)
    rate = _positive(sample_rate_hz, "sample_rate_hz")
    if not oversampling >= 2.5:
        raise InputError(f"must be ≥ 2.5, got {oversampling!r}", field="oversampling")
    factor = max(1, int(rate // (oversampling * fmax_hz)))
    first = round(start_s * rate)
    last = samples.shape[1] if stop_s is None else round(stop_s * rate)
    if first < 0 or last > samples.shape[1] or last - first < 16 * factor:
        raise InputError(
            f"window {start_s:g}–{'end' if stop_s is None else f'{stop_s:g}'} s leaves "
            f"{max(0, last - first)} samples of a {samples.shape[1] / rate:g} s record; "
            "need a longer free decay",
            field="start_s",
        )
    window = samples[:, first:last]
    if factor == 1:
        return DecimatedDecay(np.ascontiguousarray(window), rate, np.zeros(0, complex), 1)
    cutoff = 0.8 * rate / factor / 2
    sos = scipy.signal.butter(8, cutoff, fs=rate, output="sos")
    filtered = scipy.signal.sosfilt(sos, window, axis=1)
    _, z_poles, _ = scipy.signal.butter(8, cutoff, fs=rate, output="zpk")
    filter_poles = np.log(z_poles.astype(complex)) * rate
    return DecimatedDecay(
        samples=np.ascontiguousarray(filtered[:, ::factor]),
        rate_hz=rate / factor,
        filter_poles=filter_poles[filter_poles.imag >= 0],
        factor=factor,
        filter_sections=sos,
        input_rate_hz=rate,
    )


def _block_rows(
    requested: int | None,
    n_channels: int,
    max_order: int,
    rate: float,
    fmin_hz: float,
    n_samples: int,
) -> int:
    if requested is not None:
        rows = int(requested)
        if rows < 2 or rows * n_channels < max_order or rows > n_samples // 2:
            raise InputError(
                f"must be ≥ 2, ≥ max_order / n_channels and ≤ half the analysed samples, "
                f"got {requested!r}",
                field="block_rows",
            )
        return rows
    by_order = math.ceil(2 * max_order / n_channels) + 1
    by_span = math.ceil(0.5 * rate / max(fmin_hz, 0.1))  # half the longest period
    by_size = max(2, 200 // n_channels)
    rows = max(by_order, min(by_span, by_size))
    return int(min(rows, n_samples // 3))


def _leading_singular_triplets(
    matrix: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``count`` largest singular values and vectors of a wide matrix.

    From the eigen decomposition of the Gram matrix ``H Hᵀ`` (rows ≪ columns here), about
    four times faster than a full SVD; singular values below ~1e-7 of the largest lose
    accuracy, which only affects orders beyond the numerical rank.
    """
    rows, columns = matrix.shape
    if rows > columns:
        u, sigma, vt = scipy.linalg.svd(matrix, full_matrices=False)
        return u[:, :count], sigma[:count], vt[:count]
    count = min(count, rows)
    gram = matrix @ matrix.T
    values, vectors = scipy.linalg.eigh(gram, subset_by_index=[rows - count, rows - 1])
    order = np.argsort(values)[::-1]
    values, vectors = np.maximum(values[order], 0.0), vectors[:, order]
    sigma = np.sqrt(values)
    positive = sigma > 0
    vt = np.zeros((count, columns))
    vt[positive] = (vectors[:, positive].T @ matrix) / sigma[positive, None]
    return vectors, sigma, vt


def _hankel_pair(samples: np.ndarray, rows: int) -> tuple[np.ndarray, np.ndarray]:
    n_channels, n_samples = samples.shape
    columns = n_samples - rows
    windows = np.lib.stride_tricks.sliding_window_view(samples, columns, axis=1)
    # windows[c, i, j] = samples[c, i + j]; block row i stacks the channels
    h0 = windows[:, :rows, :].transpose(1, 0, 2).reshape(rows * n_channels, columns)
    h1 = windows[:, 1 : rows + 1, :].transpose(1, 0, 2).reshape(rows * n_channels, columns)
    return np.ascontiguousarray(h0), np.ascontiguousarray(h1)


def _poles_by_order(
    u: np.ndarray,
    sigma: np.ndarray,
    vt: np.ndarray,
    h1: np.ndarray,
    max_order: int,
    rate: float,
    n_samples: int,
) -> list[np.ndarray]:
    """Poles of every order: oscillating ones (upper half plane) and real decaying ones
    (``real`` set; their ``fd`` holds the pseudo-frequency ``−s/2π`` and ``zeta`` 1, so
    that the stability check and the clustering treat both alike)."""
    projected = u.T @ (h1 @ vt.T)  # (max_order, max_order)
    out = []
    dtype = [
        ("pole", complex),
        ("fd", float),
        ("zeta", float),
        ("energy", float),
        ("order", int),
        ("real", bool),
    ]
    for order in range(2, max_order + 1, 2):
        root = np.sqrt(sigma[:order])
        a = projected[:order, :order] / root[:, None] / root[None, :]
        c = u[:, :order] * root[None, :]
        x0 = root * vt[:order, 0]
        eigenvalues, vectors = np.linalg.eig(a)
        with np.errstate(divide="ignore", invalid="ignore"):
            amplitudes = np.linalg.solve(vectors, x0)
            poles = np.log(eigenvalues.astype(complex)) * rate
        real = (np.abs(eigenvalues.imag) <= 1e-12 * np.abs(eigenvalues)) & (
            (eigenvalues.real > 0) & (eigenvalues.real < 1)
        )
        keep = (poles.imag > 0) | real
        poles, vectors, amplitudes = poles[keep], vectors[:, keep], amplitudes[keep]
        eig, real = eigenvalues[keep], real[keep]
        poles = np.where(real, poles.real + 0j, poles)
        residue_norm = np.sum(np.abs(c @ vectors) ** 2, axis=0) * np.abs(amplitudes) ** 2
        decay = np.minimum(np.abs(eig) ** 2, 1.0 - 1e-12)  # growing poles: as if marginal
        sums = (1 - decay**n_samples) / (1 - decay)
        record = np.zeros(poles.size, dtype=dtype)
        record["pole"] = poles
        magnitude = np.abs(poles)
        record["fd"] = np.where(real, -poles.real, poles.imag) / (2 * np.pi)
        record["zeta"] = np.where(
            real,
            1.0,
            np.where(magnitude > 0, -poles.real / np.where(magnitude > 0, magnitude, 1), 0),
        )
        record["energy"] = residue_norm * sums
        record["order"] = order
        record["real"] = real
        finite = np.isfinite(record["fd"]) & np.isfinite(record["zeta"])
        out.append(record[finite])
    return out


def _stable_clusters(
    poles_by_order: list[np.ndarray],
    tol_f: float,
    tol_zeta: float,
    min_fraction: float,
    min_energy_share: float,
    signal_energy: float,
) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """Mark poles stable between successive orders and cluster them into modes.

    A pole's share is its ERA signal energy over ``signal_energy`` (the energy of the
    analysed signals), not over the sum of the poles' energies, which two nearly equal,
    nearly cancelling poles could inflate.
    """
    flat = []
    for index, poles in enumerate(poles_by_order):
        stable = np.zeros(poles.size, dtype=bool)
        if index > 0 and poles.size and poles_by_order[index - 1].size:
            previous = poles_by_order[index - 1]
            df = np.abs(poles["fd"][:, None] - previous["fd"][None, :]) / poles["fd"][:, None]
            dz = np.abs(poles["zeta"][:, None] - previous["zeta"][None, :]) / np.maximum(
                poles["zeta"][:, None], 1e-3
            )
            # real decays wander more between orders (nothing to lock a phase onto): a
            # five times looser frequency tolerance; the fit refines them anyway
            tol = np.where(poles["real"], 5 * tol_f, tol_f)[:, None]
            same_kind = poles["real"][:, None] == previous["real"][None, :]
            stable = np.any((df < tol) & (dz < tol_zeta) & same_kind, axis=1)
        share = poles["energy"] / max(signal_energy, np.finfo(float).tiny)
        flat.append((poles, stable, share))
    order = np.concatenate([p["order"] for p, _, _ in flat]) if flat else np.zeros(0, int)
    fd = np.concatenate([p["fd"] for p, _, _ in flat]) if flat else np.zeros(0)
    zeta = np.concatenate([p["zeta"] for p, _, _ in flat]) if flat else np.zeros(0)
    stable = np.concatenate([s for _, s, _ in flat]) if flat else np.zeros(0, bool)
    share = np.concatenate([s for _, _, s in flat]) if flat else np.zeros(0)
    pole = np.concatenate([p["pole"] for p, _, _ in flat]) if flat else np.zeros(0, complex)
    real = np.concatenate([p["real"] for p, _, _ in flat]) if flat else np.zeros(0, bool)
    cluster_of = np.full(order.size, -1)
    n_orders = len(poles_by_order)
    # a pole first seen at order n is stable from n + 2 on: at most n_orders − 1 members
    needed = min(max(3, math.ceil(min_fraction * n_orders)), max(2, n_orders - 2))
    candidates = np.flatnonzero(stable & (share >= 0.1 * min_energy_share))
    # greedy clustering, strongest poles first
    clusters: list[dict[str, Any]] = []
    remaining = list(candidates[np.argsort(-share[candidates])])
    assigned = np.zeros(order.size, dtype=bool)
    for seed in remaining:
        if assigned[seed]:
            continue
        near = candidates[
            ~assigned[candidates]
            & (real[candidates] == real[seed])
            & (np.abs(fd[candidates] - fd[seed]) < 2 * tol_f * (5 if real[seed] else 1) * fd[seed])
            & (np.abs(zeta[candidates] - zeta[seed]) < 2 * tol_zeta * max(zeta[seed], 1e-3))
        ]
        # one pole per order: the one closest to the seed
        members = np.array(
            [
                near[order[near] == o][np.argmin(np.abs(fd[near[order[near] == o]] - fd[seed]))]
                for o in np.unique(order[near])
            ],
            dtype=int,
        )
        if members.size < needed:
            continue
        assigned[members] = True
        index = len(clusters)
        cluster_of[members] = index
        highest = members[np.argmax(order[members])]
        clusters.append(
            {
                "pole": pole[highest],
                "count": int(members.size),
                "index": index,
                "real": bool(real[seed]),
            }
        )
    return clusters, {
        "order": order,
        "fd": fd,
        "zeta": zeta,
        "stable": stable,
        "cluster": cluster_of,
        "real": real,
        "pole": pole,
    }


def _basis(time: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real basis ``[e^{σt}cos ωt, −e^{σt}sin ωt]`` per pole, ``(n_t, 2 n_poles)``."""
    growth = np.exp(np.outer(time, poles))
    return np.hstack([growth.real, growth.imag])


def _fit_residues(
    samples: np.ndarray,
    time: np.ndarray,
    poles: np.ndarray,
    fixed: np.ndarray,
    decays: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Least-squares complex residues ``R`` with ``y_c(t) ≈ Re Σ R_cm e^{s_m t}``.

    ``fixed`` poles (the anti-alias filter's) are part of the model; their residues are
    returned separately. ``decays`` are real poles (1/s), fitted with one real amplitude
    per channel (returned third).
    """
    total = float(np.sqrt(np.mean(samples**2)))
    everything = np.concatenate([poles, fixed])
    if everything.size == 0 and (decays is None or len(decays) == 0):
        empty = np.zeros((samples.shape[0], 0), dtype=complex)
        return empty, empty, np.zeros((samples.shape[0], 0)), 1.0
    decays = np.zeros(0) if decays is None else np.asarray(decays, dtype=float)
    basis = np.hstack([_basis(time, everything), np.exp(np.outer(time, decays))])
    coefficients, *_ = scipy.linalg.lstsq(basis, samples.T, lapack_driver="gelsy")
    n_all = everything.size
    # Re(R e^{st}) = Re R · Re e^{st} − Im R · Im e^{st}
    residues = (coefficients[:n_all] - 1j * coefficients[n_all : 2 * n_all]).T
    decay_amplitudes = coefficients[2 * n_all :].T  # (n_channels, n_decays)
    residual = samples.T - basis @ coefficients
    relative = float(np.sqrt(np.mean(residual**2)) / total) if total > 0 else 0.0
    return residues[:, : poles.size], residues[:, poles.size :], decay_amplitudes, relative


def _mode_energies(residues: np.ndarray, poles: np.ndarray, time: np.ndarray) -> np.ndarray:
    """Signal energy ``Σ_t Σ_c (Re R_cm e^{s_m t})²`` of each mode alone."""
    if poles.size == 0:
        return np.zeros(0)
    growth = np.exp(np.outer(time, poles))  # (n_t, n_modes)
    energies = np.empty(poles.size)
    for m in range(poles.size):
        contribution = np.real(np.outer(growth[:, m], residues[:, m]))
        energies[m] = float(np.sum(contribution**2))
    return energies


def _refine(
    samples: np.ndarray,
    time: np.ndarray,
    poles: np.ndarray,
    decays: np.ndarray,
    fixed: np.ndarray,
    checked: np.ndarray,
    tol_f: float,
    tol_zeta: float,
    max_damping: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Variable-projection least-squares refinement of the poles.

    Minimises ``‖Y − Φ(θ) Φ(θ)⁺ Y‖²`` (Golub & Pereyra), with the amplitudes eliminated and
    Kaufman's approximation of the Jacobian ``J_k = −P⊥ (∂Φ/∂θ_k) Φ⁺ Y``, ``P⊥`` the
    projector onto the complement of ``Φ``'s range. Parameters
    ``θ = [Re s_1 … Re s_n, Im s_1 … Im s_n, d_1 … d_m]`` (1/s, rad/s, 1/s): the
    oscillating poles and the real ``decays``. The ``fixed`` poles (the anti-alias
    filter's) stay in the basis unchanged. The refinement is accepted only if every
    ``checked`` pole stays within twice the stability tolerances of its ERA value and
    every pole stays stable (and the oscillating ones oscillating).

    Returns
    -------
    poles, decays, refined, std_fd, std_zeta
    """
    n, m = poles.size, decays.size
    targets = samples.T  # (n_t, n_channels)
    n_channels = targets.shape[1]
    cache: dict[str, Any] = {}
    fixed_basis = _basis(time, fixed) if fixed.size else np.zeros((time.size, 0))

    def project(params: np.ndarray) -> None:
        if cache.get("params") is not None and np.array_equal(cache["params"], params):
            return
        trial = params[:n] + 1j * params[n : 2 * n]
        exponent = np.outer(time, trial)
        # a growing trial pole must not overflow; such a solution is rejected below
        growth = np.exp(np.minimum(exponent.real, 300.0) + 1j * exponent.imag)
        real_growth = np.exp(np.minimum(np.outer(time, params[2 * n :]), 300.0))
        basis = np.hstack([growth.real, growth.imag, real_growth, fixed_basis])
        q, r = np.linalg.qr(basis)
        coefficients = np.linalg.lstsq(r, q.T @ targets, rcond=None)[0]
        cache.update(
            params=params.copy(),
            growth=growth,
            real_growth=real_growth,
            q=q,
            coefficients=coefficients,
            residual=targets - basis @ coefficients,
        )

    def residual(params: np.ndarray) -> np.ndarray:
        project(params)
        return cache["residual"].ravel()

    def jacobian(params: np.ndarray) -> np.ndarray:
        project(params)
        growth, q, c = cache["growth"], cache["q"], cache["coefficients"]
        t_growth = time[:, None] * growth  # ∂e^{st}/∂σ = t e^{st}; ∂/∂ω = j t e^{st}
        c_re, c_im = c[:n], c[n : 2 * n]  # (n, n_channels): weights of Re and Im e^{st}
        c_real = c[2 * n : 2 * n + m]  # weights of the real decays
        # basis columns Re g, Im g; ∂/∂σ: (Re tg, Im tg); ∂/∂ω: (−Im tg, Re tg)
        d_sigma = t_growth.real[:, :, None] * c_re[None] + t_growth.imag[:, :, None] * c_im[None]
        d_omega = -t_growth.imag[:, :, None] * c_re[None] + t_growth.real[:, :, None] * c_im[None]
        d_decay = (time[:, None] * cache["real_growth"])[:, :, None] * c_real[None]
        derivative = np.concatenate([d_sigma, d_omega, d_decay], axis=1)  # (n_t, p, n_ch)
        n_params = 2 * n + m
        stacked = derivative.reshape(time.size, n_params * n_channels)
        projected = stacked - q @ (q.T @ stacked)
        flat = -projected.reshape(time.size, n_params, n_channels).transpose(0, 2, 1)
        return flat.reshape(time.size * n_channels, n_params)

    start = np.concatenate([poles.real, poles.imag, decays])
    failed = (poles, decays, np.zeros(n, bool), np.full(n, math.nan), np.full(n, math.nan))
    try:
        solution = scipy.optimize.least_squares(
            residual,
            start,
            jac=jacobian,
            method="lm",
            x_scale=np.abs(start),
            xtol=1e-8,
            ftol=1e-10,
            max_nfev=20 * (2 * n + m + 1),
        )
    except (ValueError, np.linalg.LinAlgError):
        return failed
    candidate = solution.x[:n] + 1j * solution.x[n : 2 * n]
    new_decays = solution.x[2 * n :]
    accepted = bool(
        np.all(candidate.imag > 0) and np.all(candidate.real < 0) and np.all(new_decays < 0)
    )
    for k in np.flatnonzero(checked):
        _, fd_old, zeta_old = pole_to_modal(complex(poles[k]))
        _, fd_new, zeta_new = pole_to_modal(complex(candidate[k]))
        accepted &= (
            abs(fd_new - fd_old) <= 2 * tol_f * fd_old
            and abs(zeta_new - zeta_old) <= 2 * tol_zeta * max(zeta_old, 1e-3)
            and zeta_new < max_damping
        )
    if not accepted:
        # one rejected pole changes the fit of the others: keep all ERA poles instead
        return failed
    std_fd, std_zeta = _standard_deviations(solution, n, candidate)
    return candidate, new_decays, np.ones(n, dtype=bool), std_fd, std_zeta


def _standard_deviations(
    solution: scipy.optimize.OptimizeResult, n: int, poles: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Standard deviations of f_d (Hz) and ζ from the Gauss–Newton covariance."""
    jac = solution.jac
    dof = max(1, jac.shape[0] - jac.shape[1])
    variance = float(np.sum(solution.fun**2)) / dof
    try:
        covariance = np.linalg.pinv(jac.T @ jac) * variance
    except np.linalg.LinAlgError:
        return np.full(n, math.nan), np.full(n, math.nan)
    std_fd = np.empty(n)
    std_zeta = np.empty(n)
    for m in range(n):
        sigma, omega = poles[m].real, poles[m].imag
        magnitude = math.hypot(sigma, omega)
        block = covariance[np.ix_([m, n + m], [m, n + m])]
        std_fd[m] = math.sqrt(max(block[1, 1], 0.0)) / (2 * np.pi)
        # ζ = −σ/√(σ²+ω²): gradient wrt (σ, ω)
        gradient = np.array([-(omega**2) / magnitude**3, sigma * omega / magnitude**3])
        std_zeta[m] = math.sqrt(max(float(gradient @ block @ gradient), 0.0))
    return std_fd, std_zeta


def _channel_names(names: Sequence[str] | None, n_channels: int) -> list[str]:
    if names is None:
        return [f"ch{i + 1}" for i in range(n_channels)]
    names = [str(n) for n in names]
    if len(names) != n_channels:
        raise InputError(f"{len(names)} names for {n_channels} channels", field="channels")
    return names


def _check_band(fmin_hz: float, fmax_hz: float, rate: float) -> None:
    if not (math.isfinite(fmin_hz) and math.isfinite(fmax_hz) and 0 <= fmin_hz < fmax_hz):
        raise InputError(
            f"need 0 ≤ fmin_hz < fmax_hz, got {fmin_hz!r}–{fmax_hz!r} Hz", field="fmax_hz"
        )
    if fmax_hz > 0.4 * rate:
        raise InputError(
            f"fmax_hz = {fmax_hz:g} Hz is above 0.4 × the sampling rate ({rate:g} Hz)",
            field="fmax_hz",
        )


def _as_channels(data: ArrayLike) -> np.ndarray:
    return as_channels(data, min_samples=16)


_positive = positive
