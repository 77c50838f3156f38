"""Loading FE modal configurations: a YAML/TOML file, or the built-in bogie frame.

The one home of the built-in frame configuration (``railmodal/data/fem/frame.yaml``), used
by ``railmodal fem``, ``railmodal demo`` and :meth:`railmodal.fem.config.FEConfig.builtin_frame`.
"""

from __future__ import annotations

import os
from importlib import resources
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from railmodal.fem.config import FEConfig

#: Name under which errors in the built-in configuration are reported.
BUILTIN_FRAME_SOURCE = "built-in frame.yaml"


def builtin_frame_text() -> str:
    """The commented YAML of the built-in frame configuration (``railmodal fem template``)."""
    return resources.files("railmodal.data").joinpath("fem/frame.yaml").read_text("utf-8")


def builtin_frame_data() -> dict[str, Any]:
    """The built-in frame configuration as a plain dictionary, to edit before validation."""
    import yaml

    data = yaml.safe_load(builtin_frame_text())
    assert isinstance(data, dict)
    return data


def builtin_frame_config() -> FEConfig:
    """The built-in bogie frame in service, validated.

    Returns
    -------
    FEConfig
        The parametric frame (geometry in m, material in Pa and kg/m³), its suspension
        and sensors, as shipped in ``railmodal/data/fem/frame.yaml``.
    """
    return fe_config_from_data(builtin_frame_data(), BUILTIN_FRAME_SOURCE)


def fe_config_from_data(data: Any, source: str | os.PathLike[str] | None = None) -> FEConfig:
    """Validate a parsed configuration mapping; errors name ``source`` and the field."""
    from railmodal.fem.config import FEConfig
    from railmodal.io.config import validate_model

    return validate_model(FEConfig, data, source)


def load_fe_config(path: str | os.PathLike[str]) -> FEConfig:
    """Read and validate an FE configuration file (``.yaml``, ``.yml`` or ``.toml``).

    Parameters
    ----------
    path : str or path-like
        The file. A ``mesh:`` path inside it is relative to the file's folder (resolved
        when the model is built).

    Raises
    ------
    InputError
        Missing or unreadable file, invalid YAML/TOML, or a field outside the schema.
    """
    from railmodal.io.config import load_config_file

    return fe_config_from_data(load_config_file(path), path)
