"""Frequency planning: service excitations, isolation criteria, transmissibility and the
plan that checks components' modes against them (bogie-frame frequency-matching paper,
Eq. 9–15).

The numerical core only: plan files are read by :func:`railmodal.io.plan.load_plan_file` (and
validated by :mod:`railmodal.planning.schema`), charts
are drawn by :mod:`railmodal.plots.planning`.
"""

from railmodal.planning.criteria import (
    BUILTIN_CRITERIA,
    IsolationCriterion,
    band_criterion,
    builtin_criteria,
    check_margins,
    sequence_passes,
    transmissibility_criterion,
)
from railmodal.planning.excitations import (
    EXCITATION_KINDS,
    Excitation,
    fixed_frequency,
    gear_mesh,
    motor_rotation,
    rail_corrugation,
    sleeper_passing,
    wheel_polygon,
    wheel_rotation,
    wheel_rotation_frequency_hz,
)
from railmodal.planning.plan import (
    CheckBlock,
    Conflicts,
    FrequencyPlan,
    PlanCase,
    PlanResult,
    Verdict,
)
from railmodal.planning.transmissibility import AvoidBand, avoid_band, transmissibility

__all__ = [
    "BUILTIN_CRITERIA",
    "EXCITATION_KINDS",
    "AvoidBand",
    "CheckBlock",
    "Conflicts",
    "Excitation",
    "FrequencyPlan",
    "IsolationCriterion",
    "PlanCase",
    "PlanResult",
    "Verdict",
    "avoid_band",
    "band_criterion",
    "builtin_criteria",
    "check_margins",
    "fixed_frequency",
    "gear_mesh",
    "motor_rotation",
    "rail_corrugation",
    "sequence_passes",
    "sleeper_passing",
    "transmissibility",
    "transmissibility_criterion",
    "wheel_polygon",
    "wheel_rotation",
    "wheel_rotation_frequency_hz",
]
