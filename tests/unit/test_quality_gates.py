"""Quality gates before `identify decay`: no modes from a constant, white-noise, stationary
or too-short record; dead, NaN, clipped and duplicated channels are left out with a warning.

The free-decay test is checked against its nominal false-alarm rate on white noise (an
independent truth: stationary noise has no decay) and against exact decaying sinusoids.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from railmodal.errors import InputError
from railmodal.identify.free_decay import identify_free_decay
from railmodal.quality import decay_test, gate_channels, spike_count
from railmodal.recording import Channel, Recording
from tests._helpers import run_cli

RATE = 200.0


def _decay(modes=((2.0, 0.03), (7.0, 0.02)), duration=8.0, noise=0.0, seed=0, n_ch=3):
    rng = np.random.default_rng(seed)
    t = np.arange(round(RATE * duration)) / RATE
    data = np.zeros((n_ch, t.size))
    for f, zeta in modes:
        wd = 2 * math.pi * f
        sigma = zeta * wd / math.sqrt(1 - zeta**2)
        data += np.outer(
            rng.uniform(0.5, 1.5, n_ch) * rng.choice([-1, 1], n_ch),
            np.exp(-sigma * t) * np.cos(wd * t + 0.3),
        )
    return data + noise * rng.standard_normal(data.shape)


def _save(path, data, names=None):
    names = names or [f"a{i + 1}" for i in range(data.shape[0])]
    np.savez(path, data=data, fs=RATE, channels=np.array(names))
    return path


def _refused(code, err):
    lines = [line for line in err.splitlines() if line.strip()]
    return code == 2 and len(lines) == 1 and lines[0].startswith("railmodal: error:")


@pytest.mark.parametrize("kind", ["constant", "white", "white-seed-2", "ambient", "short"])
def test_no_modes_from_garbage(tmp_path, kind):
    rng = np.random.default_rng(2 if kind.endswith("2") else 0)
    if kind == "constant":
        data = np.ones((3, 1600))
    elif kind.startswith("white"):
        data = rng.standard_normal((3, 1600))
    elif kind == "ambient":  # a 5 Hz resonance driven by white noise: stationary, no decay
        b, a = signal.iirpeak(5.0, 20.0, fs=RATE)
        data = signal.lfilter(b, a, rng.standard_normal((3, 4000)), axis=1)
    else:  # 1 s: shorter than one period of the default fmin 0.3 Hz
        data = _decay(duration=1.0)
    out_json = tmp_path / "modes.json"
    code, out, err = run_cli(
        ["identify", "decay", _save(tmp_path / "r.npz", data), "--json", out_json]
    )
    assert _refused(code, err), (code, err, out)
    assert not out_json.exists()
    assert "Traceback" not in err


def test_bad_channels_are_left_out_and_the_modes_still_found(tmp_path):
    data = _decay(noise=1e-4, n_ch=3)
    clipped = np.clip(data[1], -0.3, 0.3)
    with_nan = data[2].copy()
    with_nan[50:60] = np.nan
    full = np.vstack([data, data[0], np.full(data.shape[1], 0.7), clipped, with_nan])
    names = ["a1", "a2", "a3", "copy", "dead", "clip", "nan"]
    code, _, err = run_cli(
        [
            "identify",
            "decay",
            _save(tmp_path / "r.npz", full, names),
            "--fmax",
            "10",
            "--json",
            tmp_path / "m.json",
        ],
    )
    assert code == 0, err
    for name, word in (
        ("copy", "same samples as channel a1"),
        ("dead", "equal"),
        ("clip", "clipped"),
        ("nan", "non-finite"),
    ):
        assert any(
            line.startswith(f"railmodal: warning: {name}: ") and word in line and "excluded" in line
            for line in err.splitlines()
        ), (name, err)
    import json

    document = json.loads((tmp_path / "m.json").read_text())
    assert document["channels"] == ["a1", "a2", "a3"]
    era = sorted(m["damped_frequency_hz"] for m in document["modes"] if m["method"] == "era")
    assert era == pytest.approx([2.0, 7.0], rel=1e-3)
    assert {q["channel"] for q in document["quality"] if q["excluded"]} == {
        "copy",
        "dead",
        "clip",
        "nan",
    }


@pytest.mark.slow
def test_decay_test_false_alarm_rate_on_white_noise():
    rng = np.random.default_rng(12)
    hits = sum(
        decay_test(rng.standard_normal((3, 1600)), RATE, 0.3, 20.0).significant for _ in range(300)
    )
    # two tests at 1 % each: at most ~2 % expected; 5 % leaves room for 300 draws
    assert hits / 300 <= 0.05, hits


@pytest.mark.parametrize("zeta", [0.002, 0.02, 0.3])
@pytest.mark.parametrize("noise", [0.0, 1e-3])
def test_decay_test_detects_true_decays(zeta, noise):
    data = _decay(modes=((3.0, zeta),), duration=10.0, noise=noise)
    result = decay_test(data, RATE, 0.3, 20.0)
    assert result.significant, result
    # the fitted decay rate of the energy is 2 ζ ω for a noise-free, lightly damped mode
    if noise == 0 and zeta <= 0.02:
        assert result.decay_rate_per_s == pytest.approx(2 * zeta * 2 * math.pi * 3.0, rel=0.05)


def test_spike_count_ignores_smooth_signals_and_finds_spikes():
    smooth = _decay(modes=((9.0, 0.05),), duration=8.0)[0] * 1e3
    assert spike_count(smooth) == 0
    noisy = smooth + np.random.default_rng(1).standard_normal(smooth.size)
    assert spike_count(noisy) == 0
    spiky = noisy.copy()
    spiky[[900, 1100, 1501]] += 400.0  # where the decay has reached the noise
    assert spike_count(spiky) == 3


def test_gate_refuses_when_nothing_is_left():
    rec = Recording(
        data=np.zeros((2, 1000)), sample_rate_hz=RATE, channels=(Channel("x"), Channel("y"))
    )
    with pytest.raises(InputError, match=r"no usable channel left \(constant"):
        gate_channels(rec, fmin_hz=0.3)
    with pytest.raises(InputError, match="need at least 64"):
        gate_channels(Recording(data=np.ones((1, 10)), sample_rate_hz=RATE), fmin_hz=None)


def test_library_refusal_names_the_reason():
    rng = np.random.default_rng(5)
    with pytest.raises(InputError, match="no free decay"):
        identify_free_decay(rng.standard_normal((2, 3000)), RATE, source_name="noise.npz")
