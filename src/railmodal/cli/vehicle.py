"""``railmodal vehicle``: the 12-DOF vehicle system model and its modes."""

from __future__ import annotations

from pathlib import Path

import click

from railmodal.cli._common import echo, print_table

PRESET_OPTION = click.option(
    "--preset", default=None, help="Shipped parameter set (see `railmodal vehicle presets`)."
)
REPORT_OPTION = click.option(
    "--report", "report_out", type=click.Path(dir_okay=False, path_type=Path), default=None,
    help="Write an interactive, offline HTML report.",
)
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
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the damped modes as JSON.")
@click.option("--csv", "csv_out", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the damped modes as CSV.")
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
    from railmodal.vehicle.model import build_model
    from railmodal.vehicle.modes import vehicle_modes

    parameters = resolve_vehicle(preset, vehicle_file)
    model = build_model(parameters)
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
    document_extra = {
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

        report = Report("railmodal vehicle modes", subtitle=parameters.name, settings={
            "preset": preset, "vehicle_file": str(vehicle_file) if vehicle_file else None})
        vehicle_modes_section(report, model, result)
        report.add_section("Vehicle parameters").add_settings(
            parameters.model_dump(mode="json"), title="Parameters (SI units)")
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


@vehicle.command("droptest")
@PRESET_OPTION
@VEHICLE_OPTION
@click.option("--condition", default="all", show_default=True,
              help="a, b, c, d, all, a comma list (a,c) or wheel names (axle1.left,axle1.right).")
@click.option("--height", "height_m", type=float, default=0.02, show_default=True,
              help="Drop height in m.")
@click.option("--profile", type=click.Choice(["step", "freefall", "ramp"]), default="step",
              show_default=True, help="Wheel drop profile.")
@click.option("--timing", type=click.Choice(["simultaneous", "sequential"]),
              default="simultaneous", show_default=True,
              help="All dropping wheels leave together, or axle by axle at --speed.")
@click.option("--speed", "speed_kmh", type=float, default=3.0, show_default=True,
              help="Vehicle speed in km/h (sequential timing, ramp profile).")
@click.option("--duration", "duration_s", type=float, default=10.0, show_default=True,
              help="Simulated time in s.")
@click.option("--dt", "dt_s", type=float, default=1e-3, show_default=True,
              help="Time step in s.")
@click.option("--integrator", type=click.Choice(["wilson-theta", "newmark", "exact"]),
              default="wilson-theta", show_default=True)
@click.option("--theta", type=float, default=1.4, show_default=True, help="Wilson's θ.")
@click.option("--window", "initial_window_s", type=float, default=0.5, show_default=True,
              help="Initial energy window in s.")
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=Path),
              help="Write energy shares and identified modes as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Folder for PNG figures (time histories, energy ratios, spectra).")
@REPORT_OPTION
def droptest_command(
    preset: str | None,
    vehicle_file: Path | None,
    condition: str,
    height_m: float,
    profile: str,
    timing: str,
    speed_kmh: float,
    duration_s: float,
    dt_s: float,
    integrator: str,
    theta: float,
    initial_window_s: float,
    json_out: Path | None,
    plots_dir: Path | None,
    report_out: Path | None,
) -> None:
    """Simulate wedge drop tests, split the energy over the modes (MEM) and identify
    the damped natural frequencies from the free decay (FFT peaks and ERA)."""
    from railmodal.cli._common import progress_bar
    from railmodal.io.results import write_json
    from railmodal.io.vehicle import resolve_vehicle
    from railmodal.vehicle.drop_analysis import drop_study
    from railmodal.vehicle.droptest import DropSettings, resolve_conditions
    from railmodal.vehicle.model import build_model

    parameters = resolve_vehicle(preset, vehicle_file)
    model = build_model(parameters)
    settings = DropSettings(
        height_m=height_m, profile=profile, timing=timing, speed_kmh=speed_kmh,
        duration_s=duration_s, dt_s=dt_s, integrator=integrator, theta=theta,
    )
    conditions = resolve_conditions(condition)
    with progress_bar() as progress:
        study = drop_study(model, conditions, settings, initial_window_s=initial_window_s,
                           progress=progress)
    for analysis in study.conditions:
        shares = sorted(analysis.shares_initial.items(), key=lambda kv: -kv[1])
        print_table(
            f"Condition ({analysis.condition.name}): {analysis.condition.description} — "
            f"energy shares",
            ["mode", f"first {initial_window_s:g} s", "after", "excited"],
            [
                (label, f"{100 * value:.1f} %",
                 f"{100 * analysis.shares_decay[label]:.1f} %",
                 label in analysis.excited)
                for label, value in shares
                if value >= 0.01 or analysis.shares_decay[label] >= 0.01
            ],
        )
        print_table(
            f"Condition ({analysis.condition.name}): identified damped natural frequencies",
            ["mode", "method", "f_d theory (Hz)", "f_d identified (Hz)", "error %",
             "ζ theory", "ζ identified"],
            [
                (row.label, row.method, _fixed(row.theoretical_damped_frequency_hz),
                 _fixed(row.identified_damped_frequency_hz),
                 None if row.error_percent is None else f"{row.error_percent:+.3f}",
                 _fixed(row.theoretical_damping_ratio), _fixed(row.identified_damping_ratio))
                for row in analysis.identified
            ],
        )
        echo(f"dominant mode after the initial window: {analysis.dominant_decay}")
    if json_out:
        write_json(json_out, study.to_dict())
        echo(f"wrote {json_out}")
    if plots_dir:
        from railmodal.plots.decay import plot_spectrum_peaks
        from railmodal.plots.droptest import plot_energy_ratios, plot_time_histories

        for analysis in study.conditions:
            name = analysis.condition.name
            plot_time_histories(analysis.response, plots_dir / f"drop_{name}_time.png")
            plot_energy_ratios(analysis.energy, plots_dir / f"drop_{name}_energy.png",
                               title=f"Condition ({name}): motion-mode energy ratios")
            if analysis.spectrum_peaks is not None:
                plot_spectrum_peaks(plots_dir / f"drop_{name}_spectrum.png",
                                    analysis.spectrum_peaks, analysis.era_modes,
                                    title=f"Condition ({name}): free-decay spectrum")
        echo(f"wrote figures to {plots_dir}")
    if report_out:
        from dataclasses import asdict

        from railmodal.report import Report
        from railmodal.report.sections import drop_study_section

        report = Report("railmodal vehicle droptest", subtitle=parameters.name, settings={
            "preset": preset, "vehicle_file": str(vehicle_file) if vehicle_file else None,
            "condition": condition, **asdict(settings), "initial_window_s": initial_window_s})
        drop_study_section(report, study)
        report.render(report_out)
        echo(f"wrote {report_out}")


def _fixed(value: float | None, digits: int = 4) -> str:
    """Fixed-point text for tables ("" for None)."""
    return "" if value is None else f"{value:.{digits}f}"
