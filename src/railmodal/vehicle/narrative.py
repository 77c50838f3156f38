"""What the motion-mode energy finds in each drop condition, beside what the paper states.

The paper's text (its Figures 4–7 and Table 2 are not in the extraction) says, per
condition, which motions lead in the first 0.5 s and which one dominates after it.
:data:`PAPER_STATEMENTS` holds those statements, quoted; :func:`compare_with_paper` sets
the model's shares (summed per motion type) beside them and says where they differ and,
where the model can tell, why:

* *dominance after 0.5 s*: the mode that dominates the decay is the one that holds the
  most energy at the start of the decay window and loses it slowest. Both numbers are
  reported (its share at ``t0 + 0.5 s`` and its decay rate ``σ = ζ ω_n``) for the model's
  dominant mode and for the one the paper names;
* *weak equipment modes*: the equipment's own modes (10–14 Hz on its mounts) are reached
  only through the carbody, whose response lies at about 1 Hz, well below them, so the
  mounts pass that motion on quasi-statically; their share is reported with the
  frequency ratio;
* the drop height does not change any share (the model is linear; shares are ratios).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from railmodal.vehicle.modes import VehicleModes

PAPER_STATEMENTS: dict[str, dict[str, Any]] = {
    "a": {
        "initial": ("carbody bounce", "bogie bounce", "equipment bounce"),
        "after": "carbody bounce",
        "quote": "the energy contribution ratios of the bounce modes of the carbody, bogie, "
        "and equipment are not always zero. After 0.5 s, the energy contribution "
        "ratios of the bounce modes of the bogie and equipment diminish to zero",
    },
    "b": {
        "initial": ("bogie bounce", "carbody pitch", "equipment pitch"),
        "after": "carbody bounce",
        "quote": "during the initial 0.5 s of the second excitation condition, the "
        "bogie-bounce mode is the most prominent, followed by the pitch modes of "
        "the carbody and the equipment ... After 0.5 s, the carbody-bounce mode "
        "takes over as the dominant mode",
    },
    "c": {
        "initial": ("bogie pitch", "bogie bounce"),
        "after": "carbody bounce",
        "quote": "the pitch and bounce modes of the bogie are the primary modes in the "
        "initial 0.5 s; however, the carbody bounce mode soon becomes the leading "
        "mode after 0.5 s",
    },
    "d": {
        "initial": ("carbody roll", "equipment roll", "bogie roll", "bogie bounce"),
        "after": "carbody bounce",
        "quote": "the roll modes of the carbody, equipment, and bogie, as well as the bogie "
        "bounce modes, play an important role in the first 0.5 s ... after 0.5 s, "
        "the carbody bounce mode becomes the dominant one and the equipment bounce "
        "mode is the secondary one",
    },
}
"""The paper's statements per condition (motion types) with the sentence they come from."""

ROLE_THRESHOLD = 0.05
"""Share (0–1) from which a motion type counts as playing a role in a window."""


@dataclass(frozen=True)
class ConditionNarrative:
    """The model's MEM findings for one condition beside the paper's.

    Attributes
    ----------
    condition : str
    paper_initial, paper_after : tuple of str / str or None
        Motion types the paper names (None for a custom condition).
    paper_quote : str
    model_initial : tuple of str
        Motion types with at least :data:`ROLE_THRESHOLD` of the initial-window energy,
        largest first.
    model_after : str
        Motion type with the largest share after the initial window.
    agrees_after : bool or None
        Whether the dominant motion after the window is the paper's.
    missing_initial : tuple of str
        Motion types the paper names for the initial window that hold less than the
        threshold in the model.
    findings : tuple of str
        Sentences: agreement, differences and the reasons the model gives.
    """

    condition: str
    paper_initial: tuple[str, ...]
    paper_after: str | None
    paper_quote: str
    model_initial: tuple[str, ...]
    model_after: str
    agrees_after: bool | None
    missing_initial: tuple[str, ...]
    findings: tuple[str, ...]

    def to_dict(self) -> dict:
        """Return the narrative as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name.
        """
        from dataclasses import asdict

        return asdict(self)


def _decay_rate(modes: VehicleModes, kind: str) -> tuple[str, float] | None:
    from railmodal.vehicle.motion_id import motion_type

    candidates = [m for m in modes.damped if motion_type(m.label) == kind and not m.overdamped]
    if not candidates:
        return None
    mode = min(candidates, key=lambda m: m.frequency_hz)
    return mode.label, mode.damping_ratio * 2 * np.pi * mode.frequency_hz


def compare_with_paper(analysis: Any, modes: VehicleModes) -> ConditionNarrative:
    """Set a condition's modal-energy shares beside the paper's statements.

    See the module docstring for the paper's statements and the reading of them.

    Parameters
    ----------
    analysis : railmodal.vehicle.drop_analysis.ConditionAnalysis
        One condition's analysis (its energy shares, dimensionless).
    modes : VehicleModes
        The eigen solution (decay rates in 1/s for the reasons given).

    Returns
    -------
    ConditionNarrative
        The paper's and the model's dominant motions and the findings.
    """
    name = analysis.condition.name
    paper = PAPER_STATEMENTS.get(name)
    initial = analysis.motion_shares_initial
    after = analysis.motion_shares_decay
    model_initial = tuple(
        k for k, v in sorted(initial.items(), key=lambda kv: -kv[1]) if v >= ROLE_THRESHOLD
    )
    model_after = max(after, key=after.get)
    findings: list[str] = []
    if paper is None:
        return ConditionNarrative(
            name,
            (),
            None,
            "",
            model_initial,
            model_after,
            None,
            (),
            ("custom condition: the paper states nothing about it",),
        )

    def pct(value: float) -> str:
        return f"{100 * value:.1f} %"

    missing = tuple(k for k in paper["initial"] if initial.get(k, 0.0) < ROLE_THRESHOLD)
    present = [k for k in paper["initial"] if k not in missing]
    if present:
        findings.append(
            "first 0.5 s, as the paper states: "
            + ", ".join(f"{k} {pct(initial[k])}" for k in present)
        )
    if missing:
        findings.append(
            "first 0.5 s, the paper names but the model gives under "
            f"{pct(ROLE_THRESHOLD)}: "
            + ", ".join(f"{k} {pct(initial.get(k, 0.0))}" for k in missing)
        )
    agrees = model_after == paper["after"]
    if agrees:
        findings.append(
            f"after 0.5 s {model_after} dominates ({pct(after[model_after])}), as the paper states"
        )
    else:
        line = (
            f"after 0.5 s the model finds {model_after} dominant "
            f"({pct(after[model_after])}), the paper {paper['after']} "
            f"({pct(after.get(paper['after'], 0.0))} in the model)"
        )
        ours, theirs = _decay_rate(modes, model_after), _decay_rate(modes, paper["after"])
        t_split = analysis.free_decay_start_s + 0.5
        ratio = analysis.energy.ratio
        k = int(np.searchsorted(analysis.energy.time_s, t_split))
        k = min(k, ratio.shape[1] - 1)
        labels = list(analysis.energy.labels)
        if ours and theirs and ours[0] in labels and theirs[0] in labels:
            r_ours, r_theirs = ratio[labels.index(ours[0]), k], ratio[labels.index(theirs[0]), k]
            if r_ours >= r_theirs and ours[1] <= theirs[1]:
                verdict = "so it keeps the lead"
            elif ours[1] < theirs[1]:
                verdict = "so it takes the lead as the decay goes on"
            else:
                verdict = "it leads in the integral over the window"
            line += (
                f"; why: at t0 + 0.5 s {ours[0]} holds {pct(r_ours)} of the modal energy "
                f"against {pct(r_theirs)} for {theirs[0]}, and decays at "
                f"σ = {ours[1]:.2f} 1/s against {theirs[1]:.2f} 1/s (ζ·ω_n of the "
                f"modes), {verdict}; the paper's vehicle parameters, which would decide "
                "it, are not in its text"
            )
        findings.append(line)
    equipment = {k: v for k, v in initial.items() if k.startswith("equipment")}
    weak = [k for k in paper["initial"] if k.startswith("equipment")]
    if weak and max(initial.get(k, 0.0) for k in weak) < ROLE_THRESHOLD:
        carbody = min(
            (m.frequency_hz for m in modes.damped if m.label.startswith("carbody")),
            default=float("nan"),
        )
        own = min(
            (m.frequency_hz for m in modes.damped if m.label.startswith("equipment")),
            default=float("nan"),
        )
        findings.append(
            f"equipment modes carry {pct(max(equipment.values()))} at most; why: the "
            f"equipment's own modes ({own:.1f} Hz and up, on its assumed mounts) are driven "
            f"only through the carbody, which responds at about {carbody:.2f} Hz, "
            f"{own / carbody:.0f}× lower, so they pass its motion on quasi-statically "
            "and keep little energy of their own; the paper's equipment data are not in its "
            "text"
        )
    times = analysis.response.wheels.drop_times_s
    distinct = sorted({round(float(t), 3) for t in times if np.isfinite(t)})
    if len(distinct) > 1:
        findings.append(
            "wheels leave the wedges axle by axle at "
            + ", ".join(f"{t:.2f}" for t in distinct)
            + " s (pushed off at "
            f"{analysis.response.settings.speed_kmh:g} km/h); the windows start at the last "
            "drop — dropped together, two axles of one bogie excite its bounce, not its pitch"
        )
    if name == "a":
        findings.append(
            "the shares do not depend on the drop height (the model is linear); "
            "the validity checks say up to which height it holds"
        )
    return ConditionNarrative(
        name,
        tuple(paper["initial"]),
        paper["after"],
        paper["quote"],
        model_initial,
        model_after,
        agrees,
        missing,
        tuple(findings),
    )
