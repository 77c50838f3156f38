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

from railmodal._lazy import lazy_exports

_EXPORTS = {
    "analysis": ("OmaResult", "OmaSettings", "operational_modal_analysis"),
    "compare": ("ModePair", "comparison_table", "pair_modes"),
    "fdd": ("efdd_modes",),
    "poles": ("PoleSet",),
    "polymax": ("polymax_poles",),
    "selection": ("Selection", "SelectionSettings", "select_modes", "select_near"),
    "ssi": ("ssi_cov_poles",),
    "stabilization": ("StabilizationCriteria", "StabilizationDiagram", "stabilization_diagram"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS, globals())
