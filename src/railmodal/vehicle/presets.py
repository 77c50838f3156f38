"""Parameter sets shipped with railmodal.

``manchester-1``
    The Manchester Benchmark vehicle 1 (Iwnicki, *Vehicle System Dynamics* 30 (1998)
    295–313), vertical data as transcribed in public rail-dynamics codes, plus an
    under-chassis equipment box whose values are **assumed**.
``metro`` (default)
    A B-type metro car with under-chassis equipment. Masses, inertias and primary
    stiffness follow the Hangzhou Line 1 data (Hindawi *Math. Probl. Eng.* 2020, article
    1584624, Table 6, empty car, motor bogie); air-spring stiffness, all damping, the
    geometry and the equipment box are **assumed** (stated in ``assumptions``).
"""

from __future__ import annotations

from typing import Any

from railmodal.errors import InputError
from railmodal.vehicle.params import VehicleParameters

DEFAULT_PRESET = "metro"


def _assumed_equipment() -> dict[str, Any]:
    # A 2 t box of 2.5 m × 1.5 m × 0.6 m (solid-box inertias), four mounts at
    # ±1.0 m × ±0.6 m, 2.0 m ahead of the carbody centre, mounts tuned for about 10 Hz
    # bounce at 5 % damping: 4k = m(2π·10)², 4c = 2·0.05·m·2π·10.
    mass = 2000.0
    return {
        "mass_kg": mass,
        "roll_inertia_kg_m2": mass * (1.5**2 + 0.6**2) / 12,
        "pitch_inertia_kg_m2": mass * (2.5**2 + 0.6**2) / 12,
        "position_x_m": 2.0,
        "position_y_m": 0.0,
        "mount_semi_length_m": 1.0,
        "mount_semi_width_m": 0.6,
        "mount_stiffness_n_per_m": 1.974e6,
        "mount_damping_n_s_per_m": 3.14e3,
    }


_EQUIPMENT_NOTE = (
    "equipment box (no published table): 2 t, 2.5 x 1.5 x 0.6 m with solid-box inertias, "
    "four mounts at +-1.0 m x +-0.6 m, 2.0 m ahead of the carbody centre, mount stiffness "
    "1.974 MN/m and damping 3.14 kN s/m each (about 10 Hz bounce at 5 % damping)"
)

PRESETS: dict[str, dict[str, Any]] = {
    "manchester-1": {
        "name": "manchester-1",
        "description": (
            "Manchester Benchmark vehicle 1 (Iwnicki, VSD 30 (1998) 295-313), vertical "
            "parameters; primary stiffness 1.22 MN/m per axle box (one transcription gives 1.20)"
        ),
        "assumptions": (_EQUIPMENT_NOTE,),
        "carbody": {
            "mass_kg": 32000.0,
            "roll_inertia_kg_m2": 56800.0,
            "pitch_inertia_kg_m2": 1.97e6,
        },
        "bogie": {"mass_kg": 2615.0, "roll_inertia_kg_m2": 1722.0, "pitch_inertia_kg_m2": 1476.0},
        "equipment": _assumed_equipment(),
        "suspension": {
            "primary_stiffness_n_per_m": 1.22e6,
            "primary_damping_n_s_per_m": 4.0e3,
            "secondary_stiffness_n_per_m": 0.43e6,
            "secondary_damping_n_s_per_m": 20.0e3,
        },
        "geometry": {
            "bogie_semi_distance_m": 9.5,
            "semi_wheelbase_m": 1.28,
            "primary_lateral_semi_span_m": 1.0,
            "secondary_lateral_semi_span_m": 1.0,
        },
    },
    "metro": {
        "name": "metro",
        "description": (
            "B-type metro car, empty (AW0): carbody 22 t, roll 29.3 t m2, pitch 1202 t m2; "
            "motor bogie frame 3.42 t, roll 1.43 t m2, pitch 1.85 t m2; primary 1.7 MN/m per "
            "axle box (Hindawi Math. Probl. Eng. 2020, 1584624, Table 6, Hangzhou Line 1)"
        ),
        "assumptions": (
            "air spring vertical stiffness 0.30 MN/m and damping 15 kN s/m per spring "
            "(not in the source table; typical B-type values)",
            "primary vertical damping 5 kN s/m per axle box (not in the source table)",
            "geometry: bogie centres 12.6 m apart, wheelbase 2.2 m, primary and secondary "
            "lateral semi-spans 1.0 m (typical B-type car; not in the source table)",
            _EQUIPMENT_NOTE,
        ),
        "carbody": {
            "mass_kg": 22000.0,
            "roll_inertia_kg_m2": 29.3e3,
            "pitch_inertia_kg_m2": 1202.0e3,
        },
        "bogie": {"mass_kg": 3420.0, "roll_inertia_kg_m2": 1430.0, "pitch_inertia_kg_m2": 1850.0},
        "equipment": _assumed_equipment(),
        "suspension": {
            "primary_stiffness_n_per_m": 1.7e6,
            "primary_damping_n_s_per_m": 5.0e3,
            "secondary_stiffness_n_per_m": 0.30e6,
            "secondary_damping_n_s_per_m": 15.0e3,
        },
        "geometry": {
            "bogie_semi_distance_m": 6.3,
            "semi_wheelbase_m": 1.1,
            "primary_lateral_semi_span_m": 1.0,
            "secondary_lateral_semi_span_m": 1.0,
        },
    },
}


def preset_names() -> list[str]:
    """Return the names of the shipped parameter sets.

    Returns
    -------
    list of str
        Preset names, sorted.
    """
    return sorted(PRESETS)


def preset_data(name: str = DEFAULT_PRESET) -> dict[str, Any]:
    """Return the raw (unvalidated) dictionary of a preset, for templates and overrides.

    Parameters
    ----------
    name : str
        Preset name (see :func:`preset_names`).

    Returns
    -------
    dict
        A deep copy of the preset's values (SI units, keys as in the parameter file).

    Raises
    ------
    InputError
        An unknown preset name.
    """
    if name not in PRESETS:
        raise InputError(
            f"unknown preset '{name}' (available: {', '.join(preset_names())})", field="preset"
        )
    import copy

    return copy.deepcopy(PRESETS[name])


def load_preset(name: str = DEFAULT_PRESET) -> VehicleParameters:
    """Return the validated parameters of a shipped preset.

    Parameters
    ----------
    name : str
        Preset name (see :func:`preset_names`).

    Returns
    -------
    VehicleParameters
        The preset's parameters.
    """
    return VehicleParameters.model_validate(preset_data(name))
