"""Done-when bars of the OMA issue on the six-mode, 18-channel synthetic bogie record.

Truth: the exact discrete-time generator (:mod:`railmodal.oma.synthetic`): 43.8, 62.0, 82.8,
84.2, 102.6, 118.0 Hz, 0.8–2.5 % damping, the 82.8/84.2 Hz pair with orthogonal shapes,
5 % noise, 30 s at 1024 Hz. Bars: every mode found, pair separated, no spurious mode,
frequency RMS error ≤ 0.15 %, damping RMS error ≤ 10 % (relative), MAC ≥ 0.98.
"""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from railmodal.modal import Mode, ModeSet
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.compare import pair_modes
from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

MODEL = bogie_frame_model(18, rng=0)
TRUTH = ModeSet(
    tuple(Mode(f, z, MODEL.shapes[:, i])
          for i, (f, z) in enumerate(zip(MODEL.frequencies_hz, MODEL.damping_ratios,
                                         strict=True))),
    tuple(f"ch{i + 1}" for i in range(18)),
)


def _errors(method: str, seeds: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    freq_err, damp_err, macs = [], [], []
    for seed in seeds:
        record = ambient_accelerations(MODEL, AmbientSettings(), rng=seed)
        with threadpool_limits(1):
            result = operational_modal_analysis(
                record, settings=OmaSettings(method=method, fmin_hz=30.0, fmax_hz=130.0)
            )
        found = result.modes
        assert len(found) == 6, f"seed {seed}: {np.round(found.frequencies_hz, 2)}"
        pairs = pair_modes(TRUTH, found, min_mac=0.5, max_frequency_change=0.01)
        assert len(pairs) == 6, f"seed {seed}: not every true mode paired"
        # the close pair is separated: two distinct modes near 82.8 and 84.2 Hz
        close = found.frequencies_hz[(found.frequencies_hz > 82) & (found.frequencies_hz < 85)]
        assert close.size == 2 and abs(close[1] - close[0]) > 0.7
        freq_err += [p.frequency_change_percent for p in pairs]
        damp_err += [p.damping_change_percent for p in pairs]
        macs += [p.mac for p in pairs]
    return np.array(freq_err), np.array(damp_err), np.array(macs)


def _check_bars(method: str, seeds: list[int]) -> None:
    freq_err, damp_err, macs = _errors(method, seeds)
    assert np.sqrt(np.mean(freq_err**2)) <= 0.15
    assert np.sqrt(np.mean(damp_err**2)) <= 10.0
    assert macs.min() >= 0.98


@pytest.mark.parametrize("method", ["polymax", "ssi"])
def test_eight_realisations_meet_the_bars(method):
    # ≈ 15 s per method single-threaded on a shared core; seeds 100–107 are the first eight
    _check_bars(method, list(range(100, 108)))
