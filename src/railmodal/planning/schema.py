"""The plan file (YAML or TOML): schema, validation and conversion to a
:class:`~railmodal.planning.plan.FrequencyPlan`.

This module validates a parsed plan and builds the plan from it and the mode sets it
names; it reads no file: :func:`railmodal.io.plan.load_plan_file` reads the plan and its
mode-set files. ``railmodal plan template`` prints a commented example
(:func:`railmodal.io.plan.template_text`); every key is described there.

Units are in the key names: ``speed_kmh`` (km/h), ``diameter_m`` (m), ``frequency_hz``
(Hz), ``wavelength_m``/``spacing_m`` (m); damping ratios and factors are dimensionless.
Relative ``modes_file`` paths are resolved against the plan file's folder (by the reader).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from railmodal import bounds
from railmodal.errors import InputError
from railmodal.modal import ModeSet
from railmodal.planning import excitations as exc
from railmodal.planning.criteria import (
    IsolationCriterion,
    band_criterion,
    builtin_criteria,
    resolve_criteria,
    transmissibility_criterion,
)
from railmodal.planning.plan import FrequencyPlan, PlanCase

__all__ = [
    "DEFAULT_CRITERIA",
    "PlanSpec",
    "build_plan",
    "parse_orders",
    "parse_range",
]

DEFAULT_CRITERIA: tuple[str, ...] = ("eq10", "eq11", "eq14")
"""Criteria applied to a component that lists none."""

_MAX_GRID = 1_000_000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")
    _no_bools = bounds.reject_bools()


def parse_orders(text: str | int | list[int], field: str = "orders") -> tuple[int, ...]:
    """Parse an order list: ``"1-5"``, ``"1,3,5-7"``, an integer or a list of integers.

    Parameters
    ----------
    text : str or int or list of int
        The orders (dimensionless harmonic numbers), as written in the plan or on the
        command line.
    field : str, optional
        Name used in error messages (default ``"orders"``).

    Returns
    -------
    tuple of int
        The orders, in the order given (ranges expanded), each ≥ 1.

    Raises
    ------
    InputError
        If the text is not such a list or an order is < 1.
    """
    if isinstance(text, bool):
        raise InputError(f"expected orders like '1-5' or [1, 2, 3], got {text!r}", field=field)
    if isinstance(text, int):
        items: list[int] = [text]
    elif isinstance(text, list | tuple):
        items = list(text)
        if not all(isinstance(k, int) and not isinstance(k, bool) for k in items):
            raise InputError(f"expected integer orders, got {list(text)!r}", field=field)
    else:
        items = []
        for part in str(text).replace(" ", "").split(","):
            match = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
            if not match:
                raise InputError(
                    f"expected orders like '1-5' or '1,3,5', got {text!r}", field=field
                )
            first = int(match.group(1))
            last = int(match.group(2) or first)
            if last < first:
                raise InputError(f"range {part!r} runs backwards", field=field)
            items.extend(range(first, last + 1))
    if not items or min(items) < 1:
        raise InputError(f"orders must be ≥ 1, got {text!r}", field=field)
    return tuple(items)


def parse_range(
    text: str,
    field: str,
    default_step: float,
    minimum: float,
    strictly_positive: bool = False,
    maximum: float = math.inf,
    unit: str = "",
) -> np.ndarray:
    """Parse ``"a"`` or ``"a:b"`` or ``"a:b:step"`` into a grid (both ends included).

    Parameters
    ----------
    text : str
        The specification (numbers in the unit of ``field``).
    field : str
        Name used in error messages (e.g. ``"--speed"``).
    default_step : float
        Step used when ``a:b`` gives none.
    minimum : float
        Smallest allowed value.
    strictly_positive : bool
        If True, values must be > ``minimum``.
    maximum : float
        Largest allowed value (physically plausible bound).
    unit : str
        Unit named in the message.

    Returns
    -------
    numpy.ndarray
        The grid values, in the unit of ``field``, from ``a`` to ``b`` inclusive.

    Raises
    ------
    InputError
        Not one to three finite numbers, or a value outside ``minimum``–``maximum``.
    """
    parts = str(text).split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(
            f"expected a number, 'start:stop' or 'start:stop:step', got {text!r}", field=field
        ) from None
    if len(values) > 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"expected 'start:stop[:step]', got {text!r}", field=field)
    if len(values) == 1:
        grid = np.array(values)
    else:
        start, stop = values[0], values[1]
        step = values[2] if len(values) == 3 else default_step
        grid = _grid(start, stop, step=step, count=None, field=field)
    bad = grid <= minimum if strictly_positive else grid < minimum
    if np.any(bad):
        op = ">" if strictly_positive else "≥"
        raise InputError(f"values must be {op} {minimum:g}, got {text!r}", field=field)
    if np.any(grid > maximum):
        raise InputError(
            f"expected values within {minimum:g}–{maximum:g} {unit}, got {text!r}".replace(
                "  ", " "
            ),
            field=field,
        )
    return grid


def _grid(start: float, stop: float, step: float | None, count: int | None, field: str):
    if stop < start:
        raise InputError(f"stop ({stop:g}) is below start ({start:g})", field=field)
    if count is not None:
        return np.linspace(start, stop, count)
    if step is None or not step > 0:
        raise InputError(f"step must be > 0, got {step!r}", field=field)
    n = math.floor((stop - start) / step + 1e-9) + 1
    if n > _MAX_GRID:
        raise InputError(f"{n} grid points is too many (at most {_MAX_GRID})", field=field)
    grid = start + step * np.arange(n)
    if stop - grid[-1] > 1e-9 * max(1.0, abs(stop)):
        grid = np.append(grid, stop)
    return grid


# -- schema ----------------------------------------------------------------------------
class RangeSpec(_Strict):
    """An inclusive grid ``start…stop`` by ``step`` or with ``count`` points.

    The unit is that of the key holding the grid (km/h for ``speed_kmh``, m for
    ``diameter_m``).

    Attributes
    ----------
    start : float
        First value, ≥ 0.
    stop : float
        Last value, ≥ 0 (included).
    step : float, optional
        Spacing, > 0; give it or ``count``, not both.
    count : int, optional
        Number of evenly spaced values, ≥ 1; give it or ``step``, not both.
    """

    start: float = Field(ge=0)
    stop: float = Field(ge=0)
    step: float | None = Field(default=None, gt=0)
    count: int | None = Field(default=None, ge=1, le=_MAX_GRID)

    @model_validator(mode="after")
    def _one_of(self) -> RangeSpec:
        if self.step is not None and self.count is not None:
            raise ValueError("give either step or count, not both")
        if self.stop < self.start:
            raise ValueError(f"stop ({self.stop:g}) is below start ({self.start:g})")
        return self


NonNegative = Annotated[float, Field(ge=0)]
Positive = Annotated[float, Field(gt=0)]
Orders = list[Annotated[int, Field(ge=1)]] | str | Annotated[int, Field(ge=1)]


class BandCriterionSpec(_Strict):
    """A criterion with explicit factors (``kind: band``).

    A mode is violated when ``lower_factor ≤ f / f_n ≤ upper_factor`` for an excitation
    frequency ``f`` and natural frequency ``f_n`` (both Hz).

    Attributes
    ----------
    kind : {"band"}
        The criterion type.
    lower_factor : float
        Lower end of the forbidden ratio band, 0 < factor < 1 (dimensionless).
    upper_factor : float
        Upper end of the forbidden ratio band, > 1 (dimensionless).
    modes : {"all", "first"}
        Check every mode, or only the lowest one.
    description : str
        Free text shown with the criterion.
    """

    kind: Literal["band"]
    lower_factor: float = Field(gt=0, lt=1)
    upper_factor: float = Field(gt=1)
    modes: Literal["all", "first"] = "all"
    description: str = ""


class TransmissibilityCriterionSpec(_Strict):
    """A criterion whose band comes from Eq. 13 (``kind: transmissibility``).

    Attributes
    ----------
    kind : {"transmissibility"}
        The criterion type.
    damping_low : float
        Lowest damping ratio considered, 0 < ζ < 1 (dimensionless, default 0.001).
    damping_high : float
        Highest damping ratio considered, 0 < ζ < 1 (dimensionless, default 0.05).
    threshold : float
        Transmissibility rise that defines the band edges, > 0 (dimensionless, default
        0.03).
    modes : {"all", "first"}
        Check every mode, or only the lowest one.
    """

    kind: Literal["transmissibility"]
    damping_low: float = Field(default=0.001, gt=0, lt=1)
    damping_high: float = Field(default=0.05, gt=0, lt=1)
    threshold: float = Field(default=0.03, gt=0)
    modes: Literal["all", "first"] = "all"


CriterionSpec = Annotated[
    BandCriterionSpec | TransmissibilityCriterionSpec, Field(discriminator="kind")
]


class _ExcitationBase(_Strict):
    name: str | None = None
    orders: Orders | None = None


class WheelPolygonSpec(_ExcitationBase):
    """Wheel polygon orders (Eq. 15); orders default to 1–20.

    Attributes
    ----------
    kind : {"wheel_polygon"}
        The excitation type.
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["wheel_polygon"]


class WheelRotationSpec(_ExcitationBase):
    """Wheel rotation harmonics.

    Attributes
    ----------
    kind : {"wheel_rotation"}
        The excitation type.
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["wheel_rotation"]


class MotorRotationSpec(_ExcitationBase):
    """Motor shaft rotation from the gear ratio.

    Attributes
    ----------
    kind : {"motor_rotation"}
        The excitation type.
    gear_ratio : float
        Motor speed / wheel speed, > 0 (dimensionless).
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["motor_rotation"]
    gear_ratio: Positive


class GearMeshSpec(_ExcitationBase):
    """Gear mesh from gear ratio and pinion tooth count.

    Attributes
    ----------
    kind : {"gear_mesh"}
        The excitation type.
    gear_ratio : float
        Motor speed / wheel speed, > 0 (dimensionless).
    pinion_teeth : int
        Teeth on the pinion (motor-side gear), ≥ 1.
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["gear_mesh"]
    gear_ratio: Positive
    pinion_teeth: int = Field(ge=1)


class RailCorrugationSpec(_ExcitationBase):
    """Rail corrugation of one wavelength.

    Attributes
    ----------
    kind : {"rail_corrugation"}
        The excitation type.
    wavelength_m : float
        Corrugation wavelength in m, > 0.
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["rail_corrugation"]
    wavelength_m: Positive


class SleeperPassingSpec(_ExcitationBase):
    """Sleeper passing.

    Attributes
    ----------
    kind : {"sleeper_passing"}
        The excitation type.
    spacing_m : float
        Sleeper spacing in m, > 0 (default 0.6).
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["sleeper_passing"]
    spacing_m: Positive = 0.6


class FixedSpec(_ExcitationBase):
    """A speed-independent source.

    Attributes
    ----------
    kind : {"fixed"}
        The excitation type.
    frequency_hz : float
        Its frequency in Hz, > 0.
    name : str, optional
        Name shown in results (default: derived from the kind).
    orders : str or int or list of int, optional
        Harmonic orders (dimensionless), parsed by :func:`parse_orders`.
    """

    kind: Literal["fixed"]
    frequency_hz: Positive


ExcitationSpec = Annotated[
    WheelPolygonSpec
    | WheelRotationSpec
    | MotorRotationSpec
    | GearMeshSpec
    | RailCorrugationSpec
    | SleeperPassingSpec
    | FixedSpec,
    Field(discriminator="kind"),
]


class ModeSpec(_Strict):
    """One mode listed in the plan.

    Attributes
    ----------
    frequency_hz : float
        Natural frequency in Hz, > 0.
    label : str
        Name shown in results, e.g. ``"frame torsion"``.
    """

    frequency_hz: Positive
    label: str = ""


class ConditionSpec(_Strict):
    """Modes of a component in one condition: listed (``modes``) or from a mode-set file.

    Attributes
    ----------
    name : str
        Name of the load condition, e.g. ``"AW0"``.
    modes : list of float or ModeSpec, optional
        The modes, as natural frequencies in Hz or :class:`ModeSpec`; give this or
        ``modes_file``.
    modes_file : str, optional
        A mode-set JSON file (relative to the plan file's folder); give this or ``modes``.
    max_modes : int, optional
        Keep only the lowest ``max_modes`` modes (after ``frequency_range_hz``), ≥ 1.
    frequency_range_hz : (float, float), optional
        Keep modes with ``lo ≤ f ≤ hi`` (Hz), e.g. to drop rigid-body modes.
    """

    name: str = ""
    modes: list[Positive | ModeSpec] | None = None
    modes_file: str | None = None
    max_modes: int | None = Field(default=None, ge=1)
    frequency_range_hz: tuple[NonNegative, Positive] | None = None

    @model_validator(mode="after")
    def _source(self) -> ConditionSpec:
        if (self.modes is None) == (self.modes_file is None):
            raise ValueError("give exactly one of 'modes' or 'modes_file'")
        if self.modes is not None and not self.modes:
            raise ValueError("'modes' is empty")
        return self


class ComponentSpec(_Strict):
    """A component: its criteria and its modes per condition.

    Give either ``conditions`` or the mode keys directly (one unnamed condition).

    Attributes
    ----------
    name : str
        Name of the component, e.g. ``"bogie frame"`` (not empty).
    criteria : list of str
        Names of the criteria that apply (built-in or defined in the plan); default
        :data:`DEFAULT_CRITERIA`.
    conditions : list of ConditionSpec, optional
        The modes per load condition.
    modes : list of float or ModeSpec, optional
        The modes, as natural frequencies in Hz or :class:`ModeSpec`; give this or
        ``modes_file``.
    modes_file : str, optional
        A mode-set JSON file (relative to the plan file's folder); give this or ``modes``.
    max_modes : int, optional
        Keep only the lowest ``max_modes`` modes (after ``frequency_range_hz``), ≥ 1.
    frequency_range_hz : (float, float), optional
        Keep modes with ``lo ≤ f ≤ hi`` (Hz), e.g. to drop rigid-body modes.
    """

    name: str = Field(min_length=1)
    criteria: list[str] = Field(default_factory=lambda: list(DEFAULT_CRITERIA), min_length=1)
    conditions: list[ConditionSpec] | None = None
    modes: list[Positive | ModeSpec] | None = None
    modes_file: str | None = None
    max_modes: int | None = Field(default=None, ge=1)
    frequency_range_hz: tuple[NonNegative, Positive] | None = None

    @model_validator(mode="after")
    def _shape(self) -> ComponentSpec:
        direct = self.modes is not None or self.modes_file is not None
        if self.conditions is not None and direct:
            raise ValueError("give either 'conditions' or 'modes'/'modes_file', not both")
        if self.conditions is None and not direct:
            raise ValueError("needs 'conditions' or 'modes'/'modes_file'")
        if self.conditions is not None and not self.conditions:
            raise ValueError("'conditions' is empty")
        return self

    def condition_specs(self) -> list[ConditionSpec]:
        """Return the conditions (one unnamed condition for the shorthand form).

        Returns
        -------
        list of ConditionSpec
            ``conditions`` as given, or one condition made of the component's own mode keys.
        """
        if self.conditions is not None:
            return self.conditions
        return [
            ConditionSpec(
                modes=self.modes,
                modes_file=self.modes_file,
                max_modes=self.max_modes,
                frequency_range_hz=self.frequency_range_hz,
            )
        ]


class PlanSpec(_Strict):
    """The whole plan file.

    Attributes
    ----------
    title : str
        Title shown in results.
    speed_kmh : RangeSpec or list of float or float
        Running speeds in km/h, ≥ 0.
    diameter_m : RangeSpec or list of float or float
        Wheel rolling diameters in m, > 0 (default 0.84).
    criteria : dict of str to criterion spec
        Criteria defined by the plan (:class:`BandCriterionSpec` or
        :class:`TransmissibilityCriterionSpec`), by name.
    excitations : list of excitation spec
        The excitation catalogue (at least one).
    components : list of ComponentSpec
        The components to check (at least one).
    """

    title: str = ""
    speed_kmh: RangeSpec | list[NonNegative] | NonNegative
    diameter_m: RangeSpec | list[Positive] | Positive = 0.84
    criteria: dict[str, CriterionSpec] = Field(default_factory=dict)
    excitations: list[ExcitationSpec] = Field(min_length=1)
    components: list[ComponentSpec] = Field(min_length=1)

    @field_validator("speed_kmh", "diameter_m", mode="before")
    @classmethod
    def _grid_input(cls, value, info):
        """Check a grid before the union is tried, so errors name the real problem."""
        positive = info.field_name == "diameter_m"
        unit = "m" if positive else "km/h"
        low, high = (0.3, 1.5) if positive else (0.0, 600.0)
        limit = f"within {low:g}–{high:g}"

        def bad(x) -> bool:
            return (
                isinstance(x, bool)
                or not isinstance(x, int | float)
                or not math.isfinite(x)
                or not low <= x <= high
            )

        if isinstance(value, dict):
            unknown = sorted(set(value) - {"start", "stop", "step", "count"})
            if unknown:
                raise ValueError(f"unknown key(s) {unknown} (expected start, stop, step|count)")
            for key in ("start", "stop"):
                if key not in value:
                    raise ValueError(f"'{key}' is missing (expected start, stop, step|count)")
                if bad(value[key]):
                    raise ValueError(f"{key} must be a number {limit} {unit}")
            if ("step" in value) == ("count" in value):
                raise ValueError("give exactly one of step or count")
            return value
        items = value if isinstance(value, list) else [value]
        if not items:
            raise ValueError("needs at least one value")
        for item in items:
            if bad(item):
                raise ValueError(
                    f"expected numbers {limit} {unit}, a list of them or "
                    "{start, stop, step|count}"
                )
        return value


# -- conversion ------------------------------------------------------------------------
def _axis(value, field: str) -> np.ndarray:
    if isinstance(value, RangeSpec):
        if value.step is None and value.count is None:
            raise InputError("give step or count", field=field)
        return _grid(value.start, value.stop, value.step, value.count, field)
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if values.size == 0:
        raise InputError("needs at least one value", field=field)
    return values


def _criteria(spec: PlanSpec, source: str) -> dict[str, IsolationCriterion]:
    defined = builtin_criteria()
    for name, item in spec.criteria.items():
        try:
            if isinstance(item, BandCriterionSpec):
                defined[name] = band_criterion(
                    name, item.lower_factor, item.upper_factor, item.modes, "user", item.description
                )
            else:
                defined[name] = transmissibility_criterion(
                    name, item.damping_low, item.damping_high, item.threshold, item.modes
                )
        except InputError as err:
            raise InputError(
                err.detail, source=source, field=f"criteria.{name}.{err.field or ''}".rstrip(".")
            ) from None
    return defined


def _excitation(item, index: int) -> exc.Excitation:
    where = f"excitations.{index}.orders"
    orders = None if item.orders is None else parse_orders(item.orders, where)
    kw: dict[str, Any] = {"orders": orders}
    if item.name:
        kw["name"] = item.name
    if item.kind == "wheel_polygon":
        return exc.wheel_polygon(**kw)
    if item.kind == "wheel_rotation":
        return exc.wheel_rotation(**kw)
    if item.kind == "motor_rotation":
        return exc.motor_rotation(item.gear_ratio, **kw)
    if item.kind == "gear_mesh":
        return exc.gear_mesh(item.gear_ratio, item.pinion_teeth, **kw)
    if item.kind == "rail_corrugation":
        return exc.rail_corrugation(item.wavelength_m, **kw)
    if item.kind == "sleeper_passing":
        return exc.sleeper_passing(item.spacing_m, **kw)
    return exc.fixed_frequency(item.frequency_hz, **kw)


def select_modes(
    modes: ModeSet,
    max_modes: int | None = None,
    frequency_range_hz: tuple[float, float] | None = None,
) -> tuple[np.ndarray, tuple[str, ...]]:
    """Return the frequencies (Hz) and labels of a mode set, sorted, optionally restricted.

    Parameters
    ----------
    modes : ModeSet
        Test or FE modes.
    max_modes : int, optional
        Keep only the lowest ``max_modes`` (after the frequency range).
    frequency_range_hz : (float, float), optional
        Keep modes with ``lo ≤ f ≤ hi`` (Hz), e.g. to drop rigid-body modes.

    Returns
    -------
    frequencies_hz : numpy.ndarray
        Natural frequencies in Hz, ascending.
    labels : tuple of str
        The matching mode labels.
    """
    freqs = modes.frequencies_hz
    labels = modes.labels
    order = np.argsort(freqs, kind="stable")
    freqs = freqs[order]
    labels = [labels[i] for i in order]
    if frequency_range_hz is not None:
        lo, hi = frequency_range_hz
        keep = (freqs >= lo) & (freqs <= hi)
        freqs = freqs[keep]
        labels = [lab for lab, k in zip(labels, keep, strict=True) if k]
    if max_modes is not None:
        freqs, labels = freqs[:max_modes], labels[:max_modes]
    return freqs, tuple(labels)


def build_plan(
    spec: PlanSpec, mode_sets: Mapping[str, ModeSet] | None = None, source: str = "plan"
) -> FrequencyPlan:
    """Turn a validated :class:`PlanSpec` into a :class:`FrequencyPlan`.

    Parameters
    ----------
    spec : PlanSpec
        Validated plan.
    mode_sets : mapping of str to ModeSet, optional
        The mode sets of the conditions that name a ``modes_file``, keyed by that name as
        written in the plan (:func:`railmodal.io.plan.load_plan_file` reads them).
    source : str
        Name of the plan (file) used in error messages.

    Returns
    -------
    FrequencyPlan
        The plan: speed and diameter grids, excitations and one case per component and
        condition.

    Raises
    ------
    InputError
        Unknown criterion, a ``modes_file`` without its mode set, empty mode selection, bad
        grid.
    """
    mode_sets = {} if mode_sets is None else mode_sets
    try:
        speeds = _axis(spec.speed_kmh, "speed_kmh")
        diameters = _axis(spec.diameter_m, "diameter_m")
        defined = _criteria(spec, source)
        excitation_list = [_excitation(item, i) for i, item in enumerate(spec.excitations)]
    except InputError as err:
        if err.source:
            raise
        raise InputError(err.detail, source=source, field=err.field) from None
    cases = []
    for ci, comp in enumerate(spec.components):
        try:
            criteria = resolve_criteria(comp.criteria, defined, f"components.{ci}.criteria")
        except InputError as err:
            raise InputError(err.detail, source=source, field=err.field) from None
        for ki, cond in enumerate(comp.condition_specs()):
            where = (
                f"components.{ci}.conditions.{ki}"
                if comp.conditions is not None
                else f"components.{ci}"
            )
            if cond.modes_file is not None:
                try:
                    modeset = mode_sets[cond.modes_file]
                except KeyError:
                    raise InputError(
                        f"mode file {cond.modes_file!r} was not read",
                        source=source,
                        field=f"{where}.modes_file",
                    ) from None
                except InputError as err:  # a reader's error without a source: name the plan
                    if err.source:
                        raise
                    raise InputError(
                        err.detail, source=source, field=f"{where}.modes_file"
                    ) from None
                freqs, labels = select_modes(modeset, cond.max_modes, cond.frequency_range_hz)
                origin = str(cond.modes_file)
            else:
                # the model validator requires exactly one of modes and modes_file
                assert cond.modes is not None
                freqs = np.array(
                    [m if isinstance(m, float | int) else m.frequency_hz for m in cond.modes],
                    dtype=float,
                )
                labels = tuple("" if isinstance(m, float | int) else m.label for m in cond.modes)
                keep = np.ones(freqs.size, bool)
                if cond.frequency_range_hz is not None:
                    lo, hi = cond.frequency_range_hz
                    keep = (freqs >= lo) & (freqs <= hi)
                freqs = freqs[keep]
                labels = tuple(lab for lab, k in zip(labels, keep, strict=True) if k)
                order = np.argsort(freqs, kind="stable")
                freqs, labels = freqs[order], tuple(labels[i] for i in order)
                if cond.max_modes is not None:
                    freqs, labels = freqs[: cond.max_modes], labels[: cond.max_modes]
                origin = "plan"
            if freqs.size == 0:
                raise InputError(
                    "no mode left after the frequency range / max_modes selection",
                    source=source,
                    field=where,
                )
            try:
                cases.append(PlanCase(comp.name, cond.name, freqs, criteria, labels, origin))
            except InputError as err:
                raise InputError(err.detail, source=source, field=where) from None
    try:
        return FrequencyPlan(tuple(excitation_list), tuple(cases), speeds, diameters, spec.title)
    except InputError as err:
        raise InputError(err.detail, source=source, field=err.field) from None
