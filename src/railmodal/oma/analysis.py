"""Operational modal analysis pipelines: record in, :class:`~railmodal.modal.ModeSet` out.

``operational_modal_analysis`` runs one of three methods on a multi-channel acceleration
record (a numpy array ``(n_channels, n_samples)`` or a :class:`~railmodal.recording.Recording`):

* ``"polymax"`` — correlations with the references → positive power spectra (exponential
  window) → PolyMAX poles for all orders → stabilization → automatic (or manual) selection
  → LSFD shapes on all channels.
* ``"ssi"`` — correlations → covariance-driven SSI for all orders → stabilization →
  selection; shapes from the identified observation matrix.
* ``"fdd"`` — Welch spectral matrix → FDD peaks → EFDD frequency and damping.

The fitting band extends ``band_extension`` (2.3×) above the highest frequency of interest
and below the lowest by the same factor, so that modes near the edges of the band of interest
are not biased (on the six-mode benchmark a 1.5× extension left +0.2 … +0.4 % on the top two
modes; 2.3× removed it); modes are reported only inside ``[fmin_hz, fmax_hz]``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import Mode, ModeSet, mac_matrix
from railmodal.oma.defaults import RECORD_PER_LAG_SPAN, plan_record
from railmodal.oma.polymax import polymax_poles
from railmodal.oma.references import independent_references
from railmodal.oma.selection import Selection, SelectionSettings, select_modes, select_near
from railmodal.oma.shapes import lsfd_shapes, normalize_shape, shape_indicators
from railmodal.oma.significance import (
    SignificanceSettings,
    frequency_drift,
    harmonic_kurtosis,
    mode_significance,
    noise_edge_db,
)
from railmodal.oma.stabilization import (
    StabilizationCriteria,
    StabilizationDiagram,
    stabilization_diagram,
)
from railmodal.progress import ProgressCallback, report
from railmodal.recording import Recording
from railmodal.signal.spectra import (
    CrossSpectra,
    correlation_functions,
    positive_power_spectra,
    welch_cross_spectra,
)

Method = Literal["polymax", "ssi", "fdd"]

FDD_FLOOR_SPAN_DB = 20.0
"""FDD scales the channels to a unit noise floor when their floors span more than this (dB,
10× in amplitude: one channel loud everywhere, e.g. a light local mass or another unit)."""

OVERLAP_EFFICIENCY = 0.947
"""Effective averages per segment of a Hann-windowed Welch estimate with 50 % overlap
(``1 / (1 + 2 ρ²)``, ``ρ = 0.167`` the correlation of adjacent segments)."""


@dataclass(frozen=True)
class OmaSettings:
    """Settings of :func:`operational_modal_analysis` (defaults derived from each record).

    Parameters
    ----------
    method : {"polymax", "ssi", "fdd"}
        Identification method.
    fmin_hz, fmax_hz : float, optional
        Band of interest in Hz (default 0 … 0.4 · sample rate).
    max_order : int
        Highest PolyMAX model order (matrix-polynomial degree, 1–150); the state dimension
        at order ``n`` is ``n · n_references``. SSI uses ``ssi_max_states`` instead.
    references : sequence of int or str, optional
        Reference channels (rows or names); chosen automatically when omitted.
    n_references : int
        Number of references chosen automatically.
    n_lags : int, optional
        Correlation lags at the analysis rate (default from the record, see
        :func:`railmodal.oma.defaults.plan_record`: 30 periods of the design frequency, at
        most 1/20 of the record).
    window_end : float
        Exponential window value at the last lag (PolyMAX half spectra), dimensionless (0–1).
    band_extension : float
        Fitting band = ``[fmin / band_extension, fmax · band_extension]`` (capped at 0.9 ·
        Nyquist); a dimensionless factor ≥ 1.
    fit_band_hz : tuple of float, optional
        Explicit fitting band in Hz (overrides ``band_extension``).
    selection_max_order : int, optional
        Pick modes from orders up to this one only (default ``None``: all orders).
    ssi_block_rows : int, optional
        Block rows of the SSI Hankel matrix (default: one period of the design frequency).
    ssi_max_states : int
        Highest SSI model order (state dimension; capped by the Hankel size).
    fdd_segment_s : float, optional
        Welch segment length for FDD in s (default: 60 periods of the design frequency, at
        least 12 segments in the record).
    decimate : bool
        Decimate the record so that the fitting band fills ≤ 80 % of the new Nyquist
        frequency (see :func:`railmodal.oma.defaults.plan_record`).
    n_subrecords : int
        The record is also cut into this many sub-records (fewer if a sub-record would be
        shorter than 20 lag spans; 0 or 1: not done), each analysed at one model order, to
        give the spread of every mode across sub-records.
    frequencies_hz : sequence of float, optional
        Manual selection: approximate frequencies of the wanted modes (Hz).
    criteria : StabilizationCriteria
        Stabilization thresholds and hard criteria.
    selection : SelectionSettings
        Clustering settings (``max_order`` is taken from ``selection_max_order``).
    significance : SignificanceSettings
        Noise-floor margin and harmonic kurtosis limit applied to every automatically
        selected mode (:mod:`railmodal.oma.significance`).
    refine : bool
        Refine the selected poles (PolyMAX and SSI) by the ML-weighted output-error fit of
        :mod:`railmodal.oma.refine`; each mode's ``extra`` then also holds the unrefined
        values and the Jacobian standard deviations. Off by default: on the corpus it
        improved frequencies but not damping (see ``docs/oma.md``).
    """

    method: Method = "polymax"
    fmin_hz: float | None = None
    fmax_hz: float | None = None
    max_order: int = 64
    references: Sequence[int | str] | None = None
    n_references: int = 3
    n_lags: int | None = None
    window_end: float = 0.05
    band_extension: float = 2.3
    fit_band_hz: tuple[float, float] | None = None
    selection_max_order: int | None = None
    ssi_block_rows: int | None = None
    ssi_max_states: int = 80
    fdd_segment_s: float | None = None
    decimate: bool = True
    n_subrecords: int = 4
    frequencies_hz: Sequence[float] | None = None
    criteria: StabilizationCriteria = field(default_factory=StabilizationCriteria)
    selection: SelectionSettings = field(default_factory=SelectionSettings)
    significance: SignificanceSettings = field(default_factory=SignificanceSettings)
    refine: bool = False

    def to_dict(self) -> dict[str, Any]:
        """Return the settings as a JSON-ready dict.

        Returns
        -------
        dict
            One entry per field, in the units of the field (Hz, s, dimensionless);
            ``references`` as a list (or None when chosen automatically).
        """
        out = asdict(self)
        out["references"] = None if self.references is None else list(self.references)
        return out


@dataclass(frozen=True)
class OmaResult:
    """Result of an operational modal analysis.

    Parameters
    ----------
    modes : ModeSet
        Identified modes (sorted by frequency); ``extra`` holds ``frequency_std_hz``,
        ``damping_std``, ``mpc``, ``mpd``, ``complexity``, ``n_orders``.
    diagram : StabilizationDiagram or None
        Stabilization diagram (None for FDD).
    selection : Selection or None
        Clusters behind the modes, with flagged harmonics.
    references : tuple of int
        Reference channel rows used.
    spectra : CrossSpectra or None
        The spectra the method fitted (half spectra for PolyMAX, Welch for FDD).
    settings : OmaSettings
        The settings used (with the resolved band and references).
    """

    modes: ModeSet
    diagram: StabilizationDiagram | None
    selection: Selection | None
    references: tuple[int, ...]
    spectra: CrossSpectra | None
    settings: OmaSettings

    def to_dict(self) -> dict[str, Any]:
        """Return the result as a JSON-ready dict.

        Returns
        -------
        dict
            ``ModeSet.to_dict(shape_layout="list")`` (frequencies in Hz, damping ratios
            dimensionless) plus ``channels``, ``method``, ``settings`` (see
            :meth:`OmaSettings.to_dict`), ``reference_channels`` (names) and
            ``harmonics_hz`` (frequencies in Hz of the flagged harmonics).
        """
        document = self.modes.to_dict(shape_layout="list")
        document["channels"] = list(self.modes.coordinates)
        document["method"] = self.settings.method
        document["settings"] = self.settings.to_dict()
        document["reference_channels"] = [self.modes.coordinates[i] for i in self.references]
        document["harmonics_hz"] = (
            [h.frequency_hz for h in self.selection.harmonics] if self.selection else []
        )
        return document

    def to_json(self, path: str | os.PathLike[str] | None = None) -> str:
        """Return the :meth:`to_dict` document as JSON text, and write it to a file if asked.

        Parameters
        ----------
        path : str or os.PathLike, optional
            File to write the JSON text to (atomically: a temporary file renamed over it).

        Returns
        -------
        str
            The JSON text.
        """
        from railmodal.io.results import json_text, write_json

        if path is not None:
            write_json(path, self.to_dict())
        return json_text(self.to_dict())

    def to_dataframe(self) -> Any:
        """Return the modes as a :class:`pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            One row per mode, as :meth:`railmodal.modal.ModeSet.to_dataframe` gives it
            (frequencies in Hz, damping ratios dimensionless).
        """
        return self.modes.to_dataframe()

    def plot_stabilization(
        self, path: str | os.PathLike[str], title: str = "Stabilization diagram"
    ) -> None:
        """Write the stabilization diagram with the selected modes to a PNG file.

        The frequency axis spans the analysed band (``settings.fmin_hz``–``fmax_hz``, Hz).
        Delegates to :func:`railmodal.plots.stabilization.plot_stabilization`.

        Parameters
        ----------
        path : str or os.PathLike
            PNG file to write.
        title : str
            Title of the figure.

        Raises
        ------
        InputError
            The method has no diagram (FDD).
        """
        if self.diagram is None:
            raise InputError("FDD has no stabilization diagram; use polymax or ssi", field="method")
        from railmodal.plots.stabilization import plot_stabilization

        plot_stabilization(
            self.diagram,
            path,
            self.selection,
            title=title,
            fmin_hz=self.settings.fmin_hz,
            fmax_hz=self.settings.fmax_hz,
        )


def _unpack(
    record: Recording | np.ndarray,
    sample_rate_hz: float | None,
    channel_names: Sequence[str] | None,
) -> tuple[np.ndarray, float, list[str]]:
    if isinstance(record, Recording):
        return record.data, record.sample_rate_hz, record.channel_names
    if sample_rate_hz is None:
        raise InputError("a sample rate is needed for a bare array", field="sample_rate_hz")
    data = np.asarray(record, dtype=float)
    if data.ndim != 2:
        raise InputError("expected samples as (channels × samples)", field="data")
    names = list(channel_names) if channel_names else [f"ch{i + 1}" for i in range(len(data))]
    if len(names) != data.shape[0]:
        raise InputError(f"{len(names)} names for {data.shape[0]} channels", field="channels")
    return data, float(sample_rate_hz), names


def _resolve_references(refs: Sequence[int | str] | None, names: list[str]) -> tuple[int, ...]:
    rows = []
    for item in refs or ():
        if isinstance(item, int | np.integer):
            if not 0 <= int(item) < len(names):
                raise InputError(
                    f"reference index {item} outside 0..{len(names) - 1}", field="references"
                )
            rows.append(int(item))
        elif item in names:
            rows.append(names.index(item))
        elif isinstance(item, str) and item.isdigit() and int(item) < len(names):
            rows.append(int(item))
        else:
            raise InputError(f"no channel named {item!r}", field="references")
    return tuple(rows)


def operational_modal_analysis(
    record: Recording | np.ndarray,
    sample_rate_hz: float | None = None,
    settings: OmaSettings | None = None,
    channel_names: Sequence[str] | None = None,
    progress: ProgressCallback | None = None,
) -> OmaResult:
    """Identify modes from output-only accelerations.

    Parameters
    ----------
    record : Recording or numpy.ndarray
        Accelerations ``(n_channels, n_samples)`` (any consistent unit, e.g. m/s²).
    sample_rate_hz : float, optional
        Sampling rate in Hz (taken from the Recording when given one).
    settings : OmaSettings, optional
        Method and settings.
    channel_names : sequence of str, optional
        Names for a bare array's channels.
    progress : ProgressCallback, optional
        Progress hook.

    Returns
    -------
    OmaResult
        The identified modes (undamped natural frequencies in Hz, ascending; damping
        ratios dimensionless; complex shapes over all channels, largest entry 1), the
        stabilization diagram and selection (None for FDD), the reference rows, the fitted
        spectra and the settings with the resolved band and references.

    Examples
    --------
    Two unit masses (kg) with stiffness ``K`` (N/m) and stiffness-proportional damping
    ``C = 8·10⁻⁴ s · K``, so that ``|s| / 2π`` of each mode is exactly the undamped natural
    frequency ``sqrt(eig K) / 2π`` (6.036 and 11.869 Hz; damping ratios 1.5 % and 3.0 %).
    Independent white forces (N) on both masses, held over each sample, are passed through
    the exact discrete-time solution ``x[k+1] = e^{A Δt} x[k] + A⁻¹(e^{A Δt} − I) B f[k]``
    at 64 Hz; the first 20 s are dropped (transients decay to about 10⁻⁵) and the last 60 s of
    accelerations (m/s²) are analysed. PolyMAX finds both frequencies within 1 % (this
    realisation: 0.2 % and 0.5 %; the random error of a 60 s record is a few tenths of a
    percent):

    >>> import numpy as np
    >>> from railmodal.oma import OmaSettings, operational_modal_analysis
    >>> stiffness = np.array([[4000.0, -2000.0], [-2000.0, 3000.0]])
    >>> truth_hz = np.sqrt(np.linalg.eigvalsh(stiffness)) / (2 * np.pi)
    >>> fs = 64.0
    >>> a_c = np.block([[np.zeros((2, 2)), np.eye(2)], [-stiffness, -8e-4 * stiffness]])
    >>> values, vectors = np.linalg.eig(a_c)
    >>> a_d = ((vectors * np.exp(values / fs)) @ np.linalg.inv(vectors)).real
    >>> b_d = np.linalg.solve(a_c, (a_d - np.eye(4)) @ np.vstack([np.zeros((2, 2)), np.eye(2)]))
    >>> state, accelerations = np.zeros(4), []
    >>> for force in np.random.default_rng(1).standard_normal((round(80 * fs), 2)):
    ...     accelerations.append(a_c[2:] @ state + force)
    ...     state = a_d @ state + b_d @ force
    >>> record = np.array(accelerations[round(20 * fs) :]).T
    >>> settings = OmaSettings(method="polymax", fmin_hz=2.0, fmax_hz=20.0, n_references=2)
    >>> result = operational_modal_analysis(record, fs, settings)
    >>> found_hz = np.array([mode.frequency_hz for mode in result.modes])
    >>> np.round(truth_hz, 3).tolist()
    [6.036, 11.869]
    >>> len(found_hz)
    2
    >>> bool(np.all(np.abs(found_hz - truth_hz) <= 0.01 * truth_hz))
    True
    """
    settings = settings or OmaSettings()
    data, fs_record, names = _unpack(record, sample_rate_hz, channel_names)
    fmin, fmax = _check_band(settings, fs_record)
    if not np.all(np.isfinite(data)):
        raise InputError("record holds NaN or infinite samples", field="data")
    deviation = data.std(axis=1)
    live = deviation > 1e-9 * max(float(deviation.max()), np.finfo(float).tiny)
    if not np.any(deviation > 0):
        raise InputError(
            "every channel is constant: there is no vibration to analyse", field="data"
        )
    live_rows = np.flatnonzero(live)
    n_live = live_rows.size
    if settings.references is None and not 1 <= settings.n_references <= n_live:
        raise InputError(
            f"{settings.n_references} references asked for, the record has "
            f"{len(names)} channels ({n_live} not constant)",
            field="n_references",
        )
    plan = plan_record(
        data.shape[1],
        fs_record,
        fmin,
        fmax,
        settings.band_extension,
        settings.n_lags,
        settings.decimate,
    )
    data = data[live_rows]
    if plan.decimation > 1:
        from scipy import signal as sp_signal  # lazy: scipy.signal costs ~1 s to import

        data = sp_signal.decimate(data, plan.decimation, ftype="fir", axis=1, zero_phase=True)
    data = data - data.mean(axis=1, keepdims=True)
    fs = plan.sample_rate_hz
    nyquist = fs / 2
    fit_lo = fmin / settings.band_extension
    fit_hi = min(fmax * settings.band_extension, 0.9 * nyquist)
    if settings.fit_band_hz is not None:
        fit_lo, fit_hi = (float(v) for v in settings.fit_band_hz)
        if not 0 <= fit_lo < fit_hi <= nyquist:
            raise InputError(f"must satisfy 0 ≤ low < high ≤ {nyquist:g} Hz", field="fit_band_hz")
    refs_full = _resolve_references(settings.references, names)
    for row in refs_full:
        if not live[row]:
            raise InputError(f"reference channel {names[row]!r} is constant", field="references")
    to_live = {int(r): i for i, r in enumerate(live_rows)}
    refs = tuple(to_live[r] for r in refs_full)
    segment_s = settings.fdd_segment_s or plan.fdd_segment_s
    segment = min(data.shape[1], max(64, round(segment_s * fs)))
    # the noise-floor test needs ≥ 4 effective averages per channel (see significance)
    sig_segment = min(segment, max(64, int(data.shape[1] * 2 * OVERLAP_EFFICIENCY / (4 * n_live))))
    welch = None
    if settings.method == "fdd" or sig_segment == segment:
        welch = welch_cross_spectra(data, fs, segment, fmax_hz=fit_hi, progress=progress)
    sig_welch = (
        welch
        if sig_segment == segment and welch is not None
        else welch_cross_spectra(data, fs, sig_segment, fmax_hz=fit_hi)
    )
    n_averages = OVERLAP_EFFICIENCY * sig_welch.n_averages
    if settings.method != "fdd" and not refs:
        # a coarse spectrum suffices to see which channels carry which peaks
        ref_segment = min(data.shape[1], max(64, round(plan.reference_segment_s * fs)))
        coarse = welch_cross_spectra(
            data, fs, ref_segment, fmax_hz=fmax, fmin_hz=fmin, progress=progress
        )
        refs = independent_references(coarse, min(settings.n_references, n_live), fmin, fmax)
    refs_full = tuple(int(live_rows[r]) for r in refs)
    resolved = OmaSettings(
        **{**settings.__dict__, "fmin_hz": fmin, "fmax_hz": fmax, "references": list(refs_full)}
    )
    base_meta: dict[str, Any] = {
        "method": settings.method,
        "decimation": plan.decimation,
        "analysis_rate_hz": fs,
        "design_frequency_hz": plan.design_frequency_hz,
        "constant_channels": [names[i] for i in np.flatnonzero(~live)],
    }
    if settings.method == "fdd":
        assert welch is not None
        needed = 12 * 8 / plan.design_frequency_hz
        if segment_s * plan.design_frequency_hz < 8 and settings.fdd_segment_s is None:
            raise InputError(
                f"record of {data.shape[1] / fs:.3g} s is too short for FDD from "
                f"{plan.design_frequency_hz:.3g} Hz: needs ≥ {needed:.3g} s (12 segments of "
                "8 periods); raise --fmin, give a longer record or use polymax/ssi",
                field="record",
            )
        # when the channels' noise floors span more than FDD_FLOOR_SPAN_DB, one loud
        # channel (a light local mass, another unit) would own the first singular value at
        # every line: the channels are then scaled to a unit noise floor (shapes scaled
        # back); otherwise the raw matrix, where weak channels add little noise
        floor = np.percentile(np.real(np.einsum("fii->fi", welch.values)), 10, axis=0)
        floor = np.where(floor > 0, floor, max(float(floor.max()), 1e-300))
        span_db = 10 * np.log10(floor.max() / floor.min())
        scale = 1.0 / np.sqrt(floor) if span_db > FDD_FLOOR_SPAN_DB else np.ones(n_live)
        scaled = replace(welch, values=welch.values * scale[None, :, None] * scale[None, None, :])
        from railmodal.oma.fdd import efdd_modes  # lazy: only the FDD method needs it

        found = [
            Mode(m.frequency_hz, m.damping_ratio, normalize_shape(m.shape / scale), extra=m.extra)
            for m in efdd_modes(scaled, fmin, fmax, frequencies_hz=settings.frequencies_hz)
        ]
        screen = _screen(
            [(m.frequency_hz, m.damping_ratio, m.shape) for m in found],
            data,
            fs,
            sig_welch,
            n_averages,
            settings,
        )
        harmonics_fdd = [
            m.frequency_hz for m, v in zip(found, screen, strict=True) if v["verdict"] == "harmonic"
        ]
        noise_fdd = [
            m.frequency_hz for m, v in zip(found, screen, strict=True) if v["verdict"] == "noise"
        ]
        keep = [settings.frequencies_hz is not None or v["verdict"] == "mode" for v in screen]
        kept_fdd = [(m, v) for m, k, v in zip(found, keep, screen, strict=True) if k]
        modes = [
            Mode(
                m.frequency_hz,
                m.damping_ratio,
                _expand(m.shape, live_rows, len(names)),
                extra={"frequency_std_hz": None, "damping_std": None, **m.extra, **v},
            )
            for m, v in kept_fdd
        ]  # EFDD gives no spread over model orders: the keys are kept, as null
        base_meta.update(
            {
                "fdd_segment_s": segment / fs,
                "harmonics_hz": harmonics_fdd,
                "below_noise_floor_hz": noise_fdd,
                "noise_edge_db": noise_edge_db(n_live, n_averages),
            }
        )
        modeset = ModeSet(
            tuple(modes), tuple(names), source="fdd", metadata={**base_meta, "method": "efdd"}
        )
        return OmaResult(modeset, None, None, refs_full, welch, resolved)

    n_lags = plan.n_lags
    block_rows = settings.ssi_block_rows or plan.ssi_block_rows
    if settings.method == "ssi":
        n_lags = max(n_lags, 2 * block_rows + 1)
        if 2 * n_lags > data.shape[1]:
            raise InputError(
                f"{block_rows} block rows need {2 * block_rows + 1} lags, more "
                f"than the record of {data.shape[1]} samples allows",
                field="ssi_block_rows",
            )
    correlations = correlation_functions(data, fs, n_lags, refs, progress=progress)
    spectra = positive_power_spectra(correlations, settings.window_end)
    if settings.method == "polymax":
        # the order cannot exceed what the lines of the fitting band determine
        n_lines = int(
            np.sum((spectra.frequencies_hz >= fit_lo) & (spectra.frequencies_hz <= fit_hi))
        )
        max_order = min(settings.max_order, max(1, n_lines // (2 * len(refs))))
        poles = polymax_poles(spectra, max_order, fit_lo, fit_hi, progress=progress)
    elif settings.method == "ssi":
        max_states = min(settings.ssi_max_states, len(refs) * block_rows)
        from railmodal.oma.ssi import ssi_cov_poles  # lazy: imports scipy.linalg

        poles = ssi_cov_poles(
            correlations, block_rows, max_states, fit_lo, fit_hi, progress=progress
        )
    else:
        raise InputError(f"unknown method {settings.method!r} (polymax, ssi, fdd)", field="method")
    spectrum_f = spectra.band(fit_lo, fit_hi).frequencies_hz
    spectrum = spectra.band(fit_lo, fit_hi).spectrum_sum()
    diagram = stabilization_diagram(poles, settings.criteria, spectrum_f, spectrum)
    report(progress, "selection", 0, 1)
    if settings.frequencies_hz:
        selection = select_near(diagram, settings.frequencies_hz)
    else:
        sel_settings = SelectionSettings(
            **{**settings.selection.__dict__, "max_order": settings.selection_max_order}
        )
        selection = select_modes(diagram, sel_settings, fmin, fmax)
    report(progress, "selection", 1, 1)
    screen = _screen(
        [(m.frequency_hz, m.damping_ratio, m.shape) for m in selection.modes],
        data,
        fs,
        sig_welch,
        n_averages,
        settings,
    )
    if not settings.frequencies_hz:  # a manual selection is the user's call: screened only
        kept = tuple(
            m for m, v in zip(selection.modes, screen, strict=True) if v["verdict"] == "mode"
        )
        moved = tuple(
            m for m, v in zip(selection.modes, screen, strict=True) if v["verdict"] == "harmonic"
        )
        noise_hz = [
            m.frequency_hz
            for m, v in zip(selection.modes, screen, strict=True)
            if v["verdict"] == "noise"
        ]
        screen = [v for v in screen if v["verdict"] == "mode"]
        selection = Selection(
            kept,
            tuple(sorted(selection.harmonics + moved, key=lambda m: m.frequency_hz)),
            selection.settings,
        )
    else:
        noise_hz = []
    if settings.method == "polymax" and selection.modes:
        band_lo = max(fit_lo, 0.8 * min(m.frequency_hz for m in selection.modes))
        band_hi = min(fit_hi, 1.2 * max(m.frequency_hz for m in selection.modes))
        fit = lsfd_shapes(
            spectra,
            [m.pole for m in selection.modes],
            np.array([m.participation for m in selection.modes]),
            band_lo,
            band_hi,
        )
        shapes = [fit.shapes[:, i] for i in range(len(selection.modes))]
        metadata: dict[str, Any] = {"lsfd_relative_residual": fit.relative_residual}
    else:
        shapes = [normalize_shape(m.shape) for m in selection.modes]
        metadata = {}
    spread = _subrecord_spread(
        data, fs, n_lags, refs, settings, selection, diagram, fit_lo, fit_hi, block_rows
    )
    values = [(m.frequency_hz, m.damping_ratio) for m in selection.modes]
    refined_extra: list[dict[str, Any]] = [{} for _ in selection.modes]
    if settings.refine and selection.modes:
        from railmodal.oma.refine import refine_selected

        refined, refined_extra = refine_selected(
            spectra,
            [m.pole for m in selection.modes],
            [h.pole for h in selection.harmonics],
            (fit_lo, fit_hi),
            n_lags,
            sig_welch,
        )
        values = [
            (float(f), float(z))
            for f, z in zip(refined.frequencies_hz, refined.damping_ratios, strict=True)
        ]
    modes = []
    for selected, shape, verdict, sub, (f_hz, zeta), ref in zip(
        selection.modes, shapes, screen, spread, values, refined_extra, strict=True
    ):
        extra = {
            "frequency_std_hz": selected.frequency_std_hz,
            "damping_std": selected.damping_std,
            **shape_indicators(shape),
            "n_orders": selected.n_orders,
            **sub,
            **verdict,
            **ref,
        }
        modes.append(Mode(f_hz, zeta, _expand(shape, live_rows, len(names)), extra=extra))
    metadata.update(
        {
            **base_meta,
            "fit_band_hz": [fit_lo, fit_hi],
            "window_decay_per_s": spectra.window_decay_per_s,
            "n_lags": n_lags,
            "lag_span_s": n_lags / fs,
            "below_noise_floor_hz": noise_hz,
            "noise_edge_db": noise_edge_db(n_live, n_averages),
        }
    )
    if settings.method == "ssi":
        metadata["ssi_block_rows"] = block_rows
    modeset = ModeSet(tuple(modes), tuple(names), source=settings.method, metadata=metadata)
    return OmaResult(modeset, diagram, selection, refs_full, spectra, resolved)


def _subrecord_spread(
    data: np.ndarray,
    sample_rate_hz: float,
    n_lags: int,
    refs: tuple[int, ...],
    settings: OmaSettings,
    selection: Selection,
    diagram: StabilizationDiagram,
    fit_lo: float,
    fit_hi: float,
    block_rows: int,
) -> list[dict[str, Any]]:
    """Spread of each selected mode over sub-records, each analysed at one model order.

    The order is the median order of the selected clusters' poles. In each sub-record the
    pole nearest each mode (within ``max(2 ζ, 1 %)`` in frequency, shape MAC ≥ 0.8) is taken;
    ``frequency_std_subrecords_hz`` and ``damping_std_subrecords`` are the standard
    deviations of those estimates (the full record's standard error is about this divided
    by ``√n_subrecords``).
    """
    empty: dict[str, float | int | None] = {
        "frequency_std_subrecords_hz": None,
        "damping_std_subrecords": None,
        "n_subrecords": 0,
    }
    if not selection.modes:
        return []
    n_sub = min(int(settings.n_subrecords), int(data.shape[1] // (RECORD_PER_LAG_SPAN * n_lags)))
    if n_sub < 2:
        return [dict(empty) for _ in selection.modes]
    members = np.concatenate([m.members for m in selection.modes])
    order = int(np.median(diagram.poles.orders[members]))
    if settings.method == "ssi":
        order += order % 2
    length = data.shape[1] // n_sub
    estimates: list[list[tuple[float, float]]] = [[] for _ in selection.modes]
    for k in range(n_sub):
        part = data[:, k * length : (k + 1) * length]
        corr = correlation_functions(part, sample_rate_hz, n_lags, refs)
        if settings.method == "polymax":
            spectra = positive_power_spectra(corr, settings.window_end)
            poles = polymax_poles(spectra, order, fit_lo, fit_hi, min_order=order)
        else:
            states = min(order, len(refs) * block_rows)
            from railmodal.oma.ssi import ssi_cov_poles

            poles = ssi_cov_poles(corr, block_rows, states, fit_lo, fit_hi, min_states=states)
        if poles.poles.size == 0:
            continue
        freqs, damps = poles.frequencies_hz, poles.damping_ratios
        for i, mode in enumerate(selection.modes):
            near = np.flatnonzero(
                np.abs(freqs - mode.frequency_hz)
                <= max(2 * mode.damping_ratio, 0.01) * mode.frequency_hz
            )
            if near.size == 0:
                continue
            macs = mac_matrix(poles.shapes[near].T, mode.shape)[:, 0]
            good = near[macs >= 0.8]
            if good.size == 0:
                continue
            best = good[np.argmin(np.abs(freqs[good] - mode.frequency_hz))]
            estimates[i].append((float(freqs[best]), float(damps[best])))
    out = []
    for values in estimates:
        if len(values) < 2:
            out.append(dict(empty))
            continue
        arr = np.array(values)
        out.append(
            {
                "frequency_std_subrecords_hz": float(np.std(arr[:, 0], ddof=1)),
                "damping_std_subrecords": float(np.std(arr[:, 1], ddof=1)),
                "n_subrecords": len(values),
            }
        )
    return out


def _screen(
    candidates: list[tuple[float, float, np.ndarray]],
    data: np.ndarray,
    sample_rate_hz: float,
    welch: CrossSpectra,
    n_averages: float,
    settings: OmaSettings,
) -> list[dict[str, Any]]:
    """Significance (dB) and harmonic kurtosis of each candidate, and the verdict.

    ``verdict`` is ``"mode"``, ``"noise"`` (not above the noise floor, see
    :mod:`railmodal.oma.significance`) or ``"harmonic"`` (near-constant envelope).
    """
    if not candidates:
        return []
    freqs = np.array([c[0] for c in candidates])
    damps = np.array([c[1] for c in candidates])
    significance = mode_significance(welch, freqs, damps)
    needed = noise_edge_db(data.shape[0], n_averages) + settings.significance.margin_db
    out = []
    for (f, z, shape), sig in zip(candidates, significance, strict=True):
        kurt = harmonic_kurtosis(data, sample_rate_hz, shape, f, z)
        drift, corr, half = frequency_drift(
            data, sample_rate_hz, shape, f, z, settings.significance.n_windows
        )
        drifting = (
            math.isfinite(corr)
            and abs(corr) >= settings.significance.drift_min_correlation
            and abs(drift) > 0.5 * half
        )
        if not sig >= needed:
            verdict = "noise"
        elif (
            math.isfinite(kurt) and kurt < settings.significance.harmonic_max_kurtosis
        ) or drifting:
            verdict = "harmonic"
        else:
            verdict = "mode"
        out.append(
            {
                "significance_db": float(sig) if math.isfinite(sig) else None,
                "kurtosis": kurt if math.isfinite(kurt) else None,
                "drift_hz": drift,
                "verdict": verdict,
            }
        )
    return out


def _expand(shape: np.ndarray, rows: np.ndarray, n_channels: int) -> np.ndarray:
    """Shape over the live channels → shape over all channels (0 on constant channels)."""
    full = np.zeros(n_channels, dtype=complex)
    full[rows] = shape
    return full


def _check_band(settings: OmaSettings, sample_rate_hz: float) -> tuple[float, float]:
    """Resolved ``(fmin, fmax)`` in Hz; each bad bound is blamed by name."""
    nyquist = sample_rate_hz / 2
    fmin = 0.0 if settings.fmin_hz is None else float(settings.fmin_hz)
    fmax = 0.4 * sample_rate_hz if settings.fmax_hz is None else float(settings.fmax_hz)
    if not (math.isfinite(fmin) and fmin >= 0):
        raise InputError(f"must be ≥ 0 Hz, got {fmin:g} Hz", field="fmin_hz")
    if not (math.isfinite(fmax) and 0 < fmax <= nyquist):
        raise InputError(
            f"must be within 0 … {nyquist:g} Hz (Nyquist), got {fmax:g} Hz", field="fmax_hz"
        )
    if fmin >= fmax:
        raise InputError(f"must be below fmax = {fmax:g} Hz, got {fmin:g} Hz", field="fmin_hz")
    return fmin, fmax
