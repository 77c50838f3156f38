"""Operational modal analysis: PolyMAX, SSI-cov, FDD/EFDD, stabilization and selection.

Workflow::

    from railmodal.oma import OmaSettings, operational_modal_analysis
    result = operational_modal_analysis(recording, settings=OmaSettings(method="polymax"))
    result.modes            # a railmodal.ModeSet
    result.to_json("modes.json"); result.plot_stabilization("diagram.png")

Modules: ``analysis`` (the workflow), ``polymax`` (pLSCF poles for all orders), ``ssi``
(covariance-driven SSI), ``fdd`` (FDD and EFDD), ``poles`` (the common pole container),
``stabilization`` (diagram), ``selection`` (clustering, harmonics, manual picking),
``shapes`` (LSFD, MPC/MPD/complexity), ``compare`` (pairing across conditions),
``synthetic`` (exact discrete-time test data). The names below are imported on first use.
"""

from typing import TYPE_CHECKING

from railmodal._lazy import lazy_exports

if TYPE_CHECKING:
    from railmodal.oma.analysis import OmaResult, OmaSettings, operational_modal_analysis
    from railmodal.oma.compare import ModePair, comparison_table, pair_modes
    from railmodal.oma.fdd import efdd_modes
    from railmodal.oma.poles import PoleSet
    from railmodal.oma.polymax import polymax_poles
    from railmodal.oma.selection import Selection, SelectionSettings, select_modes, select_near
    from railmodal.oma.ssi import ssi_cov_poles
    from railmodal.oma.stabilization import (
        StabilizationCriteria,
        StabilizationDiagram,
        stabilization_diagram,
    )

_EXPORTS = {
    "OmaResult": "railmodal.oma.analysis",
    "OmaSettings": "railmodal.oma.analysis",
    "operational_modal_analysis": "railmodal.oma.analysis",
    "ModePair": "railmodal.oma.compare",
    "comparison_table": "railmodal.oma.compare",
    "pair_modes": "railmodal.oma.compare",
    "efdd_modes": "railmodal.oma.fdd",
    "PoleSet": "railmodal.oma.poles",
    "polymax_poles": "railmodal.oma.polymax",
    "Selection": "railmodal.oma.selection",
    "SelectionSettings": "railmodal.oma.selection",
    "select_modes": "railmodal.oma.selection",
    "select_near": "railmodal.oma.selection",
    "ssi_cov_poles": "railmodal.oma.ssi",
    "StabilizationCriteria": "railmodal.oma.stabilization",
    "StabilizationDiagram": "railmodal.oma.stabilization",
    "stabilization_diagram": "railmodal.oma.stabilization",
}
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
__all__ = [
    "ModePair",
    "OmaResult",
    "OmaSettings",
    "PoleSet",
    "Selection",
    "SelectionSettings",
    "StabilizationCriteria",
    "StabilizationDiagram",
    "comparison_table",
    "efdd_modes",
    "operational_modal_analysis",
    "pair_modes",
    "polymax_poles",
    "select_modes",
    "select_near",
    "ssi_cov_poles",
    "stabilization_diagram",
]
