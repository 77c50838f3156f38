"""Report sections for every railmodal workflow.

Each ``*_section`` function appends one section (or a few) for a workflow's result object to
a :class:`~railmodal.report.Report` and returns the report. They only reshape results into
the figure and table builders of :mod:`railmodal.report.figures`: no file I/O and no
numerical work beyond picking, slicing and relabelling arrays.

Conventions: frequencies in Hz, damping ratios as fractions (tables show them in %),
deviations ``100 · (f_other − f_ref) / f_ref`` in %, speeds in km/h, masses in kg.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from railmodal.modal import ModeSet
from railmodal.report.document import Report
from railmodal.report.figures import (
    Wireframe,
    automac_heatmap,
    campbell_chart,
    energy_share_curves,
    mac_heatmap,
    mode_shape_animation,
    mode_shape_animations,
    spectra_with_peaks,
    stabilization_diagram,
    surface_mode_animation,
    table,
    verdict_table,
)

__all__ = [
    "correlation_section",
    "decay_section",
    "drop_study_section",
    "fem_section",
    "oma_comparison_section",
    "oma_section",
    "plan_section",
    "vehicle_modes_section",
    "vehicle_wireframe",
]

#: Most samples kept of a time history drawn in a report (every k-th sample beyond that).
MAX_CURVE_SAMPLES = 600


def __getattr__(name: str) -> Any:
    """The geometry helpers that moved next to their models, still importable from here
    (imported on first use: ``railmodal.vehicle`` and ``railmodal.fem`` are not cheap)."""
    if name == "fe_surface":
        from railmodal.fem.surface import fe_surface

        return fe_surface
    if name == "vehicle_node_displacements":
        from railmodal.vehicle.geometry import vehicle_node_displacements

        return vehicle_node_displacements
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _stride(n: int, limit: int = MAX_CURVE_SAMPLES) -> int:
    return max(1, int(np.ceil(n / limit)))


def _fmt_hz(value: float | None) -> str:
    return "—" if value is None or not np.isfinite(value) else f"{value:.4g} Hz"


# -- vehicle model -------------------------------------------------------------------------
def vehicle_wireframe(model: Any) -> tuple[Wireframe, list[tuple[str, float, float]]]:
    """Return the vehicle drawing as a report :class:`Wireframe`, with its body points.

    The drawing is that of :func:`railmodal.vehicle.geometry.vehicle_wireframe_geometry`;
    the body-fixed point behind every node maps a mode shape onto the drawing.

    Parameters
    ----------
    model : railmodal.vehicle.model.VehicleModel
        The vehicle model.

    Returns
    -------
    wireframe : Wireframe
        Nodes in m: x forward from the carbody centre, y left, z up (drawing heights).
    points : list of (str, float, float)
        For every node the body and the point ``(x, y)`` about that body's centre of
        gravity (m), for :meth:`VehicleModel.point_row`.
    """
    from railmodal.vehicle.geometry import vehicle_wireframe_geometry

    geometry = vehicle_wireframe_geometry(model)
    wireframe = Wireframe(geometry.node_names, geometry.coordinates_m, geometry.lines)
    return wireframe, list(geometry.points)


def vehicle_modes_section(
    report: Report, model: Any, modes: Any, title: str = "Vehicle system modes"
) -> Report:
    """Add a section with the mode table, mode shapes on the vehicle wireframe and AutoMAC.

    Parameters
    ----------
    report : Report
        Report to extend.
    model : railmodal.vehicle.model.VehicleModel
        The vehicle model.
    modes : railmodal.vehicle.modes.VehicleModes
        Its modes (the damped set is shown).
    title : str
        Section title.

    Returns
    -------
    Report
        ``report``, with one section added.
    """
    damped: ModeSet = modes.damped
    section = report.add_section(
        title,
        f"{model.parameters.name}: {model.n_dof} DOF "
        f"({', '.join(model.bodies)}; bounce, pitch, roll). Damped modes of the state-space "
        "form; the dominant share is the largest fraction of the mode's energy in one DOF.",
    )
    rows = damped.table_rows()
    for row, mode in zip(rows, damped, strict=True):
        row["undamped_frequency_hz"] = mode.extra.get("undamped_frequency_hz")
        if mode.overdamped:
            row["damped_frequency_hz"] = None
    section.add_table(
        table(
            [
                ("mode", "#"),
                ("label", "mode"),
                ("frequency_hz", "f_n (Hz)"),
                ("damped_frequency_hz", "f_d (Hz)"),
                ("damping_ratio", "ζ (%)"),
                ("undamped_frequency_hz", "f undamped (Hz)"),
                ("dominant_share", "dominant share (%)"),
                ("overdamped", "overdamped"),
            ],
            rows,
            caption=f"Damped modes: {damped.source or model.parameters.name}",
            digits={
                "frequency_hz": 5,
                "damped_frequency_hz": 5,
                "undamped_frequency_hz": 5,
                "damping_ratio": 3,
                "dominant_share": 3,
            },
            percent=("damping_ratio", "dominant_share"),
        )
    )
    from railmodal.vehicle.geometry import vehicle_node_displacements

    wireframe, points = vehicle_wireframe(model)
    figures, labels = [], []
    for number, mode in enumerate(damped, start=1):
        if mode.overdamped:
            continue
        disp = vehicle_node_displacements(model, points, mode.shape)
        figure = mode_shape_animation(
            wireframe,
            disp,
            amplitude=0.06,
            title=f"mode {number}: {mode.label}, f_d = {mode.damped_frequency_hz:.4g} Hz, "
            f"ζ = {100 * mode.damping_ratio:.3g} %",
        )
        # a long, low model: look from closer than the default view
        figure["layout"]["scene"]["camera"] = {"eye": {"x": 0.55, "y": -0.85, "z": 0.35}}
        figures.append(figure)
        labels.append(f"{number}: {mode.label} ({mode.damped_frequency_hz:.4g} Hz)")
    if figures:
        section.add_gallery(
            figures,
            labels,
            caption="Mode shapes on the vehicle (vertical motion of the rigid bodies; press play).",
        )
    section.add_figure(automac_heatmap(damped, title="AutoMAC of the damped modes"))
    return report


# -- drop tests ----------------------------------------------------------------------------
def _energy_figure(analysis: Any, max_time_s: float) -> dict[str, Any]:
    energy = analysis.energy
    t = np.asarray(energy.time_s)
    keep = np.nonzero(t <= t[0] + max_time_s)[0]
    keep = keep[:: _stride(keep.size)]
    return energy_share_curves(
        t[keep],
        np.asarray(energy.ratio)[:, keep],
        list(energy.labels),
        title=f"Condition ({analysis.condition.name}): modal energy shares (MEM)",
        y_title="share of the modal energy",
    )


def _decay_spectrum_figure(
    peaks: Any,
    era_modes: ModeSet | None,
    title: str,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
) -> dict[str, Any]:
    spectrum = peaks.spectrum
    f = np.asarray(spectrum.frequency_hz)
    low = fmin_hz if fmin_hz is not None else peaks.settings.get("fmin_hz", 0.0)
    high = fmax_hz if fmax_hz is not None else peaks.settings.get("fmax_hz", float(f[-1]))
    band = np.nonzero((f >= low) & (f <= high))[0]
    power = np.asarray(spectrum.combined_power)
    figure = spectra_with_peaks(
        f[band],
        power[band][None, :],
        ["combined normalised power"],
        peaks_hz=[[float(x) for x in peaks.frequency_hz]],
        peak_labels=[[f"{x:.3f} Hz" for x in peaks.frequency_hz]],
        title=title,
        y_title="power (per-channel normalised, summed)",
    )
    if era_modes is not None and len(era_modes):
        era = [float(m.damped_frequency_hz) for m in era_modes if m.damped_frequency_hz is not None]
        figure["data"].append(
            {
                "type": "scatter",
                "mode": "markers",
                "name": "ERA damped frequencies",
                "x": era,
                "y": np.interp(era, f, power).tolist(),
                "marker": {
                    "symbol": "line-ns-open",
                    "size": 18,
                    "color": "#2ca02c",
                    "line": {"width": 2},
                },
                "meta": {"role": "era"},
                "hovertemplate": "ERA %{x:.4g} Hz<extra></extra>",
            }
        )
    return figure


_IDENTIFICATION_COLUMNS = [
    ("label", "mode"),
    ("method", "method"),
    ("theoretical_damped_frequency_hz", "f_d theory (Hz)"),
    ("identified_damped_frequency_hz", "f_d identified (Hz)"),
    ("error_percent", "error (%)"),
    ("theoretical_damping_ratio", "ζ theory (%)"),
    ("identified_damping_ratio", "ζ identified (%)"),
]


def drop_study_section(
    report: Report,
    study: Any,
    max_time_s: float = 3.0,
    contact_shifts: Sequence[Any] | None = None,
    measured: Any = None,
) -> Report:
    """Add the drop-test sections: summary tables, one section per condition, options.

    The summary holds tables per mode and per motion (as the paper's Table 3) and the
    validity warnings; each condition's section sets the modal energy shares (MEM) beside
    the paper's statements; optionally the contact model's frequency shifts and a
    measured-vs-simulated section follow.

    Parameters
    ----------
    report : Report
        Report to extend.
    study : railmodal.vehicle.drop_analysis.DropStudy
        The drop-test study.
    max_time_s : float
        Length (s) of the energy-share curves from the start of the simulation.
    contact_shifts : sequence of railmodal.vehicle.contact.FrequencyShift, optional
        Identified frequencies of the nonlinear (contact) drop against the linear one.
    measured : railmodal.vehicle.measured.MeasuredComparison, optional
        Measured against simulated.

    Returns
    -------
    Report
        ``report``, with a summary section, one section per condition and the optional
        sections.
    """
    conditions = study.conditions
    summary = report.add_section(
        "Drop tests: identified damped natural frequencies",
        "Theoretical damped natural frequencies of the model against those identified from "
        "the simulated free decays (FFT peaks and ERA) for every drop condition; error = "
        "100·(identified − theory)/theory.",
    )
    keys: list[tuple[str, str]] = []
    theory: dict[str, float] = {}
    for analysis in conditions:
        for row in analysis.identified:
            if (row.label, row.method) not in keys:
                keys.append((row.label, row.method))
                theory[row.label] = row.theoretical_damped_frequency_hz
    columns: list[tuple[str, str]] = [
        ("label", "mode"),
        ("method", "method"),
        ("theory", "f_d theory (Hz)"),
    ]
    rows: list[dict[str, Any]] = [
        {"label": lab, "method": method, "theory": theory[lab]} for lab, method in keys
    ]
    index = {key: i for i, key in enumerate(keys)}
    for analysis in conditions:
        name = analysis.condition.name
        columns += [(f"f_{name}", f"({name}) f_d (Hz)"), (f"e_{name}", f"({name}) error (%)")]
        for row in analysis.identified:
            target = rows[index[(row.label, row.method)]]
            target[f"f_{name}"] = row.identified_damped_frequency_hz
            target[f"e_{name}"] = row.error_percent
    summary.add_table(
        table(
            columns,
            rows,
            caption="Theory vs identification per condition",
            digits={key: 5 for key, _ in columns if key.startswith("f_")} | {"theory": 5},
        )
    )
    if study.motion_rows:
        summary.add_table(
            table(
                _MOTION_COLUMNS,
                [row.to_dict() for row in study.motion_rows],
                caption="Per-motion identification (the paper's Table 3): FFT of each motion's "
                "acceleration from the condition where it peaks highest; f_d FFT = "
                "f_peak·√(1−ζ²) with the half-power ζ; ERA modes labelled from their "
                "own shapes; theory used only for the errors; level = peak against the "
                "largest motion of the same body",
                digits={
                    "peak_frequency_hz": 5,
                    "damped_frequency_hz": 5,
                    "theory_damped_frequency_hz": 5,
                    "era_frequency_hz": 5,
                    "error_percent": 3,
                    "peak_error_percent": 3,
                    "era_error_percent": 3,
                    "damping_ratio": 3,
                },
                percent=("relative_level",),
            )
        )
        matrix = []
        for kind in (row.motion_type for row in study.motion_rows):
            entry: dict[str, Any] = {"motion": kind}
            for analysis in conditions:
                peaks = [
                    p for name, p in analysis.motion_peaks.items() if _motion_kind(name) == kind
                ]
                if peaks:
                    best = max(peaks, key=lambda p: p.magnitude)
                    entry[f"f_{analysis.condition.name}"] = best.damped_frequency_hz
                    entry[f"m_{analysis.condition.name}"] = best.magnitude
            matrix.append(entry)
        columns = [("motion", "motion")]
        for analysis in conditions:
            name = analysis.condition.name
            columns += [(f"f_{name}", f"({name}) f_d FFT (Hz)"), (f"m_{name}", f"({name}) peak")]
        summary.add_table(
            table(
                columns,
                matrix,
                caption="Per-motion FFT in every condition (f_d estimate and peak magnitude, "
                "m/s²·s or rad/s²·s); each motion is identified where its peak is highest",
                digits={key: 4 for key, _ in columns if key != "motion"},
            )
        )
    if study.warnings:
        summary.add_text(
            "Validity warnings (the linear model's assumptions do not hold): "
            + " | ".join(study.warnings)
        )
    summary.add_settings(
        {
            **asdict(study.settings),
            "initial_window_s": study.initial_window_s,
            "excitation_threshold": study.excitation_threshold,
        },
        title="Drop-test settings",
    )
    for analysis in conditions:
        c = analysis.condition
        section = report.add_section(
            f"Drop test ({c.name}): {c.description}",
            f"Excited modes (share ≥ {100 * study.excitation_threshold:g} % in the first "
            f"{study.initial_window_s:g} s after the last wheel dropped, at "
            f"{analysis.free_decay_start_s:.3f} s): {', '.join(analysis.excited) or 'none'}; "
            f"dominant after that: {analysis.dominant_decay}.",
        )
        if analysis.narrative is not None:
            n = analysis.narrative
            section.add_text(
                (f"The paper: “{n.paper_quote}”. " if n.paper_quote else "")
                + "The model: "
                + "; ".join(n.findings)
                + "."
            )
        section.add_figure(_energy_figure(analysis, max_time_s))
        share_rows = [
            {
                "label": lab,
                "initial": analysis.shares_initial[lab],
                "decay": analysis.shares_decay[lab],
                "total": analysis.shares_total[lab],
                "excited": lab in analysis.excited,
            }
            for lab in analysis.energy.labels
        ]
        section.add_table(
            table(
                [
                    ("label", "mode"),
                    ("initial", f"first {study.initial_window_s:g} s (%)"),
                    ("decay", "after (%)"),
                    ("total", "whole record (%)"),
                    ("excited", "excited"),
                ],
                share_rows,
                caption="Energy shares",
                percent=("initial", "decay", "total"),
                digits={"initial": 3, "decay": 3, "total": 3},
            )
        )
        if analysis.spectrum_peaks is not None:
            section.add_figure(
                _decay_spectrum_figure(
                    analysis.spectrum_peaks,
                    analysis.era_modes,
                    f"Condition ({c.name}): free-decay spectrum, FFT peaks and ERA",
                )
            )
        section.add_table(
            table(
                _IDENTIFICATION_COLUMNS,
                [
                    {key: getattr(row, key) for key, _ in _IDENTIFICATION_COLUMNS}
                    for row in analysis.identified
                ],
                caption="Identification",
                percent=("theoretical_damping_ratio", "identified_damping_ratio"),
                digits={
                    "theoretical_damped_frequency_hz": 5,
                    "identified_damped_frequency_hz": 5,
                    "error_percent": 3,
                    "theoretical_damping_ratio": 3,
                    "identified_damping_ratio": 3,
                },
            )
        )
    if contact_shifts:
        section = report.add_section(
            "Drop tests: nonlinear drop with unilateral contact",
            "Wheelsets as bodies on contact springs that cannot pull (assumed wheelset and "
            "contact values); identified damped frequencies against the linear model's. "
            "shift = 100·(contact − linear)/linear.",
        )
        section.add_table(
            table(
                [
                    ("motion_type", "motion"),
                    ("condition", "cond."),
                    ("linear_fft_hz", "FFT linear (Hz)"),
                    ("contact_fft_hz", "FFT contact (Hz)"),
                    ("fft_shift_percent", "shift (%)"),
                    ("linear_era_hz", "ERA linear (Hz)"),
                    ("contact_era_hz", "ERA contact (Hz)"),
                    ("era_shift_percent", "shift (%)"),
                ],
                [asdict(s) for s in contact_shifts],
                caption="Frequency shifts",
                digits={
                    "linear_fft_hz": 5,
                    "contact_fft_hz": 5,
                    "linear_era_hz": 5,
                    "contact_era_hz": 5,
                    "fft_shift_percent": 3,
                    "era_shift_percent": 3,
                },
            )
        )
    if measured is not None:
        _measured_section(report, measured)
    return report


def _motion_kind(name: str) -> str:
    from railmodal.vehicle.motion_id import motion_type

    return motion_type(name)


_MOTION_COLUMNS = [
    ("motion_type", "motion"),
    ("condition", "cond."),
    ("relative_level", "level (%)"),
    ("peak_frequency_hz", "f peak (Hz)"),
    ("damping_ratio", "ζ half-power"),
    ("damped_frequency_hz", "f_d FFT (Hz)"),
    ("theory_damped_frequency_hz", "f_d theory (Hz)"),
    ("error_percent", "error FFT (%)"),
    ("peak_error_percent", "error peak (%)"),
    ("era_frequency_hz", "f_d ERA (Hz)"),
    ("era_error_percent", "error ERA (%)"),
]


def _measured_section(report: Report, comparison: Any, max_time_s: float = 4.0) -> Report:
    """Measured against simulated motion accelerations, and the agreement table."""
    findings = "; ".join(
        f"sensor {f.sensor}: correlation {f.correlation:+.2f} with the fit "
        f"of the others ({f.action})"
        for f in comparison.sensor_findings
    )
    section = report.add_section(
        f"Drop test ({comparison.condition.name}): measured vs simulated",
        f"Drop found at {comparison.drop_time_s:.3f} s (cross-correlation refinement "
        f"{1e3 * comparison.alignment_lag_s:+.1f} ms); offsets removed from the quiet part. "
        + (
            f"Sensor checks: {findings}."
            if findings
            else "All sensors agree with the rigid-body fit of the others."
        ),
    )
    t = np.asarray(comparison.time_s)
    keep = np.nonzero(t <= max_time_s)[0]
    keep = keep[:: _stride(keep.size)]
    for row in comparison.rows:
        unit = "m/s²" if row.motion.endswith("bounce") else "rad/s²"
        section.add_figure(
            {
                "data": [
                    {
                        "type": "scatter",
                        "mode": "lines",
                        "name": "measured",
                        "x": t[keep].tolist(),
                        "y": np.asarray(comparison.measured_motions[row.motion])[keep].tolist(),
                    },
                    {
                        "type": "scatter",
                        "mode": "lines",
                        "name": "simulated",
                        "line": {"dash": "dash"},
                        "x": t[keep].tolist(),
                        "y": np.asarray(comparison.simulated_motions[row.motion])[keep].tolist(),
                    },
                ],
                "layout": {
                    "title": {
                        "text": f"{row.motion}"
                        + (
                            " (relative to the carbody)"
                            if row.motion.startswith("equipment")
                            else ""
                        )
                        + f": measured vs simulated (ρ = {row.correlation:.3f})"
                    },
                    "xaxis": {"title": {"text": "time after the drop (s)"}},
                    "yaxis": {"title": {"text": f"acceleration ({unit})"}},
                },
            }
        )
    section.add_table(
        table(
            [
                ("motion", "motion"),
                ("measured_fft_hz", "FFT meas. (Hz)"),
                ("simulated_fft_hz", "FFT sim. (Hz)"),
                ("fft_difference_percent", "diff (%)"),
                ("measured_damping", "ζ meas."),
                ("simulated_damping", "ζ sim."),
                ("measured_era_hz", "ERA meas. (Hz)"),
                ("simulated_era_hz", "ERA sim. (Hz)"),
                ("era_difference_percent", "diff (%)"),
                ("correlation", "waveform ρ"),
                ("nrmse", "NRMSE"),
                ("snr_db", "SNR (dB)"),
            ],
            [asdict(r) for r in comparison.rows],
            caption="Measured vs simulated agreement",
            digits={
                "measured_fft_hz": 5,
                "simulated_fft_hz": 5,
                "measured_era_hz": 5,
                "simulated_era_hz": 5,
                "fft_difference_percent": 3,
                "era_difference_percent": 3,
                "correlation": 3,
                "nrmse": 3,
            },
        )
    )
    return report


def decay_section(
    report: Report, result: Any, title: str = "Free-decay identification", source: str = ""
) -> Report:
    """Add a section with the spectrum, its FFT peaks and ERA frequencies, and the modes.

    Parameters
    ----------
    report : Report
        Report to extend.
    result : railmodal.identify.free_decay.FreeDecayIdentification
        Result of :func:`railmodal.identify.free_decay.identify_free_decay`.
    title : str
        Section title.
    source : str
        Recording name for the text.

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    section = report.add_section(
        title,
        f"{source + ': ' if source else ''}window {result.start_s:g}–{result.stop_s:g} s, "
        f"{len(result.channel_names)} channels at {result.sample_rate_hz:g} Hz "
        f"({', '.join(result.channel_names)}).",
    )
    section.add_figure(
        _decay_spectrum_figure(result.fft, result.parametric, "Spectrum of the free decay")
    )
    section.add_table(
        table(
            [
                ("method", "method"),
                ("damped_frequency_hz", "f_d (Hz)"),
                ("frequency_hz", "f_n (Hz)"),
                ("damping_ratio", "ζ (%)"),
                ("damped_frequency_std_hz", "σ(f_d) (Hz)"),
                ("damping_ratio_std", "σ(ζ) (%)"),
                ("energy_share", "E_mode/E_signal"),
                ("relative_power", "relative power"),
            ],
            result.modes_table(),
            caption="Identified modes (ERA and FFT peaks)",
            percent=("damping_ratio", "damping_ratio_std"),
            digits={"damped_frequency_hz": 5, "frequency_hz": 5, "damping_ratio": 3},
        )
    )
    if result.settings:
        section.add_settings(result.settings, title="Identification settings")
    return report


# -- FE ------------------------------------------------------------------------------------
def _attachment_text(model: Any) -> str:
    """How the lumped equipment is attached to the structure (per item)."""
    what = {
        "springs": "on stiff springs (the paper's way: the item is a rigid body with its own "
        "six DOFs, linked to every seat node by springs spread over the seat; "
        "total link stiffness {k} per direction, assumed — the paper gives no "
        "value)",
        "rbe2": "by an RBE2 tie (the seat nodes follow the item rigidly; master–slave elimination)",
        "rbe3": "by kinematic averaging (RBE3: the item follows the area-weighted rigid "
        "motion of its seat and adds no stiffness)",
    }
    equipment = getattr(model, "equipment", None) or []
    groups: dict[str, list[str]] = {}
    for e in equipment:
        k = e.link_stiffness_n_per_m
        key = what[e.kind].format(
            k="" if k is None else "/".join(f"{v:.3g}" for v in sorted(set(k))) + " N/m"
        )
        groups.setdefault(key, []).append(e.name)
    if not groups:
        return "No lumped equipment is attached."
    return (
        "Equipment attachment: "
        + "; ".join(f"{', '.join(names)} {how}" for how, names in groups.items())
        + ". Selectable per item (masses[].attachment): springs, RBE2 (rigid tie), RBE3 "
        "(kinematic averaging)."
    )


def _suspension_table(section: Any, model: Any) -> None:
    """Preload, pressure and stiffness of every physical suspension element per load."""
    rows = []
    for name, per_load in model.suspension_states.items():
        for load, st in per_load.items():
            kx, ky, kz = st.stiffness_n_per_m
            rows.append(
                {
                    "element": name,
                    "load": load,
                    "preload": st.preload_n / 1e3,
                    "pressure": None if st.pressure_pa is None else st.pressure_pa / 1e6,
                    "kx": kx / 1e6,
                    "ky": ky / 1e6,
                    "kz": kz / 1e6,
                    "kz0": st.static_stiffness_n_per_m[2] / 1e6,
                }
            )
    vl = model.config.vehicle_load
    section.add_table(
        table(
            [
                ("element", "element"),
                ("load", "load"),
                ("preload", "preload (kN)"),
                ("pressure", "gauge pressure (MPa)"),
                ("kx", "k_x (MN/m)"),
                ("ky", "k_y (MN/m)"),
                ("kz", "k_z (MN/m)"),
                ("kz0", "static k_z (MN/m)"),
            ],
            rows,
            caption=(
                f"Suspension from physics at {vl.evaluation_frequency_hz:g} Hz: carbody "
                f"{vl.carbody_tare_mass_kg:g} kg + {vl.passenger_mass_kg:g} kg per passenger "
                f"({', '.join(f'{k} {v}' for k, v in vl.passengers.items())} passengers), "
                f"sprung bogie mass {model.sprung_mass_kg:.0f} kg; the constants are "
                "stated (and marked assumed) in the configuration"
            ),
            digits={"preload": 4, "pressure": 3, "kx": 4, "ky": 4, "kz": 4, "kz0": 4},
        )
    )


def _frame_table(section: Any, comparison: Any) -> None:
    """The frame table: free → springs → masses → load per free mode, with the load
    effect, the sensitivities and the veering partners."""
    loads = list(comparison.loads)
    first, last = loads[0], loads[-1]
    con = {load: comparison.shape_frequencies(f"constrained {load}") for load in loads}
    parts = comparison.contributions(last)
    rows = []
    for j in range(comparison.n_free):
        b = int(comparison.shape_match[j])
        row: dict[str, Any] = {
            "mode": j + 1,
            "label": comparison.labels[j],
            "free": float(comparison.frequencies_hz["free"][j]),
            "springs": float(comparison.frequencies_hz[f"springs {first}"][j]),
            "dspr": float(parts["springs"][j]),
            "dmass": float(parts["masses"][j]),
            "mac": float(comparison.shape_mac[j]),
        }
        for load in loads:
            row[f"con {load}"] = float(con[load][j])
        row["load"] = (
            float(100 * (con[last][j] / con[first][j] - 1)) if np.isfinite(con[first][j]) else None
        )
        sens = comparison.sensitivities[f"constrained {last}"][b][:3] if b >= 0 else []
        row["sens"] = ", ".join(f"{x.parameter} {x.value:+.3f}" for x in sens) or "—"
        row["veer"] = "; ".join(comparison.veered_with(j)) or "—"
        rows.append(row)
    columns = [
        ("mode", "#"),
        ("label", "free mode"),
        ("free", "free (Hz)"),
        ("springs", f"+springs {first} (Hz)"),
    ]
    columns += [(f"con {load}", f"constrained {load} (Hz)") for load in loads]
    columns += [
        ("mac", "shape MAC"),
        ("dspr", "Δ springs (Hz)"),
        ("dmass", "Δ masses (Hz)"),
        ("load", f"{last} vs {first} (%)"),
        ("sens", f"moved most by, (∂f/f)/(∂p/p) at {last}"),
        ("veer", "veers with (masses stage)"),
    ]
    section.add_table(
        table(
            columns,
            rows,
            caption=(
                "Frame modes followed continuously: bare frame → springs → equipment "
                "masses → passenger load. 'constrained' is the frame mode carrying the free "
                "mode's shape (best MAC ≥ 0.3); Δ springs and Δ masses are the shifts of the "
                "two stages; the load column is the load effect along that branch; the "
                "sensitivities name the boundary parameters that move the mode"
            ),
            digits={
                **{key: 5 for key, _ in columns[2 : 2 + 2 + len(loads)]},
                "mac": 2,
                "dspr": 3,
                "dmass": 3,
                "load": 2,
            },
        )
    )
    text = []
    b0 = comparison.first_frame_mode(first)
    if b0 is not None:
        f0 = comparison.frequencies_hz[f"constrained {first}"][b0]
        f1 = comparison.frequencies_hz[f"constrained {last}"][b0]
        text.append(
            f"First frame mode ({comparison.end_labels[f'constrained {first}'][b0]}): "
            f"{f0:.2f} Hz at {first}, {f1:.2f} Hz at {last} ({100 * (f1 / f0 - 1):+.1f} "
            "%) — the load stiffens the air springs (pressure) and the rubber "
            "springs (preload)."
        )
    path = comparison.path
    if path is not None:
        worst = max(path.monotonicity.values(), default=0.0)
        text.append(
            f"Checks: Rayleigh monotonicity over every stage (largest relative "
            f"violation {worst:.1e}); reduced path against full solves "
            f"{100 * comparison.reduction_error:.3f} %; {path.t.size} steps, "
            f"{len(path.veerings)} veering pairs."
        )
    if text:
        section.add_text(" ".join(text))


def fem_section(
    report: Report,
    comparison: Any = None,
    results: Sequence[Any] = (),
    model: Any = None,
    max_animated_modes: int = 6,
    title: str = "Finite-element modes",
) -> Report:
    """Add a section on FE modes: free vs constrained, effective masses, animated shapes.

    Parameters
    ----------
    report : Report
        Report to extend.
    comparison : railmodal.fem.analysis.StateComparison, optional
        Free modes tracked through masses only, springs only and constrained per load.
    results : sequence of railmodal.fem.analysis.FEModeResult
        Solved states; each gets an effective-mass table.
    model : railmodal.fem.analysis.FEModel, optional
        Needed for the mode-shape animation (mesh surface, sensor points).
    max_animated_modes : int
        Modes animated from the first result (boundary triangles only, to keep the report
        small).
    title : str
        Section title.

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    section = report.add_section(title)
    if model is not None:
        mesh = model.mesh
        section.add_text(
            f"Mesh: {mesh.n_cells} {mesh.cell_type} elements, {mesh.n_nodes} "
            f"nodes, {mesh.n_dof} DOF."
        )
    if model is not None and getattr(model, "masses", None):
        section.add_text(_attachment_text(model))
    if model is not None and getattr(model, "suspension_states", None):
        _suspension_table(section, model)
    if comparison is not None:
        _frame_table(section, comparison)
    for result in results:
        name = result.state + (f" {result.load}" if result.load else "")
        total = np.asarray(result.total_mass, dtype=float)
        rows = []
        for j, (freq, label, em) in enumerate(
            zip(result.frequencies_hz, result.labels, result.effective_mass, strict=True)
        ):
            row = {"mode": j + 1, "frequency_hz": float(freq), "label": label}
            for k, axis in enumerate("xyz"):
                row[f"m_{axis}"] = float(em[k])
                row[f"p_{axis}"] = float(em[k] / total[k]) if total[k] > 0 else None
            rows.append(row)
        section.add_table(
            table(
                [
                    ("mode", "#"),
                    ("frequency_hz", "f (Hz)"),
                    ("label", "label"),
                    ("m_x", "m_eff x (kg)"),
                    ("m_y", "m_eff y (kg)"),
                    ("m_z", "m_eff z (kg)"),
                    ("p_x", "x (% of mass)"),
                    ("p_y", "y (%)"),
                    ("p_z", "z (%)"),
                ],
                rows,
                caption=f"{name}: modes and effective masses (total mass {total[0]:.6g} kg)",
                digits={"frequency_hz": 5},
                percent=("p_x", "p_y", "p_z"),
            )
        )
    if model is not None and results and max_animated_modes > 0:
        from railmodal.fem.surface import fe_surface

        result = results[0]
        nodes, xyz, triangles = fe_surface(model)
        sensors = None
        if getattr(model, "sensors", None):
            sensors = Wireframe(
                tuple(s.name for s in model.sensors),
                np.array([s.position_m for s in model.sensors], dtype=float),
            )
        vectors = np.asarray(result.vectors)
        n_nodes = model.mesh.n_nodes
        figures, labels = [], []
        for j in range(min(max_animated_modes, vectors.shape[1])):
            disp = vectors[:, j].reshape(n_nodes, 3)[nodes]
            text = f"mode {j + 1}: {result.labels[j]}, {result.frequencies_hz[j]:.4g} Hz"
            figures.append(
                surface_mode_animation(xyz, triangles, disp, title=text, wireframe=sensors)
            )
            labels.append(f"{j + 1}: {result.labels[j]} ({result.frequencies_hz[j]:.4g} Hz)")
        if figures:
            state = result.state + (f" {result.load}" if result.load else "")
            section.add_gallery(
                figures,
                labels,
                caption=f"FE mode shapes ({state}) on the "
                "mesh surface, coloured by displacement (press play).",
            )
    return report


# -- OMA -----------------------------------------------------------------------------------
def _representative_poles(diagram: Any, selection: Any) -> list[int]:
    """One pole per selected mode: its member at the highest order (nearest in f)."""
    if selection is None:
        return []
    orders = np.asarray(diagram.poles.orders)
    freqs = np.asarray(diagram.poles.frequencies_hz)
    picked = []
    for mode in selection.modes:
        members = np.asarray(mode.members, dtype=int)
        if members.size == 0:
            continue
        top = members[orders[members] == orders[members].max()]
        picked.append(int(top[np.argmin(np.abs(freqs[top] - mode.frequency_hz))]))
    return picked


def oma_section(
    report: Report,
    result: Any,
    title: str = "Operational modal analysis",
    wireframe: Wireframe | None = None,
    coordinate_dofs: Sequence[tuple[str, str]] | None = None,
) -> Report:
    """Add a section with the stabilization diagram, the modes, AutoMAC and mode shapes.

    The stabilization diagram lets the reader pick poles with a click.

    Parameters
    ----------
    report : Report
        Report to extend.
    result : railmodal.oma.analysis.OmaResult
        The OMA result.
    title : str
        Section title.
    wireframe : Wireframe, optional
        Sensor geometry; with ``coordinate_dofs`` the modes are animated on it.
    coordinate_dofs : sequence of (str, str), optional
        Node name and direction of every coordinate of ``result.modes``.

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    from railmodal.oma.stabilization import PoleStatus

    modes: ModeSet = result.modes
    settings = result.settings
    section = report.add_section(
        title,
        f"{settings.method}: {len(modes)} modes from {len(modes.coordinates)} channels"
        + (
            f", references {', '.join(modes.coordinates[i] for i in result.references)}"
            if result.references
            else ""
        )
        + ".",
    )
    diagram = result.diagram
    if diagram is not None:
        poles = diagram.poles
        preselected = _representative_poles(diagram, result.selection)
        figure = stabilization_diagram(
            poles.frequencies_hz,
            poles.damping_ratios,
            poles.orders,
            [PoleStatus(int(s)).key for s in diagram.status],
            spectrum_frequencies_hz=diagram.spectrum_frequencies_hz,
            spectrum=diagram.spectrum,
            extra_columns={"MPC": diagram.mpc, "MPD (°)": diagram.mpd_deg},
            preselected=preselected,
            title=f"Stabilization diagram ({poles.method})",
        )
        if settings.fmax_hz is not None:  # open on the analysis band (zoom out for the rest)
            band = [float(settings.fmin_hz or 0.0), float(settings.fmax_hz)]
            figure["layout"]["xaxis"]["range"] = band
        section.add_figure(
            figure,
            caption="Click a pole to add it to the picked table; the "
            "automatic selection is picked (one pole per mode, at the highest "
            "order of its cluster).",
        )
    rows = []
    for number, mode in enumerate(modes, start=1):
        rows.append(
            {
                "mode": number,
                "frequency_hz": mode.frequency_hz,
                "frequency_std_hz": mode.extra.get("frequency_std_hz"),
                "damping_ratio": mode.damping_ratio,
                "damping_std": mode.extra.get("damping_std"),
                "mpc": mode.extra.get("mpc"),
                "mpd": mode.extra.get("mpd"),
                "n_orders": mode.extra.get("n_orders"),
            }
        )
    section.add_table(
        table(
            [
                ("mode", "#"),
                ("frequency_hz", "f (Hz)"),
                ("frequency_std_hz", "σf (Hz)"),
                ("damping_ratio", "ζ (%)"),
                ("damping_std", "σζ (%)"),
                ("mpc", "MPC"),
                ("mpd", "MPD (°)"),
                ("n_orders", "orders"),
            ],
            rows,
            caption=f"Identified modes ({settings.method})",
            digits={"frequency_hz": 5, "damping_ratio": 3, "mpc": 3, "mpd": 3},
            percent=("damping_ratio", "damping_std"),
        )
    )
    if result.selection is not None and result.selection.harmonics:
        section.add_text(
            "Harmonics (flagged, not modes): "
            + ", ".join(f"{h.frequency_hz:.4g} Hz" for h in result.selection.harmonics)
            + "."
        )
    if len(modes) > 0:
        section.add_figure(automac_heatmap(modes, title=f"AutoMAC ({settings.method})"))
    if wireframe is not None and coordinate_dofs is not None and len(modes) > 0:
        figures, labels = mode_shape_animations(wireframe, modes, list(coordinate_dofs))
        section.add_gallery(
            figures, labels, caption="Mode shapes on the sensor wireframe (press play)."
        )
    section.add_settings(settings.to_dict(), title="OMA settings")
    return report


def oma_comparison_section(
    report: Report,
    results: Mapping[str, Any],
    title: str = "Modes across conditions",
    min_mac: float = 0.6,
    max_frequency_change: float = 0.2,
) -> Report:
    """Add a section pairing the first condition's modes in every other, with a MAC map.

    Each pair shows the frequency change in percent.

    Parameters
    ----------
    report : Report
        Report to extend.
    results : mapping of str to OmaResult (or ModeSet)
        Condition name → result, the baseline first.
    title : str
        Section title.
    min_mac, max_frequency_change : float
        Pairing limits of :func:`railmodal.oma.compare.pair_modes` (MAC; fraction).

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    from railmodal.oma.compare import comparison_table

    names = list(results)
    sets = [results[n] if isinstance(results[n], ModeSet) else results[n].modes for n in names]
    section = report.add_section(
        title,
        f"Modes of {names[0]} paired (MAC ≥ {min_mac:g}, |Δf| ≤ "
        f"{100 * max_frequency_change:g} %) with those of "
        f"{', '.join(names[1:]) or 'no other condition'}; Δf = 100·(f − f_"
        f"{names[0]})/f_{names[0]}.",
    )
    if len(sets) >= 2:
        columns, rows = comparison_table(
            sets, names, min_mac=min_mac, max_frequency_change=max_frequency_change
        )
        section.add_table(
            table(
                [(f"c{i}", c) for i, c in enumerate(columns)],
                [{f"c{i}": v for i, v in enumerate(row)} for row in rows],
                caption=f"Modes of {names[0]} across conditions",
            )
        )
        section.add_figure(
            automac_heatmap(
                sets[0],
                sets[1],
                title=f"MAC {names[0]} × {names[1]}",
                row_title=names[0],
                column_title=names[1],
            )
        )
    return report


# -- correlation ---------------------------------------------------------------------------
def correlation_section(
    report: Report, correlations: Mapping[str, Any], title: str = "Test–FE correlation"
) -> Report:
    """Add a section with pairs, deviations and MAC per FE state, MAC heat map and CoMAC.

    Parameters
    ----------
    report : Report
        Report to extend.
    correlations : mapping of str to railmodal.correlate.Correlation
        FE state name (e.g. ``"free"``, ``"constrained AW0"``) → correlation with the test.
    title : str
        Section title.

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    section = report.add_section(
        title, "Deviation = 100·(f_FE − f_test)/f_test; MAC on the common coordinates."
    )
    summary = [
        {
            "state": name,
            "pairs": len(c.pairs),
            "method": c.method,
            "mean": c.mean_abs_deviation_percent,
            "max": c.max_abs_deviation_percent,
            "mean_mac": (
                float(np.mean([p.mac for p in c.pairs]))
                if c.pairs and all(p.mac is not None for p in c.pairs)
                else None
            ),
        }
        for name, c in correlations.items()
    ]
    section.add_table(
        table(
            [
                ("state", "FE state"),
                ("pairs", "pairs"),
                ("method", "paired by"),
                ("mean", "mean |deviation| (%)"),
                ("max", "max |deviation| (%)"),
                ("mean_mac", "mean MAC"),
            ],
            summary,
            caption="Summary per FE state",
            digits={"mean": 3, "max": 3, "mean_mac": 3},
        )
    )
    for name, c in correlations.items():
        section.add_table(
            table(
                [
                    ("test_mode", "test #"),
                    ("test_label", "test label"),
                    ("f_test_hz", "f_test (Hz)"),
                    ("fe_mode", "FE #"),
                    ("fe_label", "FE label"),
                    ("f_fe_hz", "f_FE (Hz)"),
                    ("deviation_percent", "deviation (%)"),
                    ("mac", "MAC"),
                ],
                c.table_rows(),
                caption=f"{name}: {len(c.pairs)} pairs, mean |deviation| "
                f"{c.mean_abs_deviation_percent:.2f} %, max "
                f"{c.max_abs_deviation_percent:.2f} %",
                digits={"f_test_hz": 5, "f_fe_hz": 5, "deviation_percent": 3, "mac": 3},
            )
        )
        if c.mac is not None:
            mac = np.asarray(c.mac)
            test_labels = [f"T{i + 1}" for i in range(mac.shape[0])]
            fe_labels = [f"FE{j + 1}" for j in range(mac.shape[1])]
            for p in c.pairs:
                test_labels[p.test_index] = f"T{p.test_index + 1} {p.test_frequency_hz:.4g} Hz"
                fe_labels[p.fe_index] = f"FE{p.fe_index + 1} {p.fe_frequency_hz:.4g} Hz"
            section.add_figure(
                mac_heatmap(
                    mac,
                    test_labels,
                    fe_labels,
                    title=f"MAC test × FE ({name})",
                    row_title="test",
                    column_title=f"FE {name}",
                )
            )
        if c.comac is not None and len(c.common_coordinates):
            section.add_figure(
                {
                    "data": [
                        {
                            "type": "bar",
                            "x": list(c.common_coordinates),
                            "y": np.asarray(c.comac, dtype=float).tolist(),
                            "marker": {"color": "#4292c6"},
                            "name": "CoMAC",
                            "hovertemplate": "%{x}: CoMAC = %{y:.3f}<extra></extra>",
                        }
                    ],
                    "layout": {
                        "title": {"text": f"CoMAC per coordinate ({name})"},
                        "xaxis": {
                            "title": {"text": "coordinate"},
                            "type": "category",
                            "tickangle": -45,
                            "automargin": True,
                        },
                        "yaxis": {"title": {"text": "CoMAC"}, "range": [0, 1.05]},
                        "height": 380,
                        "margin": {"l": 60, "r": 30, "t": 50, "b": 90},
                    },
                }
            )
    return report


# -- frequency planning --------------------------------------------------------------------
def _ranges_text(ranges: Sequence[tuple[float, float]]) -> str:
    return ", ".join(f"{a:.4g}" if a == b else f"{a:.4g}–{b:.4g}" for a, b in ranges)


def _case_chart(
    result: Any, case_index: int, criterion: str | None, diameter_m: float | None
) -> dict[str, Any]:
    from railmodal.planning.campbell import campbell_data

    data = campbell_data(result, case_index, criterion, diameter_m)
    excitations = {line.label: line.frequencies_hz[:, 1].tolist() for line in data.lines}
    modes = []
    for mode in data.modes:
        entry: dict[str, Any] = {"label": mode.label, "frequency_hz": mode.frequency_hz}
        if mode.band_hz is not None:
            entry["band_low_hz"], entry["band_high_hz"] = mode.band_hz
        modes.append(entry)
    conflicts = []
    for conflict in data.conflicts:
        a, b = conflict.speed_from_kmh, conflict.speed_to_kmh
        conflicts.append(
            {
                "speed_kmh": 0.5 * (a + b),
                "frequency_hz": 0.5 * (conflict.frequency_from_hz + conflict.frequency_to_hz),
                "label": f"{data.lines[conflict.line_index].label}: {_ranges_text([(a, b)])} km/h",
            }
        )
    return campbell_chart(
        data.speeds_kmh,
        excitations,
        modes,
        conflicts=conflicts,
        operating_speeds_kmh=data.marked_speeds_kmh,
        title=f"Campbell chart: {data.title}, {data.criterion} "
        f"(D = {data.selected_diameter_m:g} m)",
    )


def plan_section(
    report: Report,
    result: Any,
    title: str = "Frequency plan",
    criterion: str | None = None,
    diameter_m: float | None = None,
) -> Report:
    """Add a section with a Campbell chart per case, verdicts and conflict speed ranges.

    The charts span the plan's speed range (a single speed: from standstill, that speed
    shaded), at the largest wheel diameter unless ``diameter_m`` is given; the excitation
    parts inside the avoid band of the chart's criterion are red, and each conflict range
    is marked at its middle.

    Parameters
    ----------
    report : Report
        Report to extend.
    result : railmodal.planning.plan.PlanResult
        The evaluated plan.
    title : str
        Section title.
    criterion : str, optional
        Criterion whose bands and conflicts the charts show (default: each case's first).
    diameter_m : float, optional
        Wheel diameter of the chart lines (m; nearest grid value; default the largest).

    Returns
    -------
    Report
        ``report``, with the new section last.
    """
    plan = result.plan
    speeds = np.asarray(plan.speeds_kmh)
    section = report.add_section(
        title if not plan.title else f"{title}: {plan.title}",
        f"{len(plan.excitations)} excitation(s), {plan.line_order.size} order line(s), "
        f"speed {speeds.min():g}–{speeds.max():g} km/h, wheel diameter "
        f"{np.min(plan.diameters_m):g}–{np.max(plan.diameters_m):g} m: {result.n_checks} "
        f"checks, {result.n_failed} failed, {len(result.conflicts)} conflict range(s).",
    )
    for case_index in range(len(plan.cases)):
        section.add_figure(_case_chart(result, case_index, criterion, diameter_m))
    rows = []
    for v in result.verdicts():
        case = plan.cases[v.case_index]
        exc, order = result.line_name(v.line_index)
        rows.append(
            {
                "case": f"{case.component} {case.condition}".strip(),
                "excitation": exc,
                "order": order,
                "criterion": v.criterion,
                "verdict": "pass" if v.passed else "fail",
                "margin": v.worst_margin_percent,
                "speeds": _ranges_text(v.speed_ranges_kmh),
                "modes": ", ".join(f"{f:.4g}" for f in v.modes_hz),
            }
        )
    section.add_table(
        verdict_table(
            [
                ("case", "case"),
                ("excitation", "excitation"),
                ("order", "order"),
                ("criterion", "criterion"),
                ("verdict", "verdict"),
                ("margin", "worst margin (% of f_n)"),
                ("speeds", "conflict speeds (km/h)"),
                ("modes", "modes hit (Hz)"),
            ],
            rows,
            caption="Verdicts per case, criterion and excitation order",
            digits={"margin": 3},
        )
    )
    conflict_rows = result.conflict_rows()
    if conflict_rows:
        section.add_table(
            table(
                [
                    ("component", "component"),
                    ("condition", "condition"),
                    ("excitation", "excitation"),
                    ("order", "order"),
                    ("diameter_m", "D (m)"),
                    ("mode_frequency_hz", "f_n (Hz)"),
                    ("criterion", "criterion"),
                    ("speed_from_kmh", "from (km/h)"),
                    ("speed_to_kmh", "to (km/h)"),
                    ("frequency_from_hz", "f from (Hz)"),
                    ("frequency_to_hz", "f to (Hz)"),
                    ("worst_margin_percent", "worst margin (%)"),
                ],
                conflict_rows,
                caption="Conflicts: speed ranges where an order lies in a band",
                digits={
                    "mode_frequency_hz": 5,
                    "speed_from_kmh": 5,
                    "speed_to_kmh": 5,
                    "worst_margin_percent": 3,
                },
            )
        )
    else:
        section.add_text("No conflicts: no excitation order enters an avoid band.")
    return report
