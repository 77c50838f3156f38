"""The vehicle system: parameters, the 12-DOF vertical model and its modes."""

from railmodal.vehicle.model import (
    BODIES,
    MOTIONS,
    WHEELS,
    VehicleModel,
    build_vehicle_model,
)
from railmodal.vehicle.modes import VehicleModes, undamped_modes, vehicle_modes
from railmodal.vehicle.params import VehicleParameters
from railmodal.vehicle.presets import DEFAULT_PRESET, load_preset, preset_names

__all__ = [
    "BODIES",
    "DEFAULT_PRESET",
    "MOTIONS",
    "WHEELS",
    "VehicleModel",
    "VehicleModes",
    "VehicleParameters",
    "build_vehicle_model",
    "load_preset",
    "preset_names",
    "undamped_modes",
    "vehicle_modes",
]
