"""Reference choice (:mod:`railmodal.oma.references`) on records with a known modal layout.

Truth: records mixed from narrow-band sources with known mixing (which channel sees which
source); the test is whether the chosen references observe every source.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from railmodal.errors import InputError
from railmodal.oma.references import independent_references
from railmodal.signal.spectra import welch_cross_spectra

FS = 500.0


def _sources(frequencies_hz, n, rng, q=30.0):
    out = []
    for f0 in frequencies_hz:
        b, a = signal.iirpeak(f0, q, fs=FS)
        out.append(signal.lfilter(b, a, rng.standard_normal(n)))
    return np.array(out)


def test_each_source_seen_by_one_channel_gets_a_reference():
    rng = np.random.default_rng(4)
    n = 60_000
    sources = _sources((20.0, 45.0, 80.0), n, rng)
    mixing = 0.05 * rng.standard_normal((8, 3))
    mixing[2, 0] = mixing[5, 1] = mixing[7, 2] = 1.0
    y = mixing @ sources + 0.01 * rng.standard_normal((8, n))
    refs = independent_references(welch_cross_spectra(y, FS, 1024), 3, 5.0, 120.0)
    assert set(refs) == {2, 5, 7}


def test_weak_partner_of_a_close_pair_seen_by_one_sensor_gets_a_reference():
    # a strong mode seen by channels 0–3 and, 0.5 % above it (merged at the coarse
    # resolution), a weak mode seen by channel 4 only: it shows in the second singular
    # vector only; a second strong mode at 45 Hz on channels 0–3 with another shape
    rng = np.random.default_rng(11)
    n = 120_000
    sources = _sources((20.0, 20.1, 45.0), n, rng, q=200.0)
    mixing = np.zeros((5, 3))
    mixing[:4, 0] = [1.0, 0.8, 0.5, 0.2]
    mixing[4, 1] = 0.3
    mixing[:4, 2] = [0.2, -0.6, 1.0, 0.9]
    y = mixing @ sources + 0.01 * rng.standard_normal((5, n))
    full = welch_cross_spectra(y, FS, 256)
    refs = independent_references(full, 3, 5.0, 100.0)
    assert 4 in refs, refs
    assert len(set(refs)) == 3


def test_bad_input():
    y = np.random.default_rng(0).standard_normal((3, 4096))
    full = welch_cross_spectra(y, FS, 256)
    with pytest.raises(InputError):
        independent_references(full, 4)
    half = welch_cross_spectra(y, FS, 256, references=[0])
    with pytest.raises(InputError):
        independent_references(half, 1)
    assert len(independent_references(full, 3)) == 3  # white noise: still three channels


def test_shared_opening_is_independent_of_channel_units():
    # the reference choosers' shared opening scales every channel to a unit noise floor:
    # a channel recorded in other units (x 1000) gives the same singular values, and the
    # peaks it returns are at the sources' frequencies (iirpeak truth)
    from railmodal.signal.spectra import noise_floor_singular_vectors, prominent_peaks

    rng = np.random.default_rng(9)
    n = 60_000
    src = _sources([40.0, 95.0], n, rng)
    mixing = np.array([[1.0, 0.1], [0.2, 1.0], [0.6, 0.6]])
    data = mixing @ src + 0.05 * rng.standard_normal((3, n))
    scaled = data * np.array([[1.0], [1000.0], [1.0]])
    one = welch_cross_spectra(data, FS, 1024)
    other = welch_cross_spectra(scaled, FS, 1024)
    _, s_one = noise_floor_singular_vectors(one, 2, 10.0, 200.0)
    _, s_other = noise_floor_singular_vectors(other, 2, 10.0, 200.0)
    np.testing.assert_allclose(s_other, s_one, rtol=1e-9)
    band = one.frequencies_hz[(one.frequencies_hz >= 10.0) & (one.frequencies_hz <= 200.0)]
    peaks = prominent_peaks(s_one[:, 0], 2, min_prominence_db=3.0)
    assert sorted(np.round(band[peaks])) == pytest.approx([40.0, 95.0], abs=1.0)
    with pytest.raises(InputError, match="n_references"):
        noise_floor_singular_vectors(one, 4, 10.0, 200.0)
