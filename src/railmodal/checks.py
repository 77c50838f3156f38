"""Plausibility checks of recorded data, run on every read.

Problems are reported, never silently repaired. Each finding is a :class:`CheckIssue`
with a ``kind``, a ``severity`` and the channel concerned:

========================  =========  ==================================================
kind                      severity   meaning
========================  =========  ==================================================
``non_finite``            fatal      NaN or ±Inf samples
``length_mismatch``       fatal      channels of different length (from the reader)
``rate_mismatch``         fatal      channels sampled at different rates (from the reader)
``missing_rate``          fatal      no sampling rate in the file and none given
``empty``                 fatal      no channel or no sample
``zero_variance``         warning    every sample of the channel has the same value
``dropout``               warning    a run of identical values (default ≥ 10 ms, ≥ 16 samples)
``clipping``              warning    flat tops: runs of ≥ 3 samples at the channel extreme
``unknown_unit``          warning    unit missing or not understood by :mod:`railmodal.units`
========================  =========  ==================================================

Fatal issues make :meth:`CheckReport.raise_if_fatal` raise :class:`~railmodal.errors.InputError`
naming the file and the channel. The checks work one channel at a time, so their extra
memory is a few times one channel, not the whole record.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from railmodal.check_report import (
    FATAL_KINDS,
    WARNING_KINDS,
    CheckIssue,
    CheckReport,
    Severity,
)
from railmodal.errors import InputError
from railmodal.recording import Recording
from railmodal.units import parse_unit

__all__ = [
    "FATAL_KINDS",
    "WARNING_KINDS",
    "CheckIssue",
    "CheckReport",
    "Severity",
    "check_channel",
    "check_layout",
    "check_recording",
]


def _runs_of_equal(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start indices and lengths of maximal runs of equal consecutive values."""
    if values.size == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    change = np.flatnonzero(values[1:] != values[:-1]) + 1
    starts = np.concatenate(([0], change))
    lengths = np.diff(np.concatenate((starts, [values.size])))
    return starts, lengths


def _runs_issue(
    kind: str, channel: str, run_lengths: np.ndarray, first_time_s: float, description: str
) -> CheckIssue:
    """A warning about runs of equal samples: ``description``, then the first run's time (s)."""
    return CheckIssue(
        kind,
        "warning",
        channel,
        f"{description}, first at t = {first_time_s:.6g} s",
        n_samples=int(run_lengths.sum()),
        first_time_s=first_time_s,
    )


def check_channel(
    values: np.ndarray,
    name: str,
    sample_rate_hz: float,
    *,
    start_time_s: float = 0.0,
    unit: str = "",
    dropout_min_s: float = 0.01,
    dropout_min_samples: int = 16,
    clip_min_run: int = 3,
) -> list[CheckIssue]:
    """Check one channel's samples (see the module table).

    Parameters
    ----------
    values : numpy.ndarray
        ``(n_samples,)`` samples in the channel unit.
    name : str
        Channel name used in the messages.
    sample_rate_hz : float
        Sampling rate in Hz (for durations and times).
    start_time_s : float
        Time of the first sample in s.
    unit : str
        Channel unit; ``""`` or an unrecognised spelling gives ``unknown_unit``.
    dropout_min_s : float
        Shortest run of identical values reported as a dropout, in s ...
    dropout_min_samples : int
        ... and in samples (the larger of the two applies).
    clip_min_run : int
        Shortest run at the channel maximum or minimum reported as clipping.

    Returns
    -------
    list of CheckIssue
        The findings for this channel, in the order of the module table (empty if none).
    """
    issues: list[CheckIssue] = []
    x = np.asarray(values)
    n = x.size
    fs = float(sample_rate_hz)
    if parse_unit(unit) is None:
        shown = f"{unit!r} is not a recognised unit" if unit else "no unit given"
        issues.append(CheckIssue("unknown_unit", "warning", name, f"{shown}"))
    if n == 0:
        issues.append(CheckIssue("empty", "fatal", name, "channel holds no sample"))
        return issues
    finite = np.isfinite(x)
    n_bad = n - int(np.count_nonzero(finite))
    if n_bad:
        first = int(np.argmin(finite))
        n_nan = int(np.count_nonzero(np.isnan(x)))
        issues.append(
            CheckIssue(
                "non_finite",
                "fatal",
                name,
                f"{n_bad} non-finite samples ({n_nan} NaN, {n_bad - n_nan} ±Inf), "
                f"first at t = {start_time_s + first / fs:.6g} s",
                n_samples=n_bad,
                first_time_s=start_time_s + first / fs,
            )
        )
    del finite
    high = float(np.nanmax(x)) if n_bad < n else np.nan
    low = float(np.nanmin(x)) if n_bad < n else np.nan
    if n_bad < n and high == low:
        issues.append(
            CheckIssue(
                "zero_variance",
                "warning",
                name,
                f"all {n} samples equal {high:.6g} (dead or disconnected channel?)",
                n_samples=n,
                first_time_s=start_time_s,
            )
        )
        return issues
    starts, lengths = _runs_of_equal(x)
    run_values = x[starts]
    # clipping: flat tops at the extremes
    at_extreme = (run_values == high) | (run_values == low)
    clip = at_extreme & (lengths >= clip_min_run)
    if np.any(clip):
        first_s = start_time_s + int(starts[np.argmax(clip)]) / fs
        issues.append(
            _runs_issue(
                "clipping",
                name,
                lengths[clip],
                first_s,
                f"{int(np.count_nonzero(clip))} flat tops at the range limits "
                f"({low:.6g} / {high:.6g}), {int(lengths[clip].sum())} samples",
            )
        )
    min_run = max(int(dropout_min_samples), round(dropout_min_s * fs))
    drop = (lengths >= min_run) & ~clip & np.isfinite(run_values)
    if np.any(drop):
        first_s = start_time_s + int(starts[np.argmax(drop)]) / fs
        longest = int(lengths[drop].max())
        issues.append(
            _runs_issue(
                "dropout",
                name,
                lengths[drop],
                first_s,
                f"{int(np.count_nonzero(drop))} runs of identical values (≥ {min_run} samples), "
                f"{int(lengths[drop].sum())} samples in all, longest {longest / fs:.4g} s",
            )
        )
    return issues


def check_recording(
    recording: Recording,
    source: str | Path | None = None,
    *,
    dropout_min_s: float = 0.01,
    dropout_min_samples: int = 16,
    clip_min_run: int = 3,
) -> CheckReport:
    """Run every per-channel check on a recording.

    Parameters
    ----------
    recording : Recording
        The samples to check.
    source : str or Path, optional
        File the recording came from (named in the messages and errors).
    dropout_min_s : float
        Shortest run of identical values reported as a dropout, in s (see
        :func:`check_channel`).
    dropout_min_samples : int
        The same in samples (the larger of the two applies).
    clip_min_run : int
        Shortest run, in samples, at the channel maximum or minimum reported as clipping.

    Returns
    -------
    CheckReport
        All findings; call :meth:`CheckReport.raise_if_fatal` to stop on fatal ones.
    """
    issues: list[CheckIssue] = []
    if recording.n_samples == 0:
        issues.append(CheckIssue("empty", "fatal", "", "the recording holds no sample"))
    else:
        for row, channel in enumerate(recording.channels):
            issues.extend(
                check_channel(
                    recording.data[row],
                    channel.name,
                    recording.sample_rate_hz,
                    start_time_s=recording.start_time_s,
                    unit=channel.unit,
                    dropout_min_s=dropout_min_s,
                    dropout_min_samples=dropout_min_samples,
                    clip_min_run=clip_min_run,
                )
            )
    return CheckReport(
        issues=tuple(issues),
        source="" if source is None else str(source),
        settings={
            "dropout_min_s": dropout_min_s,
            "dropout_min_samples": dropout_min_samples,
            "clip_min_run": clip_min_run,
        },
    )


def check_layout(
    names: Sequence[str],
    lengths: Sequence[int],
    rates_hz: Sequence[float | None],
    source: str | Path | None = None,
    *,
    rate_tolerance: float = 1e-6,
) -> float:
    """Check that channels read separately can form one recording.

    Parameters
    ----------
    names : sequence of str
        Channel names.
    lengths : sequence of int
        Number of samples of each channel.
    rates_hz : sequence of float or None
        Sampling rate of each channel in Hz (``None``: not stored).
    source : str or Path, optional
        File named in the error.
    rate_tolerance : float
        Relative difference of rates still taken as equal.

    Returns
    -------
    float
        The common sampling rate in Hz.

    Raises
    ------
    InputError
        ``empty``, ``missing_rate``, ``rate_mismatch`` or ``length_mismatch``, naming the
        first offending channel and the values found.
    """
    src = None if source is None else str(source)
    if not names:
        raise InputError("holds no channel", source=src)
    if all(n == 0 for n in lengths):
        raise InputError("holds no sample", source=src)
    missing = [name for name, r in zip(names, rates_hz, strict=True) if r is None]
    if missing:
        raise InputError(
            "no sampling rate stored; give one (sample_rate_hz=... or --rate)",
            source=src,
            field=f"channel {missing[0]}",
        )
    rates = [float(r) for r in rates_hz]  # type: ignore[arg-type]
    for name, rate in zip(names, rates, strict=True):
        if not np.isfinite(rate) or rate <= 0:
            raise InputError(
                f"sampling rate {rate!r} Hz is not a positive number",
                source=src,
                field=f"channel {name}",
            )
    reference = rates[0]
    for name, rate in zip(names, rates, strict=True):
        if abs(rate - reference) > rate_tolerance * reference:
            raise InputError(
                f"sampled at {rate:.9g} Hz but channel {names[0]!r} at {reference:.9g} Hz "
                "(resample before combining)",
                source=src,
                field=f"channel {name}",
            )
    for name, length in zip(names, lengths, strict=True):
        if length != lengths[0]:
            raise InputError(
                f"has {length} samples but channel {names[0]!r} has {lengths[0]}",
                source=src,
                field=f"channel {name}",
            )
    return reference
