"""Interactive figure builders for the HTML report.

Every builder takes plain arrays (or :class:`railmodal.modal.ModeSet` objects) and returns a
plotly figure as a JSON-serialisable ``dict`` with the keys ``data`` (list of traces),
``layout`` and, where the figure is animated, ``frames``. A figure that the report page
must wire up with its own script (pole picking, looping animation) also carries a
``"railmodal"`` key that describes the behaviour; :class:`railmodal.report.Report` removes it
before the figure is handed to plotly.js. The builders never read or write files and never
import plotly itself: the dictionaries are plain JSON.

Units are those of the argument names (Hz, km/h, s, m). Damping ratios are fractions of
critical (0.02 = 2 %); the figures *display* them in percent.

Numbers are carried into the figure exactly (Python floats, shortest round-trip form),
except the per-frame coordinates of animations, which are rounded to ``precision``
significant digits to keep reports small.

The builders are grouped by figure family: :mod:`~railmodal.report.figures.stabilization`,
:mod:`~railmodal.report.figures.animation`, :mod:`~railmodal.report.figures.charts` and
:mod:`~railmodal.report.figures.tables`; every public name is importable from here.
"""

from railmodal.report.figures.animation import (
    Wireframe,
    mode_shape_animation,
    mode_shape_animations,
    node_displacements,
    surface_mode_animation,
)
from railmodal.report.figures.charts import (
    automac_heatmap,
    campbell_chart,
    energy_share_curves,
    mac_heatmap,
    spectra_with_peaks,
)
from railmodal.report.figures.stabilization import POLE_STATUSES, stabilization_diagram
from railmodal.report.figures.tables import Table, mode_table, table, verdict_table

__all__ = [
    "POLE_STATUSES",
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
    "spectra_with_peaks",
    "stabilization_diagram",
    "surface_mode_animation",
    "table",
    "verdict_table",
]
