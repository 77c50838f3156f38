"""``railmodal oma``: operational modal analysis of a recording, and comparison of conditions.

Two forms share the group::

    railmodal oma RECORDING [--method polymax|ssi|fdd] [--fmin HZ] [--fmax HZ] ...
    railmodal oma compare A.json B.json [C.json ...] [--names AW0,AW3,...]

The first argument selects the form: ``compare`` runs the comparison, anything else is a
recording analysed by the hidden default sub-command ``run``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from railmodal.cli._common import echo, print_table, progress_bar
from railmodal.errors import InputError


class _RecordingOrCommandGroup(click.Group):
    """A group whose unknown first argument is a recording for the default ``run``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)

    def list_commands(self, ctx: click.Context) -> list[str]:
        return ["compare"]


@click.group(cls=_RecordingOrCommandGroup)
def oma() -> None:
    """Operational modal analysis (PolyMAX, SSI-cov, FDD) of ambient vibration records.

    \b
    railmodal oma RECORDING [options]     identify modes (see `railmodal oma run --help`)
    railmodal oma compare A.json B.json   pair modes across conditions, % change table
    """


def _csv_list(value: str | None, kind: type, name: str) -> list[Any] | None:
    if not value:
        return None
    try:
        return [kind(item.strip()) for item in value.split(",") if item.strip()]
    except ValueError:
        raise InputError(f"expected a comma-separated list, got {value!r}", field=name) from None


@oma.command("run", hidden=True)
@click.argument("recording", type=click.Path(path_type=Path))
@click.option(
    "--method",
    type=click.Choice(["polymax", "ssi", "fdd"]),
    default="polymax",
    show_default=True,
    help="Identification method.",
)
@click.option(
    "--fmin", "fmin_hz", type=float, default=None, help="Lowest frequency of interest [Hz]."
)
@click.option(
    "--fmax",
    "fmax_hz",
    type=float,
    default=None,
    help="Highest frequency of interest [Hz] (default 0.4 × sample rate).",
)
@click.option(
    "--max-order", type=int, default=64, show_default=True, help="Highest PolyMAX order (1–150)."
)
@click.option("--refs", default=None, help="Reference channels, names or 0-based rows: CH,…")
@click.option(
    "--n-refs",
    type=int,
    default=3,
    show_default=True,
    help="Number of automatically chosen references.",
)
@click.option(
    "--n-lags",
    type=int,
    default=None,
    help="Correlation lags at the analysis rate (default: 15 periods of fmin, "
    "at most 1/20 of the record; sets the spectral resolution).",
)
@click.option(
    "--freqs",
    default=None,
    help="Manual selection: approximate mode frequencies [Hz], comma-separated.",
)
@click.option(
    "--cross-check",
    is_flag=True,
    help="Also run the other methods and print a MAC table between methods.",
)
@click.option(
    "--json",
    "json_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write the modes as JSON.",
)
@click.option(
    "--stabilization",
    "png_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write the stabilization diagram as PNG.",
)
@click.option(
    "--report",
    "report_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write an interactive, offline HTML report.",
)
def run(
    recording: Path,
    method: str,
    fmin_hz: float | None,
    fmax_hz: float | None,
    max_order: int,
    refs: str | None,
    n_refs: int,
    n_lags: int | None,
    freqs: str | None,
    cross_check: bool,
    json_out: Path | None,
    png_out: Path | None,
    report_out: Path | None,
) -> None:
    """Identify modes of RECORDING (NPZ: data channels × samples, fs [Hz], channels)."""
    from railmodal.io.readers import read_recording
    from railmodal.io.results import write_json
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis

    record = read_recording(recording)
    warnings = record.checks.warnings if record.checks is not None else []  # set by the reader
    grouped: dict[tuple[str, str], list[str]] = {}
    for issue in warnings:  # one line per finding, channels with the same one joined
        grouped.setdefault((issue.kind, issue.message), []).append(issue.channel or recording.name)
    for (kind, message), where in grouped.items():
        echo(f"check: {kind} on {', '.join(where)}: {message}")
    if fmax_hz is None:
        fmax_hz = 0.4 * record.sample_rate_hz
    if n_lags is not None and n_lags < 8:
        raise InputError(f"must be ≥ 8, got {n_lags}", field="--n-lags")
    references = _csv_list(refs, str, "refs")
    settings = OmaSettings(
        method=method,  # type: ignore[arg-type]
        fmin_hz=fmin_hz,
        fmax_hz=fmax_hz,
        max_order=max_order,
        references=references,
        n_references=n_refs,
        n_lags=n_lags,
        frequencies_hz=_csv_list(freqs, float, "freqs"),
    )
    with progress_bar() as progress:
        result = operational_modal_analysis(record, settings=settings, progress=progress)
    modes = result.modes
    if len(modes) == 0:
        raise InputError(
            _no_mode_reason(result, settings.fmin_hz or 0.0, fmax_hz), source=recording
        )
    rows = [
        [
            i + 1,
            m.frequency_hz,
            m.extra.get("frequency_std_hz"),
            100 * m.damping_ratio,
            None if m.extra.get("damping_std") is None else 100 * m.extra["damping_std"],
            m.extra.get("mpc"),
            m.extra.get("mpd"),
            m.extra.get("n_orders"),
        ]
        for i, m in enumerate(modes)
    ]
    ref_names = ", ".join(modes.coordinates[i] for i in result.references)
    print_table(
        f"{method}: {len(modes)} modes, {record.n_channels} channels, references {ref_names}",
        ["#", "f [Hz]", "σf [Hz]", "ζ [%]", "σζ [%]", "MPC", "MPD [°]", "orders"],
        rows,
    )
    harmonics = (
        [h.frequency_hz for h in result.selection.harmonics]
        if result.selection
        else list(modes.metadata.get("harmonics_hz", []))
    )
    if harmonics:
        echo("harmonics (flagged, not modes): " + ", ".join(f"{h:.2f} Hz" for h in harmonics))
    weak = modes.metadata.get("below_noise_floor_hz") or []
    if weak:
        echo("rejected below the noise floor: " + ", ".join(f"{h:.2f} Hz" for h in weak))
    if cross_check:
        _cross_check(record, settings, result)
    if json_out is not None:
        document = result.to_dict()
        document["recording"] = str(recording)
        write_json(json_out, document)
        echo(f"wrote {json_out}")
    if png_out is not None:
        if result.diagram is None:
            raise InputError(
                "FDD has no stabilization diagram; use --method polymax or ssi",
                field="--stabilization",
            )
        from railmodal.plots.stabilization import plot_stabilization

        plot_stabilization(
            result.diagram,
            png_out,
            result.selection,
            title=f"{recording.name}: {method}",
            fmin_hz=settings.fmin_hz,
            fmax_hz=fmax_hz,
        )
        echo(f"wrote {png_out}")
    if report_out is not None:
        from railmodal.report import Report
        from railmodal.report.sections import oma_section

        report = Report(
            "railmodal oma",
            subtitle=str(recording),
            settings={
                "recording": str(recording),
                "channels": record.n_channels,
                "sample_rate_hz": record.sample_rate_hz,
            },
        )
        oma_section(report, result, title=f"Operational modal analysis: {recording.name}")
        report.render(report_out)
        echo(f"wrote {report_out}")


def _no_mode_reason(result: Any, fmin_hz: float, fmax_hz: float) -> str:
    """One line saying why no mode was reported."""
    meta = result.modes.metadata
    band = f"{fmin_hz:g}–{fmax_hz:g} Hz"
    harmonics = (
        [h.frequency_hz for h in result.selection.harmonics]
        if result.selection
        else list(meta.get("harmonics_hz", []))
    )
    weak = meta.get("below_noise_floor_hz") or []
    parts = []
    if weak:
        parts.append(f"{len(weak)} candidate(s) below the noise floor")
    if harmonics:
        parts.append(f"{len(harmonics)} harmonic(s) flagged")
    if meta.get("constant_channels"):
        parts.append(f"constant channel(s) {', '.join(meta['constant_channels'])} left out")
    detail = (
        "; ".join(parts)
        if parts
        else ("no peak stands out of the noise floor and no pole stabilises")
    )
    return f"no identifiable mode in {band}: {detail}"


def _cross_check(record: Any, settings: Any, result: Any) -> None:
    from dataclasses import replace

    from railmodal.oma.analysis import operational_modal_analysis
    from railmodal.oma.compare import pair_modes

    others = [m for m in ("polymax", "ssi", "fdd") if m != settings.method]
    columns = ["#", f"f {settings.method} [Hz]"]
    lookups = []
    for name in others:
        other = operational_modal_analysis(
            record, settings=replace(settings, method=name, references=list(result.references))
        )
        lookups.append({p.index_a: p for p in pair_modes(result.modes, other.modes)})
        columns += [f"f {name} [Hz]", f"Δf {name} [%]", f"MAC {name}"]
    rows = []
    for index, mode in enumerate(result.modes):
        row: list[Any] = [index + 1, mode.frequency_hz]
        for lookup in lookups:
            pair = lookup.get(index)
            row += (
                [pair.frequency_b_hz, pair.frequency_change_percent, pair.mac]
                if pair
                else [None, None, None]
            )
        rows.append(row)
    print_table("cross-check between methods", columns, rows)


@oma.command("compare")
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--names", default=None, help="Condition names, comma-separated (default: file stems)."
)
@click.option(
    "--min-mac", type=float, default=0.6, show_default=True, help="Minimum MAC for a pair."
)
@click.option(
    "--max-change",
    type=float,
    default=20.0,
    show_default=True,
    help="Maximum frequency change for a pair [%].",
)
@click.option(
    "--json",
    "json_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write the table as JSON.",
)
@click.option(
    "--report",
    "report_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write an interactive, offline HTML report (table and MAC map).",
)
def compare(
    files: tuple[Path, ...],
    names: str | None,
    min_mac: float,
    max_change: float,
    json_out: Path | None,
    report_out: Path | None,
) -> None:
    """Pair the modes of FILES (OMA JSON results) with the first and tabulate % changes."""
    from railmodal.io.results import read_modeset, write_json
    from railmodal.oma.compare import comparison_table

    if len(files) < 2:
        raise InputError("give at least two result files (baseline first)", field="FILES")
    labels = _csv_list(names, str, "names") or [f.stem for f in files]
    if len(labels) != len(files):
        raise InputError(f"{len(labels)} names for {len(files)} files", field="--names")
    sets = [read_modeset(f) for f in files]
    columns, rows = comparison_table(
        sets, labels, min_mac=min_mac, max_frequency_change=max_change / 100
    )
    print_table(f"modes of {labels[0]} across conditions", columns, rows)
    if json_out is not None:
        write_json(
            json_out,
            {
                "conditions": labels,
                "files": [str(f) for f in files],
                "columns": columns,
                "rows": rows,
            },
        )
        echo(f"wrote {json_out}")
    if report_out is not None:
        from railmodal.report import Report
        from railmodal.report.sections import oma_comparison_section

        report = Report(
            "railmodal oma compare",
            subtitle=", ".join(labels),
            settings={
                "files": [str(f) for f in files],
                "min_mac": min_mac,
                "max_change_percent": max_change,
            },
        )
        oma_comparison_section(
            report,
            dict(zip(labels, sets, strict=True)),
            min_mac=min_mac,
            max_frequency_change=max_change / 100,
        )
        report.render(report_out)
        echo(f"wrote {report_out}")
