"""Loading FE modal configurations (a YAML/TOML file, or the built-in bogie frame) and
the mesh files they name.

The one home of the built-in frame configuration (``railmodal/data/fem/frame.yaml``), used
by ``railmodal fem``, ``railmodal demo`` and :meth:`railmodal.fem.config.FEConfig.builtin_frame`.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from railmodal.fem.analysis import FEModel
    from railmodal.fem.config import FEConfig
    from railmodal.fem.mesh import SolidMesh
    from railmodal.progress import ProgressCallback

#: Name under which errors in the built-in configuration are reported.
BUILTIN_FRAME_SOURCE = "built-in frame.yaml"


def builtin_frame_text() -> str:
    """Return the commented YAML of the built-in frame configuration (``railmodal fem template``).

    Returns
    -------
    str
        The YAML text (units in the key names: m, kg, Pa, N/m).
    """
    return resources.files("railmodal.data").joinpath("fem/frame.yaml").read_text("utf-8")


def builtin_frame_data() -> dict[str, Any]:
    """Return the built-in frame configuration as a plain dictionary, to edit before validation.

    Returns
    -------
    dict
        The parsed YAML of :func:`builtin_frame_text`.
    """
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
    """Validate a parsed configuration mapping; errors name ``source`` and the field.

    Parameters
    ----------
    data : object
        The parsed configuration (a mapping of settings, units in the key names).
    source : str or os.PathLike, optional
        The file it came from, named in errors.

    Returns
    -------
    FEConfig
        The validated configuration.

    Raises
    ------
    InputError
        A field outside the schema, named by its dotted path.
    """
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

    Returns
    -------
    FEConfig
        The validated configuration.

    Raises
    ------
    InputError
        Missing or unreadable file, invalid YAML/TOML, or a field outside the schema.
    """
    from railmodal.io.config import load_config_file

    return fe_config_from_data(load_config_file(path), path)


def read_config_mesh(config: FEConfig, base_dir: str | os.PathLike[str] = ".") -> SolidMesh | None:
    """Return the mesh file named by ``config.mesh``, read (None for the built-in frame).

    Parameters
    ----------
    config : FEConfig
        The configuration.
    base_dir : str or path-like
        Folder against which a relative ``mesh`` path is resolved (the config file's).

    Returns
    -------
    SolidMesh or None
        The mesh (coordinates in m), or None when ``config`` names no mesh file.

    Raises
    ------
    InputError
        Missing or unreadable mesh file, or elements of an unsupported type.
    """
    if config.mesh is None:
        return None
    from railmodal.fem.mesh import read_mesh

    path = Path(config.mesh)
    if not path.is_absolute():
        path = Path(base_dir) / path
    return read_mesh(path)


def build_fe_model(
    config: FEConfig,
    base_dir: str | os.PathLike[str] = ".",
    source: str | None = None,
    progress: ProgressCallback | None = None,
) -> FEModel:
    """Read the mesh file of ``config`` (if it names one) and build the FE model.

    See :func:`read_config_mesh` and :func:`railmodal.fem.analysis.build_model`; ``source``
    (the config file's name) prefixes error messages.

    Parameters
    ----------
    config : FEConfig
        The validated configuration.
    base_dir : str or os.PathLike, optional
        Folder against which a relative ``mesh`` path is resolved (the config file's).
    source : str, optional
        Name of the configuration file, prefixed to error messages.
    progress : callable, optional
        Progress callback (see :mod:`railmodal.progress`).

    Returns
    -------
    FEModel
        The assembled model (SI units: m, kg, N).

    Raises
    ------
    InputError
        Missing or unreadable mesh file, or a configuration the model cannot be built from.
    """
    from railmodal.fem.analysis import build_model

    mesh = read_config_mesh(config, base_dir)
    return build_model(config, source=source, progress=progress, mesh=mesh)
