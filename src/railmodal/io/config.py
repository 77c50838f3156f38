"""Reading configuration files (YAML or TOML) into plain dictionaries, and validating
them against pydantic schemas with one-line error messages."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from railmodal.errors import InputError

ModelT = TypeVar("ModelT", bound=BaseModel)


def load_config_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a ``.yaml``/``.yml`` or ``.toml`` file into a dictionary.

    Raises
    ------
    InputError
        The file is missing, unreadable, not valid YAML/TOML, or not a mapping at its top.
    """
    source = Path(path)
    suffix = source.suffix.lower()
    if suffix not in {".yaml", ".yml", ".toml"}:
        raise InputError(
            f"unknown configuration format '{suffix}' (expected .yaml, .yml or .toml)",
            source=source,
        )
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file does not exist", source=source) from None
    except IsADirectoryError:
        raise InputError("is a directory, expected a file", source=source) from None
    except UnicodeDecodeError:
        raise InputError("not a UTF-8 text file", source=source) from None
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror}", source=source) from None
    try:
        data = tomllib.loads(text) if suffix == ".toml" else yaml.safe_load(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", source=source) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(f"not valid YAML{where}: {problem}", source=source) from None
    if data is None:
        raise InputError("file is empty, expected a mapping of settings", source=source)
    if not isinstance(data, dict):
        raise InputError(
            f"expected a mapping of settings at the top, got {type(data).__name__}",
            source=source,
        )
    return data


def validate_model(model: type[ModelT], data: Any, source: str | os.PathLike[str] | None = None) -> ModelT:
    """Validate ``data`` against a pydantic ``model``; raise :class:`InputError` on failure.

    The message names the first offending field as a dotted path and says what was
    expected, e.g. ``vehicle.yaml: field 'carbody.mass_kg': Input should be greater than 0``.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        error = exc.errors()[0]
        location = ".".join(str(part) for part in error["loc"]) or "(top level)"
        message = error["msg"]
        if error["type"] == "extra_forbidden":
            message = "unknown key (not part of the schema; check the spelling)"
        elif error["type"] == "missing":
            message = "required field is missing"
        elif "input" in error and error["type"] not in {"model_type", "dict_type"}:
            message = f"{message}, got {error['input']!r}"
        count = len(exc.errors())
        more = f" (and {count - 1} more problem{'s' if count > 2 else ''})" if count > 1 else ""
        raise InputError(message + more, source=source, field=location) from None
