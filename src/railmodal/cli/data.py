"""``railmodal data``: inspect, convert and segment recordings.

Sub-commands::

    railmodal data info FILE                      channel table, duration, rate, checks
    railmodal data convert IN OUT [--channels ...] [--segment T0:T1] [--unit U] ...
    railmodal data segment FILE --auto [--min-length S] [--out OUT]

Bad input exits with code 2 and one line on stderr.
"""

from __future__ import annotations

import json
import math
from typing import Any

import click
import numpy as np

from railmodal.cli._common import echo, print_table, progress_bar, state
from railmodal.errors import InputError
from railmodal.modal import jsonable
from railmodal.recording import Recording


def _channels_option(text: str | None) -> list[str | int] | None:
    if not text:
        return None
    out: list[str | int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        out.append(int(part) if part.isdigit() and len(part) < 6 else part)
    return out


def _segment_option(text: str | None) -> tuple[float | None, float | None] | None:
    if not text:
        return None
    if ":" not in text:
        raise InputError(f"expected T0:T1 in s (e.g. 10:40), got {text!r}", field="--segment")
    first, last = text.split(":", 1)
    try:
        start = float(first) if first.strip() else None
        stop = float(last) if last.strip() else None
    except ValueError:
        raise InputError(
            f"expected T0:T1 in s (e.g. 10:40), got {text!r}", field="--segment"
        ) from None
    if start is not None and stop is not None and stop <= start:
        raise InputError(f"T1 must be after T0, got {text!r}", field="--segment")
    return start, stop


def _read(
    path: str, fmt: str | None, rate: float | None, channels: str | None, check: bool
) -> Recording:
    from railmodal.io.readers import detect_format, read_recording

    fmt = fmt or detect_format(path)
    with progress_bar() as progress:
        options = {"progress": progress} if fmt == "tdms" and progress is not None else {}
        recording = read_recording(
            path,
            format=fmt,
            channels=_channels_option(channels),
            sample_rate_hz=rate,
            check=check,
            **options,
        )
    for key in ("sample_rate_note", "reader_warning"):
        note = recording.metadata.get(key)
        if note and not state().quiet:
            click.echo(f"railmodal: warning: {path}: {note}", err=True)
    return recording


_read_options = [
    click.option("--format", "fmt", default=None, help="Input format (default: detected)."),
    click.option(
        "--rate", type=float, default=None, help="Sampling rate in Hz if the file has none."
    ),
    click.option(
        "--channels", default=None, help="Comma-separated channel names or 0-based indices."
    ),
]


def _with_read_options(func):
    for option in reversed(_read_options):
        func = option(func)
    return func


@click.group()
def data() -> None:
    """Inspect, check, convert and segment recordings (UFF, TDMS, MDF, MAT, HDF5, CSV, NPZ, WAV)."""


@data.command()
@click.argument("file", type=click.Path(dir_okay=False))
@_with_read_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
def info(
    file: str, fmt: str | None, rate: float | None, channels: str | None, as_json: bool
) -> None:
    """Channel table, duration, rate and check results of FILE.

    Exit code 2 when a check is fatal (non-finite samples ...), after printing everything.
    """
    from railmodal.checks import check_recording

    recording = _read(file, fmt, rate, channels, check=False)
    report = check_recording(recording, source=file)
    rows = []
    for row, channel in enumerate(recording.channels):
        values = np.asarray(recording.data[row], dtype=np.float64)
        finite = values[np.isfinite(values)]
        with np.errstate(over="ignore", invalid="ignore"):  # 1e308 samples: inf, not a warning
            rms = (
                float(np.sqrt(np.mean((finite - finite.mean()) ** 2)))
                if finite.size
                else float("nan")
            )
        rows.append(
            {
                **recording.channel_table()[row],
                "rms": rms,
                "min": float(finite.min()) if finite.size else float("nan"),
                "max": float(finite.max()) if finite.size else float("nan"),
                "issues": ", ".join(i.kind for i in report.for_channel(channel.name)),
            }
        )
    summary: dict[str, Any] = {
        "file": str(file),
        "format": recording.metadata.get("source_format", ""),
        "sample_rate_hz": recording.sample_rate_hz,
        "n_channels": recording.n_channels,
        "n_samples": recording.n_samples,
        "duration_s": recording.duration_s,
        "start_time_s": recording.start_time_s,
        "channels": rows,
        "checks": [
            {"severity": i.severity, "kind": i.kind, "channel": i.channel, "message": i.message}
            for i in report.issues
        ],
    }
    if as_json:
        click.echo(json.dumps(jsonable(summary), indent=2, allow_nan=False, default=str))
    else:
        echo(
            f"{file}: {summary['format']}, {recording.n_channels} channels × "
            f"{recording.n_samples} samples at {recording.sample_rate_hz:g} Hz = "
            f"{recording.duration_s:g} s from t = {recording.start_time_s:g} s"
        )
        print_table(
            "channels",
            ["#", "name", "node", "dir", "unit", "sens. V/unit", "RMS", "min", "max"],
            [
                [
                    i,
                    r["name"],
                    r["node"],
                    r["direction"],
                    r["unit"],
                    r["sensitivity"],
                    r["rms"],
                    r["min"],
                    r["max"],
                ]
                for i, r in enumerate(rows)
            ],
        )
        if report.issues:
            print_table("checks", ["severity", "kind", "channel", "finding"], report.table_rows())
        else:
            echo("checks: no issue found")
    report.raise_if_fatal()


def _check_prepare_options(
    highpass: float | None,
    lowpass: float | None,
    decimate: int | None,
    resample: float | None,
) -> None:
    """Refuse filter, decimation and resampling options that cannot be meant."""
    for option, value in (
        ("--highpass", highpass),
        ("--lowpass", lowpass),
        ("--resample", resample),
    ):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"{option} {value:g}: expected a frequency > 0 Hz")
    if decimate is not None and decimate < 1:
        raise InputError(f"--decimate {decimate}: expected an integer factor ≥ 1")


def _prepare(
    recording: Recording,
    segment: tuple[float | None, float | None] | None,
    unit: str | None,
    detrend: str | None,
    highpass: float | None,
    lowpass: float | None,
    decimate: int | None,
    resample: float | None,
) -> Recording:
    """Apply the convert options in their documented order."""
    _check_prepare_options(highpass, lowpass, decimate, resample)
    if segment is not None:
        recording = recording.slice_time(*segment)
    if unit:
        recording = recording.converted(unit)
    if detrend:
        recording = recording.detrended(detrend)
    if highpass is not None and lowpass is not None:
        recording = recording.filtered("bandpass", (highpass, lowpass))
    elif highpass is not None:
        recording = recording.filtered("highpass", highpass)
    elif lowpass is not None:
        recording = recording.filtered("lowpass", lowpass)
    if decimate is not None and decimate > 1:
        recording = recording.decimated(decimate)
    if resample is not None:
        recording = recording.resampled(resample)
    return recording


@data.command()
@click.argument("source", type=click.Path(dir_okay=False))
@click.argument("target", type=click.Path(dir_okay=False))
@_with_read_options
@click.option(
    "--to",
    "to_format",
    type=click.Choice(["npz", "hdf5", "uff", "csv"]),
    default=None,
    help="Output format (default: from the suffix of TARGET).",
)
@click.option("--segment", default=None, help="Keep T0 ≤ t < T1 (s), e.g. 10:40.")
@click.option(
    "--unit", default=None, help="Convert channels of that quantity to UNIT (e.g. m/s^2)."
)
@click.option("--detrend", type=click.Choice(["constant", "linear"]), default=None)
@click.option("--highpass", type=float, default=None, help="Zero-phase high-pass cut-off in Hz.")
@click.option("--lowpass", type=float, default=None, help="Zero-phase low-pass cut-off in Hz.")
@click.option("--decimate", type=int, default=None, help="Anti-aliased decimation factor.")
@click.option("--resample", type=float, default=None, help="New sampling rate in Hz.")
@click.option("--ascii", "ascii_uff", is_flag=True, help="Write UFF 58 as ASCII (default 58b).")
def convert(
    source: str,
    target: str,
    fmt: str | None,
    rate: float | None,
    channels: str | None,
    to_format: str | None,
    segment: str | None,
    ascii_uff: bool,
    **steps: Any,
) -> None:
    """Read SOURCE, select channels and a time segment, prepare, and write TARGET.

    ``steps`` are the preparation options of :func:`_prepare` (``unit``, ``detrend``,
    ``highpass``, ``lowpass``, ``decimate``, ``resample``).
    """
    from railmodal.io.atomic import check_output_target
    from railmodal.io.writers import output_format, write_recording

    window = _segment_option(segment)
    target_format = output_format(target, to_format)
    _check_prepare_options(
        steps["highpass"], steps["lowpass"], steps["decimate"], steps["resample"]
    )
    check_output_target(target)  # before reading: a bad target wastes no work
    recording = _read(source, fmt, rate, channels, check=True)
    for issue in recording.checks.warnings if recording.checks else ():
        if not state().quiet:
            click.echo(f"railmodal: warning: {issue.channel or source}: {issue.message}", err=True)
    recording = _prepare(recording, window, **steps)
    options = {"binary": not ascii_uff} if target_format == "uff" else {}
    written = write_recording(recording, target, format=target_format, **options)
    echo(
        f"{written}: {recording.n_channels} channels × {recording.n_samples} samples at "
        f"{recording.sample_rate_hz:g} Hz ({recording.duration_s:g} s)"
    )


@data.command()
@click.argument("file", type=click.Path(dir_okay=False))
@_with_read_options
@click.option("--auto", "automatic", is_flag=True, help="Find the longest stationary segment.")
@click.option("--time", "window", default=None, help="Use this segment T0:T1 (s) instead.")
@click.option(
    "--min-length", type=float, default=30.0, show_default=True, help="Shortest segment in s."
)
@click.option(
    "--window",
    "window_s",
    type=float,
    default=1.0,
    show_default=True,
    help="Length of the RMS/kurtosis windows in s.",
)
@click.option(
    "--hop",
    "hop_s",
    type=float,
    default=None,
    help="Step between windows in s (default: --window).",
)
@click.option(
    "--rms-tolerance",
    type=float,
    default=0.5,
    show_default=True,
    help="Relative RMS bound around each channel's median.",
)
@click.option(
    "--max-kurtosis",
    type=float,
    default=1.5,
    show_default=True,
    help="Bound on |excess kurtosis| per window.",
)
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the segment to this file (format from the suffix).",
)
@click.option("--windows", "show_windows", is_flag=True, help="Print every window's values.")
def segment(
    file: str,
    fmt: str | None,
    rate: float | None,
    channels: str | None,
    automatic: bool,
    window: str | None,
    min_length: float,
    window_s: float,
    hop_s: float | None,
    rms_tolerance: float,
    max_kurtosis: float,
    out: str | None,
    show_windows: bool,
) -> None:
    """Select a stationary segment of FILE (automatically with --auto, or --time T0:T1)."""
    from railmodal.signal.preprocess import stationary_segment

    if automatic == bool(window):
        raise InputError("give exactly one of --auto or --time T0:T1", field="segment")
    recording = _read(file, fmt, rate, channels, check=True)
    if window:
        start, stop = _segment_option(window)  # type: ignore[misc]
        chosen = recording.slice_time(start, stop)
        echo(
            f"segment {chosen.start_time_s:g}–{chosen.start_time_s + chosen.duration_s:g} s "
            f"({chosen.duration_s:g} s, given)"
        )
    else:
        try:
            result = stationary_segment(
                recording.data,
                recording.sample_rate_hz,
                min_length_s=min_length,
                window_s=window_s,
                hop_s=hop_s,
                rms_tolerance=rms_tolerance,
                max_excess_kurtosis=max_kurtosis,
            )
        except InputError as exc:
            raise InputError(exc.detail, source=file, field=exc.field) from None
        t0 = recording.start_time_s + result.start_s
        t1 = recording.start_time_s + result.stop_s
        chosen = recording.slice_time(t0, t1)
        if show_windows:
            rel = (
                result.rms / np.where(result.reference_rms > 0, result.reference_rms, 1.0)[:, None]
            )
            print_table(
                "windows",
                ["start s", "RMS/median min", "RMS/median max", "max |kurt-3|", "accepted"],
                [
                    [
                        recording.start_time_s + float(result.window_start_s[k]),
                        float(rel[:, k].min()),
                        float(rel[:, k].max()),
                        float(np.abs(result.excess_kurtosis[:, k]).max()),
                        bool(result.accepted[k]),
                    ]
                    for k in range(result.accepted.size)
                ],
            )
        echo(
            f"stationary segment {t0:g}–{t1:g} s ({result.duration_s:g} s): "
            f"{int(result.accepted.sum())} of {result.accepted.size} windows of "
            f"{result.window_s:g} s within RMS ±{rms_tolerance:.0%} and |excess kurtosis| ≤ "
            f"{max_kurtosis:g}"
        )
        echo(f"override with: railmodal data segment {file} --time {t0:g}:{t1:g}")
    if out:
        from railmodal.io.writers import write_recording

        written = write_recording(chosen, out)
        echo(f"{written}: {chosen.n_channels} channels × {chosen.n_samples} samples")
