"""Checked inputs of the integrators: system matrices, load history, initial state.

The equation of motion is ``M ü(t) + C u̇(t) + K u(t) = f(t)`` with ``n_dof`` degrees of
freedom in a fixed order shared by the matrices, the load and the response. Units are
consistent SI: with DOFs in m (or rad), ``M`` in kg (kg·m²), ``C`` in N·s/m, ``K`` in N/m
and ``f`` in N (N·m).

The load is sampled at the step times ``t_k = k·Δt``, ``k = 0 … n_steps``: either an
array ``(n_steps + 1, n_dof)``, a callable ``f(t_s) -> (n_dof,)`` evaluated at each
``t_k``, or ``None`` (free vibration); the last two need ``n_steps``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from railmodal.errors import InputError, NumericalError

Load = ArrayLike | Callable[[float], ArrayLike] | None
"""A load history accepted by the integrators (see the module docstring)."""


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """Validated matrices of ``M ü + C u̇ + K u = f``.

    Parameters
    ----------
    mass : numpy.ndarray
        Symmetric positive definite mass matrix ``(n_dof, n_dof)`` in kg (kg·m²).
    damping : numpy.ndarray
        Viscous damping matrix ``(n_dof, n_dof)`` in N·s/m (need not be symmetric).
    stiffness : numpy.ndarray
        Stiffness matrix ``(n_dof, n_dof)`` in N/m (need not be symmetric or definite).
    mass_factor : tuple
        Cholesky factor of ``mass`` from :func:`scipy.linalg.cho_factor`.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    mass_factor: tuple

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return int(self.mass.shape[0])

    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M x = rhs`` with the stored Cholesky factor.

        Parameters
        ----------
        rhs : numpy.ndarray
            A vector ``(n_dof,)`` or columns ``(n_dof, n_rhs)``, in N (N·m for rotations).

        Returns
        -------
        numpy.ndarray
            ``M⁻¹ rhs``, same shape, in m/s² (rad/s²).
        """
        return scipy.linalg.cho_solve(self.mass_factor, rhs)

    def accelerations(
        self, force: np.ndarray, displacement: np.ndarray, velocity: np.ndarray
    ) -> np.ndarray:
        """Compute the accelerations from the equation of motion, row-wise.

        Parameters
        ----------
        force, displacement, velocity : numpy.ndarray
            ``(n_rows, n_dof)`` arrays (N, m, m/s) or single vectors ``(n_dof,)``.

        Returns
        -------
        numpy.ndarray
            ``M⁻¹ (f − C u̇ − K u)`` with the shape of ``force``, in m/s².
        """
        rhs = force - velocity @ self.damping.T - displacement @ self.stiffness.T
        return self.solve_mass(rhs.T).T

    def max_natural_frequency_rad_s(self) -> float:
        """Return the largest undamped natural circular frequency.

        Returns
        -------
        float
            ``sqrt(max λ(K, M))`` in rad/s.
        """
        stiffness = 0.5 * (self.stiffness + self.stiffness.T)
        eigenvalues = scipy.linalg.eigh(stiffness, self.mass, eigvals_only=True)
        return math.sqrt(max(float(eigenvalues[-1]), 0.0))


def linear_system(mass: ArrayLike, damping: ArrayLike | None, stiffness: ArrayLike) -> LinearSystem:
    """Check and bundle the system matrices.

    Parameters
    ----------
    mass : array_like
        ``(n_dof, n_dof)`` symmetric positive definite, kg.
    damping : array_like or None
        ``(n_dof, n_dof)``, N·s/m; ``None`` for an undamped system.
    stiffness : array_like
        ``(n_dof, n_dof)``, N/m.

    Returns
    -------
    LinearSystem
        The checked matrices and the Cholesky factor of the mass matrix.

    Raises
    ------
    InputError
        Wrong shape, non-finite entries or a mass matrix that is not symmetric positive
        definite (the message names the matrix).
    """
    m = _square("mass", mass)
    n = m.shape[0]
    k = _square("stiffness", stiffness, n)
    c = np.zeros((n, n)) if damping is None else _square("damping", damping, n)
    scale = max(float(np.abs(m).max()), np.finfo(float).tiny)
    if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12 * scale):
        raise InputError("must be symmetric", field="mass")
    try:
        factor = scipy.linalg.cho_factor(0.5 * (m + m.T))
    except np.linalg.LinAlgError:
        raise InputError("must be positive definite (every DOF needs mass)", field="mass") from None
    return LinearSystem(mass=m, damping=c, stiffness=k, mass_factor=factor)


def _square(name: str, value: ArrayLike, n: int | None = None) -> np.ndarray:
    array = np.array(value, dtype=float, copy=True)
    if array.ndim == 0 and n is None:
        array = array.reshape(1, 1)
    if array.ndim != 2 or array.shape[0] != array.shape[1] or array.shape[0] == 0:
        raise InputError(f"expected a square matrix, got shape {array.shape}", field=name)
    if n is not None and array.shape[0] != n:
        raise InputError(
            f"expected shape ({n}, {n}) like the mass matrix, got {array.shape}", field=name
        )
    if not np.all(np.isfinite(array)):
        raise InputError("contains NaN or infinite entries", field=name)
    return array


def sampled_load(force: Load, dt: float, n_dof: int, n_steps: int | None = None) -> np.ndarray:
    """The load at the step times as an array ``(n_steps + 1, n_dof)`` in N.

    Parameters
    ----------
    force : array_like, callable or None
        Samples ``(n_steps + 1, n_dof)`` (a 1-D array is accepted for ``n_dof = 1``), a
        function of time in s returning ``(n_dof,)``, or ``None`` for zero load.
    dt : float
        Time step in s.
    n_dof : int
        Number of degrees of freedom.
    n_steps : int, optional
        Number of steps; required for a callable or ``None`` load, checked otherwise.

    Returns
    -------
    numpy.ndarray
        Float array ``(n_steps + 1, n_dof)``.
    """
    if force is None or callable(force):
        if n_steps is None:
            raise InputError(
                "n_steps is required when the load is a function or None", field="n_steps"
            )
        n_steps = _check_steps(n_steps)
        if force is None:
            return np.zeros((n_steps + 1, n_dof))
        values = np.empty((n_steps + 1, n_dof))
        for step in range(n_steps + 1):
            sample = np.asarray(force(step * dt), dtype=float).reshape(-1)
            if sample.size != n_dof:
                raise InputError(
                    f"load function returned {sample.size} values at t = {step * dt:g} s, "
                    f"expected {n_dof}",
                    field="force",
                )
            values[step] = sample
    else:
        values = np.asarray(force, dtype=float)
        if values.ndim == 1 and n_dof == 1:
            values = values[:, None]
        if values.ndim != 2 or values.shape[1] != n_dof or values.shape[0] < 2:
            raise InputError(
                f"expected shape (n_steps + 1, {n_dof}) with n_steps ≥ 1, got {values.shape}",
                field="force",
            )
        if n_steps is not None and values.shape[0] != _check_steps(n_steps) + 1:
            raise InputError(
                f"has {values.shape[0]} rows but n_steps = {n_steps} needs {n_steps + 1}",
                field="force",
            )
    if not np.all(np.isfinite(values)):
        raise InputError("contains NaN or infinite values", field="force")
    return values


def check_time_step(dt: float) -> float:
    """Return ``dt`` as float after checking it is finite and positive.

    Parameters
    ----------
    dt : float
        Time step in s.

    Returns
    -------
    float
        The same time step in s.

    Raises
    ------
    InputError
        ``dt`` is not finite or not positive.
    """
    value = float(dt)
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"must be a positive time step in s, got {dt!r}", field="dt")
    return value


def initial_vector(name: str, value: ArrayLike | None, n_dof: int) -> np.ndarray:
    """Return an initial displacement or velocity as a checked float vector.

    Parameters
    ----------
    name : str
        Argument name, for the error message (``"u0"``, ``"v0"``).
    value : array_like or None
        ``n_dof`` values in m (rad) or m/s (rad/s); None for zeros.
    n_dof : int
        Number of degrees of freedom.

    Returns
    -------
    numpy.ndarray
        The vector ``(n_dof,)``, same units.
    """
    if value is None:
        return np.zeros(n_dof)
    vector = np.asarray(value, dtype=float).reshape(-1)
    if vector.size != n_dof:
        raise InputError(f"expected {n_dof} values, got {vector.size}", field=name)
    if not np.all(np.isfinite(vector)):
        raise InputError("contains NaN or infinite values", field=name)
    return vector


def factorize(matrix: np.ndarray, name: str) -> Callable[[np.ndarray], np.ndarray]:
    """Factorize ``matrix`` once and return its solver ``rhs -> matrix⁻¹ rhs``.

    Cholesky (:func:`scipy.linalg.cho_factor`) when the matrix is symmetric positive
    definite, LU (:func:`scipy.linalg.lu_factor`) otherwise.

    Parameters
    ----------
    matrix : numpy.ndarray
        Square matrix ``(n, n)`` (an effective stiffness in N/m, or a mass in kg).
    name : str
        What the matrix is, for the error message.

    Returns
    -------
    callable
        ``rhs -> matrix⁻¹ rhs`` for a vector ``(n,)`` or columns ``(n, k)``.

    Raises
    ------
    NumericalError
        The matrix is singular (``name`` says which one).
    """
    symmetric = np.allclose(matrix, matrix.T, rtol=1e-12, atol=0.0)
    if symmetric:
        try:
            factor = scipy.linalg.cho_factor(matrix)
        except np.linalg.LinAlgError:
            pass
        else:
            return lambda rhs: scipy.linalg.cho_solve(factor, rhs)
    lu, piv = scipy.linalg.lu_factor(matrix, check_finite=False)
    diagonal = np.abs(np.diag(lu))
    if diagonal.min() <= np.finfo(float).eps * diagonal.max() * matrix.shape[0]:
        raise NumericalError(f"the {name} is singular; cannot integrate")
    return lambda rhs: scipy.linalg.lu_solve((lu, piv), rhs, check_finite=False)


def prepare(
    mass: ArrayLike,
    damping: ArrayLike | None,
    stiffness: ArrayLike,
    force: Load,
    dt: float,
    u0: ArrayLike | None,
    v0: ArrayLike | None,
    n_steps: int | None,
) -> tuple[LinearSystem, float, np.ndarray, np.ndarray, np.ndarray]:
    """Check the inputs shared by the integrators.

    Parameters
    ----------
    mass, damping, stiffness : array_like
        ``(n_dof, n_dof)`` matrices in kg, N·s/m, N/m (``damping`` may be None).
    force : array_like, callable or None
        Load in N at the step times (see :func:`sampled_load`).
    dt : float
        Time step Δt in s.
    u0, v0 : array_like or None
        Initial displacement (m) and velocity (m/s); None for zeros.
    n_steps : int or None
        Number of steps; required when ``force`` is a function or None.

    Returns
    -------
    system : LinearSystem
        The checked matrices.
    dt : float
        Δt in s.
    loads : numpy.ndarray
        The sampled load ``(n_steps + 1, n_dof)`` in N.
    u_start : numpy.ndarray
        Initial displacement ``(n_dof,)`` in m.
    v_start : numpy.ndarray
        Initial velocity ``(n_dof,)`` in m/s.
    """
    system = linear_system(mass, damping, stiffness)
    dt = check_time_step(dt)
    loads = sampled_load(force, dt, system.n_dof, n_steps)
    return (
        system,
        dt,
        loads,
        initial_vector("u0", u0, system.n_dof),
        initial_vector("v0", v0, system.n_dof),
    )


def _check_steps(n_steps: int) -> int:
    steps = int(n_steps)
    if steps != n_steps or steps < 1:
        raise InputError(f"must be an integer ≥ 1, got {n_steps!r}", field="n_steps")
    return steps
