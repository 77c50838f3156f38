"""Modal results shared by every workflow: :class:`Mode` and :class:`ModeSet`.

A *mode* is described by its undamped natural frequency ``frequency_hz`` (Hz), its
viscous damping ratio ``damping_ratio`` (dimensionless, fraction of critical), its damped
natural frequency ``damped_frequency_hz`` (Hz, ``f_n·sqrt(1-ζ²)``; 0 for an overdamped
mode) and a complex shape over the named coordinates of its :class:`ModeSet` (vehicle
DOFs, sensor channels or FE sample points).

Relation to a continuous-time pole ``s = σ + jω_d`` (rad/s)::

    ω_n = |s|,   ζ = -σ / |s|,   f_n = ω_n / 2π,   f_d = ω_d / 2π

An *overdamped* mode has two real poles ``s1, s2 < 0``; it is reported with
``ω_n = sqrt(s1·s2)`` and ``ζ = -(s1 + s2) / (2 ω_n) ≥ 1`` so that
``(s - s1)(s - s2) = s² + 2ζω_n s + ω_n²`` still holds, ``damped_frequency_hz = 0`` and
``overdamped = True``.

The JSON form carries :data:`SCHEMA_VERSION`; readers refuse a newer major version.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal, overload

import numpy as np

from railmodal.errors import InputError

SCHEMA_VERSION = "1.0"
"""Version of the JSON layout written by :meth:`ModeSet.to_dict` (major.minor)."""

ShapeLayout = Literal["mapping", "list"]


def pole_to_modal(pole: complex) -> tuple[float, float, float]:
    """Convert a continuous-time pole to modal parameters.

    Parameters
    ----------
    pole : complex
        Pole ``s = σ + jω_d`` in rad/s (``σ < 0`` for a decaying mode).

    Returns
    -------
    frequency_hz : float
        Undamped natural frequency ``|s| / 2π`` in Hz.
    damped_frequency_hz : float
        Damped natural frequency ``|Im s| / 2π`` in Hz.
    damping_ratio : float
        ``-Re s / |s|`` (dimensionless).
    """
    magnitude = abs(pole)
    if magnitude == 0.0:
        return 0.0, 0.0, 0.0
    return magnitude / (2 * math.pi), abs(pole.imag) / (2 * math.pi), -pole.real / magnitude


def _number_or_nan(value: Any) -> float:
    """Return ``value`` as a float, or NaN (computed by :class:`Mode`) when it is ``None``."""
    return math.nan if value is None else float(value)


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode of vibration.

    Parameters
    ----------
    frequency_hz : float
        Undamped natural frequency in Hz.
    damping_ratio : float
        Viscous damping ratio (fraction of critical, dimensionless); ≥ 1 when overdamped.
    shape : numpy.ndarray
        Complex mode shape, one entry per coordinate of the owning :class:`ModeSet`
        (units of the coordinate: m or rad for vehicle DOFs, arbitrary for sensors).
    label : str
        Human-readable description, e.g. ``"carbody bounce"``.
    damped_frequency_hz : float, optional
        Damped natural frequency in Hz. When omitted (NaN, or ``None``), it is computed
        from the other two: ``f_n·sqrt(1-ζ²)``, 0 when overdamped. A constructed mode
        always holds a finite float here.
    overdamped : bool
        True when the mode has two real poles (no oscillation).
    dominant_share : float, optional
        Share (0–1) of the mode's energy in its dominant body and motion, where known.
    extra : dict
        Method-specific values (standard deviations, MPC, MPD, effective masses, ...),
        each key naming its unit.
    """

    frequency_hz: float
    damping_ratio: float
    shape: np.ndarray
    label: str = ""
    damped_frequency_hz: float = math.nan
    overdamped: bool = False
    dominant_share: float | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        shape = np.asarray(self.shape, dtype=complex).reshape(-1)
        object.__setattr__(self, "shape", shape)
        if not math.isfinite(self.frequency_hz) or self.frequency_hz < 0:
            raise InputError(
                f"must be a finite frequency ≥ 0 Hz, got {self.frequency_hz!r}",
                field="frequency_hz",
            )
        if not math.isfinite(self.damping_ratio):
            raise InputError(f"must be finite, got {self.damping_ratio!r}", field="damping_ratio")
        if self.damped_frequency_hz is None or math.isnan(self.damped_frequency_hz):
            zeta = self.damping_ratio
            fd = (
                0.0
                if self.overdamped or zeta >= 1
                else self.frequency_hz * math.sqrt(max(0.0, 1 - zeta * zeta))
            )
            object.__setattr__(self, "damped_frequency_hz", fd)

    @property
    def pole(self) -> complex:
        """Continuous-time pole ``σ + jω_d`` in rad/s (the slower pole if overdamped)."""
        wn = 2 * math.pi * self.frequency_hz
        zeta = self.damping_ratio
        if self.overdamped or zeta >= 1:
            return complex(-wn * (zeta - math.sqrt(zeta * zeta - 1)), 0.0)
        return complex(-zeta * wn, wn * math.sqrt(1 - zeta * zeta))

    def normalized_shape(self) -> np.ndarray:
        """Return the shape scaled so that its largest-magnitude entry is real and 1.

        Returns
        -------
        numpy.ndarray
            Complex shape (dimensionless), one entry per coordinate; a copy of the shape
            unchanged when it is empty or all zero.
        """
        if self.shape.size == 0:
            return self.shape.copy()
        peak = self.shape[np.argmax(np.abs(self.shape))]
        if peak == 0:
            return self.shape.copy()
        return self.shape / peak

    def with_label(self, label: str) -> Mode:
        """Return a copy with another label.

        Parameters
        ----------
        label : str
            The new label, e.g. ``"carbody bounce"``.

        Returns
        -------
        Mode
            The same mode with ``label`` replaced.
        """
        return replace(self, label=label)


def mac_matrix(shapes_a: np.ndarray, shapes_b: np.ndarray | None = None) -> np.ndarray:
    """Modal assurance criterion between two sets of (complex) shapes.

    ``MAC_ij = |a_iᴴ b_j|² / ((a_iᴴ a_i)(b_jᴴ b_j))``

    Parameters
    ----------
    shapes_a : numpy.ndarray
        Shapes as columns, ``(n_coordinates, n_a)``; a 1-D array is one shape.
    shapes_b : numpy.ndarray, optional
        Shapes as columns, ``(n_coordinates, n_b)``; defaults to ``shapes_a`` (AutoMAC).

    Returns
    -------
    numpy.ndarray
        ``(n_a, n_b)`` matrix with entries in [0, 1]; 0 where a shape is all zero.
    """
    a = np.asarray(shapes_a, dtype=complex)
    a = a[:, None] if a.ndim == 1 else a
    b = a if shapes_b is None else np.asarray(shapes_b, dtype=complex)
    b = b[:, None] if b.ndim == 1 else b
    if a.shape[0] != b.shape[0]:
        raise InputError(
            f"shapes have {a.shape[0]} and {b.shape[0]} coordinates; MAC needs the same",
            field="shapes",
        )
    cross = np.abs(a.conj().T @ b) ** 2
    norms = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(norms > 0, cross / np.where(norms > 0, norms, 1.0), 0.0)
    return np.clip(out.real, 0.0, 1.0)


def modal_phase_collinearity(shape: np.ndarray) -> float:
    """Modal phase collinearity (MPC) of a complex shape, in [0, 1].

    1 for a real (normal) mode shape, 0 for a shape with circular phase scatter:
    ``MPC = ((λ1 - λ2) / (λ1 + λ2))²`` with λ the eigenvalues of the 2×2 matrix of
    products of the real and imaginary parts (invariant to the shape's complex scale).

    Parameters
    ----------
    shape : numpy.ndarray
        Complex mode shape, one entry per coordinate (any unit; flattened).

    Returns
    -------
    float
        MPC (dimensionless, 0–1); 0 for an all-zero shape.
    """
    phi = np.asarray(shape, dtype=complex).reshape(-1)
    re, im = phi.real, phi.imag
    covariance = np.array([[re @ re, re @ im], [re @ im, im @ im]])
    lam_small, lam_large = np.linalg.eigvalsh(covariance)
    total = lam_small + lam_large
    if total <= 0:
        return 0.0
    return float(((lam_large - lam_small) / total) ** 2)


def mean_phase_deviation(shape: np.ndarray) -> float:
    """Mean phase deviation (MPD) of a complex shape, in degrees.

    Magnitude-weighted mean deviation of the entries' phase from the best straight line
    through the shape in the complex plane (0° for a real shape).

    Parameters
    ----------
    shape : numpy.ndarray
        Complex mode shape, one entry per coordinate (any unit; flattened).

    Returns
    -------
    float
        MPD in degrees (0–90); 0 for an all-zero shape.
    """
    phi = np.asarray(shape, dtype=complex).reshape(-1)
    weights = np.abs(phi)
    if weights.sum() == 0:
        return 0.0
    pts = np.column_stack([phi.real, phi.imag])
    _, _, vt = np.linalg.svd(pts, full_matrices=False)
    direction = vt[0]
    line = complex(direction[0], direction[1])
    rotated = phi * np.conj(line) / abs(line)
    deviation = np.abs(np.arctan2(rotated.imag, rotated.real))
    deviation = np.minimum(deviation, np.pi - deviation)
    return float(np.degrees(np.sum(weights * deviation) / weights.sum()))


@dataclass(frozen=True, eq=False)
class ModeSet(Sequence[Mode]):
    """An ordered set of modes over common named coordinates.

    Parameters
    ----------
    modes : sequence of Mode
        The modes; kept in the given order (use :meth:`sorted` to order by frequency).
    coordinates : sequence of str
        Names of the shape entries (e.g. ``"carbody.bounce"`` or a sensor channel name).
    source : str
        What produced the set, e.g. ``"vehicle eigen analysis"``, ``"polymax"``.
    metadata : dict
        Free settings and context (JSON-serialisable), each key naming its unit.
    """

    modes: tuple[Mode, ...]
    coordinates: tuple[str, ...]
    source: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "modes", tuple(self.modes))
        object.__setattr__(self, "coordinates", tuple(str(c) for c in self.coordinates))
        n = len(self.coordinates)
        for index, mode in enumerate(self.modes):
            if mode.shape.size != n:
                raise InputError(
                    f"mode {index + 1} has {mode.shape.size} shape entries, "
                    f"expected {n} (one per coordinate)",
                    field="modes.shape",
                )

    # -- Sequence protocol -------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.modes)

    @overload
    def __getitem__(self, index: int) -> Mode: ...

    @overload
    def __getitem__(self, index: slice) -> ModeSet: ...

    def __getitem__(self, index: int | slice) -> Mode | ModeSet:
        if isinstance(index, slice):
            return replace(self, modes=self.modes[index])
        return self.modes[index]

    def __iter__(self) -> Iterator[Mode]:
        return iter(self.modes)

    # -- arrays ------------------------------------------------------------------------
    @property
    def frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies in Hz, shape ``(n_modes,)``."""
        return np.array([m.frequency_hz for m in self.modes], dtype=float)

    @property
    def damped_frequencies_hz(self) -> np.ndarray:
        """Damped natural frequencies in Hz (0 for overdamped modes)."""
        return np.array([m.damped_frequency_hz for m in self.modes], dtype=float)

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratios (dimensionless)."""
        return np.array([m.damping_ratio for m in self.modes], dtype=float)

    @property
    def labels(self) -> list[str]:
        """Mode labels."""
        return [m.label for m in self.modes]

    @property
    def shapes(self) -> np.ndarray:
        """Shapes as columns, complex array ``(n_coordinates, n_modes)``."""
        if not self.modes:
            return np.zeros((len(self.coordinates), 0), dtype=complex)
        return np.column_stack([m.shape for m in self.modes])

    def mac(self, other: ModeSet | None = None) -> np.ndarray:
        """Return the MAC matrix with another set over the common coordinates.

        Parameters
        ----------
        other : ModeSet, optional
            The set to compare with; None gives the AutoMAC of this set.

        Returns
        -------
        numpy.ndarray
            MAC values (dimensionless, 0–1), shape ``(len(self), len(other))``.

        Raises
        ------
        InputError
            The two sets share no coordinate name.
        """
        if other is None:
            return mac_matrix(self.shapes)
        common = [c for c in self.coordinates if c in set(other.coordinates)]
        if not common:
            raise InputError(
                "the two mode sets share no coordinate names; MAC needs common points",
                field="coordinates",
            )
        return mac_matrix(self.restrict(common).shapes, other.restrict(common).shapes)

    def restrict(self, coordinates: Iterable[str]) -> ModeSet:
        """Return the set with shapes restricted (and reordered) to ``coordinates``.

        Parameters
        ----------
        coordinates : iterable of str
            Coordinate names of this set, in the wanted order.

        Returns
        -------
        ModeSet
            The same modes with shapes over ``coordinates`` only.

        Raises
        ------
        InputError
            A name is not a coordinate of this set.
        """
        names = list(coordinates)
        index = {c: i for i, c in enumerate(self.coordinates)}
        missing = [c for c in names if c not in index]
        if missing:
            raise InputError(f"unknown coordinate(s) {missing}", field="coordinates")
        rows = [index[c] for c in names]
        modes = tuple(replace(m, shape=m.shape[rows]) for m in self.modes)
        return replace(self, modes=modes, coordinates=tuple(names))

    def sorted(self) -> ModeSet:
        """Return the set ordered by undamped natural frequency.

        Returns
        -------
        ModeSet
            The same modes, ascending in ``frequency_hz`` (stable for ties).
        """
        order = np.argsort(self.frequencies_hz, kind="stable")
        return replace(self, modes=tuple(self.modes[i] for i in order))

    # -- export ------------------------------------------------------------------------
    def to_dict(self, shape_layout: ShapeLayout = "mapping") -> dict[str, Any]:
        """Return the set as a JSON-serialisable dictionary.

        Parameters
        ----------
        shape_layout : {"mapping", "list"}
            ``"mapping"`` writes each shape as ``{coordinate: [re, im]}``; ``"list"``
            writes ``[[re, im], ...]`` in the order of ``coordinates``.

        Returns
        -------
        dict
            ``schema_version``, ``source``, ``coordinates``, ``metadata`` and ``modes``
            (per mode: ``label``, ``frequency_hz`` and ``damped_frequency_hz`` in Hz,
            ``damping_ratio``, ``overdamped``, the ``extra`` fields and ``shape``).
        """
        modes = []
        for mode in self.modes:
            pairs = [[float(v.real), float(v.imag)] for v in mode.shape]
            shape: Any = (
                dict(zip(self.coordinates, pairs, strict=True))
                if shape_layout == "mapping"
                else pairs
            )
            entry: dict[str, Any] = {
                "label": mode.label,
                "frequency_hz": float(mode.frequency_hz),
                "damped_frequency_hz": float(mode.damped_frequency_hz),
                "damping_ratio": float(mode.damping_ratio),
                "overdamped": bool(mode.overdamped),
            }
            if mode.dominant_share is not None:
                entry["dominant_share"] = float(mode.dominant_share)
            entry.update(_jsonable(dict(mode.extra)))
            entry["shape"] = shape
            modes.append(entry)
        return {
            "schema_version": SCHEMA_VERSION,
            "source": self.source,
            "coordinates": list(self.coordinates),
            "metadata": _jsonable(dict(self.metadata)),
            "modes": modes,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source_name: str | None = None) -> ModeSet:
        """Build a set from :meth:`to_dict` output (either shape layout).

        Parameters
        ----------
        data : mapping
            The parsed JSON document.
        source_name : str, optional
            File name used in error messages.
        """
        if not isinstance(data, Mapping):
            raise InputError("expected a JSON object with a 'modes' list", source=source_name)
        version = str(data.get("schema_version", SCHEMA_VERSION))
        if version.split(".")[0] != SCHEMA_VERSION.split(".")[0]:
            raise InputError(
                f"schema version {version} is not supported (expected {SCHEMA_VERSION})",
                source=source_name,
                field="schema_version",
            )
        if "modes" not in data or not isinstance(data["modes"], list):
            raise InputError("missing list 'modes'", source=source_name, field="modes")
        coordinates = data.get("coordinates") or data.get("channels")
        raw_modes = data["modes"]
        if coordinates is None:
            first = raw_modes[0].get("shape") if raw_modes else None
            coordinates = list(first) if isinstance(first, Mapping) else []
            if isinstance(first, list):
                coordinates = [f"c{i + 1}" for i in range(len(first))]
        modes = []
        known = {
            "label",
            "frequency_hz",
            "damped_frequency_hz",
            "damping_ratio",
            "overdamped",
            "dominant_share",
            "shape",
        }
        for index, entry in enumerate(raw_modes):
            where = f"modes[{index}]"
            try:
                frequency = float(entry["frequency_hz"])
            except (KeyError, TypeError, ValueError):
                raise InputError(
                    "expected a number 'frequency_hz'", source=source_name, field=where
                ) from None
            shape_raw = entry.get("shape", [])
            try:
                if isinstance(shape_raw, Mapping):
                    values = [complex(*shape_raw[c]) for c in coordinates]
                else:
                    values = [
                        complex(*v) if isinstance(v, list | tuple) else complex(v)
                        for v in shape_raw
                    ]
                if not shape_raw:
                    values = [0j] * len(coordinates)
            except (KeyError, TypeError, ValueError):
                raise InputError(
                    "shape must give [re, im] for every coordinate",
                    source=source_name,
                    field=f"{where}.shape",
                ) from None
            damping = entry.get("damping_ratio", 0.0)
            modes.append(
                Mode(
                    frequency_hz=frequency,
                    damping_ratio=float(0.0 if damping is None else damping),
                    shape=np.array(values, dtype=complex),
                    label=str(entry.get("label", "")),
                    damped_frequency_hz=_number_or_nan(entry.get("damped_frequency_hz")),
                    overdamped=bool(entry.get("overdamped", False)),
                    dominant_share=entry.get("dominant_share"),
                    extra={k: v for k, v in entry.items() if k not in known},
                )
            )
        return cls(
            modes=tuple(modes),
            coordinates=tuple(coordinates),
            source=str(data.get("source", "")),
            metadata=dict(data.get("metadata", {})),
        )

    def table_rows(self) -> list[dict[str, Any]]:
        """Return one flat row per mode (no shapes), for tables and CSV.

        Returns
        -------
        list of dict
            Per mode: ``mode`` (1-based), ``label``, ``frequency_hz`` and
            ``damped_frequency_hz`` (Hz), ``damping_ratio`` (fraction of critical),
            ``overdamped``, ``dominant_share`` where known, then the scalar ``extra`` fields.
        """
        rows = []
        for number, mode in enumerate(self.modes, start=1):
            row: dict[str, Any] = {
                "mode": number,
                "label": mode.label,
                "frequency_hz": mode.frequency_hz,
                "damped_frequency_hz": mode.damped_frequency_hz,
                "damping_ratio": mode.damping_ratio,
                "overdamped": mode.overdamped,
            }
            if mode.dominant_share is not None:
                row["dominant_share"] = mode.dominant_share
            for key, value in mode.extra.items():
                if np.isscalar(value):
                    row[key] = value
            rows.append(row)
        return rows

    def to_dataframe(self) -> Any:
        """Return the rows of :meth:`table_rows` as a :class:`pandas.DataFrame`.

        Columns: ``mode`` (1-based), ``label``, ``frequency_hz`` and ``damped_frequency_hz``
        (Hz), ``damping_ratio`` (fraction of critical), ``overdamped``, then the scalar
        ``extra`` fields. Requires pandas (``pip install 'railmodal[pandas]'``).

        Returns
        -------
        pandas.DataFrame
            One row per mode.

        Raises
        ------
        MissingDependencyError
            pandas is not installed.
        """
        from railmodal._optional import require

        pandas = require("pandas", "pandas", "ModeSet.to_dataframe")
        return pandas.DataFrame(self.table_rows())

    def to_csv(self, include_shapes: bool = True) -> str:
        """Return CSV text: one row per mode; shapes as ``<coordinate>_re`` / ``_im`` columns.

        Parameters
        ----------
        include_shapes : bool, optional
            Append the real and imaginary shape columns (default True).

        Returns
        -------
        str
            The CSV text, columns of :meth:`table_rows` first, with a header line.
        """
        rows = self.table_rows()
        if include_shapes:
            for row, mode in zip(rows, self.modes, strict=True):
                for name, value in zip(self.coordinates, mode.shape, strict=True):
                    row[f"{name}_re"] = float(value.real)
                    row[f"{name}_im"] = float(value.imag)
        return rows_to_csv(rows)


def rows_to_csv(rows: list[dict[str, Any]]) -> str:
    """Return CSV text of dict rows; the header is the union of the keys in first-seen order.

    Parameters
    ----------
    rows : list of dict
        The rows; a key missing from a row gives an empty cell.

    Returns
    -------
    str
        The CSV text with a header line and newline (LF) line ends.
    """
    header: list[str] = []
    for row in rows:
        header.extend(k for k in row if k not in header)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=header, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and tuples into JSON-serialisable Python objects."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return _jsonable(np.stack([value.real, value.imag], axis=-1).tolist())
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, complex):
        return [value.real, value.imag]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def jsonable(value: Any) -> Any:
    """Return ``value`` converted into JSON-serialisable Python objects.

    Parameters
    ----------
    value : object
        Mappings, lists, tuples, numpy arrays and scalars, complex numbers (nested).

    Returns
    -------
    object
        Mappings become dicts with string keys, sequences and arrays lists, complex values
        ``[re, im]``, numpy scalars Python numbers, and non-finite floats ``None``.
    """
    return _jsonable(value)
