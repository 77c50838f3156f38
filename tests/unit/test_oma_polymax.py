"""PolyMAX against exact truths: brute-force normal equations and exactly rational spectra."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.oma.polymax import normal_equations, polymax_poles, reduced_matrices
from railmodal.signal.spectra import Correlations, CrossSpectra, positive_power_spectra


def _random_spectra(seed: int, n_lines: int = 40, n_out: int = 4, m: int = 2) -> CrossSpectra:
    rng = np.random.default_rng(seed)
    values = rng.standard_normal((n_lines, n_out, m)) + 1j * rng.standard_normal(
        (n_lines, n_out, m)
    )
    freqs = np.arange(n_lines + 10) * 0.5
    values = np.concatenate([np.ones((10, n_out, m)), values])
    return CrossSpectra(freqs, values, tuple(range(m)), 100.0, "positive")


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 1000), order=st.integers(2, 6))
def test_normal_equations_equal_brute_force(seed, order):
    spectra = _random_spectra(seed)
    fmin, fmax = 5.0, 24.5
    eq = normal_equations(spectra, order, fmin, fmax)
    band = spectra.band(fmin, fmax)
    h = band.values * eq.weights[None, :, None]
    omega = 2 * np.pi * band.frequencies_hz
    basis = np.exp(-1j * omega[:, None] * eq.dt_basis_s * np.arange(order + 1)[None, :])
    m = spectra.n_references
    r_direct = (basis.conj().T @ basis).real
    np.testing.assert_allclose(eq.r_matrix, r_direct, rtol=1e-9, atol=1e-9)
    t_direct = np.zeros(((order + 1) * m,) * 2)
    for o in range(h.shape[1]):
        x = basis  # lines × (n+1)
        y = -(basis[:, :, None] * h[:, o, None, :]).reshape(len(omega), -1)  # (r, b)
        np.testing.assert_allclose(eq.s_matrices[o], (x.conj().T @ y).real, rtol=1e-9,
                                   atol=1e-9)
        t_direct += (y.conj().T @ y).real
    np.testing.assert_allclose(eq.t_matrix, t_direct, rtol=1e-9, atol=1e-9)
    # reduced matrices of every order from the running sums
    for n_prime, reduced in reduced_matrices(eq, 1):
        size = m * (n_prime + 1)
        rr = r_direct[: n_prime + 1, : n_prime + 1]
        direct = t_direct[:size, :size].copy()
        for o in range(h.shape[1]):
            s_o = eq.s_matrices[o][: n_prime + 1, :size]
            direct -= s_o.T @ np.linalg.solve(rr, s_o)
        np.testing.assert_allclose(reduced, direct, rtol=1e-7, atol=1e-7 * np.abs(direct).max())


def _exact_half_spectra(poles, shapes, gains, fs, n_lags, window_end):
    """Positive spectra of the exact correlations R(τ) = Σ φ gᵀ μ^τ + c.c. (τ ≥ 0)."""
    tau = np.arange(n_lags)
    mu = np.exp(np.asarray(poles) / fs)
    values = np.zeros((n_lags, shapes.shape[0], gains.shape[0]))
    for i in range(len(poles)):
        term = (mu[i] ** tau)[:, None, None] * np.outer(shapes[:, i], gains[:, i])[None]
        values += 2 * term.real
    corr = Correlations(values, fs, tuple(range(gains.shape[0])), 10**7)
    return positive_power_spectra(corr, window_end=window_end)


@pytest.mark.parametrize("window_end", [1.0, 0.05])
def test_exactly_rational_half_spectra_give_exact_poles(window_end):
    fs = 200.0
    f = np.array([12.0, 30.0, 31.0, 55.0])
    zeta = np.array([0.02, 0.015, 0.01, 0.03])
    wn = 2 * np.pi * f
    poles = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    rng = np.random.default_rng(7)
    shapes = rng.standard_normal((6, 4)) + 0.2j * rng.standard_normal((6, 4))
    gains = rng.standard_normal((2, 4)) + 0.3j * rng.standard_normal((2, 4))
    half = _exact_half_spectra(poles, shapes, gains, fs, 2000, window_end)
    # basis time step equal to the sampling interval: the model is exactly rational
    result = polymax_poles(half, 8, 0.5, 99.0, basis_margin=fs / (2 * 99.0))
    for order in (6, 8):
        found = result.poles[result.orders == order]
        for pole in poles:
            nearest = found[np.argmin(np.abs(found - pole))]
            assert abs(nearest - pole) / abs(pole) < 1e-6


def test_participation_and_quick_shapes_match_residues():
    fs = 200.0
    f, zeta = np.array([20.0, 47.0]), np.array([0.02, 0.01])
    wn = 2 * np.pi * f
    poles = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    rng = np.random.default_rng(3)
    shapes = rng.standard_normal((5, 2))
    gains = rng.standard_normal((2, 2))
    half = _exact_half_spectra(poles, shapes, gains, fs, 1500, 0.1)
    result = polymax_poles(half, 4, 0.5, 99.0, basis_margin=fs / (2 * 99.0))
    at = result.orders == 4
    for i, pole in enumerate(poles):
        k = np.flatnonzero(at)[np.argmin(np.abs(result.poles[at] - pole))]
        mac_shape = abs(np.vdot(result.shapes[k], shapes[:, i])) ** 2 / (
            np.vdot(shapes[:, i], shapes[:, i]).real
        )
        mac_part = abs(np.vdot(result.participation[k], gains[:, i])) ** 2 / (
            np.vdot(gains[:, i], gains[:, i]).real
        )
        assert mac_shape > 1 - 1e-8
        assert mac_part > 1 - 1e-8


def test_order_limits():
    spectra = _random_spectra(0)
    with pytest.raises(InputError):
        polymax_poles(spectra, 0)
    with pytest.raises(InputError):
        polymax_poles(spectra, 151)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(1, 4), top=st.integers(10, 40))
def test_aberth_roots_equal_companion_eigenvalues(seed, m, top):
    from railmodal.oma.polymax import companion_matrix, matrix_polynomial_roots

    rng = np.random.default_rng(seed)
    previous = None
    for n in range(1, top + 1):
        blocks = 0.3 * rng.standard_normal((n + 1, m, m))
        blocks[n] = np.eye(m)
        roots = matrix_polynomial_roots(blocks, previous)
        reference = np.linalg.eigvals(companion_matrix(blocks))
        assert roots.size == n * m
        for value in reference:  # every eigenvalue is found (no duplicates, none missed)
            assert np.min(np.abs(roots - value)) <= 1e-8 * max(1.0, abs(value))
        previous = roots
