"""``railmodal fem``: finite-element modes of a structure (the bogie frame by default)."""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import click
import numpy as np

from railmodal.cli._common import echo, print_table, progress_bar

_DIRS = ["x (kg)", "y (kg)", "z (kg)"]


def _template_text() -> str:
    return resources.files("railmodal").joinpath("data/fem/frame.yaml").read_text("utf-8")


def _load(config: str | None):
    from railmodal.fem.config import FEConfig
    from railmodal.io.config import load_config_file, validate_model

    if config is None:
        import yaml

        data = yaml.safe_load(_template_text())
        return validate_model(FEConfig, data, "built-in frame.yaml"), Path("."), None
    data = load_config_file(config)
    return validate_model(FEConfig, data, config), Path(config).resolve().parent, config


@click.group()
def fem() -> None:
    """Finite-element modes, free and constrained (springs, coupled masses, supports)."""


@fem.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--state", type=click.Choice(["free", "constrained"]), default="constrained",
              show_default=True, help="Free structure or with its boundary conditions.")
@click.option("--load", "load", default=None, help="Load condition of the springs (AW0, AW3…).")
@click.option("--n-modes", type=click.IntRange(1, 500), default=None,
              help="Elastic modes wanted (default: the config's n_modes).")
@click.option("--json", "json_out", type=click.Path(dir_okay=False), default=None,
              help="Write modes, effective masses and sensor shapes as JSON.")
@click.option("--vtu", "vtu_out", type=click.Path(dir_okay=False), default=None,
              help="Write full-field mode shapes as VTU for ParaView.")
@click.option("--report", "report_out", type=click.Path(dir_okay=False), default=None,
              help="Write an interactive, offline HTML report.")
def modes(config: str, state: str, load: str | None, n_modes: int | None,
          json_out: str | None, vtu_out: str | None, report_out: str | None) -> None:
    """Compute the elastic modes of the structure in CONFIG (YAML or TOML)."""
    from railmodal.fem.analysis import build_model, solve_state
    from railmodal.fem.describe import vtu_point_data
    from railmodal.fem.mesh import write_mesh
    from railmodal.io.results import write_json

    cfg, base, source = _load(config)
    started = time.perf_counter()
    with progress_bar() as progress:
        model = build_model(cfg, base_dir=base, source=source, progress=progress)
        result = solve_state(model, state, load=load, n_modes=n_modes, progress=progress)
    rows = [
        [j + 1, float(f), lab, *[float(v) for v in em[:3]]]
        for j, (f, lab, em) in enumerate(zip(result.frequencies_hz, result.labels,
                                             result.effective_mass, strict=True))
    ]
    title = f"{state} modes" + (f", load {result.load}" if result.load else "")
    print_table(title, ["#", "f (Hz)", "label", *[f"m_eff {d}" for d in _DIRS]], rows)
    echo(f"{model.mesh.n_dof} DOF ({model.mesh.n_cells} {model.mesh.cell_type}); "
         f"rigid-body modes skipped: {result.rigid_body_frequencies_hz.size}; "
         f"suspension modes skipped: "
         f"{', '.join(f'{f:.2f}' for f in result.suspension_frequencies_hz) or 'none'} Hz; "
         f"{result.factorization}, {time.perf_counter() - started:.1f} s")
    for note in result.notes:
        echo(f"note: {note}")
    if json_out:
        write_json(json_out, result.to_dict())
        echo(f"wrote {json_out}")
    if vtu_out:
        write_mesh(model.mesh, vtu_out,
                   point_data=vtu_point_data(result.vectors, result.frequencies_hz))
        echo(f"wrote {vtu_out}")
    if report_out:
        _report(report_out, "railmodal fem modes", cfg, source, model, results=[result])


@fem.command()
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the meshed frame (gmsh .msh with the named seats).")
@click.option("--config", type=click.Path(dir_okay=False), default=None,
              help="Configuration with a 'frame:' section (default: the built-in one).")
@click.option("--n-modes", type=click.IntRange(1, 100), default=None,
              help="Elastic modes compared (default: the config's n_modes).")
@click.option("--mesh-only", is_flag=True, help="Only mesh (and write) the frame.")
@click.option("--report", "report_out", type=click.Path(dir_okay=False), default=None,
              help="Write an interactive, offline HTML report (with the free and the "
                   "constrained modes of the first load animated).")
def frame(out: str | None, config: str | None, n_modes: int | None, mesh_only: bool,
          report_out: str | None) -> None:
    """Mesh the parametric bogie frame and compare its modes free vs constrained.

    For each elastic mode of the free frame the table gives the matched mode with the
    masses only, the springs only and both (constrained), per load condition, and splits
    the free → constrained shift into the part of the springs, of the masses and of their
    interaction (signed: a negative part lowers the mode).
    """
    from railmodal.errors import InputError
    from railmodal.fem.analysis import build_model, compare_states, mesh_frame_config

    cfg, base, source = _load(config)
    if cfg.frame is None:
        raise InputError("has no 'frame:' section (the built-in frame's parameters)",
                         source=config)
    started = time.perf_counter()
    try:
        mesh = mesh_frame_config(cfg.frame, write_to=out)
    except InputError as exc:
        raise InputError(exc.detail, source=source or "built-in frame.yaml",
                         field=exc.field) from None
    echo(f"frame: {mesh.n_cells} {mesh.cell_type}, {mesh.n_dof} DOF, seats: "
         f"{', '.join(sorted(mesh.surfaces))}")
    if out:
        echo(f"wrote {out}")
    if mesh_only:
        return
    with progress_bar() as progress:
        model = build_model(cfg, base_dir=base, source=source, progress=progress, mesh=mesh)
        cmp = compare_states(model, n_modes=n_modes, progress=progress)
    from railmodal.fem.describe import short_label

    loads = cmp.loads
    f = cmp.frequencies_hz
    columns = ["#", "free mode", "free", "+mass", f"+spr {loads[0]}"]
    columns += [f"con {load}" for load in loads]
    columns += ["Δspr", "Δmass", "Δint"]
    if len(loads) > 1:
        columns += [f"{loads[-1]}-{loads[0]}"]
    contrib = cmp.contributions(loads[0])
    rows = []
    for j, label in enumerate(cmp.labels):
        row = [j + 1, short_label(label), f["free"][j], f["masses"][j],
               f[f"springs {loads[0]}"][j]]
        row += [f[f"constrained {load}"][j] for load in loads]
        row += [contrib["springs"][j], contrib["masses"][j], contrib["interaction"][j]]
        if len(loads) > 1:
            row += [f[f"constrained {loads[-1]}"][j] - f[f"constrained {loads[0]}"][j]]
        rows.append([_fmt_hz(v) if isinstance(v, float) else str(v) for v in row])
    _plain_table("frame modes (Hz): free vs constrained", columns, rows)
    echo(f"+mass / +spr: masses only / springs only ({loads[0]}); con: springs and masses. "
         f"Δspr, Δmass, Δint: the free → con {loads[0]} shift (Hz) split into the springs "
         f"alone, the masses alone and their interaction (negative = lowers the mode). "
         f"'-': no mode with MAC ≥ 0.5. SB/CB: side/cross beams.")
    echo(f"{time.perf_counter() - started:.1f} s")
    if report_out:
        # the states compare_states solved: the free frame and the first load, constrained
        shown = [cmp.results["free"], cmp.results[f"constrained {loads[0]}"]]
        _report(report_out, "railmodal fem frame", cfg, source, model, comparison=cmp,
                results=shown)


def _report(path, title, cfg, source, model, comparison=None, results=()) -> None:
    """Write the FE report (:func:`railmodal.report.sections.fem_section`)."""
    from railmodal.report import Report
    from railmodal.report.sections import fem_section

    report = Report(title, subtitle=str(source or "built-in frame"),
                    settings={"config": str(source or "built-in frame.yaml")})
    fem_section(report, comparison, results, model)
    report.sections[-1].add_settings(cfg.model_dump(mode="json"), title="FE configuration")
    report.render(path)
    echo(f"wrote {path}")


def _plain_table(title: str, columns: list[str], rows: list[list[str]]) -> None:
    """Fixed-width text table (fits wide rows on narrow or piped terminals)."""
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(columns)]
    echo(title)
    echo("  ".join(c.rjust(w) if i != 1 else c.ljust(w)
                   for i, (c, w) in enumerate(zip(columns, widths, strict=True))))
    for r in rows:
        echo("  ".join(v.rjust(w) if i != 1 else v.ljust(w)
                       for i, (v, w) in enumerate(zip(r, widths, strict=True))))


def _fmt_hz(value: float) -> str:
    if value is None or not np.isfinite(value):
        return "-"
    return f"{value:.2f}"


@fem.command()
def template() -> None:
    """Print a commented configuration (the built-in frame in service)."""
    click.echo(_template_text(), nl=False)
