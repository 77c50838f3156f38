"""railmodal: modal analysis and frequency planning of railway vehicles.

The package is layered so that numbers flow one way::

    input files -> validated configuration / Recording -> numerical core
                -> result objects (Mode, ModeSet, ...) -> writers, plots, reports, CLI

The numerical core (``vehicle``, ``dynamics``, ``identify``, ``oma``, ``fem``,
``planning``, ``signal``) never reads files, draws, or prints. Units are SI throughout
(m, kg, s, N, Hz, rad) unless a field name says otherwise (``speed_kmh``).
"""

from railmodal._version import __version__
from railmodal.errors import InputError, RailmodalError
from railmodal.modal import Mode, ModeSet, mac_matrix

__all__ = ["InputError", "Mode", "ModeSet", "RailmodalError", "__version__", "mac_matrix"]
