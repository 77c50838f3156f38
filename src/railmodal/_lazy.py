"""Lazy re-exports for the package ``__init__`` modules.

A package lists its public names and the module each lives in; the module is imported on
the first attribute access, so that ``import railmodal.oma`` costs nothing until a name is
used (``railmodal --version`` and the CLI's start-up pay only for what a command runs).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def lazy_exports(
    package: str, exports: Mapping[str, Sequence[str]], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """Module ``__getattr__``, ``__dir__`` and ``__all__`` that import ``exports`` on use.

    Parameters
    ----------
    package : str
        Dotted name of the package (its ``__name__``).
    exports : mapping of str to sequence of str
        Submodule name (relative to ``package``) -> the public names it defines.
    namespace : dict
        The package's ``globals()``; an imported name is cached there.

    Returns
    -------
    getattr, dir : callable
        To assign to the package's ``__getattr__`` and ``__dir__``.
    all : list of str
        The public names, sorted (the package's ``__all__``).
    """
    where = {name: f"{package}.{module}" for module, names in exports.items() for name in names}

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__, sorted(where)
