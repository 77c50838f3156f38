"""Test–FE correlation: pair measured and computed modes, deviations, MAC, AutoMAC, CoMAC.

Pairing
-------
- ``"mac"``: on the coordinates the two sets share (by name), maximise
  ``Σ MAC − frequency_weight · Σ |ln(f_FE / f_test)|`` over one-to-one pairings
  (Hungarian algorithm); pairs with ``MAC < min_mac`` are not made.
- ``"frequency"``: minimise ``Σ |ln(f_FE / f_test)|`` — for sorted sets this keeps the
  frequency order — when there are no shapes on common points (e.g. a table of FE
  frequencies such as the bogie-frame paper's Table 4).
- ``"label"``: pair modes whose labels are equal (ignoring case and surrounding blanks),
  e.g. the mode-shape descriptions a test report and an FE report both give ("frame
  torsion"); within equal labels, by frequency. Modes without a match stay unpaired.
- ``"auto"``: ``"mac"`` if the sets share at least two coordinates and every mode has a
  non-zero shape on them; else ``"label"`` if at least one label occurs in both sets;
  else ``"frequency"`` — but only when a set has no shapes (a frequency table): two sets
  that both carry shapes on points they do not share are refused.

``max_deviation_percent`` removes pairs further apart than that in frequency.

Conventions
-----------
Deviation is signed and relative to the test frequency:
``deviation_percent = 100 · (f_FE − f_test) / f_test`` (positive: the model is stiffer).
``MAC_ij`` between test mode i and FE mode j is computed on the common coordinates with
:func:`railmodal.modal.mac_matrix`. CoMAC of coordinate k over the paired modes r (each
shape first scaled to unit norm on the common coordinates; Lieven & Ewins, 1988)::

    CoMAC_k = (Σ_r |φ_test,kr| |φ_FE,kr|)² / (Σ_r |φ_test,kr|² · Σ_r |φ_FE,kr|²)

1 where the coordinate moves alike in all pairs; low values point at a bad sensor, a
wrong direction or sign convention, or a modelling error local to that point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.optimize import linear_sum_assignment

from railmodal.errors import InputError
from railmodal.modal import ModeSet, mac_matrix

__all__ = ["Correlation", "ModePair", "comac", "correlate_modes", "frequency_deviation_percent"]

PairingMethod = Literal["auto", "mac", "label", "frequency"]
_FORBIDDEN = 1e6


def frequency_deviation_percent(test_hz, fe_hz) -> np.ndarray:
    """Return the signed deviation ``100 · (f_FE − f_test) / f_test``, element-wise.

    Parameters
    ----------
    test_hz : array_like
        Test (reference) frequencies in Hz.
    fe_hz : array_like
        FE frequencies in Hz, broadcastable against ``test_hz``.

    Returns
    -------
    numpy.ndarray
        Deviation in %.
    """
    test = np.asarray(test_hz, dtype=float)
    return 100.0 * (np.asarray(fe_hz, dtype=float) - test) / test


def comac(test_shapes: np.ndarray, fe_shapes: np.ndarray) -> np.ndarray:
    """Coordinate modal assurance criterion of paired shapes.

    Parameters
    ----------
    test_shapes, fe_shapes : numpy.ndarray
        Paired shapes as columns, ``(n_coordinates, n_pairs)`` (complex or real, any
        scaling: each column is scaled to unit norm first).

    Returns
    -------
    numpy.ndarray
        CoMAC per coordinate, ``(n_coordinates,)``, in [0, 1]; 0 where a coordinate does
        not move in either set.
    """
    a = np.asarray(test_shapes, dtype=complex)
    b = np.asarray(fe_shapes, dtype=complex)
    if a.shape != b.shape:
        raise InputError(f"paired shapes have shapes {a.shape} and {b.shape}", field="shapes")
    a = a / np.where((n := np.linalg.norm(a, axis=0)) > 0, n, 1.0)
    b = b / np.where((n := np.linalg.norm(b, axis=0)) > 0, n, 1.0)
    num = np.sum(np.abs(a) * np.abs(b), axis=1) ** 2
    den = np.sum(np.abs(a) ** 2, axis=1) * np.sum(np.abs(b) ** 2, axis=1)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


@dataclass(frozen=True)
class ModePair:
    """One test mode paired with one FE mode.

    Attributes
    ----------
    test_index, fe_index : int
        0-based indices into the test and FE mode sets (in their given order).
    test_frequency_hz, fe_frequency_hz : float
        Undamped natural frequencies (Hz).
    deviation_percent : float
        ``100 · (f_FE − f_test) / f_test`` (%).
    mac : float or None
        MAC on the common coordinates (None without shapes).
    test_label, fe_label : str
        Mode labels.
    """

    test_index: int
    fe_index: int
    test_frequency_hz: float
    fe_frequency_hz: float
    deviation_percent: float
    mac: float | None
    test_label: str = ""
    fe_label: str = ""


@dataclass(frozen=True, eq=False)
class Correlation:
    """Result of :func:`correlate_modes`.

    Attributes
    ----------
    pairs : tuple of ModePair
        Pairs in ascending test frequency.
    method : {"mac", "label", "frequency"}
        Pairing actually used.
    common_coordinates : tuple of str
        Coordinates shared by both sets (in the test set's order).
    mac : numpy.ndarray or None
        MAC matrix ``(n_test, n_fe)`` on the common coordinates.
    automac_test, automac_fe : numpy.ndarray or None
        AutoMAC of each set on the common coordinates.
    comac : numpy.ndarray or None
        CoMAC per common coordinate over the pairs.
    unpaired_test, unpaired_fe : tuple of int
        Indices left without a partner.
    mean_abs_deviation_percent, max_abs_deviation_percent : float
        Mean and maximum of ``|deviation_percent|`` over the pairs (%; NaN if none).
    """

    pairs: tuple[ModePair, ...]
    method: str
    common_coordinates: tuple[str, ...]
    mac: np.ndarray | None
    automac_test: np.ndarray | None
    automac_fe: np.ndarray | None
    comac: np.ndarray | None
    unpaired_test: tuple[int, ...]
    unpaired_fe: tuple[int, ...]
    mean_abs_deviation_percent: float
    max_abs_deviation_percent: float

    def table_rows(self) -> list[dict[str, Any]]:
        """Return one flat row per pair.

        Returns
        -------
        list of dict
            Mode numbers (1-based), labels, frequencies (Hz), deviation (%) and MAC.
        """
        return [
            {
                "test_mode": p.test_index + 1,
                "test_label": p.test_label,
                "f_test_hz": p.test_frequency_hz,
                "fe_mode": p.fe_index + 1,
                "fe_label": p.fe_label,
                "f_fe_hz": p.fe_frequency_hz,
                "deviation_percent": p.deviation_percent,
                "mac": p.mac,
            }
            for p in self.pairs
        ]

    def to_dict(self) -> dict[str, Any]:
        """Return the result as a JSON-serialisable document.

        Returns
        -------
        dict
            ``kind``, ``schema_version``, method, pairs, deviation summary (%), unpaired
            modes (1-based), common coordinates and the MAC, AutoMAC and CoMAC values
            (rounded to 6 digits).
        """

        def matrix(m):
            return None if m is None else np.round(m, 6).tolist()

        return {
            "kind": "railmodal.correlation",
            "schema_version": "1.0",
            "method": self.method,
            "pairs": self.table_rows(),
            "mean_abs_deviation_percent": self.mean_abs_deviation_percent,
            "max_abs_deviation_percent": self.max_abs_deviation_percent,
            "unpaired_test_modes": [i + 1 for i in self.unpaired_test],
            "unpaired_fe_modes": [i + 1 for i in self.unpaired_fe],
            "common_coordinates": list(self.common_coordinates),
            "mac": matrix(self.mac),
            "automac_test": matrix(self.automac_test),
            "automac_fe": matrix(self.automac_fe),
            "comac": None
            if self.comac is None
            else dict(zip(self.common_coordinates, np.round(self.comac, 6).tolist(), strict=True)),
        }


def _has_shapes(modes: ModeSet) -> bool:
    shapes = modes.shapes
    return shapes.size > 0 and bool(np.all(np.any(np.abs(shapes) > 0, axis=0)))


def _names(names: tuple[str, ...], shown: int = 4) -> str:
    head = ", ".join(names[:shown])
    return head + (f", … ({len(names)} in all)" if len(names) > shown else "")


def correlate_modes(
    test: ModeSet,
    fe: ModeSet,
    method: PairingMethod = "auto",
    min_mac: float = 0.5,
    max_deviation_percent: float | None = None,
    frequency_weight: float = 1.0,
) -> Correlation:
    """Pair test and FE modes and compute deviations, MAC, AutoMAC and CoMAC.

    Parameters
    ----------
    test : ModeSet
        Measured (e.g. OMA) modes.
    fe : ModeSet
        Computed modes (free or constrained FE model).
    method : {"auto", "mac", "label", "frequency"}
        Pairing rule (see the module notes).
    min_mac : float
        Smallest MAC accepted for a pair with ``method="mac"`` (dimensionless, 0–1).
    max_deviation_percent : float, optional
        Largest ``|deviation|`` (%) accepted for a pair.
    frequency_weight : float
        Weight of ``|ln(f_FE/f_test)|`` against MAC in MAC pairing (dimensionless, ≥ 0).

    Returns
    -------
    Correlation
        The pairs, their deviations and the MAC, AutoMAC and CoMAC matrices.

    Raises
    ------
    InputError
        Empty sets, non-positive frequencies, ``method="mac"`` without common shapes, or
        out-of-range parameters.
    """
    if method not in ("auto", "mac", "label", "frequency"):
        raise InputError(f"must be auto, mac, label or frequency, got {method!r}", field="method")
    if not 0 <= min_mac <= 1:
        raise InputError(f"must be between 0 and 1, got {min_mac!r}", field="min_mac")
    if frequency_weight < 0:
        raise InputError(f"must be ≥ 0, got {frequency_weight!r}", field="frequency_weight")
    for name, modes in (("test", test), ("fe", fe)):
        if len(modes) == 0:
            raise InputError("mode set is empty", field=name)
        if np.any(modes.frequencies_hz <= 0):
            raise InputError("frequencies must be > 0 Hz (drop rigid-body modes first)", field=name)
    fe_names = set(fe.coordinates)
    common = tuple(c for c in test.coordinates if c in fe_names)
    # The shapes of both sets on their common coordinates, where both have shapes there.
    common_shapes: tuple[np.ndarray, np.ndarray] | None = None
    if len(common) >= 2:
        test_c, fe_c = test.restrict(common), fe.restrict(common)
        if _has_shapes(test_c) and _has_shapes(fe_c):
            common_shapes = (test_c.shapes, fe_c.shapes)
    shapes_ok = common_shapes is not None
    if method == "mac" and not shapes_ok:
        raise InputError(
            "MAC pairing needs shapes on at least two coordinates common to both sets "
            f"(common: {len(common)})",
            field="method",
        )
    test_labels = np.array([m.label.strip().lower() for m in test], dtype=object)
    fe_labels = np.array([m.label.strip().lower() for m in fe], dtype=object)
    same_label = (test_labels[:, None] == fe_labels[None, :]) & (test_labels[:, None] != "")
    if method == "label" and not same_label.any():
        raise InputError(
            "label pairing needs at least one label present in both sets", field="method"
        )
    if (
        method == "auto"
        and not shapes_ok
        and not same_label.any()
        and _has_shapes(test)
        and _has_shapes(fe)
    ):
        # Both sets carry shapes, yet on different points: pairing by frequency alone
        # would cross modes (as `oma compare` does, refuse rather than guess).
        raise InputError(
            f"the two mode sets have shapes but share {len(common)} coordinate(s) "
            f"(test: {_names(test.coordinates)}; FE: {_names(fe.coordinates)}); MAC needs "
            "at least two common names. Rename the coordinates to match, or pass "
            "--method frequency to pair by frequency alone",
            field="method",
        )
    if method == "auto":
        used = "mac" if shapes_ok else ("label" if same_label.any() else "frequency")
    else:
        used = method

    f_test, f_fe = test.frequencies_hz, fe.frequencies_hz
    log_gap = np.abs(np.log(f_fe[None, :] / f_test[:, None]))
    mac = None if common_shapes is None else mac_matrix(*common_shapes)
    allowed: np.ndarray
    if used == "mac":
        assert mac is not None  # used == "mac" only when shapes_ok
        cost = (1.0 - mac) + frequency_weight * log_gap
        allowed = mac >= min_mac
    elif used == "label":
        cost = log_gap.copy()
        allowed = same_label
    else:
        cost = log_gap.copy()
        allowed = np.ones_like(cost, dtype=bool)
    if max_deviation_percent is not None:
        dev = np.abs(frequency_deviation_percent(f_test[:, None], f_fe[None, :]))
        allowed &= dev <= max_deviation_percent
    cost = np.where(allowed, cost, _FORBIDDEN)
    rows, cols = linear_sum_assignment(cost)
    keep = allowed[rows, cols]
    rows, cols = rows[keep], cols[keep]
    order = np.argsort(f_test[rows], kind="stable")
    rows, cols = rows[order], cols[order]

    pairs = tuple(
        ModePair(
            test_index=int(i),
            fe_index=int(j),
            test_frequency_hz=float(f_test[i]),
            fe_frequency_hz=float(f_fe[j]),
            deviation_percent=float(frequency_deviation_percent(f_test[i], f_fe[j])),
            mac=None if mac is None else float(mac[i, j]),
            test_label=test[int(i)].label,
            fe_label=fe[int(j)].label,
        )
        for i, j in zip(rows, cols, strict=True)
    )
    deviations = np.abs([p.deviation_percent for p in pairs])
    co = None
    if common_shapes is not None and pairs:
        co = comac(common_shapes[0][:, rows], common_shapes[1][:, cols])
    return Correlation(
        pairs=pairs,
        method=used,
        common_coordinates=common,
        mac=mac,
        automac_test=None if common_shapes is None else mac_matrix(common_shapes[0]),
        automac_fe=None if common_shapes is None else mac_matrix(common_shapes[1]),
        comac=co,
        unpaired_test=tuple(sorted(set(range(len(test))) - set(rows.tolist()))),
        unpaired_fe=tuple(sorted(set(range(len(fe))) - set(cols.tolist()))),
        mean_abs_deviation_percent=float(deviations.mean()) if pairs else float("nan"),
        max_abs_deviation_percent=float(deviations.max()) if pairs else float("nan"),
    )
