"""``railmodal identify``: modal identification from measured or simulated free decays."""

from __future__ import annotations

from pathlib import Path

import click

from railmodal.cli._common import echo, print_table, progress_bar
from railmodal.errors import InputError
from railmodal.recording import Recording


@click.group()
def identify() -> None:
    """Identify modes from free decays (drop tests, release tests)."""


@identify.command("decay")
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--json",
    "json_out",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Write the identified modes (both methods) to this JSON file.",
)
@click.option(
    "--start",
    "start_s",
    type=float,
    default=None,
    help="Start of the free decay in s on the recording's time axis (skip the "
    "impact transient). Default: the first sample.",
)
@click.option("--stop", "stop_s", type=float, default=None, help="End of the window in s.")
@click.option(
    "--fmin",
    "fmin_hz",
    type=float,
    default=0.3,
    show_default=True,
    help="Lowest frequency of interest in Hz.",
)
@click.option(
    "--fmax",
    "fmax_hz",
    type=float,
    default=20.0,
    show_default=True,
    help="Highest frequency of interest in Hz.",
)
@click.option(
    "--channels",
    multiple=True,
    help="Channels to use, by name (comma-separated or repeated). Default: all.",
)
@click.option(
    "--plots",
    "plots_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Write PNG figures (time histories, spectrum, stabilization) here.",
)
@click.option(
    "--report",
    "report_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write an interactive, offline HTML report.",
)
def decay(
    recording: Path,
    json_out: Path | None,
    start_s: float | None,
    stop_s: float | None,
    fmin_hz: float,
    fmax_hz: float,
    channels: tuple[str, ...],
    plots_dir: Path | None,
    report_out: Path | None,
) -> None:
    """Identify damped frequencies and damping ratios from a free decay RECORDING.

    Runs FFT peak picking (the drop-test paper's method) and ERA with a stability check
    over model orders and a least-squares refinement.
    """
    import math

    from railmodal.identify.free_decay import identify_free_decay
    from railmodal.io.atomic import check_output_target, prepare_output_dir

    if not (math.isfinite(fmin_hz) and fmin_hz >= 0):
        raise InputError(f"expected a frequency ≥ 0 Hz, got {fmin_hz:g}", field="--fmin")
    if not (math.isfinite(fmax_hz) and fmax_hz > fmin_hz):
        raise InputError(
            f"expected a frequency above --fmin {fmin_hz:g} Hz, got {fmax_hz:g}", field="--fmax"
        )
    for target in (json_out, report_out):  # refuse a bad target before the analysis
        if target is not None:
            check_output_target(target)
    if plots_dir is not None:
        prepare_output_dir(plots_dir)
    data = load_recording(recording)
    names = [n.strip() for item in channels for n in item.split(",") if n.strip()]
    with progress_bar() as progress:
        result = identify_free_decay(
            data,
            channels=names or None,
            start_s=start_s,
            stop_s=stop_s,
            fmin_hz=fmin_hz,
            fmax_hz=fmax_hz,
            progress=progress,
            source_name=str(recording),
        )
    for finding in result.findings:
        click.echo(f"railmodal: warning: {finding.line()}", err=True)
    rows = [
        (
            row["method"],
            row["damped_frequency_hz"],
            row["damping_ratio"],
            row.get("damped_frequency_std_hz"),
            row.get("damping_ratio_std"),
            row.get("energy_share", row.get("relative_power")),
        )
        for row in result.modes_table()
    ]
    print_table(
        f"Free decay {recording.name}: {result.start_s:g}–{result.stop_s:g} s, "
        f"{len(result.channel_names)} channels",
        ["method", "f_d [Hz]", "ζ [-]", "σ(f_d) [Hz]", "σ(ζ) [-]", "E_mode/E_signal"],
        rows,
    )
    if json_out is not None:
        from railmodal.io.results import write_json

        document = {"recording": str(recording), **result.to_dict()}
        write_json(json_out, document)
        echo(f"wrote {json_out}")
    if plots_dir is not None:
        from railmodal.plots.decay import plot_spectrum_peaks, plot_time_histories
        from railmodal.plots.stabilization import plot_stabilization

        selected = data.select(list(result.channel_names))
        unit = selected.channels[0].unit or "unit"
        written = [
            plot_time_histories(
                plots_dir / "decay_time.png",
                selected.data,
                selected.sample_rate_hz,
                selected.channel_names,
                start_time_s=selected.start_time_s,
                analysis_start_s=result.start_s,
                unit=unit,
            ),
            plot_spectrum_peaks(plots_dir / "decay_spectrum.png", result.fft, result.parametric),
            plot_stabilization(result.era.stabilization, plots_dir / "decay_stabilization.png"),
        ]
        echo("wrote " + ", ".join(str(p) for p in written))
    if report_out is not None:
        from railmodal.report import Report
        from railmodal.report.sections import decay_section

        report = Report(
            "railmodal identify decay",
            subtitle=str(recording),
            settings={
                "recording": str(recording),
                "start_s": start_s,
                "stop_s": stop_s,
                "fmin_hz": fmin_hz,
                "fmax_hz": fmax_hz,
                "channels": names or "all",
            },
        )
        decay_section(report, result, source=recording.name)
        report.render(report_out)
        echo(f"wrote {report_out}")


def load_recording(path: Path) -> Recording:
    """Read a recording with :func:`railmodal.io.readers.read_recording` (any format).

    The quality gate runs later, so that NaN channels are left out rather than refusing the
    whole file; the reader's notes are printed as warnings.

    Parameters
    ----------
    path : Path
        The recording file.

    Returns
    -------
    Recording
        The recording as read (samples in the channels' units, times in s).
    """
    from railmodal.io.readers import read_recording

    recording = read_recording(path, check=False)
    for key in ("sample_rate_note", "reader_warning"):
        note = recording.metadata.get(key)
        if note:
            click.echo(f"railmodal: warning: {path}: {note}", err=True)
    return recording
