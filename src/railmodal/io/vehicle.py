"""Reading vehicle parameter files (YAML or TOML)."""

from __future__ import annotations

import os
from typing import Any

from railmodal.errors import InputError
from railmodal.io.config import load_config_file, validate_model
from railmodal.vehicle.params import VehicleParameters
from railmodal.vehicle.presets import preset_data


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def load_vehicle_file(path: str | os.PathLike[str]) -> VehicleParameters:
    """Read and validate a vehicle parameter file.

    A top-level ``extends: <preset>`` key takes every value not given in the file from a
    shipped preset (deep merge).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.yaml``/``.yml``/``.toml`` file (SI units in the key names).

    Returns
    -------
    VehicleParameters
        The validated parameters.

    Raises
    ------
    InputError
        Missing or malformed file, unknown key, impossible value; the message names the
        file and the field.
    """
    data = load_config_file(path)
    base = data.pop("extends", None)
    if base is not None:
        try:
            data = _merge(preset_data(str(base)), data)
        except InputError as exc:
            raise InputError(exc.detail, source=os.fspath(path), field="extends") from None
    return validate_model(VehicleParameters, data, source=path)


def resolve_vehicle(
    preset: str | None, vehicle_file: str | os.PathLike[str] | None
) -> VehicleParameters:
    """Return the parameters from a file if given, else from a preset (default preset if neither).

    Parameters
    ----------
    preset : str, optional
        Name of a shipped parameter set (see ``railmodal vehicle presets``).
    vehicle_file : str or os.PathLike, optional
        A vehicle parameter file (see :func:`load_vehicle_file`); it takes precedence.

    Returns
    -------
    VehicleParameters
        The validated parameters.

    Raises
    ------
    InputError
        Unknown preset or a bad file.
    """
    from railmodal.vehicle.presets import DEFAULT_PRESET, load_preset

    if preset and vehicle_file:
        raise InputError("give either --preset or --vehicle, not both", field="--vehicle")
    if vehicle_file:
        return load_vehicle_file(vehicle_file)
    return load_preset(preset or DEFAULT_PRESET)
