"""``railmodal fem``: finite-element modes of a structure (the bogie frame by default)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from railmodal.cli._common import echo, print_table, progress_bar
from railmodal.io.fe_config import BUILTIN_FRAME_SOURCE

if TYPE_CHECKING:
    from railmodal.fem.analysis import StateComparison

_DIRS = ["x (kg)", "y (kg)", "z (kg)"]


def _load(config: str | None):
    from railmodal.io.fe_config import builtin_frame_config, load_fe_config

    if config is None:
        return builtin_frame_config(), Path("."), None
    return load_fe_config(config), Path(config).resolve().parent, config


@click.group()
def fem() -> None:
    """Finite-element modes, free and constrained (springs, coupled masses, supports)."""


@fem.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option(
    "--state",
    type=click.Choice(["free", "constrained"]),
    default="constrained",
    show_default=True,
    help="Free structure or with its boundary conditions.",
)
@click.option("--load", "load", default=None, help="Load condition of the springs (AW0, AW3…).")
@click.option(
    "--n-modes",
    type=click.IntRange(1, 500),
    default=None,
    help="Elastic modes wanted (default: the config's n_modes).",
)
@click.option(
    "--json",
    "json_out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write modes, effective masses and sensor shapes as JSON.",
)
@click.option(
    "--vtu",
    "vtu_out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write full-field mode shapes as VTU for ParaView.",
)
@click.option(
    "--report",
    "report_out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write an interactive, offline HTML report.",
)
def modes(
    config: str,
    state: str,
    load: str | None,
    n_modes: int | None,
    json_out: str | None,
    vtu_out: str | None,
    report_out: str | None,
) -> None:
    """Compute the elastic modes of the structure in CONFIG (YAML or TOML)."""
    from railmodal.fem.analysis import solve_state
    from railmodal.fem.describe import vtu_point_data
    from railmodal.fem.mesh import write_mesh
    from railmodal.io.fe_config import build_fe_model
    from railmodal.io.results import write_json

    cfg, base, source = _load(config)
    started = time.perf_counter()
    with progress_bar() as progress:
        model = build_fe_model(cfg, base_dir=base, source=source, progress=progress)
        result = solve_state(model, state, load=load, n_modes=n_modes, progress=progress)
    rows = [
        [j + 1, float(f), lab, *[float(v) for v in em[:3]]]
        for j, (f, lab, em) in enumerate(
            zip(result.frequencies_hz, result.labels, result.effective_mass, strict=True)
        )
    ]
    title = f"{state} modes" + (f", load {result.load}" if result.load else "")
    print_table(title, ["#", "f (Hz)", "label", *[f"m_eff {d}" for d in _DIRS]], rows)
    echo(
        f"{model.mesh.n_dof} DOF ({model.mesh.n_cells} {model.mesh.cell_type}); "
        f"rigid-body modes skipped: {result.rigid_body_frequencies_hz.size}; "
        f"suspension modes skipped: "
        f"{', '.join(f'{f:.2f}' for f in result.suspension_frequencies_hz) or 'none'} Hz; "
        f"{result.factorization}, {time.perf_counter() - started:.1f} s"
    )
    for note in result.notes:
        echo(f"note: {note}")
    if json_out:
        write_json(json_out, result.to_dict())
        echo(f"wrote {json_out}")
    if vtu_out:
        write_mesh(
            model.mesh,
            vtu_out,
            point_data=vtu_point_data(result.vectors, result.frequencies_hz.tolist()),
        )
        echo(f"wrote {vtu_out}")
    if report_out:
        _report(report_out, "railmodal fem modes", cfg, source, model, results=[result])


@fem.command()
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the meshed frame (gmsh .msh with the named seats).",
)
@click.option(
    "--config",
    type=click.Path(dir_okay=False),
    default=None,
    help="Configuration with a 'frame:' section (default: the built-in one).",
)
@click.option(
    "--n-modes",
    type=click.IntRange(1, 100),
    default=None,
    help="Elastic modes compared (default: the config's n_modes).",
)
@click.option("--mesh-only", is_flag=True, help="Only mesh (and write) the frame.")
@click.option(
    "--report",
    "report_out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write an interactive, offline HTML report (with the free and the "
    "constrained modes of the first load animated).",
)
def frame(
    out: str | None,
    config: str | None,
    n_modes: int | None,
    mesh_only: bool,
    report_out: str | None,
) -> None:
    """Mesh the parametric bogie frame and compare its modes free vs constrained.

    For each elastic mode of the free frame the table gives the matched mode with the
    masses only, the springs only and both (constrained), per load condition, and splits
    the free → constrained shift into the part of the springs, of the masses and of their
    interaction (signed: a negative part lowers the mode).
    """
    from railmodal.errors import InputError
    from railmodal.fem.analysis import build_model, compare_states, mesh_frame_config

    cfg, _, source = _load(config)
    if cfg.frame is None:
        raise InputError("has no 'frame:' section (the built-in frame's parameters)", source=config)
    started = time.perf_counter()
    try:
        mesh = mesh_frame_config(cfg.frame, write_to=out)
    except InputError as exc:
        raise InputError(
            exc.detail, source=source or BUILTIN_FRAME_SOURCE, field=exc.field
        ) from None
    echo(
        f"frame: {mesh.n_cells} {mesh.cell_type}, {mesh.n_dof} DOF, seats: "
        f"{', '.join(sorted(mesh.surfaces))}"
    )
    if out:
        echo(f"wrote {out}")
    if mesh_only:
        return
    with progress_bar() as progress:
        model = build_model(cfg, source=source, progress=progress, mesh=mesh)
        cmp = compare_states(model, n_modes=n_modes, progress=progress)
    for line in frame_table_lines(cmp):
        echo(line)
    echo(f"{time.perf_counter() - started:.1f} s")
    if report_out:
        # the states compare_states solved: the free frame and the first load, constrained
        shown = [cmp.results["free"], cmp.results[f"constrained {cmp.loads[0]}"]]
        _report(
            report_out, "railmodal fem frame", cfg, source, model, comparison=cmp, results=shown
        )


def frame_table_lines(cmp: StateComparison) -> list[str]:
    """Return the frame table of a :class:`~railmodal.fem.analysis.StateComparison` as text.

    Parameters
    ----------
    cmp : StateComparison
        Free and constrained modes of the frame per load (frequencies in Hz).

    Returns
    -------
    list of str
        The table lines, header first.
    """
    from railmodal.fem.describe import short_label

    loads = cmp.loads
    first, last = loads[0], loads[-1]
    columns = ["#", "free mode", "free", f"+spr {first}"]
    columns += [f"con {load}" for load in loads]
    columns += ["Δspr", "Δmass"]
    if len(loads) > 1:
        columns += [f"{last}-{first} %"]
    columns += ["moved most by", "veers with"]
    parts = cmp.contributions(last)
    con = {load: cmp.shape_frequencies(f"constrained {load}") for load in loads}
    rows = []
    for j in range(cmp.n_free):
        b = int(cmp.shape_match[j])
        row = [
            str(j + 1),
            short_label(cmp.labels[j]),
            _fmt_hz(cmp.frequencies_hz["free"][j]),
            _fmt_hz(cmp.frequencies_hz[f"springs {first}"][j]),
        ]
        row += [_fmt_hz(con[load][j]) for load in loads]
        row += [_fmt_hz(parts["springs"][j]), _fmt_hz(parts["masses"][j])]
        if len(loads) > 1:
            pct = 100 * (con[last][j] / con[first][j] - 1)
            row += ["-" if not np.isfinite(pct) else f"{pct:+.1f}"]
        sens = cmp.sensitivities[f"constrained {last}"][b][:2] if b >= 0 else []
        row += [", ".join(f"{s.parameter} {s.value:+.2f}" for s in sens) or "-"]
        veer = cmp.veered_with(j)
        row += ["; ".join(veer[:2]) + (f" +{len(veer) - 2}" if len(veer) > 2 else "") or "-"]
        rows.append(row)
    widths = [
        max(len(c), *(len(r[i]) for r in rows)) if rows else len(c) for i, c in enumerate(columns)
    ]
    left = {1, len(columns) - 2, len(columns) - 1}
    fmt = lambda cells: "  ".join(  # noqa: E731
        v.ljust(w) if i in left else v.rjust(w)
        for i, (v, w) in enumerate(zip(cells, widths, strict=True))
    )
    out = [
        "frame modes (Hz): free vs constrained, followed continuously along the path",
        fmt(columns),
    ] + [fmt(r) for r in rows]
    out.append(
        f"Path: bare frame → springs ({first}) → equipment masses → load {' → '.join(loads)}. "
        f"+spr: the branch at the end of the springs stage; con: the constrained frame "
        f"mode carrying the free mode's shape (best MAC, ≥ 0.3; '-' none). Δspr, Δmass: the "
        f"shift of the springs and of the masses stage (Hz). {last}-{first}: load effect "
        f"along that branch. 'moved most by': relative sensitivity (∂f/f)/(∂p/p) at "
        f"{last}. 'veers with': modes the branch exchanged shape with in the masses stage."
    )
    first_mode = {load: cmp.first_frame_mode(load) for load in loads}
    b0 = first_mode[first]
    if b0 is not None and all(b is not None for b in first_mode.values()):
        f0 = cmp.frequencies_hz[f"constrained {first}"][b0]
        f1 = cmp.frequencies_hz[f"constrained {last}"][b0]
        out.append(
            f"first frame mode ({short_label(cmp.end_labels[f'constrained {first}'][b0])}"
            f"): {f0:.2f} Hz at {first}, {f1:.2f} Hz at {last} "
            f"({100 * (f1 / f0 - 1):+.1f} %)"
        )
    path = cmp.path
    if path is not None:
        mono = ", ".join(f"{k} {v:.1e}" for k, v in path.monotonicity.items())
        out.append(
            f"checks: Rayleigh monotonicity (largest relative violation per stage) "
            f"{mono}; reduced path vs full solves: {100 * cmp.reduction_error:.3f} %; "
            f"{path.t.size} steps, {len(path.veerings)} veerings"
        )
    return out


def _report(path, title, cfg, source, model, comparison=None, results=()) -> None:
    """Write the FE report (:func:`railmodal.report.sections.fem_section`)."""
    from railmodal.report import Report
    from railmodal.report.sections import fem_section

    report = Report(
        title,
        subtitle=str(source or "built-in frame"),
        settings={"config": str(source or BUILTIN_FRAME_SOURCE)},
    )
    fem_section(report, comparison, results, model)
    report.sections[-1].add_settings(cfg.model_dump(mode="json"), title="FE configuration")
    report.render(path)
    echo(f"wrote {path}")


def _plain_table(title: str, columns: list[str], rows: list[list[str]]) -> None:
    """Fixed-width text table (fits wide rows on narrow or piped terminals)."""
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(columns)]
    echo(title)
    echo(
        "  ".join(
            c.rjust(w) if i != 1 else c.ljust(w)
            for i, (c, w) in enumerate(zip(columns, widths, strict=True))
        )
    )
    for r in rows:
        echo(
            "  ".join(
                v.rjust(w) if i != 1 else v.ljust(w)
                for i, (v, w) in enumerate(zip(r, widths, strict=True))
            )
        )


def _fmt_hz(value: float) -> str:
    if value is None or not np.isfinite(value):
        return "-"
    return f"{value:.2f}"


@fem.command()
def template() -> None:
    """Print a commented configuration (the built-in frame in service)."""
    from railmodal.io.fe_config import builtin_frame_text

    click.echo(builtin_frame_text(), nl=False)
