"""Write a sample interactive report built from synthetic data, to look at the figures.

Usage::

    python benchmarks/sample_report.py [OUT.html]

The data are synthetic stand-ins (a four-mode system, an H-shaped frame wireframe, a plate
surface, the Eq. 15 wheel-polygon orders at D = 0.84 m), not results of railmodal's
workflows; they exercise every figure builder and the page's interactive parts.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from railmodal.modal import Mode, ModeSet
from railmodal.report import (
    Report,
    Wireframe,
    automac_heatmap,
    campbell_chart,
    energy_share_curves,
    mode_shape_animation,
    mode_table,
    node_displacements,
    spectra_with_peaks,
    stabilization_diagram,
    surface_mode_animation,
    verdict_table,
)

MODES_HZ = (43.83, 64.44, 64.97, 76.69)
DAMPING = (0.012, 0.018, 0.015, 0.021)


def synthetic_poles(rng: np.random.Generator):
    """Poles of orders 4..40 converging on ``MODES_HZ`` plus scattered noise poles."""
    freqs, damps, orders, statuses = [], [], [], []
    for order in range(4, 41, 2):
        for n, (f, z) in enumerate(zip(MODES_HZ, DAMPING, strict=True)):
            if order < 6 + 4 * n:
                continue
            settled = order > 10 + 4 * n
            freqs.append(f * (1 + rng.normal(0, 0.0005 if settled else 0.01)))
            damps.append(z * (1 + rng.normal(0, 0.03 if settled else 0.4)))
            orders.append(order)
            statuses.append("stable" if settled else str(rng.choice(["frequency", "new"])))
        for _ in range(order // 8):
            freqs.append(float(rng.uniform(20, 120)))
            damps.append(float(rng.uniform(0.0, 0.1)))
            orders.append(order)
            statuses.append(str(rng.choice(["new", "damping", "vector"], p=[0.8, 0.1, 0.1])))
    return np.array(freqs), np.array(damps), np.array(orders), statuses


def frame_wireframe() -> Wireframe:
    """An H-shaped bogie frame: two side beams (x) joined by two cross beams (y), 18 nodes."""
    xs = np.linspace(-1.3, 1.3, 7)
    nodes, names = [], []
    for side, y in (("L", 1.0), ("R", -1.0)):
        for i, x in enumerate(xs):
            nodes.append((x, y, 0.0))
            names.append(f"{side}{i + 1}")
    for side, x in (("C1", -0.35), ("C2", 0.35)):
        for j, y in enumerate((0.5, -0.5)):
            nodes.append((x, y, 0.0))
            names.append(f"{side}{j + 1}")
    lines = [(i, i + 1) for i in range(6)] + [(7 + i, 8 + i) for i in range(6)]
    # cross beams: side beam node 3 / 4 region to the cross-beam nodes
    lines += [(2, 14), (14, 15), (15, 9), (4, 16), (16, 17), (17, 11)]
    return Wireframe(tuple(names), np.array(nodes), tuple(lines))


def main(out: Path) -> Path:
    rng = np.random.default_rng(7)
    start = time.perf_counter()
    freqs, damps, orders, statuses = synthetic_poles(rng)
    f = np.linspace(0.5, 128, 2048)
    psd = sum(
        1.0 / ((1 - (f / f0) ** 2) ** 2 + (2 * z * f / f0) ** 2)
        for f0, z in zip(MODES_HZ, DAMPING, strict=True)
    ) * 1e-4 + 1e-5 * rng.lognormal(0, 0.3, f.size)
    mpc = np.clip(rng.normal(0.9, 0.1, freqs.size), 0, 1)
    stable_last = [i for i, o in enumerate(orders) if o == 30 and statuses[i] == "stable"]

    frame = frame_wireframe()
    x, y = frame.coordinates_m[:, 0], frame.coordinates_m[:, 1]
    shapes = {
        "frame torsion": np.column_stack([0 * x, 0 * x, x * y]),
        "side-beam lateral bending": np.column_stack([0 * x, np.cos(math.pi * x / 2.6), 0 * x]),
        "side-beam vertical bending": np.column_stack(
            [0 * x, 0 * x, np.cos(math.pi * x / 2.6) - 0.3]
        ),
        "side-beam horizontal bending": np.column_stack(
            [0.2 * np.sign(y), np.sin(math.pi * x / 2.6) * np.sign(y), 0 * x]
        ),
    }
    # A sensor ModeSet: vertical + lateral accelerometers on every node, slightly complex.
    dofs = [(name, d) for name in frame.node_names for d in ("+y", "+z")]
    modes = []
    for (label, disp), f0, z in zip(shapes.items(), MODES_HZ, DAMPING, strict=True):
        values = np.array(
            [disp[i, 1 if d == "y" else 2] for i in range(len(x)) for d in ("y", "z")]
        )
        values = values * np.exp(1j * rng.normal(0, 0.05, values.size))
        modes.append(Mode(f0, z, values, label=label, extra={"MPC": 0.97}))
    sensors = ModeSet(tuple(modes), tuple(f"{n}{d}" for n, d in dofs), source="PolyMAX (synthetic)")

    # FE surface: a triangulated 2.6 m × 2 m plate with a torsion-like mode.
    nx, ny = 27, 21
    gx, gy = np.meshgrid(np.linspace(-1.3, 1.3, nx), np.linspace(-1.0, 1.0, ny), indexing="ij")
    surface_xyz = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    index = np.arange(nx * ny).reshape(nx, ny)
    tri = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = index[i, j], index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]
            tri += [(a, b, c), (a, c, d)]
    surface_disp = np.column_stack([0 * gx.ravel(), 0 * gx.ravel(), gx.ravel() * gy.ravel()])

    report = Report(
        "railmodal sample report",
        subtitle="synthetic data exercising every interactive figure",
        settings={"script": "benchmarks/sample_report.py", "seed": 7},
    )
    oma = report.add_section(
        "Operational modal analysis",
        "Click a pole to add it to the **picked poles** table; click it again to drop it. "
        "The table downloads as CSV or JSON.",
    )
    oma.add_figure(
        stabilization_diagram(
            freqs,
            damps,
            orders,
            statuses,
            spectrum_frequencies_hz=f,
            spectrum=psd,
            extra_columns={"MPC": mpc},
            preselected=stable_last[:2],
        ),
        caption="Stabilization diagram over the sum of the power spectra.",
    )
    oma.add_table(mode_table(sensors, extra_keys=("MPC",)))
    oma.add_gallery(
        [
            mode_shape_animation(
                frame,
                node_displacements(m.shape, dofs, frame.node_names),
                title=f"mode {n}: {m.label}, {m.frequency_hz:.2f} Hz, "
                f"ζ = {100 * m.damping_ratio:.2f} %",
            )
            for n, m in enumerate(sensors, start=1)
        ],
        [f"mode {n}: {m.label}" for n, m in enumerate(sensors, start=1)],
        caption="Identified mode shapes on the sensor wireframe (press play).",
    )
    oma.add_figure(automac_heatmap(sensors), caption="AutoMAC of the identified modes.")
    oma.add_settings({"method": "polymax", "max_order": 40, "band_hz": [0.5, 128.0]})

    fe = report.add_section("Finite-element modes")
    fe.add_figure(
        surface_mode_animation(
            surface_xyz, np.array(tri), surface_disp, title="FE mode 1: torsion"
        ),
        caption="FE surface mode (Mesh3d), coloured by displacement magnitude.",
    )

    drop = report.add_section("Drop test")
    t = np.linspace(0, 3, 301)
    raw = np.vstack([np.exp(-t / 0.4), 0.6 * np.exp(-t / 1.2), 0.3 + 0 * t, 0.2 * (1 - np.exp(-t))])
    drop.add_figure(
        energy_share_curves(t, raw / raw.sum(axis=0), ["bounce", "pitch", "roll", "bogie"]),
        caption="Share of the vibration energy per mode after the drop.",
    )
    fd = np.linspace(0, 20, 801)
    spec = np.vstack(
        [
            1 / np.hypot(1 - (fd / 1.1) ** 2, 0.1 * fd / 1.1)
            + 1 / np.hypot(1 - (fd / 8.0) ** 2, 0.2),
            0.5 / np.hypot(1 - (fd / 1.6) ** 2, 0.12 * fd / 1.6),
        ]
    )
    drop.add_figure(
        spectra_with_peaks(
            fd,
            spec,
            ["carbody vertical", "carbody pitch"],
            peaks_hz=[[1.1, 8.0], [1.6]],
            title="Decay spectra",
        ),
    )

    plan = report.add_section("Frequency planning")
    v = np.linspace(60, 140, 161)
    excitations = {f"polygon order {r}": v * r / (3.6 * math.pi * 0.84) for r in range(1, 6)}
    plan_modes = [
        {
            "label": "frame torsion AW0",
            "frequency_hz": 43.829,
            "band_low_hz": 0.85 * 43.829,
            "band_high_hz": 1.15 * 43.829,
        },
        {
            "label": "frame mode 2",
            "frequency_hz": 64.44,
            "band_low_hz": 0.85 * 64.44,
            "band_high_hz": 1.15 * 64.44,
        },
    ]
    plan.add_figure(
        campbell_chart(
            v,
            excitations,
            plan_modes,
            operating_speeds_kmh=(100, 120),
            conflicts=[{"speed_kmh": 100, "frequency_hz": 42.10, "label": "order 4 at 100 km/h"}],
        ),
        caption="Campbell chart with the ±15 % avoid bands (Eq. 11).",
    )
    plan.add_table(
        verdict_table(
            [("order", "order"), ("frequency_hz", "f at 100 km/h (Hz)"), ("verdict", "verdict")],
            [
                {
                    "order": r,
                    "frequency_hz": 100 * r / (3.6 * math.pi * 0.84),
                    "verdict": "violates" if r in (4, 5) else "clear",
                }
                for r in range(1, 6)
            ],
            caption="Wheel-polygon orders against the first frame mode (AW0).",
        )
    )
    path = report.render(out)
    size = path.stat().st_size
    print(f"wrote {path} ({size / 1e6:.2f} MB) in {time.perf_counter() - start:.2f} s")
    return path


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("sample_report.html"))
