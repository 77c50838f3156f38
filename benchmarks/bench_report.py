"""Size and speed of a demo-sized report, side by side with plotly's own HTML export.

Usage::

    python benchmarks/bench_report.py [--browser]

Builds the figures a full ``railmodal demo`` report holds (4 stabilization diagrams of 64
orders, 4 galleries of 8 mode shapes on an 18-node wireframe, 2 galleries of 6 FE surface
modes on 5 000 nodes, MAC heat maps, energy shares, spectra, a Campbell chart) from
synthetic arrays, then measures in one run:

* railmodal: ``Report.render`` → one offline file (plotly.js inlined once);
* plotly: ``plotly.io.to_html(fig, include_plotlyjs=True)`` per figure, the offline
  alternative plotly offers (every file inlines plotly.js again);

and, with ``--browser``, the time headless Chromium needs until the railmodal page has
drawn the figures in view (the page draws the others when they are scrolled to) and until
it has drawn all of them.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from railmodal.report import (
    Report,
    Wireframe,
    campbell_chart,
    energy_share_curves,
    mac_heatmap,
    mode_shape_animation,
    spectra_with_peaks,
    stabilization_diagram,
    surface_mode_animation,
)


def _figures(rng: np.random.Generator):
    stab = []
    for _ in range(4):
        orders = np.repeat(np.arange(2, 129, 2), 40)  # 64 orders × 40 poles
        freqs = rng.uniform(1, 150, orders.size)
        stab.append(
            stabilization_diagram(
                freqs,
                rng.uniform(0, 0.1, orders.size),
                orders,
                rng.choice(["stable", "vector", "damping", "frequency", "new"], orders.size),
                spectrum_frequencies_hz=np.linspace(0, 150, 4097),
                spectrum=rng.lognormal(0, 1, 4097),
                extra_columns={"MPC": rng.uniform(0, 1, orders.size)},
            )
        )
    names = tuple(f"S{i + 1}" for i in range(18))
    frame = Wireframe(names, rng.normal(size=(18, 3)), tuple((i, i + 1) for i in range(17)))
    shapes = [
        [
            mode_shape_animation(frame, rng.normal(size=(18, 3)) + 1j * rng.normal(size=(18, 3)))
            for _ in range(8)
        ]
        for _ in range(4)
    ]
    n = 71  # 71 × 71 ≈ 5 000 surface nodes
    gx, gy = np.meshgrid(np.linspace(0, 3, n), np.linspace(0, 2, n), indexing="ij")
    xyz = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    index = np.arange(n * n).reshape(n, n)
    tri = np.vstack(
        [
            np.column_stack(
                [index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel()]
            ),
            np.column_stack(
                [index[:-1, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()]
            ),
        ]
    )
    surfaces = [
        [
            surface_mode_animation(
                xyz,
                tri,
                np.column_stack(
                    [0 * gx.ravel(), 0 * gx.ravel(), np.sin((m + 1) * gx.ravel()) * gy.ravel()]
                ),
            )
            for m in range(6)
        ]
        for _ in range(2)
    ]
    macs = [mac_heatmap(rng.uniform(0, 1, (8, 8)), [f"m{i}" for i in range(8)]) for _ in range(4)]
    t = np.linspace(0, 5, 1001)
    raw = rng.uniform(0.1, 1, (12, t.size))
    energy = energy_share_curves(t, raw / raw.sum(axis=0), [f"mode {i}" for i in range(12)])
    f = np.linspace(0, 20, 2001)
    spectra = spectra_with_peaks(
        f, rng.lognormal(0, 1, (4, f.size)), list("abcd"), peaks_hz=[1.0, 5.0]
    )
    v = np.linspace(20, 160, 281)
    campbell = campbell_chart(
        v,
        {f"order {r}": v * r / (3.6 * math.pi * 0.84) for r in range(1, 21)},
        [
            {
                "label": f"mode {k}",
                "frequency_hz": fk,
                "band_low_hz": 0.85 * fk,
                "band_high_hz": 1.15 * fk,
            }
            for k, fk in enumerate((43.8, 64.4, 65.0, 76.7))
        ],
    )
    return stab, shapes, surfaces, macs, [energy, spectra, campbell]


def _all(stab, shapes, surfaces, macs, others):
    flat = list(stab) + [f for g in shapes for f in g] + [f for g in surfaces for f in g]
    return flat + list(macs) + list(others)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--browser", action="store_true", help="also time headless Chromium")
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    stab, shapes, surfaces, macs, others = _figures(rng)
    t_build = time.perf_counter() - t0
    n_figures = len(_all(stab, shapes, surfaces, macs, others))

    out = Path(tempfile.mkdtemp(prefix="bench_report_"))
    t0 = time.perf_counter()
    report = Report("benchmark report")
    for k in range(4):
        section = report.add_section(f"OMA condition {k + 1}")
        section.add_figure(stab[k])
        section.add_gallery(shapes[k], [f"mode {i + 1}" for i in range(8)])
        section.add_figure(macs[k])
    for k in range(2):
        report.add_section(f"FE {k + 1}").add_gallery(surfaces[k], [f"m{i}" for i in range(6)])
    section = report.add_section("other")
    for figure in others:
        section.add_figure(figure)
    path = report.render(out / "report.html")
    t_render = time.perf_counter() - t0
    size = path.stat().st_size

    import plotly.io as pio

    t0 = time.perf_counter()
    plotly_size = 0
    skipped = 0
    for n, figure in enumerate(_all(stab, shapes, surfaces, macs, others)):
        if figure.get("railmodal", {}).get("harmonic"):
            skipped += 1  # frames exist only in railmodal's page
            continue
        plain = {k: v for k, v in figure.items() if k != "railmodal"}
        text = pio.to_html(plain, include_plotlyjs=True, full_html=True, validate=False)
        target = out / f"plotly_{n}.html"
        target.write_text(text, encoding="utf-8")
        plotly_size += target.stat().st_size
    t_plotly = time.perf_counter() - t0

    print(f"{n_figures} figures built from arrays in {t_build:.2f} s")
    print(f"{'':34s}{'files':>7s}{'size (MB)':>12s}{'write (s)':>11s}")
    print(f"{'railmodal Report.render':34s}{1:7d}{size / 1e6:12.1f}{t_render:11.2f}")
    print(
        f"{'plotly.io.to_html per figure':34s}{n_figures - skipped:7d}"
        f"{plotly_size / 1e6:12.1f}{t_plotly:11.2f}"
        f"   ({skipped} FE figures with page-computed frames left out)"
    )
    if args.browser:
        from playwright.sync_api import sync_playwright

        with sync_playwright() as playwright:
            context = playwright.chromium.launch_persistent_context(
                str(out / "profile"),
                executable_path="/usr/bin/chromium",
                headless=True,
                args=[
                    "--headless",
                    "--no-sandbox",
                    "--disable-gpu",
                    "--disable-quic",
                    "--no-first-run",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                    "--enable-unsafe-swiftshader",
                ],
                viewport={"width": 1400, "height": 1000},
            )
            page = context.new_page()
            t0 = time.perf_counter()
            page.goto(path.as_uri())
            page.wait_for_function("window.railmodal && window.railmodal.ready", timeout=300_000)
            t_ready = time.perf_counter() - t0
            first = page.evaluate("Object.keys(railmodal.figures).length")
            total = page.evaluate("railmodal.drawAll()")
            t_all = time.perf_counter() - t0
            context.close()
        print(
            f"headless Chromium: {first} figures in view drawn {t_ready:.1f} s after opening "
            f"the page; all {total} drawn figures (one per gallery) after {t_all:.1f} s"
        )


if __name__ == "__main__":
    main()
