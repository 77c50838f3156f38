"""The per-module tables of not-yet-fixed static-check findings kept in ``pyproject.toml``.

``[tool.railmodal.mypy-pending]`` and ``[tool.railmodal.numpydoc-pending]`` map a module
name to the number of findings it had when last measured. :func:`compare` turns a measured
count per module into the list of problems: a module not listed has findings, a listed module
has more than its entry, or a listed module has fewer (then the entry must be lowered, or
removed at zero), so that the tables can only shrink.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path


def _repository_root() -> Path:
    """Return the nearest directory above this file that holds ``pyproject.toml``."""
    for directory in Path(__file__).resolve().parents:
        if (directory / "pyproject.toml").is_file():
            return directory
    raise FileNotFoundError("no pyproject.toml above " + __file__)


ROOT = _repository_root()


def pending(table: str) -> dict[str, int]:
    """Return ``[tool.railmodal.<table>]`` of ``pyproject.toml`` as module → count."""
    with open(ROOT / "pyproject.toml", "rb") as stream:
        config = tomllib.load(stream)
    return dict(config.get("tool", {}).get("railmodal", {}).get(table, {}))


def compare(measured: Mapping[str, int], allowed: Mapping[str, int], table: str) -> list[str]:
    """Return one line per module whose measured count disagrees with the table."""
    problems = []
    for module in sorted(set(measured) | set(allowed)):
        found, limit = measured.get(module, 0), allowed.get(module)
        if limit is None and found:
            problems.append(f"{module}: {found} finding(s), and it is not in [{table}]")
        elif limit is not None and found > limit:
            problems.append(f"{module}: {found} finding(s), more than its {limit} in [{table}]")
        elif limit is not None and found < limit:
            action = "remove its entry" if found == 0 else f"lower its entry to {found}"
            problems.append(f"{module}: {found} finding(s), fewer than {limit}: {action}")
    return problems
