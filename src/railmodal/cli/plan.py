"""``railmodal plan`` (frequency planning) and ``railmodal correlate`` (test–FE correlation).

``railmodal plan PLAN.yaml`` evaluates a plan file, ``railmodal plan template`` prints a
commented plan file, and the quick form ``railmodal plan --mode 43.829 --speed 100:120
--orders 1-5 --diameter 0.84`` checks wheel-polygon orders against modes given on the
command line (or ``--modes FILE.json`` mode sets, one load condition per file).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
import numpy as np

from railmodal.cli._common import echo, print_table
from railmodal.errors import InputError

_PATH = click.Path(dir_okay=False, path_type=Path)
_ROW_LIMIT = 60


def _ranges_text(ranges) -> str:
    return ", ".join(f"{a:.4g}" if a == b else f"{a:.4g}–{b:.4g}" for a, b in ranges)


def _quick_plan(modes, mode_files, speed, diameters, orders, criteria, component, max_modes):
    from railmodal.io.results import read_modeset
    from railmodal.planning.criteria import builtin_criteria, resolve_criteria
    from railmodal.planning.excitations import wheel_polygon
    from railmodal.planning.plan import FrequencyPlan, PlanCase
    from railmodal.planning.schema import parse_orders, parse_range, select_modes

    if speed is None:
        raise InputError(
            "the quick form needs --speed (km/h: 100, 100:120 or 100:120:5)", field="--speed"
        )
    speeds = parse_range(
        speed, "--speed", default_step=1.0, minimum=0.0, maximum=600.0, unit="km/h"
    )
    grids = [
        parse_range(d, "--diameter", default_step=0.01, minimum=0.3, maximum=1.5, unit="m")
        for d in (diameters or ("0.84",))
    ]
    diameter_grid = np.unique(np.concatenate(grids))
    chosen = resolve_criteria(criteria, builtin_criteria(), "--criterion")
    cases = []
    if modes:
        cases.append(
            PlanCase(component, "", np.array(modes, dtype=float), chosen, source="command line")
        )
    for path in mode_files:
        if not Path(path).is_file():
            raise InputError("mode file does not exist", source=path)
        freqs, labels = select_modes(read_modeset(path), max_modes, (0.0, np.inf))
        freqs_ok = freqs > 0
        cases.append(
            PlanCase(
                component,
                Path(path).stem,
                freqs[freqs_ok],
                chosen,
                tuple(lab for lab, k in zip(labels, freqs_ok, strict=True) if k),
                source=str(path),
            )
        )
    excitation = wheel_polygon(parse_orders(orders, "--orders"))
    return FrequencyPlan((excitation,), tuple(cases), speeds, diameter_grid)


def _csv_text(rows) -> str:
    buffer = io.StringIO()
    writer = None
    for row in rows:
        if writer is None:
            writer = csv.DictWriter(buffer, fieldnames=list(row), lineterminator="\n")
            writer.writeheader()
        writer.writerow(row)
    return buffer.getvalue()


def _write_tables(
    rows: Callable[[], Any],
    rows_name: str,
    csv_out: str | Path | None,
    document: Callable[[], Any],
    document_name: str,
    json_out: str | Path | None,
) -> None:
    """Write ``rows()`` as CSV to ``csv_out`` and ``document()`` as JSON to ``json_out``
    (each if given), saying so."""
    if csv_out is not None:
        from railmodal.io.atomic import atomic_write_text

        atomic_write_text(csv_out, _csv_text(rows()))
        echo(f"{rows_name} written to {csv_out}")
    if json_out is not None:
        from railmodal.io.results import write_json

        write_json(json_out, document())
        echo(f"{document_name} written to {json_out}")


def _print_plan(result, all_checks: bool) -> None:
    plan = result.plan

    def span(values, unit):
        lo, hi = float(values.min()), float(values.max())
        return f"{lo:g} {unit}" if lo == hi else f"{values.size} values {lo:g}–{hi:g} {unit}"

    if plan.title:
        echo(plan.title)
    echo(
        f"{len(plan.excitations)} excitation(s), {plan.line_order.size} order line(s), "
        f"speed {span(plan.speeds_kmh, 'km/h')}, wheel diameter {span(plan.diameters_m, 'm')}: "
        f"{result.n_checks} checks, {result.n_failed} failed, "
        f"{len(result.conflicts)} conflict range(s)"
    )
    # verdicts side by side: one column per load condition of each component
    conditions: dict[str, list[int]] = {}
    for index, case in enumerate(plan.cases):
        conditions.setdefault(case.component, []).append(index)
    verdicts = {(v.case_index, v.criterion, v.line_index): v for v in result.verdicts()}
    for component, case_indices in conditions.items():
        names = [plan.cases[i].condition or "verdict" for i in case_indices]
        criteria: list[str] = []
        for i in case_indices:
            criteria.extend(k.name for k in plan.cases[i].criteria if k.name not in criteria)
        rows = []
        for line in range(plan.line_order.size):
            exc, order = result.line_name(line)
            for name in criteria:
                cells = []
                failing = False
                for i in case_indices:
                    v = verdicts.get((i, name, line))
                    if v is None:
                        cells.append("")
                    elif v.passed:
                        cells.append(f"ok {v.worst_margin_percent:+.1f} %")
                    else:
                        failing = True
                        cells.append(f"FAIL {_ranges_text(v.speed_ranges_kmh)}")
                rows.append((failing, [exc, order, name, *cells]))
        shown = rows if len(rows) <= _ROW_LIMIT else [r for r in rows if r[0]]
        title = f"{component}: FAIL at speeds (km/h) or ok with margin (% of f_n)"
        if len(shown) < len(rows):
            title += f" — {len(rows) - len(shown)} passing rows not shown"
        print_table(
            title, ["excitation", "order", "criterion", *names], [cells for _, cells in shown]
        )
    conflict_rows = result.conflict_rows()
    if conflict_rows:
        conflict_table = [
            (
                f"{c['component']} {c['condition']}".strip(),
                f"{c['excitation']} {c['order']}",
                c["diameter_m"],
                c["mode_frequency_hz"],
                c["criterion"],
                _ranges_text([(c["speed_from_kmh"], c["speed_to_kmh"])]),
                c["worst_margin_percent"],
            )
            for c in conflict_rows[:_ROW_LIMIT]
        ]
        title = "conflicts: speed ranges where an order lies in a band"
        if len(conflict_rows) > _ROW_LIMIT:
            title += f" (first {_ROW_LIMIT} of {len(conflict_rows)}; all in --json)"
        _compact_table(
            title,
            [
                "case",
                "excitation",
                "D (m)",
                "f_n (Hz)",
                "criterion",
                "speed (km/h)",
                "worst margin %",
            ],
            conflict_table,
            collapsible={"case", "D (m)", "f_n (Hz)", "criterion"},
        )
    if all_checks or result.n_checks <= 40:
        check_table = [
            (
                f"{r['component']} {r['condition']}".strip(),
                f"{r['excitation']} {r['order']}",
                r["speed_kmh"],
                r["diameter_m"],
                r["frequency_hz"],
                r["mode_frequency_hz"],
                r["criterion"],
                r["ratio"],
                r["margin_percent"],
                "pass" if r["passed"] else "FAIL",
            )
            for r in result.check_rows()
        ]
        _compact_table(
            "checks, λ = f/f_n",
            [
                "case",
                "excitation",
                "v (km/h)",
                "D (m)",
                "f (Hz)",
                "f_n (Hz)",
                "criterion",
                "λ",
                "margin %",
                "verdict",
            ],
            check_table,
            collapsible={"case", "v (km/h)", "D (m)", "f_n (Hz)", "criterion"},
        )


def _compact_table(title, columns, rows, collapsible) -> None:
    """Print a table, moving columns that hold one value for all rows into the title."""
    keep = []
    notes = []
    for index, name in enumerate(columns):
        values = {row[index] for row in rows}
        if name in collapsible and len(values) == 1:
            value = next(iter(values))
            if value != "":
                symbol, _, unit = name.partition(" (")
                text = f"{value:g}" if isinstance(value, float) else str(value)
                notes.append(f"{symbol} = {text} {unit.rstrip(')')}".rstrip())
        else:
            keep.append(index)
    if notes:
        title = f"{title} ({', '.join(notes)})"
    print_table(title, [columns[i] for i in keep], [[row[i] for i in keep] for row in rows])


@click.command("plan")
@click.argument("plan_file", required=False, metavar="[PLAN.yaml | template]")
@click.option("--json", "json_out", type=_PATH, help="Write checks, conflicts, verdicts (JSON).")
@click.option("--csv", "csv_out", type=_PATH, help="Write the check table (CSV).")
@click.option("--chart", "chart_out", type=_PATH, help="Write a Campbell chart (PNG).")
@click.option("--chart-criterion", help="Criterion drawn in the chart (default: the first).")
@click.option(
    "--chart-diameter",
    type=float,
    metavar="M",
    help="Wheel diameter of the chart's lines (default: the largest).",
)
@click.option(
    "--mode",
    "modes",
    type=float,
    multiple=True,
    metavar="HZ",
    help="Quick form: a mode frequency in Hz (repeat).",
)
@click.option(
    "--modes",
    "mode_files",
    type=_PATH,
    multiple=True,
    metavar="FILE.json",
    help="Quick form: a mode-set JSON, one load condition per file (repeat).",
)
@click.option(
    "--max-modes",
    type=click.IntRange(min=1),
    help="Quick form: use the lowest N modes of each file.",
)
@click.option("--speed", metavar="KMH", help="Speeds in km/h: 100, 100:120 (1 km/h) or 100:120:5.")
@click.option(
    "--diameter",
    "diameters",
    multiple=True,
    metavar="M",
    help="Wheel diameters in m: 0.84 or 0.77:0.84[:step] (repeat; default 0.84).",
)
@click.option(
    "--orders",
    default="1-20",
    show_default=True,
    help="Quick form: wheel-polygon orders, e.g. 1-5 or 1,3,5.",
)
@click.option(
    "--criterion",
    "criteria",
    multiple=True,
    help="Quick form: eq9, eq10, eq11, eq14 (repeat; default eq10, eq11, eq14).",
)
@click.option(
    "--component", default="component", show_default=True, help="Quick form: component name."
)
@click.option("--all-checks", is_flag=True, help="Print every check, not only verdicts.")
@click.option("--fail-on-conflict", is_flag=True, help="Exit with code 1 if any check fails.")
@click.option(
    "--report",
    "report_out",
    type=_PATH,
    help="Write an interactive, offline HTML report (Campbell charts, verdicts).",
)
def plan(
    plan_file,
    json_out,
    csv_out,
    chart_out,
    chart_criterion,
    chart_diameter,
    modes,
    mode_files,
    max_modes,
    speed,
    diameters,
    orders,
    criteria,
    component,
    all_checks,
    fail_on_conflict,
    report_out,
):
    """Check modes against wheel-polygon and other excitations (Eq. 9–15).

    PLAN.yaml evaluates a plan file; the word `template` prints a commented plan file
    (use ./template for a file of that name); without a file, --mode/--modes with --speed
    run the quick form on wheel-polygon orders. --speed and --diameter also override a
    plan file's grids.
    """
    from railmodal.io.plan import load_plan_file, template_text
    from railmodal.planning.schema import DEFAULT_CRITERIA

    if plan_file == "template":
        click.echo(template_text(), nl=False)
        return
    quick = bool(modes or mode_files)
    if plan_file is not None and quick:
        raise InputError("give either a plan file or --mode/--modes, not both", field="--mode")
    if plan_file is None and not quick:
        raise InputError(
            "give a plan file, 'template', or --mode/--modes with --speed", field="PLAN"
        )
    if plan_file is not None:
        for name, given in (
            ("--orders", orders != "1-20"),
            ("--criterion", bool(criteria)),
            ("--max-modes", max_modes is not None),
        ):
            if given:
                raise InputError(
                    f"{name} belongs to the quick form; set it in the plan file", field=name
                )
        frequency_plan = load_plan_file(plan_file)
        if speed is not None or diameters:
            frequency_plan = _override_grid(frequency_plan, speed, diameters)
    else:
        frequency_plan = _quick_plan(
            modes,
            mode_files,
            speed,
            diameters,
            orders,
            criteria or DEFAULT_CRITERIA,
            component,
            max_modes,
        )
    result = frequency_plan.evaluate()
    _print_plan(result, all_checks)
    if chart_out is not None:
        from railmodal.plots.planning import save_campbell_chart

        save_campbell_chart(
            result,
            chart_out,
            criterion=chart_criterion,
            diameter_m=chart_diameter,
            title=frequency_plan.title,
        )
        echo(f"chart written to {chart_out}")
    _write_tables(result.check_rows, "checks", csv_out, result.to_dict, "plan result", json_out)
    if report_out is not None:
        from railmodal.report import Report
        from railmodal.report.sections import plan_section

        report = Report(
            "railmodal plan",
            subtitle=str(plan_file or "quick form"),
            settings={
                "plan_file": str(plan_file) if plan_file else None,
                "speed_kmh": speed,
                "diameter_m": list(diameters) or None,
                "orders": None if plan_file else orders,
                "criteria": list(criteria) or None,
            },
        )
        plan_section(report, result, criterion=chart_criterion, diameter_m=chart_diameter)
        report.render(report_out)
        echo(f"report written to {report_out}")
    if fail_on_conflict and result.n_failed:
        raise click.ClickException(
            f"{result.n_failed} of {result.n_checks} checks failed (--fail-on-conflict)"
        ) from None


def _override_grid(frequency_plan, speed, diameters):
    from dataclasses import replace

    from railmodal.planning.schema import parse_range

    changes = {}
    if speed is not None:
        changes["speeds_kmh"] = parse_range(speed, "--speed", 1.0, 0.0, maximum=600.0, unit="km/h")
    if diameters:
        changes["diameters_m"] = np.unique(
            np.concatenate(
                [parse_range(d, "--diameter", 0.01, 0.3, maximum=1.5, unit="m") for d in diameters]
            )
        )
    return replace(frequency_plan, **changes)


@click.command("correlate")
@click.argument("test_file", type=_PATH, metavar="TEST.json")
@click.argument("fe_file", type=_PATH, metavar="FE.json")
@click.option("--json", "json_out", type=_PATH, help="Write pairs, MAC, AutoMAC, CoMAC (JSON).")
@click.option("--csv", "csv_out", type=_PATH, help="Write the pair table (CSV).")
@click.option(
    "--method",
    type=click.Choice(["auto", "mac", "label", "frequency"]),
    default="auto",
    show_default=True,
    help="Pair by MAC on common points, by equal labels, or by frequency.",
)
@click.option(
    "--min-mac",
    type=click.FloatRange(0, 1),
    default=0.5,
    show_default=True,
    help="Smallest MAC of a pair (MAC pairing).",
)
@click.option(
    "--max-deviation",
    type=click.FloatRange(min=0),
    metavar="PERCENT",
    help="Largest |frequency deviation| of a pair, in %.",
)
@click.option(
    "--min-frequency",
    type=click.FloatRange(min=0),
    default=0.1,
    show_default=True,
    metavar="HZ",
    help="Ignore modes below this frequency (rigid-body modes).",
)
@click.option(
    "--report",
    "report_out",
    type=_PATH,
    help="Write an interactive, offline HTML report (pairs, MAC, CoMAC).",
)
def correlate(
    test_file, fe_file, json_out, csv_out, method, min_mac, max_deviation, min_frequency, report_out
):
    """Pair test and FE modes; frequency deviation, MAC, AutoMAC and CoMAC.

    Deviation = 100·(f_FE − f_test)/f_test. Mode sets are ModeSet JSON files (written by
    railmodal oma / fem or ModeSet.to_dict).
    """
    from railmodal.correlate import correlate_modes
    from railmodal.io.results import read_modeset

    sets = []
    for path in (test_file, fe_file):
        modes = read_modeset(path)
        kept = type(modes)(
            modes=tuple(m for m in modes if m.frequency_hz >= min_frequency),
            coordinates=modes.coordinates,
            source=modes.source,
            metadata=modes.metadata,
        )
        if len(kept) == 0:
            raise InputError(f"no mode at or above {min_frequency:g} Hz", source=path)
        sets.append(kept)
    result = correlate_modes(
        sets[0], sets[1], method=method, min_mac=min_mac, max_deviation_percent=max_deviation
    )
    with_mac = result.mac is not None
    rows = [
        (
            r["test_mode"],
            r["test_label"],
            r["f_test_hz"],
            r["fe_mode"],
            r["fe_label"],
            r["f_fe_hz"],
            f"{r['deviation_percent']:+.2f}",
        )
        + ((f"{r['mac']:.3f}",) if with_mac else ())
        for r in result.table_rows()
    ]
    print_table(
        f"test–FE pairs (by {result.method})",
        ["test", "label", "f_test (Hz)", "FE", "label", "f_FE (Hz)", "deviation %"]
        + (["MAC"] if with_mac else []),
        rows,
    )
    echo(
        f"{len(result.pairs)} pair(s): mean |deviation| "
        f"{result.mean_abs_deviation_percent:.2f} %, max |deviation| "
        f"{result.max_abs_deviation_percent:.2f} %"
    )
    if result.unpaired_test or result.unpaired_fe:
        echo(
            f"unpaired test modes: {[i + 1 for i in result.unpaired_test]}, "
            f"unpaired FE modes: {[i + 1 for i in result.unpaired_fe]}"
        )
    if result.comac is not None:
        for name, auto in (("test", result.automac_test), ("FE", result.automac_fe)):
            off = auto - np.diag(np.diag(auto))
            if off.size > 1:
                i, j = np.unravel_index(np.argmax(off), off.shape)
                echo(
                    f"AutoMAC {name}: largest off-diagonal {off[i, j]:.3f} "
                    f"(modes {i + 1} and {j + 1})"
                )
        order = np.argsort(result.comac)
        print_table(
            "CoMAC (lowest first)",
            ["coordinate", "CoMAC"],
            [(result.common_coordinates[k], float(result.comac[k])) for k in order[:20]],
        )
    _write_tables(result.table_rows, "pairs", csv_out, result.to_dict, "correlation", json_out)
    if report_out is not None:
        from railmodal.report import Report
        from railmodal.report.sections import correlation_section

        report = Report(
            "railmodal correlate",
            subtitle=f"{test_file.name} × {fe_file.name}",
            settings={
                "test_file": str(test_file),
                "fe_file": str(fe_file),
                "method": method,
                "min_mac": min_mac,
                "max_deviation_percent": max_deviation,
                "min_frequency_hz": min_frequency,
            },
        )
        correlation_section(report, {fe_file.stem: result})
        report.render(report_out)
        echo(f"report written to {report_out}")
