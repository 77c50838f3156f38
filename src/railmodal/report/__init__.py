"""Interactive, offline HTML reports.

:class:`Report` collects sections of text, figures, tables and settings and renders one
self-contained HTML file (plotly.js inlined once, no network requests). The figure builders
in :mod:`railmodal.report.figures` turn arrays and :class:`railmodal.modal.ModeSet` objects
into plotly figure dicts; they do no file I/O.
"""

from railmodal.report import figures as _figures
from railmodal.report.document import Report, Section, plotly_js, software_versions
from railmodal.report.figures import *  # noqa: F403  (the figure builders, listed once there)

__all__ = ["Report", "Section", "plotly_js", "software_versions", *_figures.__all__]
