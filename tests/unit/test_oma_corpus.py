"""Issue 12 bars on the corpus of physical structures (:mod:`railmodal.oma.structures`).

Truth is independent of the identification: the eigenvalues and complex eigenvectors of the
state matrix of each mass–spring–dashpot structure; the records are its exact zero-order-hold
response to pink forces, with 30 % sensor noise and the disturbances of each case. Every
analysis runs with default settings and only the case's band (``fmin``, ``fmax``).

Bars (``polymax`` and ``ssi``): every true mode in the band found within 0.5 % (one reported
mode per true mode, so close pairs are split), no other mode reported, damping RMS error
≤ 10 % (relative), MAC ≥ 0.95 over the live channels. Cases the methods do not yet meet are
marked ``xfail(strict=True)`` with the measured shortfall, so that a fix shows up as XPASS.
The ``held_out`` cases were kept aside while the defaults were first tuned; they have been
evaluated since (issue 12, two sessions: the reference choice and the split of two-pole
clusters were developed on ``heldout_local_clip_hum_120hz``'s failure), so they are no
longer untouched. They are reported separately.

Bars for ``fdd`` (EFDD): every true mode at least 3 % from its neighbours (``(f₂ − f₁) / f₁``)
found within 0.5 %, damping within 30 % (relative). The closer pairs of the corpus are beyond
the resolution of a Welch spectrum and not scored for FDD.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from railmodal.modal import mac_matrix
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.structures import CORPUS, generate, true_modes

CASES = {case.name: case for case in CORPUS}

# measured shortfalls (see docs/oma.md); strict: a fix turns them into XPASS. Each MAC
# shortfall is the weaker member of a close pair carrying part of its partner's shape; it
# varies with the seed and falls with the record length (docs/oma.md, "Why one member of
# some close pairs has a low MAC")
KNOWN = {
    ("pairs_pink_100hz", "ssi"): "MAC 0.949 on the 10.89 Hz mode of the 0.8 % pair",
    ("local_drift_hum_200hz", "polymax"): "MAC 0.90 on the 23.63 Hz mode of the 0.75 % pair",
    ("heldout_drift_dead_150hz", "ssi"): "MAC 0.935 on the 17.55 Hz mode of the 0.9 % pair",
    (
        "heldout_local_clip_hum_120hz",
        "polymax",
    ): "7/7 found, MAC 0.467 on the 21.686 Hz mode (0.45 % pair; 0.499 without clipping)",
    (
        "heldout_local_clip_hum_120hz",
        "ssi",
    ): "7/7 found, MAC 0.388 on the 21.686 Hz mode (0.45 % pair), 0.856 on 15.02 Hz",
}

# FDD, per (case, true mode in Hz rounded to 0.001): measured on the branch ``oma``
KNOWN_FDD: dict[tuple[str, float], str] = {}


@dataclass(frozen=True)
class Score:
    """Comparison of one analysis with the truth."""

    missed: list[float]
    spurious: list[float]
    frequency_error_percent: list[float]
    damping_error_percent: list[float]
    macs: list[float]
    harmonics_hz: list[float]


def score(case, result) -> Score:
    """Pair each true mode with the nearest unused reported mode within 0.5 %."""
    truth = true_modes(case)
    low, high = case.band_hz
    inside = (truth.frequencies_hz >= low) & (truth.frequencies_hz <= high)
    tf, tz = truth.frequencies_hz[inside], truth.damping_ratios[inside]
    ts = truth.shapes[:, inside]
    live = np.ones(len(case.sensors), dtype=bool)
    if case.dead_channel is not None:
        live[case.dead_channel] = False
    found_f = result.modes.frequencies_hz
    found_z = result.modes.damping_ratios
    used: set[int] = set()
    missed, f_err, z_err, macs = [], [], [], []
    for i, f in enumerate(tf):
        error = np.abs(found_f - f) / f
        order = [j for j in np.argsort(error) if j not in used and error[j] <= 0.005]
        if not order:
            missed.append(float(f))
            continue
        j = int(order[0])
        used.add(j)
        f_err.append(100 * (found_f[j] - f) / f)
        z_err.append(100 * (found_z[j] - tz[i]) / tz[i])
        shape = result.modes[j].shape
        macs.append(float(mac_matrix(shape[live], ts[live, i])[0, 0]))
    spurious = [float(found_f[j]) for j in range(found_f.size) if j not in used]
    if result.selection is not None:
        harmonics = [h.frequency_hz for h in result.selection.harmonics]
    else:
        harmonics = list(result.modes.metadata.get("harmonics_hz", []))
    return Score(missed, spurious, f_err, z_err, macs, harmonics)


_RESULTS: dict[tuple[str, str], object] = {}


@pytest.fixture(scope="module")
def analysed():
    """Analyse a case once per method (records ≈ 0.3 s to make, analyses ≈ 0.2–0.7 s)."""

    def run(name: str, method: str):
        key = (name, method)
        if key not in _RESULTS:
            case = CASES[name]
            with threadpool_limits(1):
                result = operational_modal_analysis(
                    _record(name),
                    settings=OmaSettings(
                        method=method, fmin_hz=case.band_hz[0], fmax_hz=case.band_hz[1]
                    ),
                )
            _RESULTS[key] = score(case, result)
        return _RESULTS[key]

    return run


_RECORDS: dict[str, object] = {}


def _record(name: str):
    if name not in _RECORDS:
        _RECORDS[name] = generate(CASES[name])
    return _RECORDS[name]


def _params(held_out: bool):
    out = []
    for case in CORPUS:
        if case.held_out != held_out:
            continue
        for method in ("polymax", "ssi"):
            marks = (
                [pytest.mark.xfail(strict=True, reason=KNOWN[(case.name, method)])]
                if (case.name, method) in KNOWN
                else []
            )
            out.append(pytest.param(case.name, method, marks=marks, id=f"{case.name}-{method}"))
    return out


def _check(result: Score) -> None:
    assert not result.missed, f"missed {result.missed}"
    assert not result.spurious, f"spurious {result.spurious}"
    assert max(abs(e) for e in result.frequency_error_percent) <= 0.5
    assert np.sqrt(np.mean(np.square(result.damping_error_percent))) <= 10.0
    assert min(result.macs) >= 0.95


@pytest.mark.parametrize(("name", "method"), _params(held_out=False))
def test_tuning_cases_meet_the_bars(analysed, name, method):
    _check(analysed(name, method))


@pytest.mark.parametrize(("name", "method"), _params(held_out=True))
def test_held_out_cases_meet_the_bars(analysed, name, method):
    _check(analysed(name, method))


def _separated_modes():
    out = []
    for case in CORPUS:
        truth = true_modes(case)
        low, high = case.band_hz
        f = truth.frequencies_hz[(truth.frequencies_hz >= low) & (truth.frequencies_hz <= high)]
        for i, fi in enumerate(f):
            others = np.delete(f, i)
            apart = np.abs(others - fi) / np.minimum(others, fi)
            if np.all(apart >= 0.03):
                key = (case.name, round(float(fi), 3))
                marks = (
                    [pytest.mark.xfail(strict=True, reason=KNOWN_FDD[key])]
                    if key in KNOWN_FDD
                    else []
                )
                out.append(pytest.param(*key, marks=marks, id=f"{key[0]}-{key[1]}Hz"))
    return out


_FDD: dict[str, object] = {}


@pytest.mark.parametrize(("name", "true_hz"), _separated_modes())
def test_fdd_on_modes_three_percent_apart(name, true_hz):
    case = CASES[name]
    if name not in _FDD:
        with threadpool_limits(1):
            _FDD[name] = operational_modal_analysis(
                _record(name),
                settings=OmaSettings(
                    method="fdd", fmin_hz=case.band_hz[0], fmax_hz=case.band_hz[1]
                ),
            ).modes
    modes = _FDD[name]
    truth = true_modes(case)
    i = int(np.argmin(np.abs(truth.frequencies_hz - true_hz)))
    f_true, z_true = truth.frequencies_hz[i], truth.damping_ratios[i]
    assert len(modes) > 0
    j = int(np.argmin(np.abs(modes.frequencies_hz - f_true)))
    assert abs(modes.frequencies_hz[j] - f_true) / f_true <= 0.005, modes.frequencies_hz
    assert abs(modes.damping_ratios[j] - z_true) / z_true <= 0.30, modes.damping_ratios[j]


def test_drifting_line_is_flagged_not_reported(analysed):
    # the 30 → 34 Hz force line of this case: PolyMAX finds a pole cluster on it
    result = analysed("local_drift_hum_200hz", "polymax")
    assert any(30.0 <= h <= 34.5 for h in result.harmonics_hz), result.harmonics_hz
    assert not any(30.0 <= f <= 34.5 for f in result.spurious)


def test_truth_has_close_pairs_and_complex_modes():
    # the corpus is what the issue asks for: close pairs 0.3–1.5 %, non-proportional damping
    for case in CORPUS:
        truth = true_modes(case)
        gaps = np.diff(truth.frequencies_hz) / truth.frequencies_hz[:-1]
        assert np.any((gaps > 0.003) & (gaps < 0.015)), case.name
        complexity = np.abs(
            np.angle(truth.shapes[:, 0] / truth.shapes[np.argmax(np.abs(truth.shapes[:, 0])), 0])
        )
        assert np.max(np.minimum(complexity, np.pi - complexity)) > 1e-3, case.name


def test_generator_is_the_exact_sampled_response():
    # independent truth: scipy's zero-order-hold discretisation and state-space simulation
    from scipy import signal

    from railmodal.oma.structures import _state_matrix, build_structure, simulate_accelerations

    case = CASES["local_drift_hum_200hz"]
    structure = build_structure(case)
    fs, n = case.sample_rate_hz, structure.mass.shape[0]
    force = np.random.default_rng(5).standard_normal((n, 400))
    ours = simulate_accelerations(structure, force, fs)
    a_c, b_c = _state_matrix(structure)
    m_inv = np.linalg.inv(structure.mass)
    c_out = np.hstack([-m_inv @ structure.stiffness, -m_inv @ structure.damping])
    system = signal.cont2discrete((a_c, b_c, c_out, m_inv), 1 / fs, method="zoh")
    _, theirs, _ = signal.dlsim((*system[:4], 1 / fs), force.T)
    np.testing.assert_allclose(ours, theirs.T, rtol=1e-7, atol=1e-9 * np.abs(theirs).max())
    # the truth poles are the eigenvalues of the same state matrix
    truth = true_modes(case)
    poles = np.linalg.eigvals(a_c)
    poles = poles[poles.imag > 0]
    np.testing.assert_allclose(
        np.sort(np.abs(poles)) / (2 * np.pi), truth.frequencies_hz, rtol=1e-10
    )
