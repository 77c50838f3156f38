"""Newmark-β direct time integration of ``M ü + C u̇ + K u = f``.

Newmark's method (Bathe, *Finite Element Procedures*, §9.2.4, with β = α and γ = δ of
Bathe's notation):

    U_{t+Δt} = U + Δt U̇ + Δt² ((½ − β) Ü + β Ü_{t+Δt})
    U̇_{t+Δt} = U̇ + Δt ((1 − γ) Ü + γ Ü_{t+Δt})

with equilibrium enforced at ``t + Δt``. With ``c0 = 1/(βΔt²)``, ``c1 = γ/(βΔt)``,
``c2 = 1/(βΔt)``, ``c3 = 1/(2β) − 1``, ``c4 = γ/β − 1``, ``c5 = Δt (γ/(2β) − 1)``:

    K̂ = K + c0 M + c1 C
    K̂ U_{t+Δt} = R_{t+Δt} + M(c0 U + c2 U̇ + c3 Ü) + C(c1 U + c4 U̇ + c5 Ü)
    Ü_{t+Δt} = c0 (U_{t+Δt} − U) − c2 U̇ − c3 Ü
    U̇_{t+Δt} = U̇ + Δt ((1 − γ) Ü + γ Ü_{t+Δt}).

β = 1/4, γ = 1/2 (the default) is the trapezoidal or average-acceleration rule:
unconditionally stable, second-order accurate, no amplitude decay, period elongation
≈ (πΔt/T)²/3 (about 0.3 % at Δt/T = 0.03). γ > ½ adds numerical damping (first order);
γ < ½ is unstable; ``2β < γ`` is only conditionally stable, for
``ω_max Δt ≤ 1/√(γ/2 − β)`` (undamped systems).

As for :mod:`railmodal.dynamics.wilson_theta`, a step is a fixed linear map of the state
``[U, U̇, Ü]``: ``z_{k+1} = A z_k + B1 R_{k+1}``, built once from one factorization of
``K̂`` and evaluated by :func:`railmodal.dynamics.recurrence.propagate`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from railmodal.dynamics.recurrence import propagate
from railmodal.dynamics.result import TimeResponse, response_from_states
from railmodal.dynamics.system import (
    LinearSystem,
    Load,
    check_time_step,
    factorize,
    linear_system,
    prepare,
)
from railmodal.dynamics.threads import single_threaded_blas
from railmodal.errors import InputError


def newmark_step_map(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    dt: float,
    beta: float = 0.25,
    gamma: float = 0.5,
    allow_unstable: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The Newmark step as a linear map on the state ``z = [U, U̇, Ü]``.

    Parameters
    ----------
    mass, damping, stiffness : array_like
        ``(n_dof, n_dof)`` matrices in kg, N·s/m, N/m (``damping`` may be None).
    dt : float
        Time step Δt in s.
    beta, gamma : float
        Newmark parameters (dimensionless), default 1/4 and 1/2.
    allow_unstable : bool
        Skip the stability checks (γ ≥ ½; Δt limit when 2β < γ).

    Returns
    -------
    transition : numpy.ndarray
        ``A``, ``(3 n_dof, 3 n_dof)``.
    load_next : numpy.ndarray
        ``B1``, ``(3 n_dof, n_dof)``: ``z_{k+1} = A z_k + B1 R_{k+1}``.
    """
    system = linear_system(mass, damping, stiffness)
    dt = check_time_step(dt)
    beta, gamma = _check_parameters(system, dt, beta, gamma, allow_unstable)
    m, c, k = system.mass, system.damping, system.stiffness
    n = system.n_dof
    c0 = 1.0 / (beta * dt * dt)
    c1 = gamma / (beta * dt)
    c2 = 1.0 / (beta * dt)
    c3 = 1.0 / (2.0 * beta) - 1.0
    c4 = gamma / beta - 1.0
    c5 = dt * (gamma / (2.0 * beta) - 1.0)
    solve = factorize(k + c0 * m + c1 * c, "Newmark effective stiffness K + c0 M + c1 C")
    eye = np.eye(n)
    zeros = np.zeros((n, n))
    # U_{t+Δt} = X_u U + X_v U̇ + X_a Ü + X_r R_{t+Δt}
    coupling = solve(np.hstack([c0 * m + c1 * c, c2 * m + c4 * c, c3 * m + c5 * c, eye]))
    x_u, x_v, x_a, x_r = np.hsplit(coupling, 4)
    disp = np.hstack([x_u, x_v, x_a])
    acc = c0 * (disp - np.hstack([eye, zeros, zeros])) - np.hstack([zeros, c2 * eye, c3 * eye])
    vel = gamma * dt * acc + np.hstack([zeros, eye, (1.0 - gamma) * dt * eye])
    transition = np.vstack([disp, vel, acc])
    acc_r = c0 * x_r
    load_next = np.vstack([x_r, gamma * dt * acc_r, acc_r])
    return transition, load_next


@single_threaded_blas
def newmark(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    force: Load,
    dt: float,
    u0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    beta: float = 0.25,
    gamma: float = 0.5,
    allow_unstable: bool = False,
    n_steps: int | None = None,
) -> TimeResponse:
    """Integrate ``M ü + C u̇ + K u = f(t)`` with Newmark's method.

    Parameters
    ----------
    mass : array_like
        Symmetric positive definite mass matrix ``(n_dof, n_dof)`` in kg (kg·m²).
    damping : array_like or None
        Damping matrix ``(n_dof, n_dof)`` in N·s/m; None for no damping.
    stiffness : array_like
        Stiffness matrix ``(n_dof, n_dof)`` in N/m.
    force : array_like, callable or None
        Load in N at the step times ``t_k = k·Δt``: an array ``(n_steps + 1, n_dof)``, a
        function ``f(t_s) -> (n_dof,)``, or None (free vibration).
    dt : float
        Time step Δt in s.
    u0, v0 : array_like, optional
        Initial displacement (m) and velocity (m/s), default zero; the initial acceleration
        is computed from the equation of motion.
    beta, gamma : float
        Newmark parameters, default 1/4 and 1/2 (average acceleration).
    allow_unstable : bool
        Skip the stability checks (see the module docstring), default False.
    n_steps : int, optional
        Number of steps; required when ``force`` is a function or None.

    Returns
    -------
    TimeResponse
        ``method="newmark"``, settings ``dt_s``, ``beta``, ``gamma``.

    Examples
    --------
    Bathe's two-DOF example (REFERENCES.md §2):

    >>> import numpy as np
    >>> r = newmark(np.diag([2.0, 1.0]), None, [[6.0, -2.0], [-2.0, 4.0]],
    ...             np.tile([0.0, 10.0], (13, 1)), dt=0.28)
    >>> np.round(r.displacement[12], 2)
    array([1.4 , 2.31])
    """
    system, dt, loads, u_start, v_start = prepare(
        mass, damping, stiffness, force, dt, u0, v0, n_steps
    )
    beta, gamma = _check_parameters(system, dt, beta, gamma, allow_unstable)
    a_start = system.accelerations(loads[0], u_start, v_start)
    transition, load_next = newmark_step_map(
        system.mass, system.damping, system.stiffness, dt, beta, gamma, allow_unstable=True
    )
    states = propagate(
        transition, np.concatenate([u_start, v_start, a_start]), loads[1:] @ load_next.T
    )
    return response_from_states(states, dt, "newmark", {"dt_s": dt, "beta": beta, "gamma": gamma})


def _check_parameters(
    system: LinearSystem, dt: float, beta: float, gamma: float, allow_unstable: bool
) -> tuple[float, float]:
    beta, gamma = float(beta), float(gamma)
    if not (math.isfinite(beta) and beta > 0):
        raise InputError(
            f"must be > 0 for this implicit form, got {beta!r} (β = 0 is the explicit "
            "central-difference method)",
            field="beta",
        )
    if not math.isfinite(gamma):
        raise InputError(f"must be finite, got {gamma!r}", field="gamma")
    if allow_unstable:
        return beta, gamma
    if gamma < 0.5:
        raise InputError(
            f"γ = {gamma:g} < 1/2 makes Newmark's method unstable; use γ ≥ 1/2 "
            "or allow_unstable=True",
            field="gamma",
        )
    if 2.0 * beta < gamma:
        omega_max = system.max_natural_frequency_rad_s()
        limit = 1.0 / math.sqrt(gamma / 2.0 - beta)
        if omega_max * dt > limit:
            raise InputError(
                f"β = {beta:g}, γ = {gamma:g} is only conditionally stable: "
                f"ω_max·Δt = {omega_max * dt:.4g} exceeds {limit:.4g}; reduce dt below "
                f"{limit / omega_max:.4g} s, use 2β ≥ γ, or allow_unstable=True",
                field="dt",
            )
    return beta, gamma
