"""Stabilization diagram with click-to-pick poles (figure family 1).

The pole classes and their meaning are :class:`railmodal.oma.stabilization.PoleStatus`;
this module only gives each class its plotly marker."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.oma.stabilization import PoleStatus
from railmodal.report.figures._common import (
    _axis,
    _check_same_length,
    _floats,
    _layout,
    _text,
)

_POLE_MARKERS: dict[PoleStatus, dict[str, Any]] = {
    PoleStatus.STABLE: {"symbol": "circle", "color": "#1b7f3b", "size": 8},
    PoleStatus.VECTOR: {"symbol": "diamond", "color": "#2f6fb0", "size": 7},
    PoleStatus.DAMPING: {"symbol": "square", "color": "#8a4fb3", "size": 6},
    PoleStatus.FREQUENCY: {"symbol": "triangle-up", "color": "#d9822b", "size": 6},
    PoleStatus.NEW: {"symbol": "x-thin-open", "color": "#9a9a9a", "size": 6, "line": {"width": 1}},
}

POLE_STATUSES: dict[str, dict[str, Any]] = {
    status.key: {"name": status.label, "marker": marker} for status, marker in _POLE_MARKERS.items()
}
"""Plotly legend name and marker of each pole class, strongest first, keyed by
:attr:`railmodal.oma.stabilization.PoleStatus.key` (the classes and their meaning are
defined there, once)."""


# -- (1) stabilization diagram -------------------------------------------------------------
def stabilization_diagram(
    frequencies_hz: Sequence[float],
    damping_ratios: Sequence[float],
    orders: Sequence[int],
    statuses: Sequence[str],
    *,
    spectrum_frequencies_hz: Sequence[float] | None = None,
    spectrum: Sequence[float] | None = None,
    spectrum_label: str = "sum of power spectra",
    spectrum_log: bool = True,
    extra_columns: Mapping[str, Sequence[float]] | None = None,
    preselected: Sequence[int] = (),
    title: str = "Stabilization diagram",
) -> dict[str, Any]:
    """Build the stabilization diagram with click-to-pick poles over a spectrum.

    Parameters
    ----------
    frequencies_hz : sequence of float
        Undamped natural frequency of every pole, Hz.
    damping_ratios : sequence of float
        Damping ratio of every pole (fraction of critical).
    orders : sequence of int
        Model order at which each pole was found (y axis).
    statuses : sequence of str
        Class of each pole, one of :data:`POLE_STATUSES` (``"stable"``, ``"vector"``,
        ``"damping"``, ``"frequency"``, ``"new"``).
    spectrum_frequencies_hz, spectrum : sequence of float, optional
        Frequency axis (Hz) and values of the curve drawn under the poles on a secondary
        axis: the sum of the power spectra or the first singular value (units of the data,
        e.g. (m/s²)²/Hz).
    spectrum_label : str
        Legend and axis title of that curve.
    spectrum_log : bool
        Logarithmic secondary axis.
    extra_columns : mapping of str to sequence of float, optional
        Further per-pole values (e.g. ``{"MPC": [...]}``) shown on hover and carried into the
        picked-poles table and its downloads.
    preselected : sequence of int
        Indices of poles already picked when the page opens (e.g. an automatic selection).
    title : str
        Figure title.

    Returns
    -------
    dict
        Plotly figure: one marker trace per pole class present (``customdata`` rows are
        ``[pole index, frequency_hz, damping_ratio, order, *extra]``), a ``picked`` overlay
        trace and, if given, the spectrum on ``y2``. ``figure["railmodal"]`` describes the
        picking behaviour for the report page.
    """
    freqs = _floats(frequencies_hz, "frequencies_hz")
    damping = _floats(damping_ratios, "damping_ratios")
    order_values = [int(o) for o in np.asarray(orders).reshape(-1).tolist()]
    status_list = [str(s) for s in statuses]
    _check_same_length("frequencies_hz", freqs, "damping_ratios", damping)
    _check_same_length("frequencies_hz", freqs, "orders", order_values)
    _check_same_length("frequencies_hz", freqs, "statuses", status_list)
    unknown = sorted(set(status_list) - set(POLE_STATUSES))
    if unknown:
        raise InputError(
            f"unknown pole status {unknown}; expected one of {list(POLE_STATUSES)}",
            field="statuses",
        )
    extras = {str(k): _floats(v, f"extra_columns.{k}") for k, v in (extra_columns or {}).items()}
    reserved = sorted(set(extras) & {"pole", "frequency_hz", "damping_ratio", "order", "status"})
    if reserved:
        raise InputError(f"names {reserved} are taken by the pole table", field="extra_columns")
    for key, values in extras.items():
        _check_same_length("frequencies_hz", freqs, f"extra_columns.{key}", values)
    picked = sorted({int(i) for i in preselected})
    if any(i < 0 or i >= len(freqs) for i in picked):
        raise InputError(f"pole index out of range 0..{len(freqs) - 1}", field="preselected")

    extra_names = list(extras)
    hover_extra = "".join(
        f"<br>{_text(name)} = %{{customdata[{4 + n}]:.3g}}" for n, name in enumerate(extra_names)
    )
    hover = (
        "f = %{customdata[1]:.4g} Hz<br>ζ = %{customdata[2]:.3%}<br>order %{customdata[3]}"
        + hover_extra
        + "<extra>%{fullData.name}</extra>"
    )
    traces: list[dict[str, Any]] = []
    for status, style in POLE_STATUSES.items():
        members = [i for i, s in enumerate(status_list) if s == status]
        if not members:
            continue
        traces.append(
            {
                "type": "scatter",
                "mode": "markers",
                "name": style["name"],
                "x": [freqs[i] for i in members],
                "y": [order_values[i] for i in members],
                "customdata": [
                    [i, freqs[i], damping[i], order_values[i], *(extras[k][i] for k in extras)]
                    for i in members
                ],
                "marker": dict(style["marker"]),
                "hovertemplate": hover,
                "meta": {"role": "poles", "status": status},
            }
        )
    traces.append(
        {
            "type": "scatter",
            "mode": "markers",
            "name": "picked",
            "x": [freqs[i] for i in picked],
            "y": [order_values[i] for i in picked],
            "marker": {
                "symbol": "circle-open",
                "size": 16,
                "color": "#d62728",
                "line": {"width": 2.5},
            },
            "hoverinfo": "skip",
            "meta": {"role": "picked"},
        }
    )
    layout = _layout(
        title,
        xaxis=_axis("frequency (Hz)"),
        yaxis=_axis("model order", rangemode="tozero"),
        legend={"orientation": "h", "y": -0.18, "x": 0},
        height=520,
        clickmode="event",
    )
    if spectrum is not None:
        if spectrum_frequencies_hz is None:
            raise InputError("is needed together with spectrum", field="spectrum_frequencies_hz")
        sx = _floats(spectrum_frequencies_hz, "spectrum_frequencies_hz")
        sy = _floats(spectrum, "spectrum")
        _check_same_length("spectrum_frequencies_hz", sx, "spectrum", sy)
        traces.insert(
            0,
            {
                "type": "scatter",
                "mode": "lines",
                "name": _text(spectrum_label),
                "x": sx,
                "y": sy,
                "yaxis": "y2",
                "line": {"color": "#555555", "width": 1.2},
                "hoverinfo": "skip",
                "meta": {"role": "spectrum"},
            },
        )
        layout["yaxis2"] = _axis(
            spectrum_label,
            overlaying="y",
            side="right",
            showgrid=False,
            type="log" if spectrum_log else "linear",
            exponentformat="power",
        )
        positive = [v for v in sy if v is not None and v > 0]
        if spectrum_log and positive and math.log10(max(positive) / min(positive)) >= 2:
            layout["yaxis2"]["dtick"] = 1  # one labelled tick per decade
    columns = [
        {"key": "frequency_hz", "header": "frequency (Hz)", "digits": 5},
        {"key": "damping_ratio", "header": "damping (%)", "digits": 3, "percent": True},
        {"key": "order", "header": "order"},
        *({"key": name, "header": name, "digits": 4} for name in extra_names),
    ]
    return {
        "data": traces,
        "layout": layout,
        "railmodal": {
            "kind": "stabilization",
            "poles": {
                "frequency_hz": freqs,
                "damping_ratio": damping,
                "order": order_values,
                "status": status_list,
                **extras,
            },
            "columns": columns,
            "preselected": picked,
        },
    }
