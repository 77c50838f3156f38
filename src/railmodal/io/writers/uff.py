"""Write Universal Files: recordings as data set 58/58b, modal results as 55 with nodes
(15 or 2411) and trace lines (82).

Conventions of what is written:

- **58/58b** — one record per channel, function type 1 (time response), even abscissa
  from ``start_time_s`` with increment ``1/sample_rate_hz`` (printed with 7 significant
  digits; the reader snaps it back to the rate). ID line 1 is the full channel name (the
  10-character entity field holds its first 10 characters), ID line 2 ``railmodal
  recording``, ID line 4 ``node=..; direction=..`` and line 5 ``sensitivity=..`` so that
  non-numeric node names survive. The response node field holds the node number when the
  node is an integer (else 0); the direction code is 1/2/3 for +x/+y/+z, negative for −.
  Binary (58b, default) stores the samples bit-exactly in little-endian IEEE format
  (float32 as ordinate type 2, float64 as 4); ASCII (58) writes ``4E20.12`` — 13
  significant digits. **NaN and Inf are written as such** (``NAN`` in ASCII), never as 0.
- **55** — one record per mode: analysis type 3 (complex eigenvalue), data characteristic
  2 (3 DOF translation), complex single data ``6E13.5`` per node; ``λ = s = σ + jω_d``
  (rad/s) of the mode's pole in record 7. Unmeasured components are NaN.
- **15 / 2411** — node coordinates in m (15: single precision ``4I10,3E13.5``; 2411:
  double precision ``1P3D25.16``).
- **82** — one trace line per polyline, node numbers with 0 as pen-up.

Files are written atomically; an existing file is replaced, never appended to.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from railmodal.errors import InputError
from railmodal.io.atomic import atomic_write
from railmodal.modal import ModeSet
from railmodal.recording import Recording

CODE_FROM_DIRECTION = {"+x": 1, "+y": 2, "+z": 3, "-x": -1, "-y": -2, "-z": -3, "": 0}


def _line(text: str, width: int = 80) -> bytes:
    return (text[:width].ljust(width) if width else text).encode("utf-8") + b"\n"


def _id(text: str) -> str:
    cleaned = " ".join(str(text).split())
    return cleaned if cleaned else "NONE"


def _e(value: float, width: int = 13, decimals: int = 5) -> str:
    if not math.isfinite(value):
        return f"{'NAN' if math.isnan(value) else ('INF' if value > 0 else '-INF'):>{width}}"
    return f"{value:{width}.{decimals}E}"


def _node_number(node: str) -> int:
    node = node.strip()
    return int(node) if re.fullmatch(r"-?\d{1,9}", node) else 0


def write_uff58(recording: Recording, path: str | Path, *, binary: bool = True) -> Path:
    """Write a recording as one 58 (ASCII) or 58b (binary) record per channel.

    Parameters
    ----------
    recording : Recording
        What to write.
    path : str or Path
        Destination (replaced atomically).
    binary : bool
        58b (exact, compact) when True, ASCII 58 otherwise.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    increment = 1.0 / recording.sample_rate_hz
    double = recording.data.dtype == np.float64 or not binary
    ordinate_type = 4 if double else 2
    dtype = np.dtype("<f8" if double else "<f4")
    with atomic_write(path, "wb") as handle:
        for row, channel in enumerate(recording.channels):
            values = recording.data[row]
            header = [
                _line(_id(channel.name)),
                _line("railmodal recording"),
                _line(_id(str(recording.metadata.get("start_datetime", "")))),
                _line(f"node={channel.node}; direction={channel.direction}"),
                _line(
                    "sensitivity="
                    + ("" if channel.sensitivity is None else repr(float(channel.sensitivity)))
                ),
                _line(
                    f"{1:5d}{0:10d}{0:5d}{0:10d} {_id(channel.name)[:10]:<10s}"
                    f"{_node_number(channel.node):10d}{CODE_FROM_DIRECTION[channel.direction]:4d}"
                    f" {'NONE':<10s}{0:10d}{0:4d}"
                ),
                _line(
                    f"{ordinate_type:10d}{recording.n_samples:10d}{1:10d}"
                    f"{_e(recording.start_time_s)}{_e(increment, 13, 6)}{_e(0.0)}"
                ),
                _line(f"{17:10d}{0:5d}{0:5d}{0:5d} {'Time':<20s} {'s':<20s}"),
                _line(
                    f"{_spec_type(channel.unit):10d}{0:5d}{0:5d}{0:5d} "
                    f"{_id(channel.quantity or channel.name)[:20]:<20s} "
                    f"{_id(channel.unit)[:20]:<20s}"
                ),
                _line(f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20s} {'NONE':<20s}"),
                _line(f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20s} {'NONE':<20s}"),
            ]
            handle.write(_line("    -1", 6))
            if binary:
                payload = np.ascontiguousarray(values, dtype=dtype)
                handle.write(
                    _line(
                        f"{58:6d}b{1:6d}{2:6d}{11:12d}{payload.nbytes:12d}"
                        f"{0:6d}{0:6d}{0:12d}{0:12d}",
                        0,
                    )
                )
                handle.writelines(header)
                handle.write(payload.tobytes())
                handle.write(b"\n")
            else:
                handle.write(_line(f"{58:6d}", 0))
                handle.writelines(header)
                # 4E20.12 per line; "%E" prints NaN/Inf as NAN/INF (read back as such)
                block = 4 * 4096
                for first in range(0, values.size, block):
                    chunk = np.asarray(values[first : first + block], dtype=np.float64)
                    full = chunk.size // 4
                    text = ("%20.12E%20.12E%20.12E%20.12E\n" * full) % tuple(chunk[: 4 * full])
                    rest = chunk[4 * full :]
                    if rest.size:
                        text += ("%20.12E" * rest.size) % tuple(rest) + "\n"
                    handle.write(text.encode("ascii"))
            handle.write(_line("    -1", 6))
    return path


def _spec_type(unit: str) -> int:
    from railmodal.units import parse_unit

    info = parse_unit(unit)
    if info is None:
        return 0
    return {
        "acceleration": 12,
        "velocity": 11,
        "displacement": 8,
        "force": 13,
        "pressure": 15,
        "voltage": 6,
        "strain": 3,
    }.get(info.quantity, 0)


_COORD = re.compile(r"^\s*(?:node\s*)?(?P<node>\d+)\s*[:._ ]?\s*(?P<dir>[+-]?[xyzXYZ])\s*$")


def coordinate_dofs(coordinates: Sequence[str]) -> list[tuple[int, int]]:
    """Return ``(node number, direction code)`` of ModeSet coordinate names like ``"12+z"``.

    Accepted spellings: ``"12+z"``, ``"12:+Z"``, ``"12_z"``, ``"node12-y"``, ``"12 x"``.

    Parameters
    ----------
    coordinates : sequence of str
        Coordinate names of a :class:`~railmodal.modal.ModeSet`.

    Returns
    -------
    list of (int, int)
        Per coordinate: the node number and the UFF direction code (1..3 = +x..+z,
        negative for the reversed direction).

    Raises
    ------
    InputError
        If a name does not follow the pattern (pass ``dofs=`` explicitly then).
    """
    out = []
    for name in coordinates:
        match = _COORD.match(name)
        if not match:
            raise InputError(
                f"coordinate {name!r} is not 'node+direction' (e.g. '12+z'); give dofs=...",
                field="coordinates",
            )
        direction = match.group("dir").lower()
        direction = direction if direction[0] in "+-" else "+" + direction
        out.append((int(match.group("node")), CODE_FROM_DIRECTION[direction]))
    return out


def write_modeset_uff(
    modeset: ModeSet,
    path: str | Path,
    *,
    nodes: Mapping[int, Sequence[float]] | None = None,
    trace_lines: Sequence[Sequence[int]] = (),
    dofs: Sequence[tuple[int, int]] | None = None,
    node_dataset: int = 2411,
    description: str = "",
) -> Path:
    """Write mode shapes (55), node coordinates (15 or 2411) and trace lines (82).

    Parameters
    ----------
    modeset : ModeSet
        Modes to write; shape entry ``k`` belongs to coordinate ``k``.
    path : str or Path
        Destination (replaced atomically).
    nodes : mapping int → (x, y, z), optional
        Node coordinates in m. Nodes used by the shapes but missing here are not written
        to the geometry data set.
    trace_lines : sequence of sequences of int
        Polylines as node numbers; 0 lifts the pen.
    dofs : sequence of (node, direction code), optional
        Node and direction (1..3 = +x..+z, negative reversed) of each coordinate; parsed
        from the coordinate names by :func:`coordinate_dofs` when omitted.
    node_dataset : {2411, 15}
        Data set used for the nodes.
    description : str
        Written into the ID lines.

    Returns
    -------
    Path
        The written file.
    """
    if node_dataset not in (15, 2411):
        raise InputError(f"must be 15 or 2411, got {node_dataset!r}", field="node_dataset")
    dof_list = list(dofs) if dofs is not None else coordinate_dofs(modeset.coordinates)
    if len(dof_list) != len(modeset.coordinates):
        raise InputError(
            f"{len(dof_list)} DOFs for {len(modeset.coordinates)} coordinates", field="dofs"
        )
    seen = set()
    for node, code in dof_list:
        if (node, abs(code)) in seen:
            raise InputError(f"node {node} direction {abs(code)} appears twice", field="dofs")
        if abs(code) not in (1, 2, 3):
            raise InputError(f"direction code {code} of node {node} is not ±1..3", field="dofs")
        seen.add((node, abs(code)))
    node_order = sorted({n for n, _ in dof_list})
    path = Path(path)
    with atomic_write(path, "wb") as handle:
        if nodes:
            handle.write(_line("    -1", 6))
            handle.write(_line(f"{node_dataset:6d}", 0))
            for number in sorted(nodes):
                x, y, z = (float(v) for v in nodes[number])
                if node_dataset == 15:
                    handle.write(
                        _line(f"{number:10d}{0:10d}{0:10d}{11:10d}{_e(x)}{_e(y)}{_e(z)}", 0)
                    )
                else:
                    handle.write(_line(f"{number:10d}{1:10d}{1:10d}{11:10d}", 0))
                    handle.write(_line("".join(_d25(v) for v in (x, y, z)), 0))
            handle.write(_line("    -1", 6))
        for index, polyline in enumerate(trace_lines):
            handle.write(_line("    -1", 6))
            handle.write(_line(f"{82:6d}", 0))
            handle.write(_line(f"{index + 1:10d}{len(polyline):10d}{8:10d}", 0))
            handle.write(_line(f"trace {index + 1}"))
            numbers = [int(n) for n in polyline]
            for k in range(0, len(numbers), 8):
                handle.write(_line("".join(f"{n:10d}" for n in numbers[k : k + 8]), 0))
            handle.write(_line("    -1", 6))
        for mode_index, mode in enumerate(modeset.modes):
            values: dict[int, list[complex]] = {
                n: [complex(math.nan, math.nan)] * 3 for n in node_order
            }
            for (node, code), value in zip(dof_list, mode.shape, strict=True):
                values[node][abs(code) - 1] = complex(value) * (1 if code > 0 else -1)
            pole = mode.pole
            handle.write(_line("    -1", 6))
            handle.write(_line(f"{55:6d}", 0))
            handle.write(_line(_id(description or modeset.source or "railmodal modes")))
            handle.write(_line(_id(mode.label or f"mode {mode_index + 1}")))
            handle.write(
                _line(f"frequency_hz={mode.frequency_hz!r}; damping_ratio={mode.damping_ratio!r}")
            )
            handle.write(_line("railmodal modeset"))
            handle.write(_line("NONE"))
            handle.write(_line(f"{1:10d}{3:10d}{2:10d}{8:10d}{5:10d}{3:10d}", 0))
            handle.write(_line(f"{2:10d}{6:10d}{1:10d}{mode_index + 1:10d}", 0))
            handle.write(
                _line(f"{_e(pole.real)}{_e(pole.imag)}{_e(1.0)}{_e(0.0)}{_e(0.0)}{_e(0.0)}", 0)
            )
            for node in node_order:
                handle.write(_line(f"{node:10d}", 0))
                parts = []
                for v in values[node]:
                    parts.append(_e(v.real) + _e(v.imag))
                handle.write(_line("".join(parts), 0))
            handle.write(_line("    -1", 6))
    return path


def _d25(value: float) -> str:
    if not math.isfinite(value):
        return f"{'NAN':>25s}"
    return f"{value:25.16E}".replace("E", "D")
