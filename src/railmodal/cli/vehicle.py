"""``railmodal vehicle``: the 12-DOF vehicle system model and its modes."""

from __future__ import annotations

from pathlib import Path

import click

from railmodal.cli._common import echo, print_table

PRESET_OPTION = click.option(
    "--preset", default=None, help="Shipped parameter set (see `railmodal vehicle presets`)."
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
def modes_command(
    preset: str | None,
    vehicle_file: Path | None,
    json_out: Path | None,
    csv_out: Path | None,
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
