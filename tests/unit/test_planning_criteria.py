"""Transmissibility (Eq. 12), the Eq. 13 band and the isolation criteria (Eq. 9–11, 14).

Truths: closed-form values of Eq. 12 (λ = 0, 1, √2), the defining equality of Eq. 13 at
the band edges, a brute-force dense-grid solution of Eq. 13, and the literal windows of
Eq. 10/11 against the per-mode decomposition the plan uses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.planning import (
    avoid_band,
    band_criterion,
    builtin_criteria,
    check_margins,
    sequence_passes,
    transmissibility,
    transmissibility_criterion,
)

zetas = st.floats(min_value=1e-4, max_value=0.5)


@given(zetas)
def test_eq12_closed_form_points(zeta):
    assert transmissibility(0.0, zeta) == pytest.approx(1.0)
    assert transmissibility(math.sqrt(2), zeta) == pytest.approx(1.0, rel=1e-12)
    peak = math.sqrt(1 + 4 * zeta**2) / (2 * zeta)
    assert transmissibility(1.0, zeta) == pytest.approx(peak, rel=1e-12)


def test_eq12_undamped_limit_and_broadcast():
    lam = np.array([0.5, 2.0, 3.0])
    np.testing.assert_allclose(transmissibility(lam, 0.0), 1 / np.abs(1 - lam**2))
    assert transmissibility(lam[:, None], np.array([0.01, 0.05])).shape == (3, 2)


@settings(max_examples=25, deadline=None)
@given(st.floats(1e-4, 0.01), st.floats(0.02, 0.2), st.floats(0.005, 0.2))
def test_eq13_edges_satisfy_the_defining_equality(z_low, z_high, threshold):
    band = avoid_band(z_low, z_high, threshold)
    for lam in (band.lower_ratio, band.upper_ratio):
        diff = transmissibility(lam, z_low) - transmissibility(lam, z_high)
        assert diff == pytest.approx(threshold * transmissibility(lam, z_high), rel=1e-8)
    assert 0 < band.lower_ratio < 1 < band.upper_ratio < math.sqrt(2)


def test_eq13_band_matches_brute_force_grid():
    lam = np.linspace(0.5, 1.4, 900_001)
    inside = (transmissibility(lam, 0.001) - transmissibility(lam, 0.05)
              > 0.03 * transmissibility(lam, 0.05))
    band = avoid_band()
    assert lam[inside].min() == pytest.approx(band.lower_ratio, abs=2e-6)
    assert lam[inside].max() == pytest.approx(band.upper_ratio, abs=2e-6)
    assert band.contains(1.0) and not band.contains(0.82) and not band.contains(1.20)


def test_eq13_band_widens_with_a_smaller_threshold():
    wide = avoid_band(threshold=0.01)
    narrow = avoid_band(threshold=0.1)
    assert wide.lower_ratio < narrow.lower_ratio < 1 < narrow.upper_ratio < wide.upper_ratio


@pytest.mark.parametrize("kwargs, field", [
    ({"damping_low": 0.05, "damping_high": 0.01}, "damping_high"),
    ({"damping_low": -0.1}, "damping_low"),
    ({"threshold": 0.0}, "threshold"),
    ({"damping_high": 0.8}, "damping_high"),
    ({"damping_low": 0.049, "damping_high": 0.05, "threshold": 5.0}, "threshold"),
])
def test_eq13_bad_parameters(kwargs, field):
    with pytest.raises(InputError) as err:
        avoid_band(**kwargs)
    assert err.value.field == field


def test_builtin_factors():
    crit = builtin_criteria()
    assert (crit["eq9"].lower_factor, crit["eq9"].upper_factor, crit["eq9"].modes) == (
        0.7, 1.414, "first")
    assert (crit["eq10"].lower_factor, crit["eq10"].upper_factor) == (0.7, 1.414)
    assert (crit["eq11"].lower_factor, crit["eq11"].upper_factor) == (0.85, 1.15)
    assert crit["eq14"].band is not None


def test_margins_sign_and_edges():
    m = check_margins(np.array([0.5, 0.85, 1.0, 1.15, 1.3]), 0.85, 1.15)
    np.testing.assert_allclose(m, [35.0, 0.0, -15.0, 0.0, 15.0], atol=1e-12)
    assert not np.any(m[[1, 3]] > 0)  # an edge violates (strict inequalities)


mode_lists = st.lists(st.floats(5.0, 500.0), min_size=1, max_size=8)


@settings(max_examples=200, deadline=None)
@given(mode_lists, st.lists(st.floats(0.1, 1000.0), min_size=1, max_size=30),
       st.sampled_from([(0.7, 1.414), (0.85, 1.15), (0.8267, 1.1975)]))
def test_eq10_windows_equal_per_mode_bands(modes, excitations, factors):
    lower, upper = factors
    f = np.array(excitations)
    literal = sequence_passes(f, modes, lower, upper)
    per_mode = np.all(check_margins(f[:, None] / np.array(modes), lower, upper) > 0, axis=1)
    np.testing.assert_array_equal(literal, per_mode)


def test_sequence_window_between_modes():
    # 1.414·40 = 56.56 < f < 0.7·100 = 70: isolated from both modes
    assert sequence_passes([60.0], [40.0, 100.0], 0.7, 1.414)[0]
    assert not sequence_passes([55.0], [40.0, 100.0], 0.7, 1.414)[0]
    assert not sequence_passes([71.0], [40.0, 100.0], 0.7, 1.414)[0]


@pytest.mark.parametrize("lower, upper", [(1.0, 1.2), (0.8, 0.9), (0.0, 1.2), (0.8, math.inf)])
def test_band_criterion_rejects_bad_factors(lower, upper):
    with pytest.raises(InputError):
        band_criterion("bad", lower, upper)


def test_transmissibility_criterion_description_names_its_band():
    crit = transmissibility_criterion("t", 0.002, 0.04, 0.05)
    assert crit.band.damping_low == 0.002
    assert f"{crit.lower_factor:.4f}" in crit.description
    assert crit.to_dict()["threshold"] == 0.05
