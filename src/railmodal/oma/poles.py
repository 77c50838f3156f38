"""Poles of a model-order sweep: the common output of PolyMAX and SSI-cov.

A pole is a continuous-time eigenvalue ``s = σ + jω_d`` (rad/s, ``σ < 0`` for a decaying
mode) with positive imaginary part (the conjugate is implied). Each pole carries its model
order, a participation vector (one entry per reference channel; PolyMAX only, empty for SSI)
and a quick mode shape over all output channels (for MPC/MPD and the shape distance used by
stabilization and clustering; final shapes come from :mod:`railmodal.oma.shapes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


class ContinuousPoles:
    """Frequencies and damping ratios of an object's continuous ``poles`` (rad/s)."""

    poles: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies ``|s| / 2π`` in Hz."""
        return np.abs(self.poles) / (2 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratios ``−Re s / |s|`` (dimensionless)."""
        return -self.poles.real / np.abs(self.poles)


@dataclass(frozen=True)
class PoleSet(ContinuousPoles):
    """All poles of all model orders, stored as flat arrays.

    Parameters
    ----------
    orders : numpy.ndarray
        Model order of each pole, ``(n_poles,)`` int.
    poles : numpy.ndarray
        Continuous poles in rad/s, ``(n_poles,)`` complex, ``Im > 0``, corrected for the
        exponential window.
    participation : numpy.ndarray
        Participation vectors ``(n_poles, n_references)`` complex (unit norm); ``(n_poles, 0)``
        when the method has none.
    shapes : numpy.ndarray
        Quick mode shapes ``(n_poles, n_channels)`` complex (unit norm).
    method : str
        ``"polymax"`` or ``"ssi-cov"``.
    metadata : dict
        Method settings (units in the key names).
    """

    orders: np.ndarray
    poles: np.ndarray
    participation: np.ndarray
    shapes: np.ndarray
    method: str
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def max_order(self) -> int:
        """Highest model order present."""
        return int(self.orders.max()) if self.orders.size else 0

    def subset(self, keep: np.ndarray) -> PoleSet:
        """Return the poles selected by a boolean mask or an index array.

        Parameters
        ----------
        keep : numpy.ndarray
            Boolean mask ``(n_poles,)`` or integer indices of the poles to keep.

        Returns
        -------
        PoleSet
            The selected poles with their orders, participation and shapes, same method
            and a copy of the metadata.
        """
        return PoleSet(
            self.orders[keep],
            self.poles[keep],
            self.participation[keep],
            self.shapes[keep],
            self.method,
            dict(self.metadata),
        )


def unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Return the rows scaled to unit Euclidean norm (zero rows left as they are).

    Parameters
    ----------
    vectors : numpy.ndarray
        Real or complex vectors along the last axis, ``(..., k)``.

    Returns
    -------
    numpy.ndarray
        The vectors divided by their norms, the shape of ``vectors``.
    """
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return vectors / np.where(norms > 0, norms, 1.0)


def rowwise_mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the MAC between corresponding rows of two complex arrays.

    ``MAC = |aᴴ b|² / (‖a‖² ‖b‖²)`` row by row, 0 where a row is zero.

    Parameters
    ----------
    a, b : numpy.ndarray
        Complex vectors as rows, ``(n, k)`` each (or broadcastable).

    Returns
    -------
    numpy.ndarray
        MAC of each row pair, ``(n,)``, dimensionless in 0–1.
    """
    num = np.abs(np.sum(a.conj() * b, axis=-1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=-1) * np.sum(np.abs(b) ** 2, axis=-1)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
