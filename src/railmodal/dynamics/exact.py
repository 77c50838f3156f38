"""Exact discrete-time response of ``M ü + C u̇ + K u = f`` for a sampled load.

First-order form with the state ``x = [u, u̇]`` (2·n_dof)::

    ẋ = A_c x + B_c f,   A_c = [[0, I], [−M⁻¹K, −M⁻¹C]],   B_c = [[0], [M⁻¹]].

Between the samples ``f_k = f(kΔt)`` the load is either held (zero-order hold,
``f(t) = f_k`` on ``[t_k, t_{k+1})``) or interpolated linearly (first-order hold). The
response at the samples is then exact (to round-off of the matrix exponential):

    x_{k+1} = Φ x_k + Γ0 f_k + Γ1 f_{k+1},   Φ = e^{A_c Δt},

with, from the exponential of the augmented matrix (Van Loan's block method)::

    expm(Δt [[A_c, B_c, 0], [0, 0, I/Δt], [0, 0, 0]]) = [[Φ, Q1, Q2], [0, I, I], [0, 0, I]]

    Q1 = ∫₀^Δt e^{A_c s} ds B_c,   Q2 = (1/Δt) ∫₀^Δt e^{A_c s} (Δt − s) ds B_c;

first-order hold ``Γ0 = Q1 − Q2``, ``Γ1 = Q2``; zero-order hold ``Γ0 = Q1``, ``Γ1 = 0``.
The acceleration at each sample follows from the equation of motion,
``ü_k = M⁻¹ (f_k − C u̇_k − K u_k)``.

This is the verification reference for the direct integrators: its only error is the
assumption on the load between the samples (none for a constant or piecewise-linear load).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from railmodal.dynamics.recurrence import propagate
from railmodal.dynamics.result import TimeResponse
from railmodal.dynamics.system import (
    Load,
    check_time_step,
    linear_system,
    prepare,
)
from railmodal.dynamics.threads import single_threaded_blas
from railmodal.errors import InputError

InputHold = Literal["first-order", "zero-order"]
"""How the load varies between samples: linear interpolation or held constant."""


@dataclass(frozen=True, eq=False)
class DiscreteStateSpace:
    """Exact discrete-time transition ``x_{k+1} = Φ x_k + Γ0 f_k + Γ1 f_{k+1}``.

    Parameters
    ----------
    transition : numpy.ndarray
        ``Φ = e^{A_c Δt}``, ``(2 n_dof, 2 n_dof)``, state ``[u (m), u̇ (m/s)]``.
    input_current : numpy.ndarray
        ``Γ0``, ``(2 n_dof, n_dof)``, per N of the load at the start of the step.
    input_next : numpy.ndarray
        ``Γ1``, ``(2 n_dof, n_dof)``, per N of the load at the end of the step (zero for a
        zero-order hold).
    continuous_system : numpy.ndarray
        ``A_c``, ``(2 n_dof, 2 n_dof)`` in 1/s.
    dt_s : float
        Time step Δt in s.
    input_hold : str
        ``"first-order"`` or ``"zero-order"``.
    """

    transition: np.ndarray
    input_current: np.ndarray
    input_next: np.ndarray
    continuous_system: np.ndarray
    dt_s: float
    input_hold: InputHold


def discretize(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    dt: float,
    input_hold: InputHold = "first-order",
) -> DiscreteStateSpace:
    """Exact discrete-time state-space form of ``M ü + C u̇ + K u = f`` at step Δt.

    Parameters
    ----------
    mass, damping, stiffness : array_like
        ``(n_dof, n_dof)`` matrices in kg, N·s/m, N/m (``damping`` may be None).
    dt : float
        Time step Δt in s.
    input_hold : {"first-order", "zero-order"}
        Load between samples: linearly interpolated (default) or held.

    Returns
    -------
    DiscreteStateSpace
        ``Φ``, ``Γ0``, ``Γ1`` of ``x_{k+1} = Φ x_k + Γ0 f_k + Γ1 f_{k+1}`` for the state
        ``x = [u, u̇]`` (m, m/s) and the load ``f`` (N).
    """
    system = linear_system(mass, damping, stiffness)
    dt = check_time_step(dt)
    if input_hold not in ("first-order", "zero-order"):
        raise InputError(
            f"must be 'first-order' or 'zero-order', got {input_hold!r}", field="input_hold"
        )
    n = system.n_dof
    inverse_mass = system.solve_mass(np.eye(n))
    a_c = np.zeros((2 * n, 2 * n))
    a_c[:n, n:] = np.eye(n)
    a_c[n:, :n] = -inverse_mass @ system.stiffness
    a_c[n:, n:] = -inverse_mass @ system.damping
    b_c = np.vstack([np.zeros((n, n)), inverse_mass])
    augmented = np.zeros((4 * n, 4 * n))
    augmented[: 2 * n, : 2 * n] = a_c * dt
    augmented[: 2 * n, 2 * n : 3 * n] = b_c * dt
    augmented[2 * n : 3 * n, 3 * n :] = np.eye(n)  # (I/Δt)·Δt
    exponential = scipy.linalg.expm(augmented)
    phi = exponential[: 2 * n, : 2 * n]
    q1 = exponential[: 2 * n, 2 * n : 3 * n]
    q2 = exponential[: 2 * n, 3 * n :]
    if input_hold == "first-order":
        gamma0, gamma1 = q1 - q2, q2
    else:
        gamma0, gamma1 = q1, np.zeros_like(q2)
    return DiscreteStateSpace(
        transition=phi,
        input_current=gamma0,
        input_next=gamma1,
        continuous_system=a_c,
        dt_s=dt,
        input_hold=input_hold,
    )


@single_threaded_blas
def exact_response(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    force: Load,
    dt: float,
    u0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    input_hold: InputHold = "first-order",
    n_steps: int | None = None,
) -> TimeResponse:
    """Exact response at the step times for a load held or interpolated between samples.

    Parameters
    ----------
    mass : array_like
        Symmetric positive definite mass matrix ``(n_dof, n_dof)`` in kg.
    damping : array_like or None
        Damping matrix ``(n_dof, n_dof)`` in N·s/m; None for no damping.
    stiffness : array_like
        Stiffness matrix ``(n_dof, n_dof)`` in N/m.
    force : array_like, callable or None
        Load in N at ``t_k = k·Δt``: an array ``(n_steps + 1, n_dof)``, a function
        ``f(t_s) -> (n_dof,)``, or None (free vibration).
    dt : float
        Time step Δt in s.
    u0, v0 : array_like, optional
        Initial displacement (m) and velocity (m/s), default zero.
    input_hold : {"first-order", "zero-order"}
        Load between samples: linear interpolation (default) or zero-order hold.
    n_steps : int, optional
        Number of steps; required when ``force`` is a function or None.

    Returns
    -------
    TimeResponse
        ``method="exact"``, settings ``dt_s``, ``input_hold``.

    Examples
    --------
    >>> import numpy as np
    >>> r = exact_response(np.diag([2.0, 1.0]), None, [[6.0, -2.0], [-2.0, 4.0]],
    ...                    np.tile([0.0, 10.0], (13, 1)), dt=0.28)
    >>> np.round(r.displacement[12], 3)
    array([1.157, 2.489])
    """
    system, dt, loads, u_start, v_start = prepare(
        mass, damping, stiffness, force, dt, u0, v0, n_steps
    )
    discrete = discretize(system.mass, system.damping, system.stiffness, dt, input_hold)
    increments = loads[:-1] @ discrete.input_current.T
    if input_hold == "first-order":
        increments += loads[1:] @ discrete.input_next.T
    states = propagate(discrete.transition, np.concatenate([u_start, v_start]), increments)
    n = system.n_dof
    displacement, velocity = states[:, :n], states[:, n:]
    return TimeResponse(
        time_s=dt * np.arange(loads.shape[0]),
        displacement=displacement,
        velocity=velocity,
        acceleration=system.accelerations(loads, displacement, velocity),
        method="exact",
        settings={"dt_s": dt, "input_hold": input_hold},
    )
