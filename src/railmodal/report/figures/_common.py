"""Shared helpers of the report figure builders: JSON-safe numbers, escaped labels,
the base layout and axes, colour scales."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from railmodal.errors import InputError

_PALETTE = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
)

_SURFACE_COLORS = [
    [0.0, "#30123b"],
    [0.15, "#4662d7"],
    [0.35, "#1ac7c2"],
    [0.5, "#6efe5f"],
    [0.65, "#e1dd37"],
    [0.8, "#fb8022"],
    [1.0, "#7a0403"],
]
"""Colour scale of FE surfaces (a Turbo-like rainbow, dark at both ends)."""

_BASE_LAYOUT: dict[str, Any] = {
    "font": {"family": "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif", "size": 12},
    "paper_bgcolor": "#ffffff",
    "plot_bgcolor": "#ffffff",
    "margin": {"l": 60, "r": 60, "t": 50, "b": 50},
    "hovermode": "closest",
}


# -- helpers -------------------------------------------------------------------------------
def _text(value: Any) -> str:
    """User text for plotly labels: ``& < >`` escaped (plotly.js reads its own pseudo-HTML
    tags such as ``<b>`` or ``<a href>`` in labels, and decodes these entities back)."""
    return html.escape(str(value), quote=False)


def _floats(values: Any, name: str) -> list[float | None]:
    """1-D float array as a JSON list (NaN/inf → None), with a named error for bad input."""
    try:
        array = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError("expected an array of numbers", field=name) from None
    return [float(v) if math.isfinite(v) else None for v in array.tolist()]


def _rounded(array: np.ndarray, precision: int | None) -> list:
    """Array as nested lists, rounded to ``precision`` significant digits when given."""
    if precision is None:
        return np.asarray(array, dtype=float).tolist()
    flat = np.asarray(array, dtype=float)
    scale = np.max(np.abs(flat)) if flat.size else 0.0
    if not math.isfinite(scale) or scale == 0.0:
        return flat.tolist()
    decimals = max(0, precision - 1 - math.floor(math.log10(scale)))
    return np.round(flat, decimals).tolist()


def _rounded_to(array: np.ndarray, limit: float, precision: int | None) -> np.ndarray:
    """Round to ``precision`` significant digits of ``limit`` (the largest magnitude)."""
    values = np.asarray(array, dtype=float)
    if precision is None or limit == 0.0 or not math.isfinite(limit):
        return values
    return np.round(values, max(0, precision - 1 - math.floor(math.log10(limit))))


def _layout(title: str, **extra: Any) -> dict[str, Any]:
    layout = {**_BASE_LAYOUT, "title": {"text": _text(title), "x": 0.01}}
    layout.update(extra)
    return layout


def _axis(title: str, **extra: Any) -> dict[str, Any]:
    axis = {
        "title": {"text": _text(title)},
        "showgrid": True,
        "gridcolor": "#e6e6e6",
        "zeroline": False,
        "showline": True,
        "linecolor": "#444",
        "ticks": "outside",
    }
    axis.update(extra)
    return axis


def _check_same_length(name_a: str, a: Sequence, name_b: str, b: Sequence) -> None:
    if len(a) != len(b):
        raise InputError(
            f"has {len(b)} entries but {name_a} has {len(a)}; they must match", field=name_b
        )


def labelled_mac(
    mac: Any, row_labels: Sequence[str], column_labels: Sequence[str] | None
) -> tuple[np.ndarray, list[str], list[str]]:
    """Return a MAC matrix with its row and column labels, checked against each other.

    Shared by the HTML heat map and its PNG counterpart
    (:func:`railmodal.plots.report_figures.mac_heatmap_png`).

    Parameters
    ----------
    mac : array_like
        ``(n_rows, n_columns)`` MAC values (0–1).
    row_labels : sequence of str
        One label per row.
    column_labels : sequence of str, optional
        One label per column; default the row labels (AutoMAC).

    Returns
    -------
    matrix : numpy.ndarray
        The values as floats.
    rows, columns : list of str
        The labels.
    """
    matrix = np.asarray(mac, dtype=float)
    rows = [str(v) for v in row_labels]
    cols = rows if column_labels is None else [str(v) for v in column_labels]
    if matrix.shape != (len(rows), len(cols)):
        raise InputError(
            f"is {matrix.shape} but there are {len(rows)} row and {len(cols)} column labels",
            field="mac",
        )
    return matrix, rows, cols
