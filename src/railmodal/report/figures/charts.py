"""Charts: MAC heat maps, energy shares, spectra with peaks, Campbell chart (figure
families 3–6)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from railmodal.errors import InputError
from railmodal.modal import ModeSet
from railmodal.report.figures._common import (
    _PALETTE,
    _axis,
    _floats,
    _layout,
    _text,
    labelled_mac,
)


# -- (3) MAC heat maps ---------------------------------------------------------------------
def mac_heatmap(
    mac: Any,
    row_labels: Sequence[str],
    column_labels: Sequence[str] | None = None,
    *,
    title: str = "MAC",
    row_title: str = "",
    column_title: str = "",
    annotate: bool = True,
) -> dict[str, Any]:
    """Build the heat map of a MAC (or AutoMAC) matrix with labelled rows and columns.

    Parameters
    ----------
    mac : array_like
        ``(n_rows, n_columns)`` values in [0, 1]; entry ``[i, j]`` pairs row mode ``i`` with
        column mode ``j`` (see :func:`railmodal.modal.mac_matrix`).
    row_labels, column_labels : sequence of str
        Mode labels; column labels default to the row labels (AutoMAC).
    title, row_title, column_title : str
        Figure and axis titles.
    annotate : bool
        Print each value in its cell.

    Returns
    -------
    dict
        Figure with one ``heatmap`` trace; ``z`` rows follow ``row_labels`` top to bottom.
    """
    matrix, rows, cols = labelled_mac(mac, row_labels, column_labels)
    trace: dict[str, Any] = {
        "type": "heatmap",
        "z": matrix.tolist(),
        "x": [_text(c) for c in cols],
        "y": [_text(r) for r in rows],
        "zmin": 0.0,
        "zmax": 1.0,
        "colorscale": [[0.0, "#ffffff"], [0.3, "#c6dbef"], [0.7, "#4292c6"], [1.0, "#08306b"]],
        "colorbar": {"title": {"text": "MAC"}},
        "hovertemplate": "%{y} × %{x}<br>MAC = %{z:.3f}<extra></extra>",
        "xgap": 1,
        "ygap": 1,
    }
    if annotate:
        trace["texttemplate"] = "%{z:.2f}"
        trace["textfont"] = {"size": 10}
    size = max(380, 55 * len(rows) + 250)
    layout = _layout(
        title,
        xaxis=_axis(
            column_title,
            showgrid=False,
            type="category",
            tickangle=-35,
            automargin=True,
            constrain="domain",
        ),
        yaxis=_axis(
            row_title,
            showgrid=False,
            type="category",
            autorange="reversed",
            automargin=True,
            scaleanchor="x",
            constrain="domain",  # square cells
        ),
        height=min(size, 900),
        # room for the row labels (about 7 px a character at 12 px) and the axis title
        margin={
            "l": int(min(360, 7 * max(map(len, rows), default=4) + 30 + (28 if row_title else 0))),
            "r": 40,
            "t": 50,
            "b": 60,
        },
    )
    return {"data": [trace], "layout": layout}


def _mode_labels(modes: ModeSet) -> list[str]:
    return [
        f"{n}: {m.label + ' ' if m.label else ''}{m.frequency_hz:.4g} Hz"
        for n, m in enumerate(modes, start=1)
    ]


def automac_heatmap(modes: ModeSet, other: ModeSet | None = None, **kwargs: Any) -> dict[str, Any]:
    """Build the MAC heat map of a :class:`ModeSet` with itself (AutoMAC) or ``other``.

    Parameters
    ----------
    modes : ModeSet
        Row modes.
    other : ModeSet, optional
        Column modes; MAC is taken over the common coordinates (:meth:`ModeSet.mac`).
    **kwargs
        Passed to :func:`mac_heatmap` (``title``, ``row_title``, ``column_title``, ...).

    Returns
    -------
    dict
        Figure of :func:`mac_heatmap`, labelled with mode number and frequency (Hz).
    """
    matrix = modes.mac(other)
    if other is None:
        kwargs.setdefault("title", f"AutoMAC: {modes.source}" if modes.source else "AutoMAC")
    else:
        kwargs.setdefault("title", "MAC")
        kwargs.setdefault("row_title", modes.source)
        kwargs.setdefault("column_title", other.source)
    return mac_heatmap(
        matrix,
        _mode_labels(modes),
        None if other is None else _mode_labels(other),
        **kwargs,
    )


# -- (4) energy shares ---------------------------------------------------------------------
def energy_share_curves(
    time_s: ArrayLike,
    shares: Any,
    labels: Sequence[str],
    *,
    stacked: bool = True,
    title: str = "Energy share per mode",
    y_title: str = "share of energy",
) -> dict[str, Any]:
    """Build the chart of the energy share of each mode (or body) over time.

    Parameters
    ----------
    time_s : array_like of float
        Time axis in s, ``(n_times,)``.
    shares : array_like
        ``(n_modes, n_times)`` shares as fractions (0–1); for ``stacked=True`` each column
        should sum to 1.
    labels : sequence of str
        One label per row of ``shares``.
    stacked : bool
        Stacked areas (True) or one line per mode.
    title, y_title : str
        Figure and y-axis titles.

    Returns
    -------
    dict
        Figure with one ``scatter`` trace per mode; ``y`` carries the shares unchanged.
    """
    t = _floats(time_s, "time_s")
    values = np.asarray(shares, dtype=float)
    if values.ndim == 1:
        values = values[None, :]
    if values.shape != (len(labels), len(t)):
        raise InputError(
            f"must be (n_modes={len(labels)}, n_times={len(t)}), got {values.shape}",
            field="shares",
        )
    traces = []
    for n, (label, row) in enumerate(zip(labels, values, strict=True)):
        color = _PALETTE[n % len(_PALETTE)]
        trace: dict[str, Any] = {
            "type": "scatter",
            "mode": "lines",
            "name": _text(label),
            "x": t,
            "y": _floats(row, "shares"),
            "line": {"color": color, "width": 1.5},
            "hovertemplate": "t = %{x:.3f} s<br>%{y:.1%}<extra>%{fullData.name}</extra>",
        }
        if stacked:
            trace["stackgroup"] = "energy"
            trace["line"]["width"] = 0.5
        traces.append(trace)
    layout = _layout(
        title,
        xaxis=_axis("time (s)"),
        yaxis=_axis(y_title, tickformat=".0%", range=[0, 1] if stacked else None),
        height=420,
    )
    if not stacked:
        layout["yaxis"].pop("range")
        layout["yaxis"]["rangemode"] = "tozero"
    return {"data": traces, "layout": layout}


# -- (5) spectra with peaks ----------------------------------------------------------------
def spectra_with_peaks(
    frequencies_hz: ArrayLike,
    spectra: Any,
    labels: Sequence[str],
    *,
    peaks_hz: Sequence[Sequence[float]] | Sequence[float] | None = None,
    peak_labels: Sequence[Sequence[str]] | None = None,
    log_y: bool = True,
    title: str = "Spectra",
    y_title: str = "amplitude",
) -> dict[str, Any]:
    """Build the chart of spectra with their picked peaks marked and labelled.

    Parameters
    ----------
    frequencies_hz : array_like of float
        Common frequency axis in Hz, ``(n_freq,)``.
    spectra : array_like
        ``(n_curves, n_freq)`` magnitudes (units of the data, named in ``y_title``).
    labels : sequence of str
        One legend label per curve.
    peaks_hz : sequence, optional
        Peak frequencies in Hz: either one list per curve, or one flat list used for every
        curve. The marker sits on the curve (linear interpolation at the peak frequency).
    peak_labels : sequence of sequence of str, optional
        Annotation per peak (default: the frequency, e.g. ``"43.83 Hz"``).
    log_y : bool
        Logarithmic magnitude axis.
    title, y_title : str
        Figure and y-axis titles.

    Returns
    -------
    dict
        Figure: per curve one ``lines`` trace followed, if it has peaks, by a ``markers+text``
        trace of its peaks (``meta.role == "peaks"``).
    """
    f = np.asarray(frequencies_hz, dtype=float).reshape(-1)
    values = np.asarray(spectra, dtype=float)
    if values.ndim == 1:
        values = values[None, :]
    if values.shape != (len(labels), f.size):
        raise InputError(
            f"must be (n_curves={len(labels)}, n_freq={f.size}), got {values.shape}",
            field="spectra",
        )
    per_curve: list[list[float]]
    if peaks_hz is None or len(peaks_hz) == 0:
        per_curve = [[] for _ in labels]
    elif len(peaks_hz) and all(np.isscalar(p) for p in peaks_hz):
        flat = cast(Sequence[float], peaks_hz)
        per_curve = [[float(p) for p in flat] for _ in labels]
    else:
        if len(peaks_hz) != len(labels):
            raise InputError(
                f"has {len(peaks_hz)} lists but there are {len(labels)} curves", field="peaks_hz"
            )
        nested = cast(Sequence[Sequence[float]], peaks_hz)
        per_curve = [[float(p) for p in curve] for curve in nested]
    traces: list[dict[str, Any]] = []
    for n, (label, row) in enumerate(zip(labels, values, strict=True)):
        color = _PALETTE[n % len(_PALETTE)]
        traces.append(
            {
                "type": "scatter",
                "mode": "lines",
                "name": _text(label),
                "x": _floats(f, "frequencies_hz"),
                "y": _floats(row, "spectra"),
                "line": {"color": color, "width": 1.3},
                "legendgroup": f"c{n}",
                "hovertemplate": "%{x:.4g} Hz<br>%{y:.4g}<extra>%{fullData.name}</extra>",
            }
        )
        peaks = per_curve[n]
        if not peaks:
            continue
        texts = (
            [str(t) for t in peak_labels[n]]
            if peak_labels is not None
            else [f"{p:.4g} Hz" for p in peaks]
        )
        if len(texts) != len(peaks):
            raise InputError(f"curve {n + 1}: one label per peak expected", field="peak_labels")
        traces.append(
            {
                "type": "scatter",
                "mode": "markers+text",
                "name": _text(f"{label} peaks"),
                "x": peaks,
                "y": np.interp(peaks, f, row).tolist(),
                "text": [_text(t) for t in texts],
                "textposition": "top center",
                "textfont": {"size": 10, "color": color},
                "marker": {"symbol": "triangle-down", "size": 9, "color": color},
                "legendgroup": f"c{n}",
                "showlegend": False,
                "meta": {"role": "peaks"},
                "hovertemplate": "peak %{x:.4g} Hz<extra>%{fullData.name}</extra>",
            }
        )
    layout = _layout(
        title,
        xaxis=_axis("frequency (Hz)"),
        yaxis=_axis(y_title, type="log" if log_y else "linear"),
        height=420,
    )
    return {"data": traces, "layout": layout}


# -- (6) Campbell chart --------------------------------------------------------------------
def campbell_chart(
    speeds_kmh: ArrayLike,
    excitations: Mapping[str, Sequence[float]],
    modes: Sequence[Mapping[str, Any]],
    *,
    conflicts: Sequence[Mapping[str, Any]] = (),
    operating_speeds_kmh: tuple[float, float] | None = None,
    mark_crossings: bool = True,
    title: str = "Campbell chart",
) -> dict[str, Any]:
    """Build a Campbell chart: excitation frequencies over speed against mode frequencies.

    Parameters
    ----------
    speeds_kmh : array_like of float
        Vehicle speeds in km/h (x axis), increasing.
    excitations : mapping of str to sequence of float
        Excitation frequency in Hz at every speed, per label (e.g. ``"polygon order 4"``).
    modes : sequence of mapping
        One mapping per mode with ``label``, ``frequency_hz`` and optionally
        ``band_low_hz`` / ``band_high_hz``, the band that excitations must avoid (drawn
        shaded).
    conflicts : sequence of mapping
        Conflicts to mark, each with ``speed_kmh``, ``frequency_hz`` and ``label`` (e.g.
        from the planning verdicts).
    operating_speeds_kmh : (float, float), optional
        Operating speed range, shaded vertically.
    mark_crossings : bool
        Draw the parts of every excitation line that lie inside an avoid band in red (at
        the given speed samples).
    title : str
        Figure title.

    Returns
    -------
    dict
        Figure with, in order: one filled band trace per mode that has a band, one dashed
        line per mode frequency, one line per excitation, the in-band segments
        (``meta.role == "in_band"``) and the conflict markers (``meta.role == "conflicts"``).
    """
    v = np.asarray(speeds_kmh, dtype=float).reshape(-1)
    if v.size < 2 or np.any(np.diff(v) <= 0):
        raise InputError("must hold at least two increasing speeds", field="speeds_kmh")
    vx = v.tolist()
    v_lo, v_hi = float(v[0]), float(v[-1])
    traces: list[dict[str, Any]] = []
    bands: list[tuple[float, float]] = []
    for n, mode in enumerate(modes):
        try:
            f0 = float(mode["frequency_hz"])
        except (KeyError, TypeError, ValueError):
            raise InputError("needs a number 'frequency_hz'", field=f"modes[{n}]") from None
        label = str(mode.get("label", f"mode {n + 1}"))
        lo, hi = mode.get("band_low_hz"), mode.get("band_high_hz")
        color = _PALETTE[n % len(_PALETTE)]
        if lo is not None and hi is not None:
            lo, hi = float(lo), float(hi)
            if not lo <= f0 <= hi:
                raise InputError(f"band {lo}–{hi} Hz does not contain {f0} Hz", field=f"modes[{n}]")
            bands.append((lo, hi))
            traces.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "name": _text(f"{label} avoid band"),
                    "x": [v_lo, v_hi, v_hi, v_lo, v_lo],
                    "y": [lo, lo, hi, hi, lo],
                    "fill": "toself",
                    "fillcolor": "rgba(214,39,40,0.10)",
                    "line": {"width": 0},
                    "legendgroup": f"m{n}",
                    "showlegend": False,
                    "hovertemplate": f"{_text(label)}: avoid {lo:.4g}–{hi:.4g} Hz<extra></extra>",
                    "meta": {"role": "band"},
                }
            )
        traces.append(
            {
                "type": "scatter",
                "mode": "lines",
                "name": _text(f"{label} {f0:.4g} Hz"),
                "x": [v_lo, v_hi],
                "y": [f0, f0],
                "line": {"color": color, "width": 2, "dash": "dash"},
                "legendgroup": f"m{n}",
                "hovertemplate": f"{_text(label)}: {f0:.4g} Hz<extra></extra>",
                "meta": {"role": "mode"},
            }
        )
    crossing_x: list[float | None] = []
    crossing_y: list[float | None] = []
    for label, freqs in excitations.items():
        fy = np.asarray(freqs, dtype=float).reshape(-1)
        if fy.size != v.size:
            raise InputError(
                f"has {fy.size} values, expected one per speed ({v.size})",
                field=f"excitations.{label}",
            )
        traces.append(
            {
                "type": "scatter",
                "mode": "lines",
                "name": _text(label),
                "x": vx,
                "y": _floats(fy, f"excitations.{label}"),
                "line": {"color": "#333333", "width": 1.2},
                "opacity": 0.85,
                "hovertemplate": "%{x:.4g} km/h: %{y:.4g} Hz<extra>%{fullData.name}</extra>",
                "meta": {"role": "excitation"},
            }
        )
        if mark_crossings and bands:
            inside = np.zeros(v.size, dtype=bool)
            for lo, hi in bands:
                inside |= (fy >= lo) & (fy <= hi)
            for i in range(v.size):
                if inside[i]:
                    crossing_x.append(float(v[i]))
                    crossing_y.append(float(fy[i]))
                elif crossing_x and crossing_x[-1] is not None:
                    crossing_x.append(None)
                    crossing_y.append(None)
            if crossing_x and crossing_x[-1] is not None:
                crossing_x.append(None)
                crossing_y.append(None)
    if crossing_x:
        traces.append(
            {
                "type": "scatter",
                "mode": "lines",
                "name": "excitation inside an avoid band",
                "x": crossing_x,
                "y": crossing_y,
                "line": {"color": "#d62728", "width": 4},
                "connectgaps": False,
                "hoverinfo": "skip",
                "meta": {"role": "in_band"},
            }
        )
    if conflicts:
        traces.append(
            {
                "type": "scatter",
                "mode": "markers",
                "name": "conflict",
                "x": [float(c["speed_kmh"]) for c in conflicts],
                "y": [float(c["frequency_hz"]) for c in conflicts],
                "text": [_text(c.get("label", "")) for c in conflicts],
                "marker": {
                    "symbol": "x",
                    "size": 13,
                    "color": "#d62728",
                    "line": {"width": 1, "color": "#7a0000"},
                },
                "hovertemplate": "%{text}<br>%{x:.4g} km/h, %{y:.4g} Hz<extra>conflict</extra>",
                "meta": {"role": "conflicts"},
            }
        )
    shapes = []
    if operating_speeds_kmh is not None:
        a, b = (float(s) for s in operating_speeds_kmh)
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": "paper",
                "x0": a,
                "x1": b,
                "y0": 0,
                "y1": 1,
                "fillcolor": "rgba(31,119,180,0.08)",
                "line": {"width": 1, "color": "rgba(31,119,180,0.5)", "dash": "dot"},
                "layer": "below",
            }
        )
    layout = _layout(
        title,
        xaxis=_axis("speed (km/h)", range=[v_lo, v_hi]),
        yaxis=_axis("frequency (Hz)", rangemode="tozero"),
        shapes=shapes,
        height=520,
        legend={"orientation": "v", "x": 1.02, "y": 1},
    )
    return {"data": traces, "layout": layout}
