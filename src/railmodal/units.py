"""Physical units of recorded channels: parsing, canonical spelling and conversion.

Test labs spell the same unit many ways (``m/s2``, ``m/s²``, ``m/s^2``, ``m s^-2``,
``m/s/s``). :func:`parse_unit` maps each spelling to one :class:`Unit` with a canonical
symbol, the physical quantity it measures and the factor to the SI unit of that quantity,
so that ``value_SI = value · unit.si_factor``. Standard gravity is
``g = 9.80665 m/s²`` exactly (CGPM 1901), so ``1 g = 9.80665 m/s²`` and
``1 mm/s² = 0.001 m/s²``. Only multiplicative units are supported (no °C/°F offsets).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError

STANDARD_GRAVITY_M_PER_S2 = 9.80665
"""Standard acceleration of gravity g₀ in m/s² (exact by definition)."""


@dataclass(frozen=True)
class Unit:
    """A recognised physical unit.

    Parameters
    ----------
    symbol : str
        Canonical spelling, e.g. ``"m/s^2"``, ``"g"``, ``"mm/s"``.
    quantity : str
        Measured quantity: ``"acceleration"``, ``"velocity"``, ``"displacement"``,
        ``"force"``, ``"pressure"``, ``"voltage"``, ``"strain"``, ``"angle"``,
        ``"angular velocity"``, ``"angular acceleration"``, ``"time"``, ``"frequency"``,
        ``"dimensionless"``.
    si_factor : float
        Multiply a value in this unit by ``si_factor`` to get the SI unit of the quantity.
    si_symbol : str
        Canonical symbol of that SI unit.
    """

    symbol: str
    quantity: str
    si_factor: float
    si_symbol: str


_SI = {
    "acceleration": "m/s^2",
    "velocity": "m/s",
    "displacement": "m",
    "force": "N",
    "pressure": "Pa",
    "voltage": "V",
    "strain": "m/m",
    "angle": "rad",
    "angular velocity": "rad/s",
    "angular acceleration": "rad/s^2",
    "time": "s",
    "frequency": "Hz",
    "dimensionless": "1",
}

# canonical symbol -> (quantity, factor to SI)
_TABLE: dict[str, tuple[str, float]] = {
    "m/s^2": ("acceleration", 1.0),
    "mm/s^2": ("acceleration", 1e-3),
    "cm/s^2": ("acceleration", 1e-2),
    "um/s^2": ("acceleration", 1e-6),
    "g": ("acceleration", STANDARD_GRAVITY_M_PER_S2),
    "mg": ("acceleration", 1e-3 * STANDARD_GRAVITY_M_PER_S2),
    "ug": ("acceleration", 1e-6 * STANDARD_GRAVITY_M_PER_S2),
    "in/s^2": ("acceleration", 0.0254),
    "ft/s^2": ("acceleration", 0.3048),
    "m/s": ("velocity", 1.0),
    "mm/s": ("velocity", 1e-3),
    "cm/s": ("velocity", 1e-2),
    "um/s": ("velocity", 1e-6),
    "km/h": ("velocity", 1 / 3.6),
    "in/s": ("velocity", 0.0254),
    "m": ("displacement", 1.0),
    "mm": ("displacement", 1e-3),
    "cm": ("displacement", 1e-2),
    "um": ("displacement", 1e-6),
    "in": ("displacement", 0.0254),
    "N": ("force", 1.0),
    "kN": ("force", 1e3),
    "lbf": ("force", 4.4482216152605),
    "Pa": ("pressure", 1.0),
    "kPa": ("pressure", 1e3),
    "MPa": ("pressure", 1e6),
    "bar": ("pressure", 1e5),
    "V": ("voltage", 1.0),
    "mV": ("voltage", 1e-3),
    "uV": ("voltage", 1e-6),
    "m/m": ("strain", 1.0),
    "um/m": ("strain", 1e-6),
    "rad": ("angle", 1.0),
    "deg": ("angle", np.pi / 180),
    "rad/s": ("angular velocity", 1.0),
    "deg/s": ("angular velocity", np.pi / 180),
    "rad/s^2": ("angular acceleration", 1.0),
    "deg/s^2": ("angular acceleration", np.pi / 180),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "Hz": ("frequency", 1.0),
    "1": ("dimensionless", 1.0),
}

# Normalised spelling (see _normalise) -> canonical symbol, for spellings that differ.
_ALIASES: dict[str, str] = {
    "m/s2": "m/s^2",
    "m/s/s": "m/s^2",
    "ms^-2": "m/s^2",
    "ms-2": "m/s^2",
    "m*s^-2": "m/s^2",
    "m.s^-2": "m/s^2",
    "mps2": "m/s^2",
    "mm/s2": "mm/s^2",
    "mms^-2": "mm/s^2",
    "mm/s/s": "mm/s^2",
    "cm/s2": "cm/s^2",
    "gal": "cm/s^2",
    "um/s2": "um/s^2",
    "g0": "g",
    "gn": "g",
    "gs": "g",
    "in/s2": "in/s^2",
    "ft/s2": "ft/s^2",
    "ms^-1": "m/s",
    "ms-1": "m/s",
    "m*s^-1": "m/s",
    "mms^-1": "mm/s",
    "kmh": "km/h",
    "kph": "km/h",
    "ips": "in/s",
    "micron": "um",
    "microns": "um",
    "newton": "N",
    "pascal": "Pa",
    "volt": "V",
    "volts": "V",
    "ustrain": "um/m",
    "microstrain": "um/m",
    "ue": "um/m",
    "strain": "m/m",
    "degree": "deg",
    "degrees": "deg",
    "°": "deg",
    "°/s": "deg/s",
    "°/s^2": "deg/s^2",
    "rad/s2": "rad/s^2",
    "deg/s2": "deg/s^2",
    "sec": "s",
    "hz": "Hz",
    "-": "1",
    "none": "1",
    "dimensionless": "1",
    "unitless": "1",
    "ratio": "1",
}

# Case-folded lookup. For channel units "G" means standard gravity in lab exports.
_CASE_FOLD_SAFE = {k.lower(): k for k in _TABLE}


def _normalise(text: str) -> str:
    s = text.strip()
    for bracket in ("[]", "()", "{}"):
        if len(s) >= 2 and s[0] == bracket[0] and s[-1] == bracket[1]:
            s = s[1:-1].strip()
    s = (
        s.replace("²", "^2")
        .replace("³", "^3")
        .replace("⁻", "^-")
        .replace("µ", "u")  # micro sign
        .replace("μ", "u")  # Greek mu
        .replace("**", "^")
        .replace("·", "*")
        .replace(" ", "")
    )
    s = re.sub(r"\^\+?(\d)", r"^\1", s)
    return s


def parse_unit(text: str | None) -> Unit | None:
    """Recognise a unit spelling.

    Parameters
    ----------
    text : str or None
        Unit as written in a file, e.g. ``"m/s2"``, ``"m/s²"``, ``"[g]"``, ``"mm/s^2"``.

    Returns
    -------
    Unit or None
        The unit, or ``None`` when the text is empty or not recognised.

    Examples
    --------
    >>> parse_unit("m/s²").symbol
    'm/s^2'
    >>> parse_unit("G").si_factor
    9.80665
    """
    if text is None:
        return None
    s = _normalise(str(text))
    if not s:
        return None
    symbol = None
    if s in _TABLE:
        symbol = s
    elif s in _ALIASES:
        symbol = _ALIASES[s]
    elif s.lower() in _ALIASES:
        symbol = _ALIASES[s.lower()]
    elif s.lower() in _CASE_FOLD_SAFE:
        # upper-case exports: "MM/S^2", "G", "M/S2" (no unit here differs only by case)
        symbol = _CASE_FOLD_SAFE[s.lower()]
    if symbol is None:
        return None
    quantity, factor = _TABLE[symbol]
    return Unit(symbol=symbol, quantity=quantity, si_factor=factor, si_symbol=_SI[quantity])


def canonical_unit(text: str | None) -> str:
    """Return the canonical spelling of a unit.

    Parameters
    ----------
    text : str or None
        A unit as written in a file (``"m/s^2"``, ``"g"``, ...).

    Returns
    -------
    str
        The canonical symbol if :func:`parse_unit` recognises ``text``, else ``text``
        stripped (``""`` for None).
    """
    unit = parse_unit(text)
    if unit is not None:
        return unit.symbol
    return "" if text is None else str(text).strip()


def conversion_factor(from_unit: str, to_unit: str) -> float:
    """Factor ``k`` with ``value_in_to_unit = k · value_in_from_unit``.

    Parameters
    ----------
    from_unit, to_unit : str
        Unit spellings understood by :func:`parse_unit`.

    Returns
    -------
    float
        The multiplicative factor (dimensionless).

    Raises
    ------
    InputError
        If a unit is not recognised or the two measure different quantities.

    Examples
    --------
    >>> conversion_factor("g", "m/s^2")
    9.80665
    >>> conversion_factor("mm/s^2", "m/s^2")
    0.001
    """
    source = parse_unit(from_unit)
    target = parse_unit(to_unit)
    if source is None:
        raise InputError(f"unknown unit {from_unit!r}", field="unit")
    if target is None:
        raise InputError(f"unknown unit {to_unit!r}", field="unit")
    if source.quantity != target.quantity:
        raise InputError(
            f"cannot convert {source.symbol} ({source.quantity}) to "
            f"{target.symbol} ({target.quantity})",
            field="unit",
        )
    if source.symbol == target.symbol:
        return 1.0
    return source.si_factor / target.si_factor


def convert(values: np.ndarray, from_unit: str, to_unit: str) -> np.ndarray:
    """Convert ``values`` from ``from_unit`` to ``to_unit``.

    Parameters
    ----------
    values : numpy.ndarray
        Values in ``from_unit``.
    from_unit, to_unit : str
        Unit spellings understood by :func:`parse_unit`, of the same quantity.

    Returns
    -------
    numpy.ndarray
        A new array in ``to_unit``; a float dtype is kept.

    Raises
    ------
    InputError
        If a unit is not recognised or the two measure different quantities.
    """
    factor = conversion_factor(from_unit, to_unit)
    array = np.asarray(values)
    if factor == 1.0:
        return array.copy()
    if array.dtype.kind == "f":
        return array * array.dtype.type(factor)
    return array * factor
