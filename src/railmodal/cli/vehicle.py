"""``railmodal vehicle``: the 12-DOF vehicle system model and its modes."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from railmodal.cli._common import echo, print_table

if TYPE_CHECKING:
    from railmodal.vehicle.droptest import Integrator, Profile, Timing

PRESET_OPTION = click.option(
    "--preset", default=None, help="Shipped parameter set (see `railmodal vehicle presets`)."
)
REPORT_OPTION = click.option(
    "--report",
    "report_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write an interactive, offline HTML report.",
)


def _file_option(name: str, dest: str, help: str, folder: bool = False):
    """A ``--name FILE`` (or folder) option stored as a :class:`~pathlib.Path` in ``dest``."""
    kind = (
        click.Path(file_okay=False, path_type=Path)
        if folder
        else click.Path(dir_okay=False, path_type=Path)
    )
    return click.option(name, dest, type=kind, help=help)


VEHICLE_OPTION = click.option(
    "--vehicle",
    "vehicle_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Vehicle parameter file (YAML/TOML; `railmodal vehicle template` prints one).",
)


@click.group()
def vehicle() -> None:
    """Vehicle system model: carbody, two bogie frames and equipment (bounce, pitch, roll)."""


@vehicle.command("modes")
@PRESET_OPTION
@VEHICLE_OPTION
@_file_option("--json", "json_out", "Write the damped modes as JSON.")
@_file_option("--csv", "csv_out", "Write the damped modes as CSV.")
@REPORT_OPTION
def modes_command(
    preset: str | None,
    vehicle_file: Path | None,
    json_out: Path | None,
    csv_out: Path | None,
    report_out: Path | None,
) -> None:
    """Eigen analysis of the vehicle model: f_n, f_d, damping ratio and labels."""
    from railmodal.io.results import write_modeset_csv, write_modeset_json
    from railmodal.io.vehicle import resolve_vehicle
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.modes import vehicle_modes

    parameters = resolve_vehicle(preset, vehicle_file)
    model = build_vehicle_model(parameters)
    result = vehicle_modes(model)
    rows = [
        (
            i,
            m.label,
            m.frequency_hz,
            m.damped_frequency_hz if not m.overdamped else "overdamped",
            m.damping_ratio,
            m.extra.get("undamped_frequency_hz"),
            f"{100 * (m.dominant_share or 0):.0f} %",
        )
        for i, m in enumerate(result.damped, start=1)
    ]
    print_table(
        f"Vehicle system modes — {parameters.name} ({model.n_dof} DOF)",
        ["#", "mode", "f_n (Hz)", "f_d (Hz)", "ζ", "f undamped (Hz)", "dominant share"],
        rows,
    )
    if parameters.assumptions:
        echo("Assumed values: " + "; ".join(parameters.assumptions))
    document_extra: dict[str, Any] = {
        "vehicle": parameters.name,
        "dof_order": list(model.dof_names),
        "parameters": parameters.model_dump(mode="json"),
    }
    if json_out:
        write_modeset_json(json_out, result.damped, **document_extra)
        echo(f"wrote {json_out}")
    if csv_out:
        write_modeset_csv(csv_out, result.damped)
        echo(f"wrote {csv_out}")
    if report_out:
        from railmodal.report import Report
        from railmodal.report.sections import vehicle_modes_section

        report = Report(
            "railmodal vehicle modes",
            subtitle=parameters.name,
            settings={
                "preset": preset,
                "vehicle_file": str(vehicle_file) if vehicle_file else None,
            },
        )
        vehicle_modes_section(report, model, result)
        report.add_section("Vehicle parameters").add_settings(
            parameters.model_dump(mode="json"), title="Parameters (SI units)"
        )
        report.render(report_out)
        echo(f"wrote {report_out}")


@vehicle.command("presets")
def presets_command() -> None:
    """List the shipped vehicle parameter sets."""
    from railmodal.vehicle.presets import DEFAULT_PRESET, PRESETS

    rows = [
        (name + (" (default)" if name == DEFAULT_PRESET else ""), data["description"])
        for name, data in sorted(PRESETS.items())
    ]
    print_table("Vehicle presets", ["name", "description"], rows)


@vehicle.command("template")
@click.option("--preset", default=None, help="Preset whose values fill the template.")
def template_command(preset: str | None) -> None:
    """Print a commented vehicle parameter file to start from."""
    from railmodal.vehicle.params import parameter_template
    from railmodal.vehicle.presets import DEFAULT_PRESET, preset_data

    click.echo(parameter_template(preset_data(preset or DEFAULT_PRESET)), nl=False)


@vehicle.command("sensors")
@PRESET_OPTION
@VEHICLE_OPTION
def sensors_command(preset: str | None, vehicle_file: Path | None) -> None:
    """Print the default sensor layout (YAML) to edit for --sensors."""
    from railmodal.io.vehicle import resolve_vehicle
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.sensors import default_sensors, sensor_layout_yaml

    parameters = resolve_vehicle(preset, vehicle_file)
    model = build_vehicle_model(parameters)
    click.echo(
        sensor_layout_yaml(default_sensors(model), f"default layout for {parameters.name}"),
        nl=False,
    )


@vehicle.command("droptest")
@PRESET_OPTION
@VEHICLE_OPTION
@click.option(
    "--condition",
    default="all",
    show_default=True,
    help="a, b, c, d, all, a comma list (a,c) or wheel names (axle1.left,axle1.right).",
)
@click.option(
    "--height", "height_m", type=float, default=0.02, show_default=True, help="Drop height in m."
)
@click.option(
    "--profile",
    type=click.Choice(["step", "freefall", "ramp"]),
    default="step",
    show_default=True,
    help="Wheel drop profile.",
)
@click.option(
    "--timing",
    type=click.Choice(["procedure", "simultaneous", "sequential"]),
    default="procedure",
    show_default=True,
    help="Each condition's wedge arrangement (c axle by axle, the others "
    "together), all together, or all axle by axle at --speed.",
)
@click.option(
    "--speed",
    "speed_kmh",
    type=float,
    default=3.0,
    show_default=True,
    help="Push-off speed in km/h (axle-by-axle timing, ramp profile).",
)
@click.option(
    "--duration",
    "duration_s",
    type=float,
    default=10.0,
    show_default=True,
    help="Simulated time after the last wheel has dropped, in s.",
)
@click.option("--dt", "dt_s", type=float, default=5e-4, show_default=True, help="Time step in s.")
@click.option(
    "--integrator",
    type=click.Choice(["wilson-theta", "newmark", "exact"]),
    default="wilson-theta",
    show_default=True,
)
@click.option("--theta", type=float, default=1.4, show_default=True, help="Wilson's θ.")
@click.option(
    "--window",
    "initial_window_s",
    type=float,
    default=0.5,
    show_default=True,
    help="Initial energy window in s.",
)
@click.option(
    "--contact",
    is_flag=True,
    help="Also run the nonlinear drop (wheelsets as bodies, contact that cannot "
    "pull) and show how far its identified frequencies move.",
)
@_file_option(
    "--measured", "measured_file", "Recording of a drop test to compare with the simulation."
)
@_file_option(
    "--sensors",
    "sensors_file",
    "Sensor layout YAML (`railmodal vehicle sensors` prints the default).",
)
@_file_option("--json", "json_out", "Write energy shares and identified modes as JSON.")
@_file_option(
    "--plots",
    "plots_dir",
    "Folder for PNG figures (time histories, energy ratios, spectra).",
    folder=True,
)
@REPORT_OPTION
def droptest_command(
    preset: str | None,
    vehicle_file: Path | None,
    condition: str,
    height_m: float,
    profile: Profile,
    timing: Timing,
    speed_kmh: float,
    duration_s: float,
    dt_s: float,
    integrator: Integrator,
    theta: float,
    initial_window_s: float,
    contact: bool,
    measured_file: Path | None,
    sensors_file: Path | None,
    json_out: Path | None,
    plots_dir: Path | None,
    report_out: Path | None,
) -> None:
    """Simulate wedge drop tests, split the energy over the modes (MEM), identify the
    damped natural frequencies per motion (FFT peak picking, as the paper) and by ERA, and
    check the linear model's assumptions."""
    from railmodal.cli._common import progress_bar
    from railmodal.errors import InputError
    from railmodal.io.results import write_json
    from railmodal.io.vehicle import resolve_vehicle
    from railmodal.vehicle.drop_analysis import drop_study
    from railmodal.vehicle.droptest import DropSettings, resolve_conditions
    from railmodal.vehicle.model import build_vehicle_model

    parameters = resolve_vehicle(preset, vehicle_file)
    model = build_vehicle_model(parameters)
    settings = DropSettings(
        height_m=height_m,
        profile=profile,
        timing=timing,
        speed_kmh=speed_kmh,
        duration_s=duration_s,
        dt_s=dt_s,
        integrator=integrator,
        theta=theta,
    )
    sensors = None
    if sensors_file is not None:
        from railmodal.vehicle.sensors import load_sensor_layout

        sensors = load_sensor_layout(sensors_file)
    if measured_file is not None and sensors is None:
        raise InputError(
            "--measured needs --sensors LAYOUT.yaml (the channels' positions)", field="sensors"
        )
    conditions = resolve_conditions(condition)
    recording = None
    if measured_file is not None:
        from railmodal.io.readers import read_recording

        recording = read_recording(measured_file)
        if len(conditions) > 1:
            conditions = conditions[:1]
            echo(
                f"--measured: comparing with condition ({conditions[0].name}); give "
                "--condition for another"
            )
    with progress_bar() as progress:
        study = drop_study(
            model,
            conditions,
            settings,
            sensors=sensors,
            initial_window_s=initial_window_s,
            progress=progress,
        )
    fit = study.conditions[0].fit if study.conditions else None
    if fit is not None:
        echo(
            "sensor fit (rigid body per body): "
            + ", ".join(
                f"{body} {fit.sensor_counts[body]} sensors, condition number {cond:.2f}"
                for body, cond in fit.condition_number.items()
            )
            + "".join(f"; not fitted: {m}" for m in fit.missing_bodies)
        )
    for line in study.warnings:  # on stderr, also with --quiet
        click.echo(f"warning: {line}", err=True)
    for analysis in study.conditions:
        c = analysis.condition
        shares = analysis.motion_shares_initial
        print_table(
            f"Condition ({c.name}): {c.description} — energy per motion type",
            ["motion", f"first {initial_window_s:g} s", "after"],
            [
                (kind, f"{100 * value:.1f} %", f"{100 * analysis.motion_shares_decay[kind]:.1f} %")
                for kind, value in shares.items()
                if value >= 0.005 or analysis.motion_shares_decay[kind] >= 0.005
            ],
        )
        if analysis.narrative is not None:
            for line in analysis.narrative.findings:
                echo(f"  ({c.name}) {line}")
    print_table(
        "Per-motion identification (the paper's Table 3): FFT peak, half-power ζ, ERA",
        [
            "motion",
            "cond.",
            "level",
            "f peak (Hz)",
            "ζ half-power",
            "f_d FFT (Hz)",
            "f_d theory (Hz)",
            "err FFT %",
            "err peak %",
            "f_d ERA (Hz)",
            "err ERA %",
        ],
        [
            (
                r.motion_type,
                r.condition or "—",
                "" if r.relative_level is None else f"{100 * r.relative_level:.0f} %",
                _fixed(r.peak_frequency_hz),
                _fixed(r.damping_ratio, 3),
                _fixed(r.damped_frequency_hz),
                _fixed(r.theory_damped_frequency_hz),
                _signed(r.error_percent, 2),
                _signed(r.peak_error_percent, 2),
                _fixed(r.era_frequency_hz),
                _signed(r.era_error_percent, 3),
            )
            for r in study.motion_rows
        ],
    )
    document = study.to_dict()
    shifts = None
    if contact:
        from dataclasses import asdict

        from railmodal.vehicle.contact import ContactOptions, frequency_shifts

        with progress_bar() as progress:
            nonlinear = drop_study(
                model,
                conditions,
                settings,
                sensors=sensors,
                initial_window_s=initial_window_s,
                progress=progress,
                contact=ContactOptions(),
            )
        shifts = frequency_shifts(study.motion_rows, nonlinear.motion_rows)
        for result in nonlinear.contact_results:
            name = result.response.condition.name
            echo(
                f"contact ({name}): longest flight after landing "
                f"{1e3 * result.flight_time_s.max():.0f} ms, largest gap "
                f"{1e3 * result.max_lift_m.max():.1f} mm"
            )
        print_table(
            "Nonlinear drop (unilateral contact) against the linear model",
            [
                "motion",
                "cond.",
                "FFT linear (Hz)",
                "FFT contact (Hz)",
                "shift %",
                "ERA linear (Hz)",
                "ERA contact (Hz)",
                "shift %",
            ],
            [
                (
                    s.motion_type,
                    s.condition or "—",
                    _fixed(s.linear_fft_hz),
                    _fixed(s.contact_fft_hz),
                    _signed(s.fft_shift_percent, 2),
                    _fixed(s.linear_era_hz),
                    _fixed(s.contact_era_hz),
                    _signed(s.era_shift_percent, 3),
                )
                for s in shifts
            ],
        )
        document["contact"] = {
            "options": asdict(ContactOptions()),
            "conditions": [r.to_dict() for r in nonlinear.contact_results],
            "motion_identification": [r.to_dict() for r in nonlinear.motion_rows],
            "frequency_shifts": [asdict(s) for s in shifts],
        }
    comparison = None
    if recording is not None and sensors is not None:  # --measured requires --sensors
        from railmodal.vehicle.measured import compare_measured

        comparison = compare_measured(recording, sensors, model, conditions[0], settings)
        echo(
            f"measured: drop at t = {comparison.drop_time_s:.3f} s "
            f"(correlation refinement {1e3 * comparison.alignment_lag_s:+.1f} ms)"
        )
        for finding in comparison.sensor_findings:
            click.echo(
                f"warning: sensor {finding.sensor} correlates "
                f"{finding.correlation:+.2f} with the rigid-body fit of the others on "
                f"its body ({finding.action})",
                err=True,
            )
        print_table(
            f"Measured vs simulated, condition ({conditions[0].name})",
            [
                "motion",
                "FFT meas. (Hz)",
                "FFT sim. (Hz)",
                "diff %",
                "ζ meas.",
                "ζ sim.",
                "ERA meas. (Hz)",
                "ERA sim. (Hz)",
                "diff %",
                "waveform ρ",
                "NRMSE",
                "SNR (dB)",
            ],
            [
                (
                    r.motion,
                    _fixed(r.measured_fft_hz),
                    _fixed(r.simulated_fft_hz),
                    _signed(r.fft_difference_percent, 2),
                    _fixed(r.measured_damping, 3),
                    _fixed(r.simulated_damping, 3),
                    _fixed(r.measured_era_hz),
                    _fixed(r.simulated_era_hz),
                    _signed(r.era_difference_percent, 2),
                    f"{r.correlation:.3f}",
                    f"{r.nrmse:.3f}",
                    "" if r.snr_db is None else f"{r.snr_db:.0f}",
                )
                for r in comparison.rows
            ],
        )
        document["measured_comparison"] = {
            "recording": str(measured_file),
            "sensors": str(sensors_file),
            **comparison.to_dict(),
        }
    if json_out:
        write_json(json_out, document)
        echo(f"wrote {json_out}")
    if plots_dir:
        from railmodal.plots.decay import plot_spectrum_peaks
        from railmodal.plots.droptest import (
            plot_energy_ratios,
            plot_measured_overlay,
            plot_time_histories,
        )

        for analysis in study.conditions:
            name = analysis.condition.name
            plot_time_histories(analysis.response, plots_dir / f"drop_{name}_time.png")
            plot_energy_ratios(
                analysis.energy,
                plots_dir / f"drop_{name}_energy.png",
                title=f"Condition ({name}): motion-mode energy ratios",
            )
            if analysis.spectrum_peaks is not None:
                plot_spectrum_peaks(
                    plots_dir / f"drop_{name}_spectrum.png",
                    analysis.spectrum_peaks,
                    analysis.era_modes,
                    title=f"Condition ({name}): free-decay spectrum",
                )
        if comparison is not None:
            plot_measured_overlay(comparison, plots_dir / "drop_measured_vs_simulated.png")
        echo(f"wrote figures to {plots_dir}")
    if report_out:
        from dataclasses import asdict

        from railmodal.report import Report
        from railmodal.report.sections import drop_study_section

        report = Report(
            "railmodal vehicle droptest",
            subtitle=parameters.name,
            settings={
                "preset": preset,
                "vehicle_file": str(vehicle_file) if vehicle_file else None,
                "condition": condition,
                **asdict(settings),
                "initial_window_s": initial_window_s,
            },
        )
        drop_study_section(report, study, contact_shifts=shifts, measured=comparison)
        report.render(report_out)
        echo(f"wrote {report_out}")


def _signed(value: float | None, digits: int = 2) -> str:
    """Signed fixed-point text ("" for None)."""
    return "" if value is None else f"{value:+.{digits}f}"


def _fixed(value: float | None, digits: int = 4) -> str:
    """Fixed-point text for tables ("" for None)."""
    return "" if value is None else f"{value:.{digits}f}"
