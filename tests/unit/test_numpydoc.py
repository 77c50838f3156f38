"""numpydoc validation of every public function, class, method and property of railmodal.

The checked codes are those of ``[tool.numpydoc_validation]`` in ``pyproject.toml``: all of
numpydoc's checks except SA01 (See Also), EX01 (Examples) and ES01 (Extended Summary), which
most projects do not require of every function. Public means: defined in a railmodal module
(not imported into it), name without a leading underscore, and for members, defined on the
class itself. One relaxation, for classes whose constructor is generated from their fields
(dataclasses, pydantic models): a constructor argument counts as documented when the class
documents it under Parameters or Attributes, or (pydantic) its field has a ``description``.

Every module must be clean, except those listed with their count in
``[tool.railmodal.numpydoc-pending]``; a listed module must have exactly that count.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import tomllib
from collections import Counter
from collections.abc import Iterator

import pytest

from tests._pending import ROOT, compare, pending

# Importing these runs code: the CLI entry point, and the fork server's preload module
# (it ties the importing process's life to its parent's); neither defines a public name.
NOT_IMPORTED = {"railmodal.__main__", "railmodal.batch.forkserver_preload"}


def checked_codes(all_codes: dict[str, str]) -> set[str]:
    """Return the error codes selected by ``[tool.numpydoc_validation] checks``."""
    with open(ROOT / "pyproject.toml", "rb") as stream:
        checks = tomllib.load(stream)["tool"]["numpydoc_validation"]["checks"]
    if "all" in checks:
        return set(all_codes) - {code for code in checks if code != "all"}
    return set(checks)


def module_names() -> list[str]:
    """Return the names of railmodal and all its submodules, except :data:`NOT_IMPORTED`."""
    import railmodal

    found = [info.name for info in pkgutil.walk_packages(railmodal.__path__, "railmodal.")]
    return ["railmodal", *sorted(set(found) - NOT_IMPORTED)]


def public_objects(module_name: str) -> Iterator[tuple[str, object]]:
    """Yield ``(qualified name, object)`` for the public names defined in one module."""
    module = importlib.import_module(module_name)
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isfunction(obj):
            yield f"{module_name}.{name}", obj
        elif inspect.isclass(obj):
            yield f"{module_name}.{name}", obj
            for attribute, member in vars(obj).items():
                if attribute.startswith("_"):
                    continue
                if isinstance(member, classmethod | staticmethod):
                    member = member.__func__
                if inspect.isfunction(member) or isinstance(member, property):
                    yield f"{module_name}.{name}.{attribute}", member


def generated_constructor_documents(cls: type) -> set[str]:
    """Return the constructor arguments a field-generated class documents by its fields."""
    from numpydoc.docscrape import ClassDoc

    documented: set[str] = set()
    if dataclasses.is_dataclass(cls) or hasattr(cls, "model_fields"):
        doc = ClassDoc(cls, config={"show_class_members": False})
        for section in ("Parameters", "Attributes"):
            for entry in doc[section]:
                documented.update(part.strip() for part in entry.name.split(","))
    for field_name, field in getattr(cls, "model_fields", {}).items():
        if field.description:
            documented.add(field.alias or field_name)
            documented.add(field_name)
    return documented


UNDOCUMENTED = re.compile(r"Parameters \{(?P<names>[^}]*)\} not documented")


def findings(qualified_name: str, obj: object, codes: set[str]) -> list[tuple[str, str]]:
    """Return the checked ``(code, message)`` pairs numpydoc reports for one object."""
    from numpydoc.validate import validate

    result = []
    for code, message in validate(qualified_name)["errors"]:
        if code not in codes:
            continue
        if code == "PR01" and inspect.isclass(obj):
            match = UNDOCUMENTED.search(message)
            names = {name.strip().strip("'\"") for name in match["names"].split(",")}
            missing = names - generated_constructor_documents(obj)
            if not missing:
                continue
            message = f"Parameters {sorted(missing)} not documented"
        result.append((code, message))
    return result


def test_numpydoc_clean_outside_the_pending_list():
    pytest.importorskip("numpydoc", reason="numpydoc is not installed (it is in the 'test' extra)")
    from numpydoc.validate import ERROR_MSGS

    codes = checked_codes(ERROR_MSGS)
    measured: Counter[str] = Counter()
    lines = []
    allowed = pending("numpydoc-pending")
    for module_name in module_names():
        for qualified_name, obj in public_objects(module_name):
            for code, message in findings(qualified_name, obj, codes):
                measured[module_name] += 1
                if module_name not in allowed:
                    lines.append(f"{qualified_name}: {code} {message}")
    problems = compare(measured, allowed, "tool.railmodal.numpydoc-pending")
    assert not problems, "\n".join([*problems, "", *lines])
