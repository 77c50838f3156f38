"""``railmodal demo``: the main job — both papers end to end on the embedded defaults."""

from __future__ import annotations

import click

from railmodal.cli._common import echo, print_table, progress_bar


@click.command("demo")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default="railmodal-demo",
    show_default=True,
    help="Output folder.",
)
@click.option(
    "--quick", is_flag=True, help="Short smoke-test run (coarse FE mesh, 15 s records): under 30 s."
)
@click.option("--no-report", is_flag=True, help="Skip the HTML report.")
def demo(out_dir: str, quick: bool, no_report: bool) -> None:
    """Vehicle modes, drop tests, FE modes, synthetic OMA, correlation and the frequency plan,
    with JSON/CSV/PNG results and one offline HTML report."""
    from railmodal.demo import run_demo

    with progress_bar() as progress:
        result = run_demo(out_dir, quick=quick, progress=progress, report_html=not no_report)
    s = result.summary
    rows = [
        (
            "vehicle",
            f"{s['vehicle']['modes']} modes; first {s['vehicle']['first_mode']}; "
            f"drop (a) decays in {s['vehicle']['dominant_after_drop_a']}",
        ),
        (
            "drop identification",
            f"worst error ERA {s['vehicle']['drop_worst_era_error_percent']:.3f} %, "
            f"FFT {s['vehicle']['drop_worst_fft_error_percent']:.2f} %",
        ),
        (
            "FE frame",
            f"{s['fem']['n_dof']} DOF; free {s['fem']['free_hz']} Hz; "
            + "; ".join(
                f"{k.replace('_hz', '').replace('_', ' ')} {v} Hz"
                for k, v in s["fem"].items()
                if k.startswith("constrained")
            ),
        ),
        (
            "test article",
            "not the FE model: "
            + "; ".join(
                f"{d['what']} {d['model']} → {d['true']}" for d in s["true_system"]["differences"]
            ),
        ),
        *[
            (f"PolyMAX {name}", ", ".join(f"{f:g}" for f in freqs) + " Hz")
            for name, freqs in s["oma"].items()
        ],
        *[
            (
                f"correlation {state}",
                f"mean |Δf| {c['mean_abs_deviation_percent']} %, "
                f"max {c['max_abs_deviation_percent']} %, {c['pairs']} pairs",
            )
            for state, c in s["correlation"].items()
        ],
        (
            "frequency plan",
            f"{s['plan']['checks']} checks, {s['plan']['failed']} failed, "
            f"{s['plan']['conflicts']} conflict ranges at 100–120 km/h",
        ),
        ("time", ", ".join(f"{k} {v:.1f} s" for k, v in s["timings_s"].items())),
    ]
    print_table("railmodal demo", ["step", "result"], rows)
    if result.report_path:
        echo(f"report: {result.report_path}")
    echo(f"{len(result.files)} files in {result.out_dir}")
