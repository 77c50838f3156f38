"""Fuzz suite: hypothesis corrupts every reader's input and every configuration type; each
command must give "exit 2 with one line" or a valid result (exit 0), never a traceback,
within a time bound.

Runs derandomized in CI (tests/conftest.py). To look for new failing cases run
``RAILMODAL_FUZZ_FACTOR=20 python -m pytest tests/integration/test_fuzz_inputs.py
--hypothesis-profile=explore --hypothesis-seed=random`` (see docs/recordings.md,
"Finding new bad inputs").
"""

from __future__ import annotations

import contextlib
import copy
import json
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.io.readers.hdf5_probe import PROBE_BASE_TIMEOUT_S
from railmodal.recording import Channel, Recording
from tests._helpers import CORRUPTIONS, corrupt, one_line_error
from tests._helpers import run_cli as run_cli_streams

TIME_LIMIT_S = PROBE_BASE_TIMEOUT_S + 10.0
"""Longest a single corrupted input may take to be read or refused (s): a corrupt HDF5
header that loops the HDF5 library is refused when its structure probe times out (20 s)."""


def fuzz(examples: int):
    """Hypothesis settings of one fuzz test: ``examples`` per CI run, times the factor in
    ``RAILMODAL_FUZZ_FACTOR`` (for exploring runs)."""
    factor = max(1, int(os.environ.get("RAILMODAL_FUZZ_FACTOR", "1") or 1))
    return settings(
        max_examples=examples * factor,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


def run_cli(args) -> tuple[int, str, str, float]:
    """:func:`tests._helpers.run_cli` and its wall time: (exit code, stdout, stderr, s).

    (The name is kept so that the test functions' source, and with it the derandomized
    examples hypothesis draws for them, stay as they were.)
    """
    start = time.perf_counter()
    code, out, err = run_cli_streams(args)
    return code, out, err, time.perf_counter() - start


def assert_refused_or_valid(code, err, elapsed, context=""):
    """Exit 2 with exactly one ``railmodal: error:`` line, or exit 0; never a traceback."""
    assert "Traceback" not in err, (context, err)
    assert elapsed < TIME_LIMIT_S, (context, elapsed)
    if code == 0:
        return
    assert code == 2, (context, code, err)
    assert one_line_error(err), (context, err)


# --- readers --------------------------------------------------------------------------
def _recording() -> Recording:
    rng = np.random.default_rng(3)
    t = np.arange(256) / 128.0
    data = np.vstack([np.sin(2 * math.pi * 5 * t), 0.5 * rng.standard_normal(t.size)])
    return Recording(
        data=data,
        sample_rate_hz=128.0,
        channels=(Channel("a1", unit="m/s^2"), Channel("a2", unit="m/s^2")),
    )


def _wav(path: Path) -> None:
    from scipy.io import wavfile

    wavfile.write(path, 128, (_recording().data.T * 10000).astype(np.int16))


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    """One valid small file per readable format."""
    from railmodal.io.writers import write_recording

    folder = tmp_path_factory.mktemp("originals")
    files = {}
    for suffix in ("npz", "csv", "h5", "uff"):
        files[suffix] = write_recording(_recording(), folder / f"rec.{suffix}")
    _wav(folder / "rec.wav")
    files["wav"] = folder / "rec.wav"
    try:
        from scipy.io import savemat

        savemat(folder / "rec.mat", {"data": _recording().data, "fs": 128.0})
        files["mat"] = folder / "rec.mat"
    except ImportError:  # pragma: no cover - scipy is a dependency
        pass
    return {key: Path(path).read_bytes() for key, path in files.items()}


@pytest.mark.parametrize("fmt", ["npz", "csv", "h5", "uff", "wav", "mat"])
@fuzz(10)
@given(how=CORRUPTIONS)
def test_corrupted_recordings(originals, tmp_path, fmt, how):
    if fmt not in originals:
        pytest.skip(f"no {fmt} writer")
    path = tmp_path / f"bad.{fmt}"
    path.write_bytes(corrupt(originals[fmt], how))
    code, _, err, elapsed = run_cli(["data", "info", path])
    assert_refused_or_valid(code, err, elapsed, (fmt, how))
    code, _, err, elapsed = run_cli(["data", "convert", path, tmp_path / "out.npz"])
    assert_refused_or_valid(code, err, elapsed, (fmt, how, "convert"))


# --- configuration documents -------------------------------------------------------------
odd_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.sampled_from([0, -1, 1e308, -1e308, 1e-320, math.inf, -math.inf, math.nan, 1e12, 84]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.integers(-5, 5), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _paths(document, prefix=()):
    """Every key path of a nested document (mappings and lists)."""
    if isinstance(document, dict):
        for key, value in document.items():
            yield (*prefix, key)
            yield from _paths(value, (*prefix, key))
    elif isinstance(document, list):
        for index, value in enumerate(document):
            yield (*prefix, index)
            yield from _paths(value, (*prefix, index))


def mutate(document, data) -> dict:
    """Replace, delete or add one entry of ``document`` (hypothesis draws which)."""
    doc = copy.deepcopy(document)
    paths = list(_paths(doc))
    path = data.draw(st.sampled_from(paths))
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    action = data.draw(st.sampled_from(["replace", "delete", "add"]))
    if action == "replace":
        parent[path[-1]] = data.draw(odd_values)
    elif action == "delete":
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[data.draw(st.text(min_size=1, max_size=8))] = data.draw(odd_values)
    else:
        parent.append(data.draw(odd_values))
    return doc


def _dump(doc) -> str:
    # JSON is YAML 1.2; nan/inf become .nan/.inf through yaml.safe_dump
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)


@pytest.fixture(scope="module")
def vehicle_document():
    from railmodal.vehicle.presets import preset_data

    return json.loads(json.dumps(preset_data("metro")))


@fuzz(12)
@given(data=st.data())
def test_mutated_vehicle_files(vehicle_document, tmp_path, data):
    path = tmp_path / "vehicle.yaml"
    path.write_text(_dump(mutate(vehicle_document, data)))
    code, _, err, elapsed = run_cli(["vehicle", "modes", "--vehicle", path])
    assert_refused_or_valid(code, err, elapsed, path.read_text()[:2000])


@pytest.fixture(scope="module")
def plan_document():
    from railmodal.io.plan import template_text

    return yaml.safe_load(template_text())


@fuzz(15)
@given(data=st.data())
def test_mutated_plan_files(plan_document, tmp_path, data):
    path = tmp_path / "plan.yaml"
    path.write_text(_dump(mutate(plan_document, data)))
    code, _, err, elapsed = run_cli(["plan", path])
    assert_refused_or_valid(code, err, elapsed, path.read_text()[:2000])


@pytest.fixture(scope="module")
def fe_document():
    from railmodal.io.fe_config import builtin_frame_text as _template_text

    return yaml.safe_load(_template_text())


@fuzz(40)
@given(data=st.data())
def test_mutated_fe_configs(fe_document, data):
    from railmodal.fem.config import FEConfig
    from railmodal.io.config import validate_model

    doc = mutate(fe_document, data)
    try:
        validate_model(FEConfig, doc, "fe.yaml")
    except InputError as exc:
        assert "\n" not in str(exc) and "function-after" not in str(exc)


@fuzz(40)
@given(data=st.data())
def test_mutated_batch_configs(tmp_path, data):
    from railmodal.batch.config import load_batch_config
    from railmodal.batch.synthetic import fast_config_text

    doc = mutate(yaml.safe_load(fast_config_text()), data)
    path = tmp_path / "oma.yaml"
    path.write_text(_dump(doc))
    try:
        load_batch_config(path)
    except InputError as exc:
        assert "\n" not in str(exc) and "function-after" not in str(exc)


@fuzz(25)
@given(
    rows=st.lists(
        st.fixed_dictionaries(
            {
                "path": st.sampled_from(["a.npz", "missing.npz", "", "a.npz"]),
                "speed_kmh": st.one_of(st.just(""), odd_values.map(str)),
                "wheel_diameter_m": st.one_of(st.just(""), odd_values.map(str)),
                "condition": st.sampled_from(["AW0", "AW4", "", "x"]),
            }
        ),
        min_size=1,
        max_size=4,
    )
)
def test_mutated_manifests(tmp_path, rows):
    np.savez(tmp_path / "a.npz", data=np.zeros((1, 10)), fs=100.0)
    text = "path,speed_kmh,wheel_diameter_m,condition\n" + "".join(
        ",".join(
            str(r[k]).replace(",", ";").replace("\n", " ")
            for k in ("path", "speed_kmh", "wheel_diameter_m", "condition")
        )
        + "\n"
        for r in rows
    )
    manifest = tmp_path / "m.csv"
    manifest.write_text(text)
    from railmodal.batch.manifest import read_manifest

    try:
        read_manifest(manifest)
    except InputError as exc:
        assert "\n" not in str(exc)
        assert "row" in str(exc) or "manifest" in str(exc) or "m.csv" in str(exc)


@fuzz(30)
@given(
    target=st.sampled_from(
        [
            "",
            "-",
            ".",
            "/",
            "/proc/x.json",
            "/dev/full",
            "a/../",
            "nul\x00l.json",
            "/proc/self/none/x.json",
            "line\nbreak.json",
        ]
    ),
    option=st.sampled_from(["--json", "--csv", "--report"]),
)
def test_output_targets(tmp_path, target, option):
    with contextlib.chdir(tmp_path):  # relative names land in the test's folder
        code, _, err, elapsed = run_cli(["vehicle", "modes", "--preset", "metro", option, target])
    assert_refused_or_valid(code, err, elapsed, (option, target))
