"""Wilson-θ direct time integration of ``M ü + C u̇ + K u = f``.

Bathe & Wilson's method (Bathe, *Finite Element Procedures*, §9.2.3; formulas as in
``REFERENCES.md`` §2): the acceleration is assumed to vary linearly over the extended
interval ``[t, t + θΔt]``, equilibrium is enforced at ``t + θΔt`` with the load
extrapolated linearly, ``R_{t+θΔt} = R_t + θ (R_{t+Δt} − R_t)``, and the state at
``t + Δt`` is interpolated back. With the integration constants

    a0 = 6/(θΔt)², a1 = 3/(θΔt), a2 = 2 a1, a3 = θΔt/2, a4 = a0/θ, a5 = −a2/θ,
    a6 = 1 − 3/θ, a7 = Δt/2, a8 = Δt²/6,

    K̂ = K + a0 M + a1 C
    K̂ U_{t+θΔt} = R_t + θ(R_{t+Δt} − R_t) + M(a0 U + a2 U̇ + 2 Ü) + C(a1 U + 2 U̇ + a3 Ü)
    Ü_{t+Δt} = a4 (U_{t+θΔt} − U) + a5 U̇ + a6 Ü
    U̇_{t+Δt} = U̇ + a7 (Ü_{t+Δt} + Ü)
    U_{t+Δt} = U + Δt U̇ + a8 (Ü_{t+Δt} + 2 Ü).

The method is unconditionally stable for θ ≥ (1 + √3)/2 ≈ 1.366. At θ = 1.4 the period
elongation is 0.07 % / 1.7 % / 6.1 % and the amplitude decay per cycle 0.01 % / 1.4 % /
7.9 % at Δt/T = 0.01 / 0.05 / 0.10.

Implementation: for a linear time-invariant system one step is a fixed linear map of the
state ``z = [U, U̇, Ü]``, ``z_{k+1} = A z_k + B0 R_k + B1 R_{k+1}``. ``K̂`` is factorized
once, ``A``, ``B0``, ``B1`` are built from the formulas above with that factorization,
the load terms of all steps are formed with two matrix products, and the recurrence is
evaluated by :func:`railmodal.dynamics.recurrence.propagate`. The result equals the
textbook step-by-step evaluation up to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from railmodal.dynamics.recurrence import propagate
from railmodal.dynamics.result import TimeResponse, response_from_states
from railmodal.dynamics.system import (
    Load,
    check_time_step,
    factorize,
    linear_system,
    prepare,
)
from railmodal.dynamics.threads import single_threaded_blas
from railmodal.errors import InputError

THETA_STABILITY_LIMIT = (1.0 + math.sqrt(3.0)) / 2.0
"""Smallest θ for unconditional stability, ``(1 + √3)/2 ≈ 1.366``."""


def wilson_theta_step_map(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    dt: float,
    theta: float = 1.4,
    allow_unstable: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Wilson-θ step as a linear map on the state ``z = [U, U̇, Ü]``.

    Parameters
    ----------
    mass, damping, stiffness : array_like
        ``(n_dof, n_dof)`` matrices in kg, N·s/m, N/m (``damping`` may be None).
    dt : float
        Time step Δt in s.
    theta : float
        Wilson's θ (dimensionless), default 1.4.
    allow_unstable : bool
        Accept θ below :data:`THETA_STABILITY_LIMIT` (conditionally stable or unstable).

    Returns
    -------
    transition : numpy.ndarray
        ``A``, ``(3 n_dof, 3 n_dof)``.
    load_current, load_next : numpy.ndarray
        ``B0`` and ``B1``, ``(3 n_dof, n_dof)``: ``z_{k+1} = A z_k + B0 R_k + B1 R_{k+1}``.
    """
    system = linear_system(mass, damping, stiffness)
    dt = check_time_step(dt)
    theta = _check_theta(theta, allow_unstable)
    m, c, k = system.mass, system.damping, system.stiffness
    n = system.n_dof
    a0 = 6.0 / (theta * dt) ** 2
    a1 = 3.0 / (theta * dt)
    a2 = 2.0 * a1
    a3 = theta * dt / 2.0
    a4 = a0 / theta
    a5 = -a2 / theta
    a6 = 1.0 - 3.0 / theta
    a7 = dt / 2.0
    a8 = dt * dt / 6.0
    solve = factorize(k + a0 * m + a1 * c, "Wilson-θ effective stiffness K + a0 M + a1 C")
    eye = np.eye(n)
    # U_{t+θΔt} = X_u U + X_v U̇ + X_a Ü + X_r ((1 − θ) R_t + θ R_{t+Δt})
    coupling = solve(np.hstack([a0 * m + a1 * c, a2 * m + 2.0 * c, 2.0 * m + a3 * c, eye]))
    x_u, x_v, x_a, x_r = np.hsplit(coupling, 4)
    # Ü_{t+Δt} rows
    acc = np.hstack([a4 * (x_u - eye), a4 * x_v + a5 * eye, a4 * x_a + a6 * eye])
    acc_r0 = a4 * (1.0 - theta) * x_r
    acc_r1 = a4 * theta * x_r
    zeros = np.zeros((n, n))
    # U̇_{t+Δt} = U̇ + a7 (Ü_{t+Δt} + Ü)
    vel = a7 * acc + np.hstack([zeros, eye, a7 * eye])
    # U_{t+Δt} = U + Δt U̇ + a8 (Ü_{t+Δt} + 2 Ü)
    disp = a8 * acc + np.hstack([eye, dt * eye, 2.0 * a8 * eye])
    transition = np.vstack([disp, vel, acc])
    load_current = np.vstack([a8 * acc_r0, a7 * acc_r0, acc_r0])
    load_next = np.vstack([a8 * acc_r1, a7 * acc_r1, acc_r1])
    return transition, load_current, load_next


@single_threaded_blas
def wilson_theta(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    force: Load,
    dt: float,
    u0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    theta: float = 1.4,
    allow_unstable: bool = False,
    n_steps: int | None = None,
) -> TimeResponse:
    """Integrate ``M ü + C u̇ + K u = f(t)`` with the Wilson-θ method.

    Parameters
    ----------
    mass : array_like
        Symmetric positive definite mass matrix ``(n_dof, n_dof)`` in kg (kg·m²).
    damping : array_like or None
        Damping matrix ``(n_dof, n_dof)`` in N·s/m; None for no damping.
    stiffness : array_like
        Stiffness matrix ``(n_dof, n_dof)`` in N/m (N·m/rad).
    force : array_like, callable or None
        Load in N at the step times ``t_k = k·Δt``: an array ``(n_steps + 1, n_dof)``, a
        function ``f(t_s) -> (n_dof,)``, or None (free vibration). Between steps the method
        uses the linear extrapolation ``R_t + θ (R_{t+Δt} − R_t)``.
    dt : float
        Time step Δt in s.
    u0, v0 : array_like, optional
        Initial displacement (m) and velocity (m/s), default zero. The initial
        acceleration is computed from the equation of motion,
        ``Ü_0 = M⁻¹ (R_0 − C U̇_0 − K U_0)``.
    theta : float
        Wilson's θ (dimensionless), default 1.4.
    allow_unstable : bool
        Accept ``θ < (1 + √3)/2`` (not unconditionally stable), default False.
    n_steps : int, optional
        Number of steps; required when ``force`` is a function or None.

    Returns
    -------
    TimeResponse
        ``method="wilson-theta"``, settings ``dt_s``, ``theta``.

    Raises
    ------
    InputError
        Bad shapes, a non-positive Δt, or θ below the stability limit without
        ``allow_unstable``.

    Examples
    --------
    Bathe's two-DOF example (REFERENCES.md §2):

    >>> import numpy as np
    >>> r = wilson_theta(np.diag([2.0, 1.0]), None, [[6.0, -2.0], [-2.0, 4.0]],
    ...                  np.tile([0.0, 10.0], (13, 1)), dt=0.28)
    >>> np.round(r.displacement[12], 2)
    array([1.54, 2.29])
    """
    theta = _check_theta(theta, allow_unstable)
    system, dt, loads, u_start, v_start = prepare(
        mass, damping, stiffness, force, dt, u0, v0, n_steps
    )
    a_start = system.accelerations(loads[0], u_start, v_start)
    transition, load_current, load_next = wilson_theta_step_map(
        system.mass, system.damping, system.stiffness, dt, theta, allow_unstable=True
    )
    increments = loads[:-1] @ load_current.T + loads[1:] @ load_next.T
    states = propagate(transition, np.concatenate([u_start, v_start, a_start]), increments)
    return response_from_states(states, dt, "wilson-theta", {"dt_s": dt, "theta": theta})


def _check_theta(theta: float, allow_unstable: bool) -> float:
    value = float(theta)
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"must be a positive number, got {theta!r}", field="theta")
    if value < THETA_STABILITY_LIMIT and not allow_unstable:
        raise InputError(
            f"θ = {value:g} is below the unconditional-stability limit (1 + √3)/2 ≈ "
            f"{THETA_STABILITY_LIMIT:.4f}; use θ ≥ 1.37 (1.4 is usual) or allow_unstable=True",
            field="theta",
        )
    return value
