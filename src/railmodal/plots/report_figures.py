"""Static (PNG) counterparts of generic report figures, drawn with matplotlib's Agg backend.

Functions return PNG bytes, so callers choose where they go: a file through
:func:`railmodal.io.atomic.atomic_write_bytes` or a report via
:meth:`railmodal.report.Section.add_image_png`. matplotlib is imported inside the functions.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np

from railmodal.report.figures._common import labelled_mac


def mac_heatmap_png(
    mac: np.ndarray,
    row_labels: Sequence[str],
    column_labels: Sequence[str] | None = None,
    *,
    title: str = "MAC",
    annotate: bool = True,
    dpi: int = 120,
) -> bytes:
    """Draw a MAC (or AutoMAC) matrix as a PNG heat map.

    Parameters
    ----------
    mac : numpy.ndarray
        ``(n_rows, n_columns)`` values in [0, 1]; row ``i`` is drawn top to bottom.
    row_labels, column_labels : sequence of str
        Mode labels; column labels default to the row labels (AutoMAC).
    title : str
        Figure title.
    annotate : bool
        Print each value (two decimals) in its cell.
    dpi : int
        Resolution in dots per inch.

    Returns
    -------
    bytes
        The PNG file content.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    matrix, rows, cols = labelled_mac(mac, row_labels, column_labels)
    size = 1.6 + 0.45 * max(len(rows), len(cols))
    figure = Figure(figsize=(size + 1.8, size + 1.0), dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    image = axes.imshow(matrix, vmin=0.0, vmax=1.0, cmap="Blues", aspect="equal")
    axes.set_xticks(range(len(cols)), cols, rotation=40, ha="right", fontsize=8)
    axes.set_yticks(range(len(rows)), rows, fontsize=8)
    axes.set_title(title)
    if annotate:
        for (i, j), value in np.ndenumerate(matrix):
            axes.text(
                j,
                i,
                f"{value:.2f}",
                ha="center",
                va="center",
                fontsize=7,
                color="white" if value > 0.6 else "black",
            )
    figure.colorbar(image, ax=axes, shrink=0.8, label="MAC")
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()
