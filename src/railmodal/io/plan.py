"""Reading frequency-plan files (YAML or TOML) and the mode-set files they name.

The file boundary of :mod:`railmodal.planning`: :func:`load_plan_file` parses and validates
the plan (:class:`railmodal.planning.schema.PlanSpec`), reads each ``modes_file`` (relative
paths against the plan's folder) and builds the plan with
:func:`railmodal.planning.schema.build_plan`, which takes objects only.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from railmodal.errors import InputError

if TYPE_CHECKING:
    from railmodal.modal import ModeSet
    from railmodal.planning.plan import FrequencyPlan


class ModeFiles(Mapping[str, "ModeSet"]):
    """The mode sets named by a plan, read on first access (the plan's order of errors).

    Parameters
    ----------
    base_dir : path-like
        Folder against which relative names are resolved (the plan file's).
    """

    def __init__(self, base_dir: str | os.PathLike[str]) -> None:
        self._base = Path(base_dir)
        self._read: dict[str, ModeSet] = {}

    def __getitem__(self, name: str) -> ModeSet:
        """The mode set of file ``name``; :class:`InputError` if it is missing or bad."""
        if name not in self._read:
            from railmodal.io.results import read_modeset

            path = Path(name)
            path = path if path.is_absolute() else self._base / path
            if not path.is_file():
                raise InputError(f"mode file {str(path)!r} does not exist")
            self._read[name] = read_modeset(path)
        return self._read[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._read)

    def __len__(self) -> int:
        return len(self._read)


def load_plan_file(path: str | os.PathLike[str]) -> FrequencyPlan:
    """Read, validate and build a plan file (YAML or TOML).

    Parameters
    ----------
    path : str or path-like
        The plan file; relative ``modes_file`` names are resolved against its folder.

    Returns
    -------
    FrequencyPlan
        The plan with its mode sets read: speeds in km/h, diameters in m, frequencies in
        Hz.

    Raises
    ------
    InputError
        With a one-line message naming the file and the field.
    """
    from railmodal.io.config import load_config_file, validate_model
    from railmodal.planning.schema import PlanSpec, build_plan

    source = Path(path)
    data = load_config_file(source)
    spec = validate_model(PlanSpec, data, source=source)
    return build_plan(spec, ModeFiles(source.parent), source=str(source))


def template_text() -> str:
    """Return the commented example plan printed by ``railmodal plan template``.

    Returns
    -------
    str
        The YAML text shipped as ``railmodal/data/plans/template.yaml``.
    """
    return (resources.files("railmodal") / "data" / "plans" / "template.yaml").read_text(
        encoding="utf-8"
    )
