"""Universal File modal data: mode shapes (55), nodes (15, 2411) and trace lines (82).

Reads what :func:`railmodal.io.writers.write_modeset_uff` writes and the same data sets
exported by Simcenter Testlab, ARTeMIS and pyuff. Coordinates of the returned
:class:`~railmodal.modal.ModeSet` are named ``"<node>+x"``, ``"+y"``, ``"+z"`` (and
``"+rx"``, ``"+ry"``, ``"+rz"`` for 6-DOF data), sorted by node then direction; components
that are NaN in every mode (unmeasured) are dropped. Frequencies and damping come from
the eigenvalue ``s = σ + jω_d`` of complex modes (analysis type 3: ``f = |s|/2π``,
``ζ = −σ/|s|``) or from the frequency and viscous damping of normal modes (type 2); when
railmodal wrote the file, the exact values in ID line 3 are used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railmodal.errors import InputError
from railmodal.io.readers._common import reading
from railmodal.io.readers.uff import iter_blocks, parse_numbers, read_uff_bytes
from railmodal.modal import Mode, ModeSet, pole_to_modal

_DOF_NAMES = ("+x", "+y", "+z", "+rx", "+ry", "+rz")


@dataclass(frozen=True)
class UffModel:
    """Modal content of a universal file.

    Parameters
    ----------
    modeset : ModeSet or None
        Modes of the 55 data sets (None if there are none).
    nodes : dict
        Node number → ``(x, y, z)`` in the file's length unit (m for railmodal files).
    trace_lines : list of list of int
        Node numbers of each trace line (0 lifts the pen).
    datasets : dict
        Data-set number → count, for every data set in the file.
    """

    modeset: ModeSet | None
    nodes: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    trace_lines: list[list[int]] = field(default_factory=list)
    datasets: dict[int, int] = field(default_factory=dict)


def _ints(line: bytes, line_no: int, source: Path, where: str) -> list[int]:
    values, _ = parse_numbers([line], line_no, source, where)
    if np.any(values != np.round(values)):
        raise InputError(f"line {line_no}: expected integers", source=source, field=where)
    return [int(v) for v in values]


def read_uff_model(path: str | Path) -> UffModel:
    """Read modes, nodes and trace lines of a universal file.

    Parameters
    ----------
    path : str or Path
        The file (other data sets are counted in :attr:`UffModel.datasets` and skipped).

    Returns
    -------
    UffModel
        Its modes (data sets 55), nodes (coordinates in the file's length unit), trace
        lines and data-set counts.

    Raises
    ------
    InputError
        Malformed data sets (naming record and line), inconsistent node counts.
    """
    path = Path(path)
    buf = read_uff_bytes(path)
    counts: dict[int, int] = {}
    nodes: dict[int, tuple[float, float, float]] = {}
    traces: list[list[int]] = []
    modes_raw: list[tuple[float, float, str, dict[tuple[int, int], complex]]] = []
    with reading(path, "UFF"):
        for block in iter_blocks(buf, path):
            counts[block.dataset] = counts.get(block.dataset, 0) + 1
            where = f"record {block.index + 1} ({block.dataset})"
            if block.dataset == 15:
                values, _ = parse_numbers(block.lines, block.first_line, path, where)
                if values.size % 7:
                    raise InputError(
                        f"{values.size} numbers, expected 7 per node", source=path, field=where
                    )
                for row in values.reshape(-1, 7):
                    nodes[int(row[0])] = (float(row[4]), float(row[5]), float(row[6]))
            elif block.dataset == 2411:
                if len(block.lines) % 2:
                    raise InputError(
                        "odd number of lines, expected 2 per node", source=path, field=where
                    )
                for k in range(0, len(block.lines), 2):
                    head = _ints(block.lines[k], block.first_line + k, path, where)
                    xyz, _ = parse_numbers(
                        [block.lines[k + 1]], block.first_line + k + 1, path, where
                    )
                    if len(head) < 1 or xyz.size != 3:
                        raise InputError(
                            f"line {block.first_line + k}: expected node label and 3 coordinates",
                            source=path,
                            field=where,
                        )
                    nodes[head[0]] = (float(xyz[0]), float(xyz[1]), float(xyz[2]))
            elif block.dataset == 82:
                if len(block.lines) < 2:
                    raise InputError("trace line without header", source=path, field=where)
                head = _ints(block.lines[0], block.first_line, path, where)
                numbers = []
                for k, line in enumerate(block.lines[2:]):
                    numbers.extend(_ints(line, block.first_line + 2 + k, path, where))
                declared = head[1] if len(head) >= 2 else len(numbers)
                # Testlab pads the last line with zeros beyond the declared count
                if len(numbers) < declared or any(numbers[declared:]):
                    raise InputError(
                        f"declares {declared} nodes, holds {len(numbers)}", source=path, field=where
                    )
                traces.append(numbers[:declared])
            elif block.dataset == 55:
                modes_raw.append(_decode55(block, path, where))
    modeset = None
    if modes_raw:
        dofs = sorted(
            {dof for *_, shape in modes_raw for dof, v in shape.items() if np.isfinite(v)}
        )
        coordinates = [f"{node}{_DOF_NAMES[d]}" for node, d in dofs]
        modes = []
        for frequency, damping, label, shape in modes_raw:
            vector = np.array([shape.get(dof, complex(np.nan, np.nan)) for dof in dofs])
            modes.append(
                Mode(frequency_hz=frequency, damping_ratio=damping, shape=vector, label=label)
            )
        modeset = ModeSet(
            modes=tuple(modes),
            coordinates=tuple(coordinates),
            source=f"uff {path.name}",
            metadata={"source_file": str(path)},
        )
    return UffModel(modeset=modeset, nodes=nodes, trace_lines=traces, datasets=counts)


def _decode55(block, path: Path, where: str) -> tuple[float, float, str, dict]:
    from railmodal.io.readers._common import as_text

    lines = block.lines
    if len(lines) < 8:
        raise InputError(f"has {len(lines)} lines, a 55 record needs ≥ 8", source=path, field=where)
    ln = block.first_line
    ids = [as_text(line).strip() for line in lines[:5]]
    rec6 = _ints(lines[5], ln + 5, path, where)
    if len(rec6) < 6:
        raise InputError(f"line {ln + 5}: record 6 needs 6 integers", source=path, field=where)
    analysis_type, characteristic, data_type, n_values = rec6[1], rec6[2], rec6[4], rec6[5]
    if data_type not in (2, 4, 5, 6):
        raise InputError(
            f"line {ln + 5}: data type {data_type} not 2, 4, 5, 6", source=path, field=where
        )
    is_complex = data_type in (5, 6)
    rec7 = _ints(lines[6], ln + 6, path, where)
    n_int = rec7[0] if rec7 else 0
    n_real = rec7[1] if len(rec7) > 1 else 0
    # record 8 may span several lines of 6 values
    reals: list[float] = []
    k = 7
    while len(reals) < n_real and k < len(lines):
        more, _ = parse_numbers([lines[k]], ln + k, path, where)
        reals.extend(more.tolist())
        k += 1
    if len(reals) < n_real:
        raise InputError(
            f"record 8 holds {len(reals)} of {n_real} values", source=path, field=where
        )
    del n_int
    frequency = damping = None
    fields = {}
    for part in ids[2].split(";"):
        if "=" in part:
            key, value = part.split("=", 1)
            fields[key.strip()] = value.strip()
    if "frequency_hz" in fields and "damping_ratio" in fields:
        frequency, damping = float(fields["frequency_hz"]), float(fields["damping_ratio"])
    elif analysis_type == 3 and len(reals) >= 2:
        frequency, _, damping = pole_to_modal(complex(reals[0], reals[1]))
    elif analysis_type == 2 and len(reals) >= 3:
        frequency, damping = reals[0], reals[2]
    else:
        raise InputError(
            f"analysis type {analysis_type} carries no frequency (need 2 or 3)",
            source=path,
            field=where,
        )
    per_node = n_values * (2 if is_complex else 1)
    numbers, _ = parse_numbers(lines[k:], ln + k, path, where)
    if numbers.size % (1 + per_node):
        raise InputError(
            f"{numbers.size} numbers after the header, expected a multiple of {1 + per_node} "
            "(node + values)",
            source=path,
            field=where,
        )
    shape: dict[tuple[int, int], complex] = {}
    if characteristic not in (1, 2, 3):
        raise InputError(
            f"data characteristic {characteristic} not supported", source=path, field=where
        )
    for row in numbers.reshape(-1, 1 + per_node):
        node = int(row[0])
        vals = row[1:]
        comps = vals[0::2] + 1j * vals[1::2] if is_complex else vals.astype(complex)
        for d, value in enumerate(comps[: min(6, n_values)]):
            shape[(node, d)] = complex(value)
    label = ids[1] if ids[1] and ids[1] != "NONE" else ""
    return float(frequency), float(damping), label, shape
