"""Result of a time integration: :class:`TimeResponse`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railmodal.errors import InputError


@dataclass(frozen=True, eq=False)
class TimeResponse:
    """Displacement, velocity and acceleration of a linear system at the step times.

    Row ``k`` of every array belongs to ``time_s[k] = k·Δt`` (``k = 0 … n_steps``); column
    ``j`` to degree of freedom ``j`` in the order of the system matrices.

    Parameters
    ----------
    time_s : numpy.ndarray
        Step times in s, shape ``(n_steps + 1,)``, starting at 0.
    displacement : numpy.ndarray
        Displacements ``u``, shape ``(n_steps + 1, n_dof)``, in the DOF units (m or rad).
    velocity : numpy.ndarray
        Velocities ``u̇``, same shape, in m/s or rad/s.
    acceleration : numpy.ndarray
        Accelerations ``ü``, same shape, in m/s² or rad/s².
    method : str
        Integrator that produced the response (``"wilson-theta"``, ``"newmark"``,
        ``"exact"``).
    settings : mapping
        The integrator's parameters (``dt_s`` in s, ``theta``, ``beta``, ``gamma``,
        ``input_hold`` ...), JSON-serialisable.
    """

    time_s: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    method: str
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        time_s = np.asarray(self.time_s, dtype=float).reshape(-1)
        object.__setattr__(self, "time_s", time_s)
        for name in ("displacement", "velocity", "acceleration"):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.ndim != 2 or values.shape[0] != time_s.size:
                raise InputError(
                    f"expected shape ({time_s.size}, n_dof), got {values.shape}", field=name
                )
            object.__setattr__(self, name, values)
        if not (self.displacement.shape == self.velocity.shape == self.acceleration.shape):
            raise InputError(
                "displacement, velocity and acceleration must have the same shape",
                field="acceleration",
            )
        object.__setattr__(self, "settings", dict(self.settings))

    @property
    def n_steps(self) -> int:
        """Number of time steps (one less than the number of rows)."""
        return int(self.time_s.size - 1)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return int(self.displacement.shape[1])

    @property
    def dt_s(self) -> float:
        """Time step in s."""
        return float(self.settings.get("dt_s", self.time_s[1] - self.time_s[0]))

    @property
    def state(self) -> np.ndarray:
        """First-order state ``[u, u̇]`` per step, shape ``(n_steps + 1, 2·n_dof)``."""
        return np.hstack([self.displacement, self.velocity])

    def __repr__(self) -> str:
        return (
            f"TimeResponse(method={self.method!r}, n_steps={self.n_steps}, "
            f"n_dof={self.n_dof}, dt_s={self.dt_s:g})"
        )


def response_from_states(
    states: np.ndarray, dt: float, method: str, settings: Mapping[str, Any]
) -> TimeResponse:
    """Return a :class:`TimeResponse` from stacked ``[u, u̇, ü]`` states.

    Parameters
    ----------
    states : numpy.ndarray
        ``(n_steps + 1, 3·n_dof)``: displacement (m), velocity (m/s), acceleration (m/s²);
        rad, rad/s, rad/s² for rotations.
    dt : float
        Time step Δt in s; the first state is at ``t = 0``.
    method : str
        Integrator name stored in the response.
    settings : mapping
        Integrator settings stored in the response (each key naming its unit).

    Returns
    -------
    TimeResponse
        The states split into displacement, velocity and acceleration.
    """
    n = states.shape[1] // 3
    return TimeResponse(
        time_s=dt * np.arange(states.shape[0]),
        displacement=states[:, :n],
        velocity=states[:, n : 2 * n],
        acceleration=states[:, 2 * n :],
        method=method,
        settings=settings,
    )
