"""Animated mode shapes on wireframes and FE surfaces (figure family 2)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from railmodal.errors import InputError
from railmodal.modal import ModeSet
from railmodal.report.figures._common import (
    _SURFACE_COLORS,
    _layout,
    _rounded,
    _rounded_to,
    _text,
)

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
    shape: ArrayLike,
    coordinate_dofs: Sequence[tuple[str, str]],
    node_names: Sequence[str],
) -> np.ndarray:
    """Spread a mode shape over nodes and global directions.

    Parameters
    ----------
    shape : array_like of complex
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
    return (
        [None if v is None else float(v) for v in xs],
        [None if v is None else float(v) for v in ys],
        [None if v is None else float(v) for v in zs],
    )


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


def _animation_layout(
    title: str,
    positions: Sequence[np.ndarray],
    names: list[str],
    frame_ms: int,
    scale: float,
    n_frames: int,
) -> dict[str, Any]:
    """Layout of an animated 3-D mode shape: the scene around all frames, play controls."""
    menus, sliders = _animation_controls(names, frame_ms)
    return _layout(
        title,
        scene=_scene(positions),
        height=560,
        showlegend=False,
        updatemenus=menus,
        sliders=sliders,
        margin={"l": 10, "r": 10, "t": 50, "b": 60},
        meta={"scale": scale, "n_frames": n_frames},
    )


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
    """Build an animated 3-D mode shape on a wireframe of nodes and lines.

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
    frames = [
        {"name": n, "traces": [1, 2], "data": moving(p)}
        for n, p in zip(names, positions, strict=True)
    ]
    layout = _animation_layout(title, positions, names, frame_ms, scale, n_frames)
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
    """Build one :func:`mode_shape_animation` per mode of a sensor :class:`ModeSet`.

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
        figures.append(mode_shape_animation(wireframe, displacement, title=title, **kwargs))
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
    """Build an animated 3-D mode shape on an FE surface of triangles.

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
            "base": dict(zip("xyz", np.asarray(_rounded(xyz, precision)).T.tolist(), strict=True)),
            "re": dict(zip("xyz", _rounded_to(re_part, limit, precision).T.tolist(), strict=True)),
            "im": dict(zip("xyz", _rounded_to(im_part, limit, precision).T.tolist(), strict=True)),
            "peak": scale * peak,
        }
    layout = _animation_layout(title, positions, names, frame_ms, scale, n_frames)
    return {"data": data, "layout": layout, "frames": frames, "railmodal": behaviour}
