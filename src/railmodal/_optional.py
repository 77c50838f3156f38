"""Optional dependencies: one way to import them, with the pip hint when one is missing."""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

from railmodal.errors import InputError


class MissingDependencyError(InputError, ImportError):
    """An optional dependency is not installed (the message names the pip extra).

    Parameters
    ----------
    message : str
        What needs the package and the ``pip install`` line that provides it.
    source : str or Path, optional
        The file being processed, prefixed to the message.
    field : str, optional
        The option or key that asked for the feature, prefixed to the message.
    """


def require(
    module: str, extra: str, purpose: str | None = None, *, source: str | Path | None = None
) -> ModuleType:
    """Import ``module`` or fail with one line naming the extra that installs it.

    Parameters
    ----------
    module : str
        Dotted module name, e.g. ``"pandas"`` or ``"matplotlib.pyplot"``.
    extra : str
        The ``railmodal`` extra that provides it (``pip install 'railmodal[extra]'``).
    purpose : str, optional
        What needs it, for the message (default: ``"this feature"``).
    source : str or Path, optional
        The file being processed, prefixed to the message.

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingDependencyError
        ``module`` (or one of its own dependencies) cannot be imported. It is both an
        :class:`~railmodal.errors.InputError` (the CLI prints one line, exit code 2) and an
        :class:`ImportError`.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        raise MissingDependencyError(
            f"{purpose or 'this feature'} needs the optional package {top}: "
            f"pip install 'railmodal[{extra}]'",
            source=source,
        ) from exc
