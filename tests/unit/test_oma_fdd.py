"""EFDD's bell / correlation-function estimator against single-DOF truths.

Truth: an SDOF of natural frequency ``f_n`` and damping ``ζ`` sampled at ``fs`` has the
discrete-time poles ``z = exp(s Δt)``, ``s = −ζω_n ± jω_n sqrt(1 − ζ²)``; driven by white
noise it is exactly the AR(2) process ``x[k] = 2 Re z · x[k−1] − |z|² x[k−2] + e[k]``, whose
power spectrum is ``1 / |1 − a₁ e^{−jωΔt} − a₂ e^{−2jωΔt}|²`` in closed form and whose
correlation is ``C |z|^k cos(θk − φ)``: the same decay rate and damped frequency.
"""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.oma.fdd import efdd_modes, hann_lag_window, sdof_from_bell
from railmodal.signal.spectra import welch_cross_spectra

FS, FN, ZETA = 50.0, 2.0, 0.01


def _ar2(fn: float, zeta: float, fs: float) -> tuple[float, float]:
    wn = 2 * np.pi * fn
    z = np.exp((-zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)) / fs)
    return 2 * z.real, -(abs(z) ** 2)


def _simulate(fn: float, zeta: float, fs: float, duration_s: float, seed: int) -> np.ndarray:
    a1, a2 = _ar2(fn, zeta, fs)
    e = np.random.default_rng(seed).standard_normal(int(duration_s * fs))
    x = np.zeros(e.size)
    x1 = x2 = 0.0
    for k, ek in enumerate(e):  # exact recursion (a few 10⁵ steps)
        x1, x2 = a1 * x1 + a2 * x2 + ek, x1
        x[k] = x1
    return x


@pytest.mark.parametrize(("fn", "zeta"), [(2.0, 0.01), (7.5, 0.02), (12.0, 0.005)])
def test_closed_form_sdof_spectrum(fn, zeta):
    # the exact spectrum on a grid fine enough that the correlation decays to 0.1 within a
    # quarter of 1/Δf; the bell is the peak down to 1/17 of its height (±4 half-power widths)
    a1, a2 = _ar2(fn, zeta, FS)
    n_fft = int(np.ceil(FS * 5 * np.log(10) / (2 * np.pi * zeta * fn)))  # Δf = fs / N exactly
    df = FS / n_fft
    f = np.arange(0.0, FS / 2 + df / 2, df)
    zz = np.exp(-2j * np.pi * f / FS)
    spectrum = 1 / np.abs(1 - a1 * zz - a2 * zz**2) ** 2
    peak = int(np.argmax(spectrum))
    inside = np.flatnonzero(spectrum >= spectrum[peak] / 17)
    lo, hi = inside[0], inside[-1]
    f_est, z_est = sdof_from_bell(spectrum[lo : hi + 1], lo, df, FS)
    assert abs(f_est - fn) / fn < 1e-3  # truncating the (asymmetric) bell: ≤ 0.015 %
    # the cut's damping bias (+5.5 … +6 % with the envelope-weighted fit) is corrected on
    # the SDOF model of the estimate; what is left: ≤ 0.73 %
    assert abs(z_est - zeta) / zeta < 0.01
    _, z_raw = sdof_from_bell(spectrum[lo : hi + 1], lo, df, FS, correct_truncation=False)
    assert 0.04 < (z_raw - zeta) / zeta < 0.08  # the bias the correction removes
    # a narrow bell (±1 half-power width, down to 1/5 of the peak): still within 5 %
    inside = np.flatnonzero(spectrum >= spectrum[peak] / 5)
    f_n5, z_n5 = sdof_from_bell(spectrum[inside[0] : inside[-1] + 1], inside[0], df, FS)
    assert abs(f_n5 - fn) / fn < 1e-3
    assert abs(z_n5 - zeta) / zeta < 0.05
    # the whole spectrum (no truncation) is nearly exact
    f_all, z_all = sdof_from_bell(spectrum, 0, df, FS)
    assert abs(f_all - fn) / fn < 1e-4
    assert abs(z_all - zeta) / zeta < 0.005


def test_hann_lag_window_is_the_welch_bias():
    # the closed form against the direct autocorrelation of a sampled periodic Hann window
    n = 400
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    direct = np.correlate(w, w, mode="full")[n - 1 :]
    np.testing.assert_allclose(
        hann_lag_window(np.arange(n) / n), direct / direct[0], rtol=0, atol=1e-9
    )


def test_welch_of_the_simulated_sdof():
    # two channels (rank one plus nothing), one hour at 50 Hz, four independent records:
    # EFDD of the Welch matrix (20 s Hann segments) must find one mode near the truth
    estimates = []
    for seed in range(4):
        x = _simulate(FN, ZETA, FS, 3600.0, seed)
        spectra = welch_cross_spectra(np.vstack([x, -0.5 * x]), FS, int(20 * FS), fmax_hz=10.0)
        modes = efdd_modes(spectra, 0.5, 10.0)
        assert len(modes) == 1, [m.frequency_hz for m in modes]
        estimates.append((modes[0].frequency_hz, modes[0].damping_ratio))
    f_est, z_est = np.array(estimates).T
    assert np.max(np.abs(f_est - FN) / FN) < 2e-3
    assert abs(np.mean(z_est) - ZETA) / ZETA < 0.10  # mean of four: the window bias removed
    assert np.max(np.abs(z_est - ZETA) / ZETA) < 0.20


def test_fdd_module_has_no_top_level_scipy_signal_import():
    # scipy.signal costs ~1-2 s at start-up; fdd imports it inside the functions that need it
    # (its dependency railmodal.signal.spectra still imports it at module level)
    import ast
    import inspect

    import railmodal.oma.fdd as fdd

    tree = ast.parse(inspect.getsource(fdd))
    names = []
    for node in tree.body:
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names += [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
    assert not [n for n in names if n.startswith("scipy")], names
