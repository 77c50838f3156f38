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
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import ModeSet
from railmodal.oma.stabilization import PoleStatus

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

_POLE_MARKERS: dict[PoleStatus, dict[str, Any]] = {
    PoleStatus.STABLE: {"symbol": "circle", "color": "#1b7f3b", "size": 8},
    PoleStatus.VECTOR: {"symbol": "diamond", "color": "#2f6fb0", "size": 7},
    PoleStatus.DAMPING: {"symbol": "square", "color": "#8a4fb3", "size": 6},
    PoleStatus.FREQUENCY: {"symbol": "triangle-up", "color": "#d9822b", "size": 6},
    PoleStatus.NEW: {"symbol": "x-thin-open", "color": "#9a9a9a", "size": 6, "line": {"width": 1}},
}

POLE_STATUSES: dict[str, dict[str, Any]] = {
    status.key: {"name": status.label, "marker": marker}
    for status, marker in _POLE_MARKERS.items()
}
"""Plotly legend name and marker of each pole class, strongest first, keyed by
:attr:`railmodal.oma.stabilization.PoleStatus.key` (the classes and their meaning are
defined there, once)."""

_PALETTE = (
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
    "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
)

_SURFACE_COLORS = [
    [0.0, "#30123b"], [0.15, "#4662d7"], [0.35, "#1ac7c2"], [0.5, "#6efe5f"],
    [0.65, "#e1dd37"], [0.8, "#fb8022"], [1.0, "#7a0403"],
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
    """Stabilization diagram with click-to-pick poles over a spectrum.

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
        f"<br>{_text(name)} = %{{customdata[{4 + n}]:.3g}}"
        for n, name in enumerate(extra_names)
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


# -- (2) animated mode shapes --------------------------------------------------------------
_DIRECTIONS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Wireframe:
    """Sensor or node geometry drawn under an animated mode shape.

    Parameters
    ----------
    node_names : sequence of str
        Node names, matched to :attr:`railmodal.recording.Channel.node`.
    coordinates_m : numpy.ndarray
        Node positions ``(n_nodes, 3)`` in m (x longitudinal, y lateral, z vertical).
    lines : sequence of (int, int)
        Pairs of node indices joined by a line.
    """

    node_names: tuple[str, ...]
    coordinates_m: np.ndarray
    lines: tuple[tuple[int, int], ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.node_names)
        xyz = np.asarray(self.coordinates_m, dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] != 3 or xyz.shape[0] != len(names):
            raise InputError(
                f"must be (n_nodes={len(names)}, 3), got {xyz.shape}", field="coordinates_m"
            )
        lines = tuple((int(a), int(b)) for a, b in self.lines)
        for a, b in lines:
            if not (0 <= a < len(names) and 0 <= b < len(names)):
                raise InputError(f"line ({a}, {b}) names a missing node", field="lines")
        object.__setattr__(self, "node_names", names)
        object.__setattr__(self, "coordinates_m", xyz)
        object.__setattr__(self, "lines", lines)


def node_displacements(
    shape: Sequence[complex],
    coordinate_dofs: Sequence[tuple[str, str]],
    node_names: Sequence[str],
) -> np.ndarray:
    """Spread a mode shape over nodes and global directions.

    Parameters
    ----------
    shape : sequence of complex
        One shape entry per coordinate (e.g. ``Mode.shape`` of a sensor ModeSet).
    coordinate_dofs : sequence of (str, str)
        For every coordinate the node name and direction, ``"+x"``, ``"-x"``, ... ``"-z"``
        (the :class:`railmodal.recording.Channel` ``node`` and ``direction``). A ``-``
        direction flips the sign. Entries with an empty node or direction are skipped.
    node_names : sequence of str
        The nodes of the wireframe, in its order.

    Returns
    -------
    numpy.ndarray
        Complex ``(n_nodes, 3)`` displacements; directions not measured are 0. Two
        coordinates on the same node and direction are averaged.
    """
    values = np.asarray(shape, dtype=complex).reshape(-1)
    if len(coordinate_dofs) != values.size:
        raise InputError(
            f"has {len(coordinate_dofs)} entries but the shape has {values.size}",
            field="coordinate_dofs",
        )
    index = {str(n): i for i, n in enumerate(node_names)}
    total = np.zeros((len(index), 3), dtype=complex)
    count = np.zeros((len(index), 3))
    for value, (node, direction) in zip(values, coordinate_dofs, strict=True):
        if not node or not direction:
            continue
        if node not in index:
            raise InputError(f"node {node!r} is not in the wireframe", field="coordinate_dofs")
        sign = -1.0 if direction.startswith("-") else 1.0
        axis = _DIRECTIONS.get(direction.lstrip("+-").lower())
        if axis is None:
            raise InputError(
                f"direction {direction!r} is not one of +x, -x, +y, -y, +z, -z",
                field="coordinate_dofs",
            )
        total[index[node], axis] += sign * value
        count[index[node], axis] += 1
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def _animation_scale(xyz: np.ndarray, disp: np.ndarray, amplitude: float) -> float:
    """Scale factor that makes the largest nodal displacement ``amplitude`` × model size."""
    extent = float(np.linalg.norm(np.ptp(xyz, axis=0))) if xyz.size else 1.0
    peak = float(np.max(np.linalg.norm(np.abs(disp), axis=1))) if disp.size else 0.0
    if peak == 0.0:
        return 0.0
    return amplitude * (extent if extent > 0 else 1.0) / peak


def _phase_positions(
    xyz: np.ndarray, disp: np.ndarray, scale: float, n_frames: int
) -> list[np.ndarray]:
    """Positions ``xyz + scale · Re(u · e^{iθ_k})`` for ``θ_k = 2πk / n_frames``."""
    return [
        xyz + scale * np.real(disp * np.exp(2j * math.pi * k / n_frames)) for k in range(n_frames)
    ]


def _scene(all_positions: Sequence[np.ndarray]) -> dict[str, Any]:
    """A 3-D scene with fixed ranges covering every frame (so the view does not jump)."""
    stacked = np.vstack(all_positions)
    low, high = stacked.min(axis=0), stacked.max(axis=0)
    span = np.maximum(high - low, 1e-9)
    pad = 0.05 * span.max()
    low, high = low - pad, high + pad
    span = high - low
    ratio = np.maximum(span / span.max(), 0.3)  # flat frames are not squashed to a sheet
    axes = {}
    for name, lo, hi in zip(("x", "y", "z"), low, high, strict=True):
        axes[f"{name}axis"] = {
            "title": {"text": f"{name} (m)"},
            "range": [float(lo), float(hi)],
            "autorange": False,
            "backgroundcolor": "#fafafa",
            "gridcolor": "#dddddd",
        }
    return {
        **axes,
        "aspectmode": "manual",
        "aspectratio": {"x": float(ratio[0]), "y": float(ratio[1]), "z": float(ratio[2])},
        "camera": {"eye": {"x": 0.95, "y": -1.25, "z": 0.75}},
    }


def _line_xyz(positions: np.ndarray, lines: Sequence[tuple[int, int]], precision: int | None):
    """x, y, z lists of line segments separated by ``None`` (plotly's gap marker)."""
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    rounded = np.asarray(_rounded(positions, precision)) if len(positions) else positions
    for a, b in lines:
        xs += [rounded[a, 0], rounded[b, 0], None]
        ys += [rounded[a, 1], rounded[b, 1], None]
        zs += [rounded[a, 2], rounded[b, 2], None]
    return [None if v is None else float(v) for v in xs], [
        None if v is None else float(v) for v in ys
    ], [None if v is None else float(v) for v in zs]


def _animation_controls(frame_names: list[str], frame_ms: int) -> tuple[list, list]:
    """Play/pause buttons and a phase slider for ``frame_names``."""
    play_args = {
        "frame": {"duration": frame_ms, "redraw": True},
        "transition": {"duration": 0},
        "fromcurrent": True,
        "mode": "immediate",
    }
    menus = [
        {
            "type": "buttons",
            "direction": "left",
            "showactive": False,
            "x": 0.0,
            "y": 0.0,
            "xanchor": "left",
            "yanchor": "top",
            "pad": {"t": 10, "r": 10},
            "buttons": [
                {"label": "▶ play", "method": "animate", "args": [None, play_args]},
                {
                    "label": "❚❚ pause",
                    "method": "animate",
                    "args": [
                        [None],
                        {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"},
                    ],
                },
            ],
        }
    ]
    sliders = [
        {
            "active": 0,
            "x": 0.22,
            "len": 0.78,
            "y": 0.0,
            "yanchor": "top",
            "pad": {"t": 10},
            "currentvalue": {"prefix": "phase ", "suffix": "°"},
            "steps": [
                {
                    "label": f"{round(360 * k / len(frame_names))}",
                    "method": "animate",
                    "args": [
                        [name],
                        {"frame": {"duration": 0, "redraw": True}, "mode": "immediate"},
                    ],
                }
                for k, name in enumerate(frame_names)
            ],
        }
    ]
    return menus, sliders


def _check_disp(disp: Any, n_nodes: int) -> np.ndarray:
    array = np.asarray(disp, dtype=complex)
    if array.shape != (n_nodes, 3):
        raise InputError(
            f"must be complex (n_nodes={n_nodes}, 3), got {array.shape}", field="displacements"
        )
    return array


def mode_shape_animation(
    wireframe: Wireframe,
    displacements: Any,
    *,
    title: str = "Mode shape",
    n_frames: int = 24,
    amplitude: float = 0.12,
    frame_ms: int = 60,
    precision: int | None = 6,
    loop: bool = True,
) -> dict[str, Any]:
    """Animated 3-D mode shape on a wireframe of nodes and lines.

    Parameters
    ----------
    wireframe : Wireframe
        Nodes (m) and the lines between them.
    displacements : array_like
        Complex nodal displacement ``(n_nodes, 3)`` (x, y, z) of the mode, arbitrary scale
        (see :func:`node_displacements`).
    title : str
        Figure title (e.g. ``"mode 1: 43.83 Hz, ζ = 1.2 %"``).
    n_frames : int
        Frames per vibration cycle; frame ``k`` shows phase ``θ_k = 360° k / n_frames``.
    amplitude : float
        Largest drawn displacement as a fraction of the model's bounding-box diagonal.
    frame_ms : int
        Frame duration in ms.
    precision : int or None
        Significant digits of the frame coordinates (relative to the largest); None keeps
        them exact.
    loop : bool
        Ask the report page to loop the animation after *play* (plain plotly plays one
        cycle).

    Returns
    -------
    dict
        Figure with traces ``[undeformed lines, deformed lines, deformed nodes]`` and
        ``frames`` named ``"0" .. str(n_frames - 1)`` that update traces 1 and 2; frame ``k``
        positions are ``xyz + s · Re(u · e^{iθ_k})`` with ``s`` = ``layout.meta.scale``.
    """
    if n_frames < 2:
        raise InputError("must be at least 2", field="n_frames")
    xyz = wireframe.coordinates_m
    disp = _check_disp(displacements, xyz.shape[0])
    scale = _animation_scale(xyz, disp, amplitude)
    positions = _phase_positions(xyz, disp, scale, n_frames)
    magnitude = np.linalg.norm(np.abs(disp), axis=1)
    magnitude = magnitude / magnitude.max() if magnitude.max() > 0 else magnitude
    ux, uy, uz = _line_xyz(xyz, wireframe.lines, None)
    names = [str(k) for k in range(n_frames)]

    def moving(pos: np.ndarray) -> list[dict[str, Any]]:
        lx, ly, lz = _line_xyz(pos, wireframe.lines, precision)
        rounded = _rounded(pos, precision)
        return [
            {"type": "scatter3d", "x": lx, "y": ly, "z": lz},
            {
                "type": "scatter3d",
                "x": [p[0] for p in rounded],
                "y": [p[1] for p in rounded],
                "z": [p[2] for p in rounded],
            },
        ]

    first = moving(positions[0])
    data = [
        {
            "type": "scatter3d",
            "mode": "lines",
            "name": "undeformed",
            "x": ux,
            "y": uy,
            "z": uz,
            "line": {"color": "#b8b8b8", "width": 2, "dash": "dot"},
            "hoverinfo": "skip",
        },
        {
            **first[0],
            "mode": "lines",
            "name": "mode shape",
            "line": {"color": "#1f4e8c", "width": 5},
            "hoverinfo": "skip",
        },
        {
            **first[1],
            "mode": "markers",
            "name": "nodes",
            "text": [_text(n) for n in wireframe.node_names],
            "marker": {
                "size": 4,
                "color": magnitude.tolist(),
                "colorscale": "Viridis",
                "cmin": 0.0,
                "cmax": 1.0,
            },
            "hovertemplate": "%{text}<extra></extra>",
        },
    ]
    frames = [{"name": n, "traces": [1, 2], "data": moving(p)} for n, p in zip(names, positions,
                                                                           strict=True)]
    menus, sliders = _animation_controls(names, frame_ms)
    layout = _layout(
        title,
        scene=_scene(positions),
        height=560,
        showlegend=False,
        updatemenus=menus,
        sliders=sliders,
        margin={"l": 10, "r": 10, "t": 50, "b": 60},
        meta={"scale": scale, "n_frames": n_frames},
    )
    return {
        "data": data,
        "layout": layout,
        "frames": frames,
        "railmodal": {"kind": "animation", "loop": bool(loop), "frame_ms": frame_ms},
    }


def mode_shape_animations(
    wireframe: Wireframe,
    modes: ModeSet,
    coordinate_dofs: Sequence[tuple[str, str]],
    **kwargs: Any,
) -> tuple[list[dict[str, Any]], list[str]]:
    """One :func:`mode_shape_animation` per mode of a sensor :class:`ModeSet`.

    Parameters
    ----------
    wireframe : Wireframe
        Sensor nodes (m) and lines.
    modes : ModeSet
        Identified or computed modes over sensor coordinates.
    coordinate_dofs : sequence of (str, str)
        Node name and direction (``"+x"`` .. ``"-z"``) of every coordinate of ``modes``,
        e.g. ``[(c.node, c.direction) for c in recording.channels]``.
    **kwargs
        Passed to :func:`mode_shape_animation` (``n_frames``, ``amplitude``, ...).

    Returns
    -------
    figures : list of dict
        One animated figure per mode, titled with number, label, frequency and damping.
    labels : list of str
        Short labels for :meth:`railmodal.report.Section.add_gallery`.
    """
    if len(coordinate_dofs) != len(modes.coordinates):
        raise InputError(
            f"has {len(coordinate_dofs)} entries but the mode set has "
            f"{len(modes.coordinates)} coordinates",
            field="coordinate_dofs",
        )
    figures, labels = [], []
    for number, mode in enumerate(modes, start=1):
        name = f"mode {number}" + (f": {mode.label}" if mode.label else "")
        title = f"{name}, {mode.frequency_hz:.4g} Hz, ζ = {100 * mode.damping_ratio:.3g} %"
        displacement = node_displacements(mode.shape, coordinate_dofs, wireframe.node_names)
        figures.append(
            mode_shape_animation(wireframe, displacement, title=title, **kwargs)
        )
        labels.append(f"{name} ({mode.frequency_hz:.4g} Hz)")
    return figures, labels


def surface_mode_animation(
    coordinates_m: Any,
    triangles: Any,
    displacements: Any,
    *,
    title: str = "FE mode shape",
    n_frames: int = 16,
    amplitude: float = 0.08,
    frame_ms: int = 80,
    precision: int | None = 5,
    loop: bool = True,
    wireframe: Wireframe | None = None,
    embed_frames: bool | None = None,
) -> dict[str, Any]:
    """Animated 3-D mode shape on an FE surface of triangles.

    Parameters
    ----------
    coordinates_m : array_like
        Surface node positions ``(n_nodes, 3)`` in m.
    triangles : array_like
        Node indices of the surface triangles, ``(n_triangles, 3)`` integers (0-based).
    displacements : array_like
        Complex nodal displacement ``(n_nodes, 3)`` of the mode (arbitrary scale; a real FE
        mode is simply a real array).
    title : str
        Figure title.
    n_frames : int
        Frames per cycle (phase ``360° k / n_frames``).
    amplitude : float
        Largest drawn displacement as a fraction of the bounding-box diagonal.
    frame_ms : int
        Frame duration in ms.
    precision : int or None
        Significant digits of the frame coordinates; None keeps them exact.
    loop : bool
        Ask the report page to loop the animation.
    wireframe : Wireframe, optional
        Sensor positions to show as points on the undeformed surface (m).
    embed_frames : bool, optional
        True: store every frame in the figure (plain plotly). False: store only the
        surface, ``s·Re u`` and ``s·Im u`` in ``figure["railmodal"]["harmonic"]`` and let
        the report page compute the frames (about 7× smaller for 16 frames). Default: embed
        when ``n_nodes · n_frames ≤ 40 000``.

    Returns
    -------
    dict
        Figure whose trace 0 is a ``mesh3d`` (``i, j, k`` = triangle corners, ``intensity``
        = displacement magnitude at the frame's phase, normalized to the mode's largest
        amplitude) and ``frames`` that update trace 0 (empty when the page computes them:
        frame ``k`` is ``x0 + re·cos θ_k − im·sin θ_k``, the same as the embedded form).
    """
    xyz = np.asarray(coordinates_m, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InputError(f"must be (n_nodes, 3), got {xyz.shape}", field="coordinates_m")
    tri = np.asarray(triangles)
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise InputError("must be an integer array (n_triangles, 3)", field="triangles")
    if tri.size and (tri.min() < 0 or tri.max() >= xyz.shape[0]):
        raise InputError("refers to a node index outside coordinates_m", field="triangles")
    if n_frames < 2:
        raise InputError("must be at least 2", field="n_frames")
    disp = _check_disp(displacements, xyz.shape[0])
    scale = _animation_scale(xyz, disp, amplitude)
    positions = _phase_positions(xyz, disp, scale, n_frames)
    peak = float(np.max(np.linalg.norm(np.abs(disp), axis=1))) if disp.size else 0.0
    names = [str(k) for k in range(n_frames)]

    def surface(k: int) -> dict[str, Any]:
        pos = positions[k]
        current = np.real(disp * np.exp(2j * math.pi * k / n_frames))
        level = np.linalg.norm(current, axis=1) / peak if peak > 0 else np.zeros(len(pos))
        rounded = _rounded(pos, precision)
        return {
            "type": "mesh3d",
            "x": [p[0] for p in rounded],
            "y": [p[1] for p in rounded],
            "z": [p[2] for p in rounded],
            "intensity": np.round(level, 4).tolist(),  # fraction of the peak, 0–1
        }

    data: list[dict[str, Any]] = [
        {
            **surface(0),
            "i": tri[:, 0].tolist(),
            "j": tri[:, 1].tolist(),
            "k": tri[:, 2].tolist(),
            "name": "FE surface",
            "colorscale": _SURFACE_COLORS,
            "cmin": 0.0,
            "cmax": 1.0,
            "colorbar": {"title": {"text": "|u| / max"}, "len": 0.6},
            "flatshading": False,
            "lighting": {"ambient": 0.55, "diffuse": 0.7, "specular": 0.15},
            "hoverinfo": "skip",
        }
    ]
    if wireframe is not None:
        w = wireframe.coordinates_m
        data.append(
            {
                "type": "scatter3d",
                "mode": "markers",
                "name": "sensors",
                "x": w[:, 0].tolist(),
                "y": w[:, 1].tolist(),
                "z": w[:, 2].tolist(),
                "text": [_text(n) for n in wireframe.node_names],
                "marker": {"size": 3, "color": "#000000"},
                "hovertemplate": "%{text}<extra></extra>",
            }
        )
    if embed_frames is None:
        embed_frames = xyz.shape[0] * n_frames <= 40_000
    behaviour: dict[str, Any] = {"kind": "animation", "loop": bool(loop), "frame_ms": frame_ms}
    if embed_frames:
        frames = [{"name": n, "traces": [0], "data": [surface(k)]} for k, n in enumerate(names)]
    else:
        frames = []
        re_part, im_part = scale * disp.real, scale * disp.imag
        limit = float(np.max(np.abs(np.concatenate([re_part, im_part])))) if disp.size else 0.0
        behaviour["harmonic"] = {
            "trace": 0,
            "n_frames": n_frames,
            "base": dict(zip("xyz", np.asarray(_rounded(xyz, precision)).T.tolist(),
                             strict=True)),
            "re": dict(zip("xyz", _rounded_to(re_part, limit, precision).T.tolist(),
                           strict=True)),
            "im": dict(zip("xyz", _rounded_to(im_part, limit, precision).T.tolist(),
                           strict=True)),
            "peak": scale * peak,
        }
    menus, sliders = _animation_controls(names, frame_ms)
    layout = _layout(
        title,
        scene=_scene(positions),
        height=560,
        showlegend=False,
        updatemenus=menus,
        sliders=sliders,
        margin={"l": 10, "r": 10, "t": 50, "b": 60},
        meta={"scale": scale, "n_frames": n_frames},
    )
    return {"data": data, "layout": layout, "frames": frames, "railmodal": behaviour}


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
    """Heat map of a MAC (or AutoMAC) matrix with labelled rows and columns.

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
    matrix = np.asarray(mac, dtype=float)
    rows = [str(v) for v in row_labels]
    cols = rows if column_labels is None else [str(v) for v in column_labels]
    if matrix.shape != (len(rows), len(cols)):
        raise InputError(
            f"is {matrix.shape} but there are {len(rows)} row and {len(cols)} column labels",
            field="mac",
        )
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
            column_title, showgrid=False, type="category", tickangle=-35, automargin=True,
            constrain="domain",
        ),
        yaxis=_axis(
            row_title, showgrid=False, type="category", autorange="reversed", automargin=True,
            scaleanchor="x", constrain="domain",  # square cells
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
    """MAC heat map of a :class:`ModeSet` with itself (AutoMAC) or with ``other``.

    Parameters
    ----------
    modes : ModeSet
        Row modes.
    other : ModeSet, optional
        Column modes; MAC is taken over the common coordinates (:meth:`ModeSet.mac`).
    **kwargs
        Passed to :func:`mac_heatmap` (``title``, ``row_title``, ``column_title``, ...).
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
    time_s: Sequence[float],
    shares: Any,
    labels: Sequence[str],
    *,
    stacked: bool = True,
    title: str = "Energy share per mode",
    y_title: str = "share of energy",
) -> dict[str, Any]:
    """Energy share of each mode (or body) over time.

    Parameters
    ----------
    time_s : sequence of float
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
    frequencies_hz: Sequence[float],
    spectra: Any,
    labels: Sequence[str],
    *,
    peaks_hz: Sequence[Sequence[float]] | Sequence[float] | None = None,
    peak_labels: Sequence[Sequence[str]] | None = None,
    log_y: bool = True,
    title: str = "Spectra",
    y_title: str = "amplitude",
) -> dict[str, Any]:
    """Spectra with their picked peaks marked and labelled.

    Parameters
    ----------
    frequencies_hz : sequence of float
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
        per_curve = [[float(p) for p in peaks_hz] for _ in labels]  # type: ignore[union-attr]
    else:
        if len(peaks_hz) != len(labels):
            raise InputError(
                f"has {len(peaks_hz)} lists but there are {len(labels)} curves", field="peaks_hz"
            )
        per_curve = [[float(p) for p in curve] for curve in peaks_hz]  # type: ignore[union-attr]
    traces = []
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
    speeds_kmh: Sequence[float],
    excitations: Mapping[str, Sequence[float]],
    modes: Sequence[Mapping[str, Any]],
    *,
    conflicts: Sequence[Mapping[str, Any]] = (),
    operating_speeds_kmh: tuple[float, float] | None = None,
    mark_crossings: bool = True,
    title: str = "Campbell chart",
) -> dict[str, Any]:
    """Campbell chart: excitation frequencies over speed against mode frequencies.

    Parameters
    ----------
    speeds_kmh : sequence of float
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
                raise InputError(
                    f"band {lo}–{hi} Hz does not contain {f0} Hz", field=f"modes[{n}]"
                )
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
                    "hovertemplate": f"{_text(label)}: avoid {lo:.4g}–{hi:.4g} Hz"
                    "<extra></extra>",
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


# -- (7) tables ----------------------------------------------------------------------------
_VERDICT_CLASSES = {
    "pass": "ok", "ok": "ok", "clear": "ok", "yes": "ok", "true": "ok",
    "fail": "bad", "violates": "bad", "violation": "bad", "conflict": "bad", "no": "bad",
    "false": "bad", "warn": "warn", "warning": "warn", "marginal": "warn",
}


def _format_cell(value: Any, digits: int | None, percent: bool) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            return "—"
        if percent:
            x *= 100
        return f"{x:.{digits or 4}g}"
    if isinstance(value, complex | np.complexfloating):
        return f"{complex(value):.4g}"
    return str(value)


@dataclass(frozen=True)
class Table:
    """A table for the report, rendered as a (sortable) HTML table.

    Parameters
    ----------
    columns : tuple of (str, str)
        ``(key, header)`` pairs in display order; the header names the unit.
    rows : tuple of dict
        One mapping per row, keyed like ``columns`` (missing keys show ``—``).
    caption : str
        Caption above the table.
    digits : dict
        Significant digits per float column (default 4).
    percent : tuple of str
        Keys of columns holding fractions that are shown in percent.
    verdict_key : str, optional
        Column whose value (``pass``/``fail``/``warn``/``clear``/``violates``, ...) colours its
        row.
    """

    columns: tuple[tuple[str, str], ...]
    rows: tuple[Mapping[str, Any], ...]
    caption: str = ""
    digits: Mapping[str, int] = field(default_factory=dict)
    percent: tuple[str, ...] = ()
    verdict_key: str | None = None

    def to_html(self, table_id: str | None = None) -> str:
        """The table as an HTML fragment (values escaped; raw values in ``data-value``)."""
        ident = f' id="{html.escape(table_id)}"' if table_id else ""
        out = [f'<table class="rm-table sortable"{ident}>']
        if self.caption:
            out.append(f"<caption>{html.escape(self.caption)}</caption>")
        out.append("<thead><tr>")
        out.extend(f"<th>{html.escape(header)}</th>" for _, header in self.columns)
        out.append("</tr></thead><tbody>")
        for row in self.rows:
            css = ""
            if self.verdict_key is not None:
                verdict = str(row.get(self.verdict_key, "")).strip().lower()
                cls = _VERDICT_CLASSES.get(verdict)
                css = f' class="verdict-{cls}"' if cls else ""
            out.append(f"<tr{css}>")
            for key, _ in self.columns:
                value = row.get(key)
                text = _format_cell(value, self.digits.get(key), key in self.percent)
                raw = ""
                if isinstance(value, int | float | np.integer | np.floating) and not isinstance(
                    value, bool | np.bool_
                ):
                    raw = f' data-value="{float(value)!r}"'
                css_cell = ' class="num"' if raw else ""
                out.append(f"<td{css_cell}{raw}>{html.escape(text)}</td>")
            out.append("</tr>")
        out.append("</tbody></table>")
        return "".join(out)


def table(
    columns: Sequence[tuple[str, str]] | Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    caption: str = "",
    digits: Mapping[str, int] | None = None,
    percent: Sequence[str] = (),
    verdict_key: str | None = None,
) -> Table:
    """Generic table from row mappings.

    Parameters
    ----------
    columns : sequence of (key, header) or of key
        Columns in display order; a bare key is its own header.
    rows : sequence of mapping
        The rows.
    caption : str
        Caption.
    digits : mapping of str to int, optional
        Significant digits per float column.
    percent : sequence of str
        Columns shown in percent (values are fractions).
    verdict_key : str, optional
        Column that colours its row (see :class:`Table`).
    """
    cols = tuple((c, c) if isinstance(c, str) else (str(c[0]), str(c[1])) for c in columns)
    return Table(
        columns=cols,
        rows=tuple(dict(r) for r in rows),
        caption=caption,
        digits=dict(digits or {}),
        percent=tuple(percent),
        verdict_key=verdict_key,
    )


def mode_table(modes: ModeSet, *, caption: str = "", extra_keys: Sequence[str] = ()) -> Table:
    """Table of a :class:`ModeSet`: number, label, f_n (Hz), f_d (Hz), ζ (%), extras.

    Parameters
    ----------
    modes : ModeSet
        The modes (in their order).
    caption : str
        Caption (default: the set's ``source``).
    extra_keys : sequence of str
        Scalar keys of ``Mode.extra`` / ``dominant_share`` to add as columns.
    """
    columns: list[tuple[str, str]] = [
        ("mode", "#"),
        ("label", "label"),
        ("frequency_hz", "f (Hz)"),
        ("damped_frequency_hz", "f_d (Hz)"),
        ("damping_ratio", "ζ (%)"),
    ]
    columns += [(k, k) for k in extra_keys]
    return table(
        columns,
        modes.table_rows(),
        caption=caption or modes.source,
        digits={"frequency_hz": 5, "damped_frequency_hz": 5, "damping_ratio": 3},
        percent=("damping_ratio",),
    )


def verdict_table(
    columns: Sequence[tuple[str, str]] | Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    verdict_key: str = "verdict",
    caption: str = "",
    digits: Mapping[str, int] | None = None,
) -> Table:
    """Table whose rows are coloured by a verdict column (pass / fail / warn ...).

    Parameters
    ----------
    columns, rows, caption, digits
        As for :func:`table`.
    verdict_key : str
        The verdict column (must be among ``columns``).
    """
    cols = table(columns, rows).columns
    if verdict_key not in {k for k, _ in cols}:
        raise InputError(f"verdict column {verdict_key!r} is not among the columns",
                         field="verdict_key")
    return table(columns, rows, caption=caption, digits=digits, verdict_key=verdict_key)
