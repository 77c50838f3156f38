"""Interactive, offline HTML reports.

:class:`Report` collects sections of text, figures, tables and settings and renders one
self-contained HTML file (plotly.js inlined once, no network requests). The figure builders
in :mod:`railmodal.report.figures` turn arrays and :class:`railmodal.modal.ModeSet` objects
into plotly figure dicts; they do no file I/O.
"""

from railmodal.report.document import Report, Section, plotly_js, software_versions
from railmodal.report.figures import (
    POLE_STATUSES,
    Table,
    Wireframe,
    automac_heatmap,
    campbell_chart,
    energy_share_curves,
    mac_heatmap,
    mode_shape_animation,
    mode_shape_animations,
    mode_table,
    node_displacements,
    spectra_with_peaks,
    stabilization_diagram,
    surface_mode_animation,
    table,
    verdict_table,
)

__all__ = [
    "POLE_STATUSES",
    "Report",
    "Section",
    "Table",
    "Wireframe",
    "automac_heatmap",
    "campbell_chart",
    "energy_share_curves",
    "mac_heatmap",
    "mode_shape_animation",
    "mode_shape_animations",
    "mode_table",
    "node_displacements",
    "plotly_js",
    "software_versions",
    "spectra_with_peaks",
    "stabilization_diagram",
    "surface_mode_animation",
    "table",
    "verdict_table",
]
