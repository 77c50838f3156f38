"""The main job: both papers end to end on the embedded defaults.

This is an application layer (like the CLI): it runs the numerical core, writes JSON, CSV
and PNG results and one HTML report into an output folder. Steps:

1. the default vehicle's modes (12-DOF model, ``metro`` preset);
2. the four wedge drop conditions with the motion-mode energy method and the
   identification of damped natural frequencies (the paper's Table 3, with ERA beside FFT);
3. the default bogie frame's FE modes, free and constrained (air springs at AW0 and AW3,
   primary springs, motor and gearbox masses), with the part of each boundary condition;
4. synthetic ambient recordings of a **"true" frame that is not the FE model**
   (:data:`TRUE_SYSTEM`: thinner walls at the plate tolerance, a stiffer rubber and a
   larger air-spring area than the model assumes, a finer mesh in the full run, one
   accelerometer mounted off its nominal point, 5 % sensor noise) at an 18-accelerometer
   layout (vertical and lateral) for the paper's four conditions (AW0/AW3 × before/after
   wheel reprofiling; before reprofiling the worn wheels add polygon harmonics), each
   identified with PolyMAX;
5. test–FE correlation, free vs constrained (the paper's Table 5 comparison): the "test"
   (the true frame, identified) against the FE model, so the constrained deviation is a
   genuine model error whose causes are the listed differences, and the free one adds
   the effect of the boundary conditions;
6. the frequency plan of the identified frame modes against wheel-polygon orders at
   100–120 km/h.

``quick=True`` shortens everything (coarse mesh, fewer tracking steps, shorter records) for
smoke tests.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railmodal.io.atomic import atomic_write_text
from railmodal.io.results import rows_to_csv, write_json, write_modeset_csv, write_modeset_json
from railmodal.modal import ModeSet
from railmodal.progress import ProgressCallback, report

#: The 18 accelerometers: vertical on both side beams at six sections, lateral at three.
ACCELEROMETERS: tuple[str, ...] = (
    *(f"S{i:02d}.z" for i in range(1, 13)),
    "S01.y",
    "S03.y",
    "S06.y",
    "S07.y",
    "S09.y",
    "S12.y",
)

#: Assumed modal damping ratios of the frame modes used for the synthetic recordings.
SYNTHETIC_DAMPING: tuple[float, ...] = (0.012, 0.018, 0.010, 0.022, 0.015, 0.009)

#: How the demo's "true" frame (the one the synthetic recordings come from) differs from
#: the FE model it is compared with. Each entry: what, model value, true value, why.
TRUE_SYSTEM: tuple[tuple[str, str, str, str], ...] = (
    ("side_beam_wall_m", "0.016", "0.0154", "plate at the lower thickness tolerance"),
    ("rubber dynamic_ratio", "1.3", "1.45", "the rubber stiffens more at 40-50 Hz"),
    ("air spring effective_area_m2", "0.2", "0.21", "bellows larger than catalogued"),
    (
        "S05 position",
        "[-0.8, 1.0, 0.16]",
        "[-0.68, 1.0, 0.16]",
        "accelerometer glued 0.12 m off its point",
    ),
    ("sensor noise", "0", "5 % of RMS", "measurement noise"),
)
#: The mis-placed accelerometer of the true system: (name, true position m).
MISPLACED_SENSOR = ("S05", (-0.68, 1.0, 0.16))
#: The load conditions the demo measures.
DEMO_LOADS = ("AW0", "AW3")

SPEED_RANGE_KMH = (100.0, 120.0)
WHEEL_DIAMETER_M = 0.84
CONDITIONS = (
    "AW0 before reprofiling",
    "AW0 after reprofiling",
    "AW3 before reprofiling",
    "AW3 after reprofiling",
)


@dataclass
class DemoResult:
    """Paths written and headline numbers of a demo run.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    files : list of Path
        Every file written, in order.
    summary : dict of str to Any
        Headline numbers per part (``vehicle``, ``fem``...), units in the key names
        (``_hz``, ``_percent``).
    timings_s : dict of str to float
        Wall time of each stage (s).
    cpu_s : dict of str to float
        Process CPU time of each stage (s).
    report_path : Path or None
        The HTML report, when written.
    """

    out_dir: Path
    files: list[Path] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    cpu_s: dict[str, float] = field(default_factory=dict)
    report_path: Path | None = None


class _Run:
    """Keeps the output folder, the file list and the stage timings."""

    def __init__(self, out_dir: Path, progress: ProgressCallback | None, n_stages: int):
        self.result = DemoResult(out_dir=out_dir)
        self.progress = progress
        self.n_stages = n_stages
        self.done = 0

    def path(self, relative: str) -> Path:
        target = self.result.out_dir / relative
        self.result.files.append(target)
        return target

    def stage(self, name: str, work: Callable[[], Any], blas_threads: int | None = 1) -> Any:
        from threadpoolctl import threadpool_limits

        report(self.progress, "demo", self.done, self.n_stages)
        start, cpu = time.perf_counter(), time.process_time()
        with threadpool_limits(blas_threads):
            value = work()
        self.result.timings_s[name] = time.perf_counter() - start
        self.result.cpu_s[name] = time.process_time() - cpu
        self.done += 1
        report(self.progress, "demo", self.done, self.n_stages)
        return value


# -- 1 + 2: vehicle --------------------------------------------------------------------------
def _vehicle(run: _Run, quick: bool):
    from railmodal.plots.decay import plot_spectrum_peaks
    from railmodal.plots.droptest import plot_energy_ratios, plot_time_histories
    from railmodal.vehicle.drop_analysis import drop_study
    from railmodal.vehicle.droptest import CONDITIONS as DROPS
    from railmodal.vehicle.droptest import DropSettings
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.presets import DEFAULT_PRESET, load_preset

    model = build_vehicle_model(load_preset(DEFAULT_PRESET))
    study = drop_study(model, list(DROPS.values()), DropSettings(duration_s=6.0 if quick else 10.0))
    modes = study.modes
    write_modeset_json(
        run.path("vehicle/modes.json"),
        modes.damped,
        vehicle=model.parameters.name,
        dof_order=list(model.dof_names),
    )
    write_modeset_csv(run.path("vehicle/modes.csv"), modes.damped)
    write_json(run.path("vehicle/droptest.json"), study.to_dict())
    rows: list[dict[str, Any]] = []  # CSV rows: str, float or None per column
    for analysis in study.conditions:
        name = analysis.condition.name
        for row in analysis.identified:
            rows.append(
                {
                    "condition": name,
                    "mode": row.label,
                    "method": row.method,
                    "theoretical_damped_frequency_hz": row.theoretical_damped_frequency_hz,
                    "identified_damped_frequency_hz": row.identified_damped_frequency_hz,
                    "error_percent": row.error_percent,
                    "theoretical_damping_ratio": row.theoretical_damping_ratio,
                    "identified_damping_ratio": row.identified_damping_ratio,
                }
            )
        plot_time_histories(analysis.response, run.path(f"vehicle/drop_{name}_time.png"))
        plot_energy_ratios(
            analysis.energy,
            run.path(f"vehicle/drop_{name}_energy.png"),
            title=f"Condition ({name}): motion-mode energy ratios",
        )
        if analysis.spectrum_peaks is not None:
            plot_spectrum_peaks(
                run.path(f"vehicle/drop_{name}_spectrum.png"),
                analysis.spectrum_peaks,
                analysis.era_modes,
                title=f"Condition ({name}): free-decay spectrum",
            )
    atomic_write_text(run.path("vehicle/table3_identification.csv"), rows_to_csv(rows))
    # the paper's Table 3: one row per motion type (per-motion FFT and ERA)
    atomic_write_text(
        run.path("vehicle/table3_per_motion.csv"),
        rows_to_csv([r.to_dict() for r in study.motion_rows]),
    )
    era = [r for r in rows if r["method"] == "era" and r["error_percent"] is not None]
    fft = [r for r in rows if r["method"] == "fft" and r["error_percent"] is not None]
    run.result.summary["vehicle"] = {
        "modes": len(modes.damped),
        "first_mode": f"{modes.damped[0].label} {modes.damped[0].frequency_hz:.3f} Hz",
        "drop_worst_era_error_percent": max((abs(r["error_percent"]) for r in era), default=None),
        "drop_worst_fft_error_percent": max((abs(r["error_percent"]) for r in fft), default=None),
        "dominant_after_drop_a": study.conditions[0].dominant_decay,
    }
    return model, study


# -- 3: FE -----------------------------------------------------------------------------------
def _fe_config(quick: bool, true_system: bool = False):
    """The built-in frame configuration: the FE model, or (``true_system``) the frame the
    synthetic recordings come from (:data:`TRUE_SYSTEM`)."""
    from railmodal.fem.config import FEConfig
    from railmodal.io.config import validate_model
    from railmodal.io.fe_config import builtin_frame_data

    data = builtin_frame_data()
    if quick:
        data["frame"]["mesh_size_m"] = 0.24
        data["frame"]["joint_mesh_size_m"] = 0.12
    elif true_system:
        data["frame"]["mesh_size_m"] = 0.11  # finer than the model
        data["frame"]["joint_mesh_size_m"] = 0.055
    else:
        data["frame"]["mesh_size_m"] = 0.16
        data["frame"]["joint_mesh_size_m"] = 0.08
    if true_system:
        data["frame"]["side_beam_wall_m"] = 0.0154
        for element in data["suspension"]:
            if "rubber" in element:
                element["rubber"] = {**element["rubber"], "dynamic_ratio": 1.45}
            if "air_spring" in element:
                element["air_spring"] = {**element["air_spring"], "effective_area_m2": 0.21}
        name, position = MISPLACED_SENSOR
        for sensor in data["sensors"]:
            if sensor["name"] == name:
                sensor["position_m"] = list(position)
    return validate_model(FEConfig, data, "built-in frame.yaml")


def _fem(run: _Run, quick: bool):
    from railmodal.fem.analysis import build_model, compare_states, frame_modeset

    cfg = _fe_config(quick)
    model = build_model(cfg)
    n_modes = 8
    # the free modes followed continuously to the constrained states (fewer steps in the
    # quick run); the frame modes are picked from that path, not by a MAC threshold
    comparison = compare_states(
        model, n_modes=n_modes, loads=list(DEMO_LOADS), steps=8 if quick else 24
    )
    results = comparison.results
    rows = []
    for j, label in enumerate(comparison.labels):
        row: dict[str, Any] = {"free_mode": j + 1, "label": label}
        for column, values in comparison.frequencies_hz.items():
            row[f"{column}_hz"] = float(values[j])
        if j < comparison.n_free:
            for load in comparison.loads:
                for part, values in comparison.contributions(load).items():
                    row[f"shift_{part}_{load}_hz"] = float(values[j])
        rows.append(row)
    atomic_write_text(run.path("fem/free_vs_constrained.csv"), rows_to_csv(rows))
    for name, result in results.items():
        write_json(run.path(f"fem/{name.replace(' ', '_')}.json"), result.to_dict())
    loads = list(DEMO_LOADS)
    frames = {"free": _labelled(results["free"])}
    for load in loads:
        frames[f"constrained {load}"] = frame_modeset(model, comparison, load)
        write_modeset_json(
            run.path(f"fem/frame_modes_constrained_{load}.json"), frames[f"constrained {load}"]
        )
    run.result.summary["fem"] = {
        "n_dof": model.mesh.n_dof,
        "attachments": model.attachments(),
        "free_hz": [round(float(f), 2) for f in results["free"].frequencies_hz[:4]],
        **{
            f"constrained_{load}_hz": [
                round(float(f), 2) for f in frames[f"constrained {load}"].frequencies_hz[:4]
            ]
            for load in loads
        },
    }
    return model, comparison, results, frames


def _labelled(result) -> ModeSet:
    """The sensor mode set of an FE result with the deformation labels."""
    modes = [m.with_label(label) for m, label in zip(result.modeset, result.labels, strict=True)]
    return ModeSet(
        modes=tuple(modes),
        coordinates=result.modeset.coordinates,
        source=f"FE {result.state}" + (f" {result.load}" if result.load else ""),
        metadata=result.modeset.metadata,
    )


def _true_frame(run: _Run, quick: bool):
    """The frame the synthetic recordings come from: constrained modes at the demo's loads
    (the frame modes, labelled), and the differences from the FE model."""
    from railmodal.fem.analysis import build_model, compare_states, frame_modeset

    model = build_model(_fe_config(quick, true_system=True))
    comparison = compare_states(model, n_modes=8, loads=list(DEMO_LOADS), steps=8 if quick else 24)
    frames = {}
    for load in DEMO_LOADS:
        frames[f"constrained {load}"] = frame_modeset(model, comparison, load)
        write_modeset_json(
            run.path(f"true_system/frame_modes_constrained_{load}.json"),
            frames[f"constrained {load}"],
        )
    run.result.summary["true_system"] = {
        "differences": [{"what": w, "model": m, "true": t, "why": y} for w, m, t, y in TRUE_SYSTEM],
        "n_dof": model.mesh.n_dof,
        **{
            f"constrained_{load}_hz": [
                round(float(f), 2) for f in frames[f"constrained {load}"].frequencies_hz[:4]
            ]
            for load in DEMO_LOADS
        },
    }
    return frames


# -- 4: synthetic ambient recordings + PolyMAX -------------------------------------------------
def _band_modes(modeset: ModeSet, fmin: float, fmax: float, count: int) -> ModeSet:
    keep = [m for m in modeset if fmin <= m.frequency_hz <= fmax][:count]
    return ModeSet(
        modes=tuple(keep),
        coordinates=modeset.coordinates,
        source=modeset.source,
        metadata=modeset.metadata,
    )


def _oma(run: _Run, fe_frames: dict[str, ModeSet], quick: bool, seed: int = 2024):
    """Synthetic recordings from ``fe_frames`` (the true frame's modes) and PolyMAX."""
    from railmodal.io.writers import write_recording
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
    from railmodal.oma.compare import comparison_table
    from railmodal.oma.synthetic import AmbientSettings, Harmonic, ModalModel, ambient_accelerations
    from railmodal.planning.excitations import wheel_polygon
    from railmodal.plots.stabilization import plot_stabilization

    fmin, fmax = 20.0, 130.0
    duration = 15.0 if quick else 30.0
    rng = np.random.default_rng(seed)
    results, truths = {}, {}
    for name in CONDITIONS:
        load = name.split()[0]
        fe = fe_frames[f"constrained {load}"].restrict(ACCELEROMETERS)
        truth = _band_modes(fe, fmin, fmax / 1.1, len(SYNTHETIC_DAMPING))
        shapes = np.real(truth.shapes)
        shapes = shapes / np.abs(shapes).max(axis=0, keepdims=True)
        model = ModalModel(
            frequencies_hz=truth.frequencies_hz,
            damping_ratios=np.array(SYNTHETIC_DAMPING[: len(truth)]),
            shapes=shapes,
        )
        harmonics = []
        if "before" in name:
            # Worn wheels: polygon orders at 100 km/h on 0.84 m wheels, inside the band.
            polygon = wheel_polygon(range(1, 21))
            lines = polygon.frequencies_hz(
                np.array([SPEED_RANGE_KMH[0]]), np.array([WHEEL_DIAMETER_M])
            )
            for frequency in np.ravel(lines):
                if (
                    fmin < frequency < fmax
                    and min(abs(frequency / truth.frequencies_hz - 1)) > 0.03
                ):
                    harmonics.append(
                        Harmonic(
                            float(frequency),
                            0.15 * rng.uniform(0.5, 1.0, len(ACCELEROMETERS)),
                            float(rng.uniform(0, 2 * np.pi)),
                        )
                    )
        record = ambient_accelerations(
            model,
            AmbientSettings(
                sample_rate_hz=1024.0,
                duration_s=duration,
                noise_ratio=0.05,
                harmonics=tuple(harmonics),
            ),
            rng=rng,
            channel_names=list(ACCELEROMETERS),
        )
        slug = name.replace(" ", "_")
        write_recording(record, run.path(f"oma/{slug}.npz"))
        result = operational_modal_analysis(
            record, settings=OmaSettings(fmin_hz=fmin, fmax_hz=fmax)
        )
        write_json(run.path(f"oma/{slug}.json"), result.to_dict())
        if result.diagram is not None:
            plot_stabilization(
                result.diagram,
                run.path(f"oma/{slug}_stabilization.png"),
                selection=result.selection,
                title=f"PolyMAX — {name}",
                fmin_hz=fmin,
                fmax_hz=fmax,
            )
        results[name], truths[name] = result, truth
    columns, rows = comparison_table([results[n].modes for n in CONDITIONS], list(CONDITIONS))
    atomic_write_text(
        run.path("oma/conditions.csv"),
        rows_to_csv([dict(zip(columns, row, strict=True)) for row in rows]),
    )
    errors = []
    for name in CONDITIONS:
        found = results[name].modes
        for mode in truths[name]:
            if len(found):
                nearest = np.min(np.abs(found.frequencies_hz / mode.frequency_hz - 1))
                errors.append(100 * nearest)
    run.result.summary["oma"] = {
        name: [round(float(f), 2) for f in results[name].modes.frequencies_hz]
        for name in CONDITIONS
    }
    run.result.summary["oma_worst_frequency_error_percent"] = (
        round(max(errors), 3) if errors else None
    )
    return results, truths


# -- 5: correlation ----------------------------------------------------------------------------
def _correlation(run: _Run, oma_results: dict, fe_frames: dict[str, ModeSet]):
    from railmodal.correlate import correlate_modes

    correlations = {}
    # each load's test (before reprofiling) against the FE model at the same load; the
    # frame modes are the same physical modes at both loads (frame_modeset)
    for state, condition in (
        ("free", CONDITIONS[0]),
        ("constrained AW0", CONDITIONS[0]),
        ("constrained AW3", CONDITIONS[2]),
    ):
        test = oma_results[condition].modes
        fe = fe_frames[state].restrict(ACCELEROMETERS)
        correlation = correlate_modes(test, fe, method="mac")
        correlations[state] = correlation
        write_json(run.path(f"correlation/{state.replace(' ', '_')}.json"), correlation.to_dict())
    run.result.summary["correlation"] = {
        state: {
            "mean_abs_deviation_percent": round(c.mean_abs_deviation_percent, 2),
            "max_abs_deviation_percent": round(c.max_abs_deviation_percent, 2),
            "pairs": len(c.pairs),
        }
        for state, c in correlations.items()
    }
    run.result.summary["correlation_cause"] = (
        "the test frame is not the FE model: "
        + "; ".join(f"{w} {m} → {t} ({y})" for w, m, t, y in TRUE_SYSTEM)
        + "; plus the PolyMAX identification error. The free state adds the missing "
        "boundary conditions."
    )
    return correlations


# -- 6: frequency plan -------------------------------------------------------------------------
def _plan(run: _Run, oma_results: dict):
    from railmodal.planning.criteria import builtin_criteria
    from railmodal.planning.excitations import wheel_polygon
    from railmodal.planning.plan import FrequencyPlan, PlanCase
    from railmodal.plots.planning import save_campbell_chart

    criteria = builtin_criteria()
    cases = []
    for load in ("AW0", "AW3"):
        modes = oma_results[f"{load} after reprofiling"].modes
        cases.append(
            PlanCase(
                component="bogie frame",
                condition=load,
                frequencies_hz=modes.frequencies_hz,
                criteria=(criteria["eq10"], criteria["eq11"], criteria["eq14"]),
                labels=tuple(f"mode {i + 1}" for i in range(len(modes))),
                source="PolyMAX (synthetic)",
            )
        )
    plan = FrequencyPlan(
        excitations=(wheel_polygon(range(1, 21)),),
        cases=tuple(cases),
        speeds_kmh=np.linspace(*SPEED_RANGE_KMH, 41),
        diameters_m=np.array([WHEEL_DIAMETER_M]),
        title="Bogie frame vs wheel polygon, 100–120 km/h",
    )
    result = plan.evaluate()
    write_json(run.path("plan/plan.json"), result.to_dict())
    atomic_write_text(run.path("plan/conflicts.csv"), rows_to_csv(result.conflict_rows()))
    save_campbell_chart(result, run.path("plan/campbell.png"), criterion="eq11")
    run.result.summary["plan"] = {
        "checks": result.n_checks,
        "failed": result.n_failed,
        "conflicts": len(result.conflict_rows()),
    }
    return result


# -- report --------------------------------------------------------------------------------------
def _sensor_wireframe(fe_model):
    """Wireframe of the accelerometer points (from the FE sensor table): each side beam's
    points joined in order along x, and the first and last points of the two beams across;
    plus each accelerometer's (node, direction)."""
    from railmodal.report.figures import Wireframe

    used = sorted({c.split(".")[0] for c in ACCELEROMETERS})
    positions = {s.name: s.position_m for s in fe_model.sensors if s.name in used}
    names = [n for n in used if n in positions]
    xyz = np.array([positions[n] for n in names], dtype=float)
    index = {n: i for i, n in enumerate(names)}
    lines = []
    for side in (1.0, -1.0):
        row = sorted(
            (i for i, n in enumerate(names) if np.sign(xyz[i, 1]) == side), key=lambda i: -xyz[i, 0]
        )
        lines += list(itertools.pairwise(row))
        if side == 1.0:
            left = row
        else:
            lines += [(left[0], row[0]), (left[-1], row[-1])]
    # a channel whose point is not in the FE sensor table is left out of the picture
    dofs = [
        (node if node in index else "", "+" + axis)
        for node, axis in (c.split(".") for c in ACCELEROMETERS)
    ]
    return Wireframe(node_names=tuple(names), coordinates_m=xyz, lines=tuple(lines)), dofs


def _report(run: _Run, parts: dict[str, Any], quick: bool) -> Path:
    from railmodal.report import Report, sections

    doc = Report(
        title="railmodal demo: vehicle system modes and bogie-frame modes",
        subtitle="Both papers end to end on the embedded defaults"
        + (" (quick run)" if quick else ""),
        settings={
            "quick": quick,
            "vehicle preset": "metro",
            "accelerometers": ", ".join(ACCELEROMETERS),
            "synthetic damping (assumed)": list(SYNTHETIC_DAMPING),
            "test article vs FE model": "; ".join(f"{w}: {m} → {t}" for w, m, t, _ in TRUE_SYSTEM),
            "speed range km/h": list(SPEED_RANGE_KMH),
            "wheel diameter m": WHEEL_DIAMETER_M,
        },
    )
    sections.vehicle_modes_section(doc, parts["vehicle_model"], parts["drop_study"].modes)
    sections.drop_study_section(doc, parts["drop_study"])
    sections.fem_section(
        doc,
        comparison=parts["fem_comparison"],
        results=tuple(parts["fem_results"].values()),
        model=parts["fem_model"],
    )
    wireframe, dofs = _sensor_wireframe(parts["fem_model"])
    for name, result in parts["oma"].items():
        sections.oma_section(
            doc,
            result,
            title=f"Operational modal analysis — {name}",
            wireframe=wireframe,
            coordinate_dofs=dofs,
        )
    sections.oma_comparison_section(doc, parts["oma"])
    sections.correlation_section(doc, parts["correlation"])
    c = parts["correlation"]["constrained AW0"]
    doc.sections[-1].add_text(
        "What this measures: the test article is not the FE model (it differs by "
        + "; ".join(f"{w} {m} → {t}, {y}" for w, m, t, y in TRUE_SYSTEM)
        + f"). The constrained deviation, mean {c.mean_abs_deviation_percent:.2f} % and "
        f"max {c.max_abs_deviation_percent:.2f} %, is the FE model's error on that article "
        "(plus the identification error); a user would conclude that the model's walls "
        "or its suspension stiffness need updating before the FE frequencies are used for "
        "planning, and that the free model is no substitute for the constrained one."
    )
    sections.plan_section(doc, parts["plan"])
    path = run.path("report.html")
    doc.render(path)
    return path


def run_demo(
    out_dir: str | Path = "railmodal-demo",
    quick: bool = False,
    progress: ProgressCallback | None = None,
    report_html: bool = True,
) -> DemoResult:
    """Run the whole demo and write its outputs.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    quick : bool
        Short run for smoke tests (coarse FE mesh, free + constrained only, 15 s records).
    progress : ProgressCallback, optional
        Called per stage.
    report_html : bool
        Write the HTML report.

    Returns
    -------
    DemoResult
        The files written, the headline numbers and the stage timings (s).
    """
    from railmodal.io.atomic import prepare_output_dir

    prepare_output_dir(out_dir)
    run = _Run(Path(out_dir), progress, 8 if report_html else 7)
    parts: dict[str, Any] = {}
    parts["vehicle_model"], parts["drop_study"] = run.stage(
        "vehicle and drop tests", lambda: _vehicle(run, quick)
    )
    (parts["fem_model"], parts["fem_comparison"], parts["fem_results"], parts["fem_frames"]) = (
        run.stage("FE modes", lambda: _fem(run, quick), blas_threads=None)
    )
    parts["true_frames"] = run.stage(
        "true frame (the test article)", lambda: _true_frame(run, quick), blas_threads=None
    )
    parts["oma"], parts["oma_truth"] = run.stage(
        "synthetic recordings and PolyMAX", lambda: _oma(run, parts["true_frames"], quick)
    )
    parts["correlation"] = run.stage(
        "test-FE correlation", lambda: _correlation(run, parts["oma"], parts["fem_frames"])
    )
    parts["plan"] = run.stage("frequency plan", lambda: _plan(run, parts["oma"]))
    if report_html:
        run.result.report_path = run.stage("report", lambda: _report(run, parts, quick))
    run.result.summary["timings_s"] = {k: round(v, 2) for k, v in run.result.timings_s.items()}
    run.result.summary["cpu_s"] = {k: round(v, 2) for k, v in run.result.cpu_s.items()}
    write_json(run.path("summary.json"), run.result.summary)
    return run.result
