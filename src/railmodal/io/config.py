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
from railmodal.io._oserror import read_text_file

ModelT = TypeVar("ModelT", bound=BaseModel)


def load_config_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a ``.yaml``/``.yml`` or ``.toml`` file into a dictionary.

    Parameters
    ----------
    path : str or os.PathLike
        The configuration file; its suffix selects the parser.

    Returns
    -------
    dict
        The settings (units in the key names, as the schemas define them).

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
    text = read_text_file(source)
    try:
        data = tomllib.loads(text) if suffix == ".toml" else load_yaml_text(text, source)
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


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses a key given twice in one mapping."""


def _construct_unique_mapping(
    loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False
) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key: let the normal constructor complain
            break
        line = key_node.start_mark.line + 1
        if first is not None:
            raise _DuplicateKey(f"key {key!r} given twice (lines {first} and {line}); keep one")
        seen[key] = line
    return loader.construct_mapping(node, deep=deep)


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.problem = message
        self.problem_mark = None


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def load_yaml_text(text: str, source: str | os.PathLike[str] | None = None) -> Any:
    """Parse YAML like :func:`yaml.safe_load`, but refuse duplicate keys (with their lines).

    Parameters
    ----------
    text : str
        The YAML text.
    source : str or os.PathLike, optional
        The file it came from, named in errors.

    Returns
    -------
    object
        The parsed document (mapping, list, scalar or None for an empty text).

    Raises
    ------
    InputError
        Invalid YAML or a key given twice in one mapping.
    """
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except _DuplicateKey as exc:
        where = None if source is None else os.fspath(source)
        raise InputError(f"not valid YAML: {exc.problem}", source=where) from None


def _field_path(loc: tuple[Any, ...], data: Any, error_type: str) -> tuple[str, str]:
    """The field as the file names it, and the 1-based list item if any.

    pydantic adds the names of union members and validators to ``loc`` (``float``,
    ``function-after[...]``); only the parts that are keys or indices of ``data`` (and a
    missing key at the end) are kept.
    """
    names: list[str] = []
    items: list[int] = []
    current = data
    for position, part in enumerate(loc):
        last = position == len(loc) - 1
        if isinstance(current, dict) and part in current:
            names.append(str(part))
            current = current[part]
        elif (
            isinstance(current, list | tuple) and isinstance(part, int) and 0 <= part < len(current)
        ):
            items.append(part + 1)
            current = current[part]
        elif last and error_type in ("missing", "extra_forbidden") and isinstance(part, str):
            names.append(part)
    item = ""
    if items:
        item = " (item " + ", ".join(str(i) for i in items) + ")"
    return ".".join(names) or "(top level)", item


def validate_model(
    model: type[ModelT], data: Any, source: str | os.PathLike[str] | None = None
) -> ModelT:
    """Validate ``data`` against a pydantic ``model``; raise :class:`InputError` on failure.

    The message names the first offending field as a dotted path and says what was
    expected, e.g. ``vehicle.yaml: field 'carbody.mass_kg': Input should be greater than 0``.

    Parameters
    ----------
    model : type of pydantic.BaseModel
        The schema.
    data : object
        The parsed configuration.
    source : str or os.PathLike, optional
        The file it came from, named in errors.

    Returns
    -------
    pydantic.BaseModel
        The validated ``model`` instance.

    Raises
    ------
    InputError
        ``data`` does not follow ``model`` (the count of further problems is appended).
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        error = exc.errors()[0]
        location, item = _field_path(tuple(error["loc"]), data, error["type"])
        message = str(error["msg"])
        for prefix in ("Value error, ", "Assertion failed, "):
            message = message.removeprefix(prefix)
        if message.startswith("[") and "] " in message:  # a model validator names its key
            key, message = message[1:].split("] ", 1)
            location = key if location == "(top level)" else f"{location}.{key}"
        if error["type"] == "extra_forbidden":
            message = "unknown key (not part of the schema; check the spelling)"
        elif error["type"] == "missing":
            message = "required field is missing"
        elif (
            "input" in error
            and error["type"] not in {"model_type", "dict_type"}
            and ", got " not in message
            and not isinstance(error["input"], dict)
        ):
            message = f"{message}, got {error['input']!r}"
        message += item
        count = len(exc.errors())
        more = f" (and {count - 1} more problem{'s' if count > 2 else ''})" if count > 1 else ""
        where = None if source is None else os.fspath(source)
        raise InputError(message + more, source=where, field=location) from None
