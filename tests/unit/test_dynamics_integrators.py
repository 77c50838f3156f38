"""Wilson-θ, Newmark and the exact discrete-time reference against independent truths:
Bathe's published example, analytic SDOF solutions, published period errors, energy
conservation and second-order convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.dynamics import (
    THETA_STABILITY_LIMIT,
    discretize,
    exact_response,
    newmark,
    newmark_step_map,
    wilson_theta,
    wilson_theta_step_map,
)
from railmodal.dynamics.recurrence import propagate
from railmodal.errors import InputError

# Bathe, Finite Element Procedures, Example 9.1 family (REFERENCES.md §2)
BATHE_M = np.diag([2.0, 1.0])
BATHE_K = np.array([[6.0, -2.0], [-2.0, 4.0]])
BATHE_DT = 0.28
BATHE_LOAD = np.tile([0.0, 10.0], (13, 1))
BATHE_WILSON_U1 = "0.0060 0.0525 0.196 0.490 0.952 1.54 2.16 2.67 2.92 2.82 2.33 1.54".split()
BATHE_WILSON_U2 = "0.366 1.34 2.64 3.92 4.88 5.31 5.18 4.61 3.82 3.06 2.52 2.29".split()


def _matches_printed(value: float, printed: str) -> bool:
    """``value`` rounds to ``printed`` (the printed number of decimals)."""
    decimals = len(printed.split(".")[1])
    return abs(value - float(printed)) <= 0.5 * 10.0**-decimals + 1e-12


def test_wilson_theta_reproduces_bathe_two_dof_example_at_all_steps():
    response = wilson_theta(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT, theta=1.4)
    for step in range(12):
        u1, u2 = response.displacement[step + 1]
        assert _matches_printed(u1, BATHE_WILSON_U1[step]), (step + 1, u1)
        assert _matches_printed(u2, BATHE_WILSON_U2[step]), (step + 1, u2)


def test_newmark_and_exact_reproduce_bathe_values_at_twelve_steps():
    trapezoidal = newmark(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT)
    assert _matches_printed(trapezoidal.displacement[12, 0], "1.40")
    assert _matches_printed(trapezoidal.displacement[12, 1], "2.31")
    exact = exact_response(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT)
    assert _matches_printed(exact.displacement[12, 0], "1.157")
    assert _matches_printed(exact.displacement[12, 1], "2.489")


def test_initial_acceleration_comes_from_the_equation_of_motion():
    u0, v0 = np.array([0.1, -0.2]), np.array([0.3, 0.0])
    damping = 0.1 * BATHE_K
    for integrate in (wilson_theta, newmark, exact_response):
        response = integrate(BATHE_M, damping, BATHE_K, BATHE_LOAD, BATHE_DT, u0=u0, v0=v0)
        expected = np.linalg.solve(BATHE_M, BATHE_LOAD[0] - damping @ v0 - BATHE_K @ u0)
        np.testing.assert_allclose(response.acceleration[0], expected, rtol=1e-12)
        assert np.abs(expected).max() > 1.0  # not the zero a naive start would give


def _sdof_period_error(step_map: np.ndarray, dt: float, period: float) -> tuple[float, float]:
    """Period elongation and amplitude decay per (true) period from the amplification
    matrix's principal eigenvalue (Bathe's definitions)."""
    eigenvalues = np.linalg.eigvals(step_map)
    oscillating = np.abs(np.angle(eigenvalues)) * (np.abs(eigenvalues) > 0.5)
    principal = eigenvalues[np.argmax(oscillating)]
    numerical_period = 2 * math.pi * dt / abs(np.angle(principal))
    return numerical_period / period - 1, 1 - abs(principal) ** (period / dt)


@pytest.mark.parametrize(
    ("dt_over_t", "elongation", "decay"),
    [(0.01, 0.0007, 0.0001), (0.05, 0.017, 0.014), (0.10, 0.061, 0.079)],
)
def test_wilson_theta_period_elongation_and_decay_match_published_values(
    dt_over_t, elongation, decay
):
    period = 1.0
    stiffness = (2 * math.pi / period) ** 2
    dt = dt_over_t * period
    transition, _, _ = wilson_theta_step_map([[1.0]], None, [[stiffness]], dt, theta=1.4)
    pe, ad = _sdof_period_error(transition, dt, period)
    # REFERENCES.md §2 prints two significant digits (0.07 %, 1.7 %, 6.1 % / 0.01 %, ...)
    assert abs(pe - elongation) <= 0.05 * elongation + 5e-5
    assert abs(ad - decay) <= 0.05 * decay + 5e-5


def test_wilson_theta_agrees_with_exact_within_its_period_error():
    # SDOF free vibration, Δt/T = 0.05, five periods
    period, dt = 1.0, 0.05
    stiffness = (2 * math.pi / period) ** 2
    n_steps = 100
    wilson = wilson_theta([[1.0]], None, [[stiffness]], None, dt, u0=[1.0], n_steps=n_steps)
    exact = exact_response([[1.0]], None, [[stiffness]], None, dt, u0=[1.0], n_steps=n_steps)
    t = exact.time_s
    np.testing.assert_allclose(exact.displacement[:, 0], np.cos(2 * math.pi * t), atol=1e-10)
    transition, _, _ = wilson_theta_step_map([[1.0]], None, [[stiffness]], dt)
    pe, ad = _sdof_period_error(transition, dt, period)
    # the phase lag after n cycles is 2π n PE; the amplitude loss AD per cycle
    cycles = t[-1] / period
    bound = 2 * math.pi * cycles * pe + cycles * ad + 0.02
    error = np.abs(wilson.displacement[:, 0] - exact.displacement[:, 0]).max()
    assert error <= bound
    assert error > 0.5 * 2 * math.pi * cycles * pe  # the error is the known one, not less
    # and the Wilson solution is the exact one with stretched period and decay
    numerical_period = period * (1 + pe)
    amplitude = (1 - ad) ** (t / period)
    # after the first steps (the spurious root decays), Wilson follows that model closely
    model = amplitude * np.cos(2 * math.pi * t / numerical_period)
    assert np.abs(wilson.displacement[20:, 0] - model[20:]).max() < 0.01


def _damped_sdof(t, omega, zeta, u0, v0):
    wd = omega * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * omega * t) * (
        u0 * np.cos(wd * t) + (v0 + zeta * omega * u0) / wd * np.sin(wd * t)
    )


def test_exact_reference_matches_analytic_free_and_step_response():
    mass, omega, zeta = 3.0, 2 * math.pi * 1.3, 0.12
    k, c = mass * omega**2, 2 * zeta * omega * mass
    dt, n = 0.01, 500
    t = dt * np.arange(n + 1)
    free = exact_response([[mass]], [[c]], [[k]], None, dt, u0=[0.02], v0=[-0.1], n_steps=n)
    np.testing.assert_allclose(free.displacement[:, 0], _damped_sdof(t, omega, zeta, 0.02, -0.1),
                               rtol=0, atol=1e-13)
    force = 50.0
    step = exact_response([[mass]], [[c]], [[k]], np.full((n + 1, 1), force), dt,
                          input_hold="zero-order")
    analytic = force / k * (1 - _damped_sdof(t, omega, zeta, 1.0, 0.0))
    np.testing.assert_allclose(step.displacement[:, 0], analytic, atol=1e-14 + 1e-11 * force / k)


def test_first_order_hold_is_exact_for_a_ramp_and_zero_order_hold_is_not():
    mass, omega, zeta = 1.0, 2 * math.pi, 0.05
    k, c = omega**2, 2 * zeta * omega
    dt, n, slope = 0.02, 300, 4.0
    t = dt * np.arange(n + 1)
    load = (slope * t)[:, None]
    # particular solution of u'' + 2ζω u' + ω² u = a t: u_p = (a/k)(t − 2ζ/ω)
    particular = slope / k * (t - 2 * zeta / omega)
    homogeneous = _damped_sdof(t, omega, zeta, slope / k * 2 * zeta / omega, -slope / k)
    analytic = particular + homogeneous
    foh = exact_response([[mass]], [[c]], [[k]], load, dt, input_hold="first-order")
    zoh = exact_response([[mass]], [[c]], [[k]], load, dt, input_hold="zero-order")
    np.testing.assert_allclose(foh.displacement[:, 0], analytic, atol=1e-12)
    assert np.abs(zoh.displacement[:, 0] - analytic).max() > 1e-4


def test_newmark_average_acceleration_converges_at_second_order():
    mass, omega, zeta = 1.0, 2 * math.pi, 0.05
    k, c = omega**2, 2 * zeta * omega
    errors = []
    for dt in (0.02, 0.01, 0.005):
        n = round(2.0 / dt)
        response = newmark([[mass]], [[c]], [[k]], None, dt, u0=[1.0], n_steps=n)
        truth = _damped_sdof(response.time_s, omega, zeta, 1.0, 0.0)
        errors.append(np.abs(response.displacement[:, 0] - truth).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), orders
    # γ > ½ is only first order accurate
    errors = []
    for dt in (0.01, 0.005):
        n = round(2.0 / dt)
        response = newmark([[mass]], [[c]], [[k]], None, dt, u0=[1.0], n_steps=n,
                           beta=0.3025, gamma=0.6)
        truth = _damped_sdof(response.time_s, omega, zeta, 1.0, 0.0)
        errors.append(np.abs(response.displacement[:, 0] - truth).max())
    assert abs(math.log2(errors[0] / errors[1]) - 1.0) < 0.2


def test_newmark_trapezoidal_conserves_energy_of_undamped_free_vibration():
    rng = np.random.default_rng(3)
    a = rng.standard_normal((4, 4))
    mass = a @ a.T + 4 * np.eye(4)
    b = rng.standard_normal((4, 4))
    stiffness = 100 * (b @ b.T + np.eye(4))
    response = newmark(mass, None, stiffness, None, 0.01, u0=rng.standard_normal(4),
                       n_steps=2000)
    u, v = response.displacement, response.velocity
    energy = 0.5 * np.einsum("ki,ij,kj->k", v, mass, v) + 0.5 * np.einsum(
        "ki,ij,kj->k", u, stiffness, u
    )
    np.testing.assert_allclose(energy, energy[0], rtol=1e-10)


def test_stability_limits_are_enforced_unless_allowed():
    with pytest.raises(InputError, match="theta"):
        wilson_theta(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT, theta=1.3)
    assert THETA_STABILITY_LIMIT == pytest.approx((1 + math.sqrt(3)) / 2)
    wilson_theta(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT, theta=1.0, allow_unstable=True)
    with pytest.raises(InputError, match="gamma"):
        newmark(BATHE_M, None, BATHE_K, BATHE_LOAD, BATHE_DT, gamma=0.4)
    # β = 1/12, γ = ½ (Fox–Goodwin) is stable only for ω Δt ≤ √6
    omega_max = math.sqrt(max(np.linalg.eigvals(np.linalg.solve(BATHE_M, BATHE_K)).real))
    with pytest.raises(InputError, match="dt"):
        newmark(BATHE_M, None, BATHE_K, BATHE_LOAD, 3.0 / omega_max, beta=1 / 12)
    newmark(BATHE_M, None, BATHE_K, BATHE_LOAD, 2.0 / omega_max, beta=1 / 12)


def test_bad_inputs_name_the_field():
    with pytest.raises(InputError, match="mass"):
        wilson_theta([[1.0, 0.0], [0.0, -1.0]], None, BATHE_K, BATHE_LOAD, 0.1)
    with pytest.raises(InputError, match="stiffness"):
        newmark(BATHE_M, None, np.eye(3), BATHE_LOAD, 0.1)
    with pytest.raises(InputError, match="force"):
        exact_response(BATHE_M, None, BATHE_K, np.zeros((5, 3)), 0.1)
    with pytest.raises(InputError, match="dt"):
        exact_response(BATHE_M, None, BATHE_K, BATHE_LOAD, -0.1)
    with pytest.raises(InputError, match="n_steps"):
        wilson_theta(BATHE_M, None, BATHE_K, None, 0.1)


def test_callable_load_is_sampled_at_the_step_times():
    def load(t):
        return [0.0, 10.0 * math.sin(t)]

    sampled = np.array([load(k * 0.05) for k in range(41)])
    a = wilson_theta(BATHE_M, None, BATHE_K, load, 0.05, n_steps=40)
    b = wilson_theta(BATHE_M, None, BATHE_K, sampled, 0.05)
    np.testing.assert_array_equal(a.displacement, b.displacement)


@given(
    n=st.integers(1, 4000),
    block=st.sampled_from([None, 1, 7, 64]),
    seed=st.integers(0, 2**16),
)
@settings(max_examples=25, deadline=None)
def test_blocked_recurrence_equals_plain_loop(n, block, seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((6, 6))
    a *= 0.999 / max(np.abs(np.linalg.eigvals(a)))
    z0 = rng.standard_normal(6)
    g = rng.standard_normal((n, 6))
    expected = np.empty((n + 1, 6))
    expected[0] = z0
    for k in range(n):
        expected[k + 1] = a @ expected[k] + g[k]
    np.testing.assert_allclose(propagate(a, z0, g, block), expected, rtol=1e-9, atol=1e-9)


@st.composite
def spd_systems(draw):
    n = draw(st.integers(1, 5))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    mass = a @ a.T + n * np.eye(n)
    b = rng.standard_normal((n, n))
    stiffness = b @ b.T + 0.5 * np.eye(n)
    alpha, beta = draw(st.floats(0, 0.5)), draw(st.floats(0, 0.05))
    damping = alpha * mass + beta * stiffness
    return mass, damping, stiffness, rng


@given(spd_systems())
@settings(max_examples=30, deadline=None)
def test_integrators_converge_to_exact_reference_on_random_spd_systems(system):
    mass, damping, stiffness, rng = system
    omega_max = math.sqrt(max(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real))
    period_min = 2 * math.pi / omega_max
    dt = period_min / 200
    n_steps = 400  # two shortest periods
    u0 = rng.standard_normal(mass.shape[0])
    t = dt * np.arange(n_steps + 1)
    load = np.outer(np.sin(0.3 * omega_max * t), rng.standard_normal(mass.shape[0]))
    exact = exact_response(mass, damping, stiffness, load, dt, u0=u0)
    scale = np.abs(exact.displacement).max()
    for integrate in (wilson_theta, newmark):
        response = integrate(mass, damping, stiffness, load, dt, u0=u0)
        # at Δt/T = 0.005 both methods are accurate to well under 1 % here
        assert np.abs(response.displacement - exact.displacement).max() < 0.01 * scale


def test_step_maps_and_discretization_have_expected_shapes():
    transition, b0, b1 = wilson_theta_step_map(BATHE_M, None, BATHE_K, 0.1)
    assert transition.shape == (6, 6) and b0.shape == b1.shape == (6, 2)
    transition, b1 = newmark_step_map(BATHE_M, None, BATHE_K, 0.1)
    assert transition.shape == (6, 6) and b1.shape == (6, 2)
    discrete = discretize(BATHE_M, None, BATHE_K, 0.1)
    # Φ = e^{A Δt} commutes with A and has the right eigenvalues
    np.testing.assert_allclose(
        np.sort(np.abs(np.angle(np.linalg.eigvals(discrete.transition)))),
        np.sort(np.abs(np.imag(np.linalg.eigvals(discrete.continuous_system)))) * 0.1,
        rtol=1e-10,
    )


def test_non_symmetric_damping_uses_lu_and_still_converges():
    # a gyroscopic-like skew damping term makes K̂ non-symmetric (LU instead of Cholesky)
    mass = np.diag([1.0, 2.0])
    stiffness = np.array([[40.0, -10.0], [-10.0, 30.0]])
    damping = np.array([[0.2, 1.5], [-1.5, 0.3]])
    dt, n = 0.002, 2000
    load = np.tile([1.0, 0.0], (n + 1, 1))
    exact = exact_response(mass, damping, stiffness, load, dt, u0=[0.01, 0.0])
    for integrate in (wilson_theta, newmark):
        response = integrate(mass, damping, stiffness, load, dt, u0=[0.01, 0.0])
        scale = np.abs(exact.displacement).max()
        assert np.abs(response.displacement - exact.displacement).max() < 2e-3 * scale
