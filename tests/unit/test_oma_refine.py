"""Pole refinement (:mod:`railmodal.oma.refine`) against exact discrete-time truths.

Truth: a 2-DOF mass–spring–dashpot structure with non-proportional damping under white
zero-order-held forces. Its exact output correlations follow from the discrete Lyapunov
equation of the ZOH state-space model, ``R_k = C A_dᵏ Σ Cᵀ + C A_dᵏ⁻¹ B_d Q Dᵀ`` (``k ≥ 1``),
and its poles are the eigenvalues of the continuous state matrix — nothing in this truth
uses the modal model that the refinement fits.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from railmodal.errors import InputError
from railmodal.oma.polymax import polymax_poles
from railmodal.oma.refine import refine_poles
from railmodal.signal.spectra import Correlations, positive_power_spectra


def _two_dof(fs: float):
    mass = np.diag([1.0, 0.8])
    stiffness = np.array([[2.0, -1.0], [-1.0, 1.05]]) * (2 * np.pi * 10.0) ** 2
    damping = np.array([[3.0, -0.5], [-0.5, 0.6]])  # not proportional: complex modes
    m_inv = np.linalg.inv(mass)
    a_c = np.block([[np.zeros((2, 2)), np.eye(2)], [-m_inv @ stiffness, -m_inv @ damping]])
    b_c = np.vstack([np.zeros((2, 2)), m_inv])
    c_out = np.hstack([-m_inv @ stiffness, -m_inv @ damping])  # accelerations
    d_out = m_inv
    a_d = linalg.expm(a_c / fs)
    b_d = np.linalg.solve(a_c, (a_d - np.eye(4)) @ b_c)
    return a_c, a_d, b_d, c_out, d_out


def _exact_correlations(fs: float, n_lags: int, refs=(0, 1)) -> Correlations:
    _, a_d, b_d, c_out, d_out = _two_dof(fs)
    q = np.eye(2)
    sigma = linalg.solve_discrete_lyapunov(a_d, b_d @ q @ b_d.T)
    values = np.empty((n_lags, 2, 2))
    values[0] = c_out @ sigma @ c_out.T + d_out @ q @ d_out.T
    power = np.eye(4)  # A_d^(k-1)
    for k in range(1, n_lags):
        values[k] = c_out @ power @ (a_d @ sigma @ c_out.T + b_d @ q @ d_out.T)
        power = power @ a_d
    values = values[:, :, list(refs)]
    return Correlations(values, fs, tuple(refs), 10**9)


def _truth():
    a_c = _two_dof(100.0)[0]
    poles = np.linalg.eigvals(a_c)
    poles = poles[poles.imag > 0]
    poles = poles[np.argsort(np.abs(poles))]
    return poles, np.abs(poles) / (2 * np.pi), -poles.real / np.abs(poles)


@pytest.mark.parametrize("window_end", [1.0, 0.05])
def test_refined_poles_reach_the_exact_truth_where_polymax_is_biased(window_end):
    fs, n_lags = 100.0, 400
    spectra = positive_power_spectra(_exact_correlations(fs, n_lags), window_end)
    true_poles, true_f, true_z = _truth()
    band = (0.8 * true_f[0], 1.2 * true_f[1])
    # the pipeline's PolyMAX: basis mapped onto the band (not exactly rational)
    found = polymax_poles(spectra, 8, 2.0, 45.0)
    at = found.poles[found.orders == 8]
    start = np.array([at[np.argmin(np.abs(at - p))] for p in true_poles])
    start_z = -start.real / np.abs(start)
    refined = refine_poles(spectra, start, *band, n_lags)
    assert refined.accepted.all()
    z_err = np.abs(refined.damping_ratios - true_z) / true_z
    f_err = np.abs(refined.frequencies_hz - true_f) / true_f
    start_err = np.abs(start_z - true_z) / true_z
    assert np.all(z_err < 1e-6), (z_err, start_err)
    assert np.all(f_err < 1e-8)
    assert np.all(z_err < start_err)  # the start was biased by more
    # residues are rank one: the shapes are the eigenvector displacement parts (up to s²)
    a_c = _two_dof(fs)[0]
    values, vectors = np.linalg.eig(a_c)
    for i, pole in enumerate(true_poles):
        k = int(np.argmin(np.abs(values - pole)))
        shape = vectors[2:, k]
        mac = abs(np.vdot(refined.shapes[:, i], shape)) ** 2 / np.vdot(shape, shape).real
        assert mac > 1 - 1e-9


def test_refinement_from_a_rough_start_and_with_ml_weights():
    fs, n_lags = 100.0, 600
    spectra = positive_power_spectra(_exact_correlations(fs, n_lags), 0.1)
    true_poles, true_f, true_z = _truth()
    rough = true_poles.real * 1.3 + 1j * true_poles.imag * 1.003
    auto_f = spectra.frequencies_hz
    auto = 2 * np.real(np.einsum("fii->fi", spectra.values))
    refined = refine_poles(
        spectra,
        rough,
        0.8 * true_f[0],
        1.2 * true_f[1],
        n_lags,
        auto_spectra=auto,
        auto_frequencies_hz=auto_f,
    )
    np.testing.assert_allclose(refined.damping_ratios, true_z, rtol=1e-6)
    np.testing.assert_allclose(refined.frequencies_hz, true_f, rtol=1e-9)


def test_noisy_correlations_give_a_finite_uncertainty_and_reject_runaway_poles():
    fs, n_lags = 100.0, 400
    corr = _exact_correlations(fs, n_lags)
    rng = np.random.default_rng(4)
    noisy = Correlations(
        corr.values + 1e-3 * np.abs(corr.values).max() * rng.standard_normal(corr.values.shape),
        fs,
        (0, 1),
        10**6,
    )
    spectra = positive_power_spectra(noisy, 0.05)
    true_poles, true_f, _ = _truth()
    refined = refine_poles(spectra, true_poles, 0.8 * true_f[0], 1.2 * true_f[1], n_lags)
    assert np.all(np.isfinite(refined.damping_std[refined.accepted]))
    assert np.all(refined.damping_std[refined.accepted] > 0)
    # a start pole far from any mode is not moved onto a mode: it is rejected
    lonely = refine_poles(
        spectra, [2 * np.pi * (-0.2 + 1j * 30.0)], 25.0, 35.0, n_lags, max_shift=0.5
    )
    assert lonely.poles.size == 1


def test_bad_input():
    fs = 100.0
    spectra = positive_power_spectra(_exact_correlations(fs, 100), 0.1)
    with pytest.raises(InputError):
        refine_poles(spectra, [1j], 1.0, 40.0, 100, structure="diagonal")
    welch_like = type(spectra)(spectra.frequencies_hz, spectra.values, (0, 1), fs, "welch")
    with pytest.raises(InputError):
        refine_poles(welch_like, [1j], 1.0, 40.0, 100)
    empty = refine_poles(spectra, [], 1.0, 40.0, 100)
    assert empty.poles.size == 0


def test_pipeline_with_refinement_reports_refined_and_unrefined_values():
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

    model = bogie_frame_model(8, rng=0)
    record = ambient_accelerations(model, AmbientSettings(duration_s=60.0), rng=3)
    result = operational_modal_analysis(
        record, settings=OmaSettings(fmin_hz=30.0, fmax_hz=130.0, refine=True)
    )
    assert result.settings.refine and len(result.modes) >= 5
    for mode in result.modes:
        extra = mode.extra
        assert {"refined", "frequency_unrefined_hz", "damping_unrefined"} <= set(extra)
        true_f = model.frequencies_hz[np.argmin(np.abs(model.frequencies_hz - mode.frequency_hz))]
        assert abs(mode.frequency_hz - true_f) / true_f < 0.005
        if extra["refined"]:
            assert extra["damping_std_jacobian"] > 0
        else:
            assert mode.frequency_hz == extra["frequency_unrefined_hz"]
    assert any(m.extra["refined"] for m in result.modes)
