"""The real record of issue 12: the Palisaden CLT building (pyOMA2's test data).

``pyoma2/test_data/palisaden/Palisaden_dataset.npy`` (540 000 samples × 6 channels at
100 Hz) is taken at test time from the PyPI wheel ``pyoma-2==0.6.0`` with ``pip download``
and cached under ``$RAILMODAL_TEST_CACHE`` (default ``~/.cache/railmodal-tests``); without a
network the tests are skipped. Published modes: 1.882, 2.422 and 2.687 Hz. The record also
carries a fourth, weaker mode near 3.62 Hz (a peak ≈ 30 dB above the noise floor of the
first singular value, found by all three methods and not in the published list); it is
accepted, nothing else is.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from railmodal.oma.analysis import OmaSettings, operational_modal_analysis

PUBLISHED_HZ = (1.882, 2.422, 2.687)
FOURTH_HZ = 3.62
MEMBER = "pyoma2/test_data/palisaden/Palisaden_dataset.npy"


def _cache_dir() -> Path:
    root = os.environ.get("RAILMODAL_TEST_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "railmodal-tests"


@pytest.fixture(scope="module")
def palisaden_npz() -> Path:
    """Path of the record as an NPZ (``data`` channels × samples, ``fs`` = 100 Hz)."""
    cache = _cache_dir()
    target = cache / "palisaden.npz"
    if target.exists():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    wheels = list(cache.glob("pyoma_2-0.6.0-*.whl"))
    if not wheels:
        try:
            done = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pip",
                    "download",
                    "pyoma-2==0.6.0",
                    "--no-deps",
                    "--disable-pip-version-check",
                    "-q",
                    "-d",
                    str(cache),
                ],
                capture_output=True,
                text=True,
                timeout=300,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            pytest.skip(f"cannot fetch pyoma-2==0.6.0 ({exc})")
        wheels = list(cache.glob("pyoma_2-0.6.0-*.whl"))
        if done.returncode != 0 or not wheels:
            pytest.skip(
                "pyoma-2==0.6.0 not downloadable (offline?): "
                + (done.stderr.strip().splitlines() or ["no output"])[-1]
            )
    with zipfile.ZipFile(wheels[0]) as archive, archive.open(MEMBER) as handle:
        samples = np.load(handle)
    partial = cache / "palisaden.tmp.npz"
    np.savez(partial, data=np.ascontiguousarray(samples.T), fs=100.0)
    partial.replace(target)
    return target


@pytest.fixture(scope="module")
def palisaden(palisaden_npz):
    with np.load(palisaden_npz) as archive:
        return archive["data"], float(archive["fs"])


@pytest.mark.parametrize("method", ["polymax", "ssi", "fdd"])
def test_default_settings_find_the_published_modes(palisaden, method):
    data, fs = palisaden
    assert data.shape == (6, 540_000)
    result = operational_modal_analysis(
        data, fs, OmaSettings(method=method, fmin_hz=0.5, fmax_hz=5.0)
    )
    found = result.modes.frequencies_hz
    for published in PUBLISHED_HZ:
        error = np.min(np.abs(found - published)) / published
        assert error <= 0.005, f"{published} Hz: nearest {found}"
    for f in found:
        near_published = min(abs(f - p) / p for p in PUBLISHED_HZ) <= 0.005
        assert near_published or abs(f - FOURTH_HZ) / FOURTH_HZ <= 0.01, f"spurious {f:.3f} Hz"
    assert np.all((result.modes.damping_ratios > 0.005) & (result.modes.damping_ratios < 0.04))
    for mode in result.modes:  # well above the noise floor, not harmonics
        assert mode.extra["significance_db"] > 20
        assert mode.extra["verdict"] == "mode"


def test_cli_on_the_real_record(palisaden_npz, tmp_path):
    out = tmp_path / "pal.json"
    png = tmp_path / "pal.png"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "railmodal",
            "oma",
            str(palisaden_npz),
            "--fmin",
            "0.5",
            "--fmax",
            "5",
            "--json",
            str(out),
            "--stabilization",
            str(png),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    found = sorted(m["frequency_hz"] for m in doc["modes"])
    assert len(found) >= 3
    for published in PUBLISHED_HZ:
        assert min(abs(f - published) / published for f in found) <= 0.005
    assert png.read_bytes()[:4] == b"\x89PNG"
