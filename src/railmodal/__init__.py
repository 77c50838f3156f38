"""railmodal: modal analysis and frequency planning of railway vehicles.

The package is layered so that numbers flow one way::

    input files -> validated configuration / Recording -> numerical core
                -> result objects (Mode, ModeSet, ...) -> writers, plots, reports, CLI

The numerical core (``vehicle``, ``dynamics``, ``identify``, ``oma``, ``fem``,
``planning``, ``signal``) never reads files, draws, or prints. Units are SI throughout
(m, kg, s, N, Hz, rad) unless a field name says otherwise (``speed_kmh``).
"""

from typing import TYPE_CHECKING, Any

from railmodal._version import __version__
from railmodal.errors import InputError, RailmodalError

if TYPE_CHECKING:
    from railmodal.modal import Mode, ModeSet, mac_matrix

_LAZY = {"Mode": "railmodal.modal", "ModeSet": "railmodal.modal", "mac_matrix": "railmodal.modal"}


def __getattr__(name: str) -> Any:
    """Import the result types on first use, so that ``railmodal --version`` needs no numpy."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'railmodal' has no attribute {name!r}")


__all__ = ["InputError", "Mode", "ModeSet", "RailmodalError", "__version__", "mac_matrix"]
