"""SSI-cov, FDD/EFDD, LSFD shapes, selection and synthetic data against exact truths."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from threadpoolctl import threadpool_limits

from railmodal.errors import InputError
from railmodal.modal import mac_matrix, mean_phase_deviation, modal_phase_collinearity
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.fdd import efdd_modes
from railmodal.oma.shapes import lsfd_shapes, shape_complexity
from railmodal.oma.ssi import block_hankel, ssi_cov_poles
from railmodal.oma.stabilization import _reference_quality, shape_quality
from railmodal.oma.synthetic import (
    AmbientSettings,
    Harmonic,
    ModalModel,
    ambient_accelerations,
    bogie_frame_model,
    modal_acceleration_filter,
)
from railmodal.signal.spectra import (
    Correlations,
    correlation_functions,
    positive_power_spectra,
    welch_cross_spectra,
)


def _state_space(seed: int = 0):
    rng = np.random.default_rng(seed)
    fs = 100.0
    f = np.array([8.0, 15.0, 15.6])
    zeta = np.array([0.02, 0.01, 0.015])
    wn = 2 * np.pi * f
    s = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    mu = np.exp(s / fs)
    a = np.zeros((6, 6))
    for i, m in enumerate(mu):  # real block-diagonal A with eigenvalues μ, μ*
        a[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = [[m.real, m.imag], [-m.imag, m.real]]
    c = rng.standard_normal((5, 6))
    g = rng.standard_normal((6, 2))  # not symmetric to C: transposition would be wrong
    return fs, s, a, c, g


def _exact_correlations(a, c, g, n_lags, fs):
    values = np.zeros((n_lags, c.shape[0], g.shape[1]))
    power = np.eye(a.shape[0])
    for k in range(1, n_lags):
        values[k] = c @ power @ g  # R_k = C A^{k-1} G
        power = power @ a
    return Correlations(values, fs, (0, 1), 10**6)


def test_hankel_uses_non_transposed_blocks_and_factorises():
    fs, _, a, c, g = _state_space()
    corr = _exact_correlations(a, c, g, 40, fs)
    i = 6
    hankel = block_hankel(corr, i)
    obs = np.vstack([c @ np.linalg.matrix_power(a, p) for p in range(i)])
    ctrb = np.hstack([np.linalg.matrix_power(a, q) @ g for q in range(i)])
    np.testing.assert_allclose(hankel, obs @ ctrb, atol=1e-12)
    assert np.linalg.matrix_rank(hankel, tol=1e-9 * np.abs(hankel).max()) == 6


def test_ssi_recovers_exact_poles_and_shapes():
    fs, s_true, a, c, g = _state_space()
    corr = _exact_correlations(a, c, g, 40, fs)
    poles = ssi_cov_poles(corr, block_rows=8, max_states=12)
    at = poles.orders == 6
    eigvals, eigvecs = np.linalg.eig(a)
    for pole in s_true:
        k = np.flatnonzero(at)[np.argmin(np.abs(poles.poles[at] - pole))]
        assert abs(poles.poles[k] - pole) / abs(pole) < 1e-8
        true_shape = c @ eigvecs[:, np.argmin(np.abs(eigvals - np.exp(pole / fs)))]
        assert mac_matrix(poles.shapes[k], true_shape)[0, 0] > 1 - 1e-8


def test_generator_is_exact_in_discrete_time():
    b, a = modal_acceleration_filter(43.8, 0.012, 1024.0)
    s = np.log(np.roots(a)) * 1024.0
    np.testing.assert_allclose(np.sort(np.abs(s)) / (2 * np.pi), [43.8, 43.8], rtol=1e-12)
    np.testing.assert_allclose(-s.real / np.abs(s), [0.012, 0.012], rtol=1e-10)
    # impulse response = analytic acceleration after a unit force held for one Δt:
    # a(0) = 1, a(kΔt) = h'(kΔt) − h'((k−1)Δt) with h'(t) = e^{−ζωt}(cos ω_d t − ζω/ω_d sin ω_d t)
    wn, zeta, dt = 2 * np.pi * 43.8, 0.012, 1 / 1024.0
    wd = wn * np.sqrt(1 - zeta**2)

    def dh(t):
        return np.exp(-zeta * wn * t) * (np.cos(wd * t) - zeta * wn / wd * np.sin(wd * t))

    k = np.arange(1, 40)
    analytic = np.r_[1.0, dh(k * dt) - dh((k - 1) * dt)]
    ours = signal.lfilter(b, a, np.r_[1.0, np.zeros(39)])
    np.testing.assert_allclose(ours, analytic, rtol=1e-9, atol=1e-12)


def test_generator_noise_and_harmonics():
    model = ModalModel([20.0], [0.02], np.ones((3, 1)))
    clean = ambient_accelerations(model, AmbientSettings(200.0, 50.0, 0.0), rng=1).data
    noisy = ambient_accelerations(model, AmbientSettings(200.0, 50.0, 0.1), rng=1).data
    ratio = np.std(noisy - clean, axis=1) / np.std(clean, axis=1)
    np.testing.assert_allclose(ratio, 0.1, rtol=0.05)
    tone = Harmonic(33.0, np.array([1.0, 2.0, 3.0]))
    with_tone = ambient_accelerations(model, AmbientSettings(200.0, 50.0, 0.0, (tone,)), rng=1)
    t = np.arange(clean.shape[1]) / 200.0
    np.testing.assert_allclose(with_tone.data - clean,
                               np.array([[1.0], [2.0], [3.0]]) * np.cos(2 * np.pi * 33 * t),
                               atol=1e-9)


def test_lsfd_recovers_exact_complex_shapes():
    fs, n_lags = 200.0, 1500
    f, zeta = np.array([20.0, 22.0, 47.0]), np.array([0.02, 0.01, 0.015])
    wn = 2 * np.pi * f
    poles = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    rng = np.random.default_rng(5)
    shapes = rng.standard_normal((6, 3)) + 0.3j * rng.standard_normal((6, 3))
    gains = rng.standard_normal((2, 3)) + 0.2j * rng.standard_normal((2, 3))
    tau = np.arange(n_lags)
    values = np.zeros((n_lags, 6, 2))
    for i in range(3):
        term = (np.exp(poles[i] / fs) ** tau)[:, None, None] * np.outer(shapes[:, i], gains[:, i])
        values += 2 * term.real
    half = positive_power_spectra(Correlations(values, fs, (0, 1), 10**7), window_end=0.1)
    fit = lsfd_shapes(half, poles, gains.T, 10.0, 60.0)
    for i in range(3):
        assert mac_matrix(fit.shapes[:, i], shapes[:, i])[0, 0] > 1 - 1e-9
        ratio = fit.shapes[:, i] / shapes[:, i]
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-6)  # same complex scale
    assert fit.relative_residual < 1e-4


def test_shape_indicators():
    real = np.array([1.0, -2.0, 0.5, 3.0]) * np.exp(0.7j)
    assert modal_phase_collinearity(real) == pytest.approx(1.0)
    assert shape_complexity(real) == pytest.approx(0.0, abs=1e-12)
    circular = np.exp(1j * np.linspace(0, 2 * np.pi, 8, endpoint=False))
    assert shape_complexity(circular) == pytest.approx(0.5)
    rng = np.random.default_rng(0)
    many = rng.standard_normal((20, 7)) + 1j * rng.standard_normal((20, 7))
    mpc, mpd = shape_quality(many)
    reference = np.array([_reference_quality(s) for s in many])
    np.testing.assert_allclose(mpc, reference[:, 0], atol=1e-12)
    np.testing.assert_allclose(mpd, reference[:, 1], atol=1e-9)
    assert mean_phase_deviation(real) == pytest.approx(0.0, abs=1e-9)


@pytest.fixture(scope="module")
def bogie_record():
    return ambient_accelerations(bogie_frame_model(18, rng=0), AmbientSettings(), rng=11)


def test_efdd_finds_the_six_modes(bogie_record):
    model = bogie_frame_model(18, rng=0)
    welch = welch_cross_spectra(bogie_record.data, 1024.0, 2048, fmax_hz=200.0)
    modes = efdd_modes(welch, 30.0, 130.0)
    found = np.array([m.frequency_hz for m in modes])
    for f_true in model.frequencies_hz:
        # EFDD on a 30 s record (29 Welch averages) is a cross-check: ±1.5 %
        assert np.min(np.abs(found - f_true)) / f_true < 0.015
    separated = found[(found > 82) & (found < 85)]
    assert separated.size == 2
    manual = efdd_modes(welch, 30.0, 130.0, frequencies_hz=[43.8, 102.6])
    np.testing.assert_allclose([m.frequency_hz for m in manual], [43.8, 102.6], rtol=0.015)
    for mode in manual:
        assert 0.004 < mode.damping_ratio < 0.04


def test_harmonic_is_flagged_not_reported():
    model = bogie_frame_model(18, rng=0)
    tone = Harmonic(150.0, np.linspace(0.5, 1.0, 18))
    record = ambient_accelerations(model, AmbientSettings(harmonics=(tone,)), rng=5)
    with threadpool_limits(1):
        result = operational_modal_analysis(record, settings=OmaSettings(fmin_hz=30,
                                                                         fmax_hz=160))
    assert result.selection is not None
    assert [round(h.frequency_hz) for h in result.selection.harmonics] == [150]
    assert np.all(np.abs(result.modes.frequencies_hz - 150.0) > 2.0)
    assert len(result.modes) == 6
    assert result.to_dict()["harmonics_hz"][0] == pytest.approx(150.0, abs=0.1)


def test_white_noise_gives_no_modes():
    noise = np.random.default_rng(9).standard_normal((8, 30 * 512))
    with threadpool_limits(1):
        result = operational_modal_analysis(noise, 512.0, OmaSettings(fmin_hz=10, fmax_hz=100,
                                                                      max_order=32))
        ssi = operational_modal_analysis(noise, 512.0, OmaSettings(method="ssi", fmin_hz=10,
                                                                   fmax_hz=100))
    assert len(result.modes) == 0
    assert len(ssi.modes) == 0


def test_manual_selection_and_bad_manual_frequency(bogie_record):
    settings = OmaSettings(fmin_hz=30, fmax_hz=130, frequencies_hz=[62.0, 118.0])
    with threadpool_limits(1):
        result = operational_modal_analysis(bogie_record, settings=settings)
        assert np.allclose(result.modes.frequencies_hz, [62.0, 118.0], rtol=0.01)
        with pytest.raises(InputError, match="75"):
            operational_modal_analysis(
                bogie_record, settings=OmaSettings(fmin_hz=30, fmax_hz=130,
                                                   frequencies_hz=[75.0])
            )


def test_correlations_from_generator_match_theory():
    # single mode, long record: lag-1 correlation ratio equals the theoretical decay
    model = ModalModel([10.0], [0.05], np.ones((1, 1)))
    record = ambient_accelerations(model, AmbientSettings(100.0, 2000.0, 0.0), rng=3)
    corr = correlation_functions(record.data, 100.0, 200).values[:, 0, 0]
    poles = ssi_cov_poles(Correlations(corr[:, None, None], 100.0, (0,), record.n_samples),
                          block_rows=20, max_states=2)
    assert poles.frequencies_hz[0] == pytest.approx(10.0, rel=0.005)
    assert poles.damping_ratios[0] == pytest.approx(0.05, rel=0.1)


def test_recording_and_array_inputs_agree_and_progress_is_reported(bogie_record):
    calls = []
    settings = OmaSettings(fmin_hz=30, fmax_hz=130, max_order=24, references=[14, 11, 7])
    with threadpool_limits(1):
        from_record = operational_modal_analysis(
            bogie_record, settings=settings, progress=lambda *a: calls.append(a)
        )
        from_array = operational_modal_analysis(bogie_record.data, 1024.0, settings)
    np.testing.assert_allclose(from_record.modes.frequencies_hz, from_array.modes.frequencies_hz)
    assert from_record.modes.coordinates == tuple(bogie_record.channel_names)
    tasks = {c[0] for c in calls}
    assert {"correlations", "polymax orders", "selection"} <= tasks
    assert ("polymax orders", 24, 24) in calls
    with pytest.raises(InputError):
        operational_modal_analysis(bogie_record.data, None, settings)


def test_stabilization_plot_is_a_png(bogie_record, tmp_path):
    from railmodal.plots.stabilization import plot_stabilization

    with threadpool_limits(1):
        result = operational_modal_analysis(
            bogie_record, settings=OmaSettings(fmin_hz=30, fmax_hz=130, max_order=20)
        )
    out = tmp_path / "diagram.png"
    plot_stabilization(result.diagram, out, result.selection, fmin_hz=30, fmax_hz=130)
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".diagram*"))  # no temporary file left behind
