"""Quality gates before an identification: which channels can be used, and whether the
record can support an answer at all.

:func:`gate_channels` runs the recording checks (:mod:`railmodal.checks`) plus two checks
across channels and decides per channel:

==================  ========  ===========================================================
finding             action    rule
==================  ========  ===========================================================
``non_finite``      excluded  any NaN or ±Inf sample
``zero_variance``   excluded  every sample equal (dead or disconnected)
``clipping``        excluded  more than ``max_clipped_fraction`` (0.5 %) of the samples
                              in flat tops at the range limits; fewer: warning
``spikes``          warning   samples more than ``spike_threshold`` (12) local scales
                              (1.4826 × median |first difference| of their block) from
                              the median of their five-sample neighbourhood
``duplicate``       excluded  a channel whose samples equal another's (the first is kept)
``dropout``         warning   runs of identical values (from the checks)
``too_short``       refused   fewer than ``min_cycles`` (1) periods of the lowest
                              frequency of interest, or fewer than 64 samples
==================  ========  ===========================================================

:func:`gate_channels` raises :class:`~railmodal.errors.InputError` (one line) when no
channel is left. :func:`decay_test` tells a free decay from stationary noise: the band
energy of consecutive segments must fall significantly over the window (one-sided t-test
on the slope of the log energy). A white-noise or constant record therefore never yields
"modes" from :func:`railmodal.identify.free_decay.identify_free_decay`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railmodal.checks import check_recording
from railmodal.errors import InputError
from railmodal.recording import Recording

_LABELS = {
    "non_finite": "NaN/Inf samples",
    "zero_variance": "constant (dead or disconnected)",
    "clipping": "clipped",
    "duplicate": "duplicate of another channel",
}

MIN_SAMPLES = 64
"""Fewest samples of a record that an identification is attempted on."""


@dataclass(frozen=True)
class QualityFinding:
    """One finding of :func:`gate_channels`.

    Attributes
    ----------
    kind : str
        See the module table.
    channel : str
        Channel concerned (``""`` for the whole record).
    message : str
        What was found, with counts.
    excluded : bool
        True if the channel is left out of the identification.
    """

    kind: str
    channel: str
    message: str
    excluded: bool

    def line(self) -> str:
        """Return the finding as one line for the console.

        Returns
        -------
        str
            ``channel: message — excluded`` (without the parts that do not apply).
        """
        action = " — excluded" if self.excluded else ""
        where = f"{self.channel}: " if self.channel else ""
        return f"{where}{self.message}{action}"


@dataclass(frozen=True)
class QualityGate:
    """Outcome of :func:`gate_channels`.

    Attributes
    ----------
    usable : tuple of str
        Channels left for the identification, in recording order.
    findings : tuple of QualityFinding
        Everything found, excluded channels first.
    """

    usable: tuple[str, ...]
    findings: tuple[QualityFinding, ...]

    @property
    def excluded(self) -> tuple[str, ...]:
        """Channels left out."""
        return tuple(dict.fromkeys(f.channel for f in self.findings if f.excluded))


def spike_count(values: np.ndarray, threshold: float = 12.0, block: int = 64) -> int:
    """Count the isolated spikes in a channel.

    A spike is a sample farther than ``threshold`` local scales from the median of its
    five-sample neighbourhood, where the local scale is 1.4826 × the median absolute
    first difference in its block of ``block`` samples (so a smooth oscillation of any
    amplitude, decaying or not, has none).

    Parameters
    ----------
    values : numpy.ndarray
        ``(n_samples,)`` finite samples.
    threshold : float
        Threshold in local scales.
    block : int
        Samples per block of the local scale.

    Returns
    -------
    int
        Number of spikes (0 for a record shorter than ``max(5, block)`` samples).
    """
    from scipy.ndimage import median_filter

    x = np.asarray(values, dtype=float)
    if x.size < max(5, block):
        return 0
    residual = np.abs(x - median_filter(x, size=5, mode="nearest"))
    step = np.abs(np.diff(x, append=x[-1]))
    n_blocks = x.size // block
    head = step[: n_blocks * block].reshape(n_blocks, block)
    scale = 1.4826 * np.median(head, axis=1)
    local = np.repeat(scale, block)
    local = np.concatenate([local, np.full(x.size - local.size, scale[-1])])
    floor = 1e-12 * max(float(np.max(np.abs(x))), 1e-300)
    spikes = residual > threshold * np.maximum(local, floor)
    return int(np.count_nonzero(spikes))


def gate_channels(
    recording: Recording,
    *,
    fmin_hz: float | None = None,
    source: str | None = None,
    min_cycles: float = 1.0,
    max_clipped_fraction: float = 0.005,
    spike_threshold: float = 12.0,
) -> QualityGate:
    """Decide which channels of ``recording`` an identification may use.

    Parameters
    ----------
    recording : Recording
        The record (already restricted to the analysis window if there is one).
    fmin_hz : float, optional
        Lowest frequency of interest in Hz (for the length check).
    source : str, optional
        File named in the refusal.
    min_cycles : float
        Periods of ``fmin_hz`` the record must hold at least.
    max_clipped_fraction : float
        Fraction of clipped samples above which a channel is excluded.
    spike_threshold : float
        See :func:`spike_count`.

    Returns
    -------
    QualityGate
        The usable channels and the findings (channels left out, spikes, dropouts).

    Raises
    ------
    InputError
        Too short a record, or no usable channel (the findings are in the message).
    """
    n = recording.n_samples
    rate = recording.sample_rate_hz
    if n < MIN_SAMPLES:
        raise InputError(
            f"only {n} samples in the analysis window; need at least {MIN_SAMPLES}", source=source
        )
    if fmin_hz is not None and fmin_hz > 0 and n / rate * fmin_hz < min_cycles:
        raise InputError(
            f"the analysis window ({n / rate:.4g} s) is shorter than "
            f"{min_cycles:g} period(s) of fmin = {fmin_hz:g} Hz; need ≥ "
            f"{min_cycles / fmin_hz:.4g} s or a higher --fmin",
            source=source,
        )
    report = check_recording(recording)
    findings: list[QualityFinding] = []
    excluded: set[str] = set()
    for issue in report.issues:
        if issue.kind in ("non_finite", "zero_variance"):
            findings.append(QualityFinding(issue.kind, issue.channel, issue.message, True))
            excluded.add(issue.channel)
        elif issue.kind == "clipping":
            fraction = issue.n_samples / max(n, 1)
            drop = fraction > max_clipped_fraction
            findings.append(
                QualityFinding(
                    issue.kind,
                    issue.channel,
                    f"clipped: {issue.message} ({100 * fraction:.2g} % of the samples)",
                    drop,
                )
            )
            if drop:
                excluded.add(issue.channel)
        elif issue.kind == "dropout":
            findings.append(QualityFinding(issue.kind, issue.channel, issue.message, False))
    names = recording.channel_names
    kept_rows: list[int] = []
    for row, name in enumerate(names):
        if name in excluded:
            continue
        values = recording.data[row]
        duplicate_of = next(
            (names[k] for k in kept_rows if np.array_equal(recording.data[k], values)), None
        )
        if duplicate_of is not None:
            findings.append(
                QualityFinding("duplicate", name, f"same samples as channel {duplicate_of}", True)
            )
            excluded.add(name)
            continue
        spikes = spike_count(values, spike_threshold)
        if spikes:
            findings.append(
                QualityFinding(
                    "spikes",
                    name,
                    f"{spikes} isolated spike(s) above {spike_threshold:g} "
                    "robust standard deviations",
                    False,
                )
            )
        kept_rows.append(row)
    findings.sort(key=lambda f: not f.excluded)
    usable = tuple(names[r] for r in kept_rows)
    if not usable:
        groups: dict[str, list[str]] = {}
        for finding in findings:
            if finding.excluded:
                groups.setdefault(_LABELS.get(finding.kind, finding.kind), []).append(
                    finding.channel
                )
        reasons = "; ".join(f"{label}: {', '.join(chans)}" for label, chans in groups.items())
        raise InputError(f"no usable channel left ({reasons})", source=source)
    return QualityGate(usable, tuple(findings))


@dataclass(frozen=True)
class DecayTest:
    """Outcome of :func:`decay_test`.

    Attributes
    ----------
    decay_rate_per_s : float
        Fitted decay rate of the band energy in 1/s (positive for a decay): energy
        ∝ exp(−rate · t).
    t_statistic : float
        Slope over its standard error (negative for a decay).
    threshold : float
        One-sided critical value of the t statistic at the test's level.
    energy_ratio : float
        Fitted energy of the first segment over that of the last.
    significant : bool
        True if the energy falls significantly.
    """

    decay_rate_per_s: float
    t_statistic: float
    threshold: float
    energy_ratio: float
    significant: bool


def decay_test(
    data: np.ndarray,
    sample_rate_hz: float,
    fmin_hz: float,
    fmax_hz: float,
    n_segments: int = 8,
    alpha: float = 0.01,
) -> DecayTest:
    """Test whether the band energy of a record falls over time (a free decay).

    The record is cut into ``n_segments`` equal segments; the energy in ``fmin_hz``–
    ``fmax_hz`` (summed over channels) of each, from its FFT, is fitted by
    ``log E = a − r t``. Stationary noise gives a slope compatible with zero; a free
    decay a significantly negative one (one-sided t-test at level ``alpha``, with
    ``n_segments − 2`` degrees of freedom).

    Parameters
    ----------
    data : numpy.ndarray
        ``(n_channels, n_samples)`` samples.
    sample_rate_hz : float
        Sampling rate in Hz.
    fmin_hz, fmax_hz : float
        Band in Hz.
    n_segments : int
        Segments (≥ 4).
    alpha : float
        Level of the test.

    Returns
    -------
    DecayTest
        Decay rate (1/s), t statistic, its threshold and the verdict.
    """
    from scipy import stats

    x = np.atleast_2d(np.asarray(data, dtype=float))
    n = x.shape[1]
    m = max(4, int(n_segments))
    length = n // m
    if length < 8:
        return DecayTest(math.nan, math.nan, math.nan, math.nan, False)
    freqs = np.fft.rfftfreq(length, 1.0 / sample_rate_hz)
    band = (freqs >= fmin_hz) & (freqs <= fmax_hz)
    if not band.any():
        band = np.ones_like(freqs, dtype=bool)
    energies = []
    mean_spectrum = np.zeros(int(np.count_nonzero(band)))
    for k in range(m):
        segment = x[:, k * length : (k + 1) * length]
        segment = segment - segment.mean(axis=1, keepdims=True)
        spectrum = (np.abs(np.fft.rfft(segment, axis=1)) ** 2)[:, band].sum(axis=0)
        mean_spectrum += spectrum / m
        energies.append(float(spectrum.sum()))
    energy = np.array(energies)
    if not np.all(energy > 0):
        return DecayTest(math.nan, math.nan, math.nan, math.nan, False)
    t = (np.arange(m) + 0.5) * length / sample_rate_hz
    y = np.log(energy)
    fit = stats.linregress(t, y)
    se = float(fit.stderr)
    slope = float(fit.slope)
    t_stat = slope / se if se > 0 else (-math.inf if slope < 0 else math.inf)
    threshold = -float(stats.t.isf(alpha, m - 2))
    ratio = math.exp(-slope * (t[-1] - t[0]))
    significant = bool(t_stat < threshold)
    # A decay that reaches the noise floor is not log-linear: compare the first segment
    # with the noise-only estimate of the last half instead (F test, Satterthwaite dof of
    # the band energy from the mean spectrum).
    dof = max(2.0, 2.0 * mean_spectrum.sum() ** 2 / float(np.sum(mean_spectrum**2)))
    tail = float(np.median(energy[m // 2 :]))
    f_ratio = energy[0] / tail
    if f_ratio > float(stats.f.isf(alpha, dof, dof * (m - m // 2))):
        significant = True
        ratio = max(ratio, f_ratio)
    return DecayTest(-slope, t_stat, threshold, ratio, significant)
