"""Reading real UFF exports from other tools (``shared/testdata/uff``, see its README).

The independent truth is pyuff, a separate parser of the same files: values must agree.
Read through the ``shared_dir`` fixture (tests/conftest.py): skipped cleanly when the
shared folder is absent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railmodal.errors import InputError
from railmodal.io.readers import read_recording
from railmodal.io.readers.uff import read_uff58_records
from railmodal.io.readers.uff_modal import read_uff_model


@pytest.fixture(scope="module")
def uff_dir(shared_dir: Path) -> Path:
    """``testdata/uff`` of the shared test data (skips when it is absent)."""
    path = shared_dir / "testdata" / "uff"
    if not path.is_dir():
        pytest.skip(f"{path} not present")
    return path


@pytest.fixture
def vendor(uff_dir: Path):
    """``vendor(name)``: the path of one shared UFF file (skips when it is absent)."""

    def path_of(name: str) -> Path:
        path = uff_dir / name
        if not path.exists():
            pytest.skip(f"{name} not in {uff_dir}")
        return path

    return path_of


def pyuff_58(path: Path) -> list[dict]:
    pyuff = pytest.importorskip("pyuff")
    sets = pyuff.UFF(str(path)).read_sets()
    sets = sets if isinstance(sets, list) else [sets]
    return [s for s in sets if s["type"] == 58]


def test_multipoint_58b_four_channels(vendor):
    path = vendor("multipoint_time_58b_3200hz.uff")
    rec = read_recording(path)
    assert rec.n_channels == 4
    assert rec.n_samples == 222_400
    assert rec.sample_rate_hz == 3200.0
    # entity names repeat ("1+Z" twice) so the unique ID line 1 names the channels
    assert rec.channel_names == [f"MPS set1 Dof{i}" for i in range(1, 5)]
    assert [c.node for c in rec.channels] == ["1", "2", "3", "1"]
    assert {c.direction for c in rec.channels} == {"+z"}
    assert {c.unit for c in rec.channels} == {"m/s^2"}
    assert rec.data.dtype == np.float32
    for row, s in enumerate(pyuff_58(path)):
        np.testing.assert_array_equal(rec.data[row], s["data"])
    assert rec.checks is not None and not rec.checks.fatal


@pytest.mark.slow
def test_58_ascii_and_58b_binary_samples_agree(vendor):
    ascii_rec = read_recording(vendor("sample_58_ascii.uff"))
    binary_rec = read_recording(vendor("sample_58b_binary.uff"))
    assert ascii_rec.sample_rate_hz == binary_rec.sample_rate_hz == 65536.0
    assert ascii_rec.channel_names == ["Mic 01"]
    assert ascii_rec.channels[0].unit == "Pa"
    # the ASCII file prints 6 significant digits of the same float32 samples
    np.testing.assert_allclose(ascii_rec.data, binary_rec.data, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(
        ascii_rec.data[0], pyuff_58(vendor("sample_58_ascii.uff"))[0]["data"]
    )


def test_58b_float64(vendor):
    path = vendor("binary_58b_float64.uff")
    rec = read_recording(path)
    assert rec.data.dtype == np.float64
    assert rec.sample_rate_hz == 100.0
    assert rec.channels[0].unit == "g"
    np.testing.assert_array_equal(rec.data[0], pyuff_58(path)[0]["data"])
    # the record is a 5 Hz sine: an analytic check independent of any parser
    t = np.arange(rec.n_samples) / 100.0
    np.testing.assert_allclose(rec.data[0], np.sin(2 * np.pi * 5 * t), atol=1e-5)


def test_hbm_catman_utf8_unit_and_short_last_line(vendor):
    path = vendor("hbm_catman_58_short_last_line.uff")
    rec = read_recording(path)
    assert rec.n_samples == 13
    assert rec.channels[0].unit == "m/s^2"  # written "m/s²" in UTF-8
    assert rec.sample_rate_hz == 20000.0
    np.testing.assert_allclose(rec.data[0], pyuff_58(path)[0]["data"], rtol=1e-12)
    assert rec.data[0, -1] == pytest.approx(-5.84096)


def test_non_ascii_latin1_header_frf_record(vendor):
    path = vendor("non_ascii_header_58.uff")
    records, _ = read_uff58_records(path)
    assert len(records) == 1
    frf = records[0]
    assert frf.function_type == 4
    assert frf.ordinate_unit == "(1/N)*(m/s²)"  # Latin-1 ² decoded, pyuff gives '�'
    np.testing.assert_allclose(frf.values, pyuff_58(path)[0]["data"], rtol=1e-6)
    with pytest.raises(InputError, match=r"no time-history record.*frequency response function"):
        read_recording(path)


def test_minus_one_inside_header_is_not_a_delimiter(vendor):
    # record 6 ends in "-1   0" (reference node -1): a naive "-1" search splits the record
    path = vendor("milestone_in_header_58.uff")
    with pytest.raises(InputError) as info:
        read_recording(path)
    # the header is parsed completely; the sample file itself is cut after 42 values
    assert "declares 2508876 points" in str(info.value)
    assert "holds 42" in str(info.value)


def test_testlab_geometry_and_trace_lines(vendor):
    model = read_uff_model(vendor("testlab_151_164_18_15_82.uff"))
    assert model.datasets[15] == 1 and model.datasets[82] == 3
    assert len(model.nodes) == 36
    # Testlab pads trace lines with zeros beyond the declared count
    assert [len(t) for t in model.trace_lines] == [9, 32, 11]
    assert model.trace_lines[0] == [2, 5, 6, 3, 4, 1, 2, 3, 0]
    pyuff = pytest.importorskip("pyuff")
    sets = [s for s in pyuff.UFF(str(vendor("testlab_151_164_18_15_82.uff"))).read_sets()]
    nodes15 = next(s for s in sets if s["type"] == 15)
    for label, x in zip(nodes15["node_nums"], nodes15["x"], strict=True):
        assert model.nodes[int(label)][0] == pytest.approx(x)


def test_artemis_geometry(vendor):
    model = read_uff_model(vendor("artemis_geometry_15_82.uff"))
    assert len(model.nodes) == 74
    assert len(model.trace_lines) == 2
    assert model.modeset is None


def test_mode_shape_files_against_pyuff(vendor):
    pyuff = pytest.importorskip("pyuff")
    for name in ("modal_55_record10.uff", "modal_55_translation_rotation.uff"):
        path = vendor(name)
        model = read_uff_model(path)
        sets = pyuff.UFF(str(path)).read_sets()
        (s,) = [d for d in (sets if isinstance(sets, list) else [sets]) if d["type"] == 55]
        mode = model.modeset.modes[0]
        if s["analysis_type"] == 3:
            pole = s["eig"]
            assert mode.frequency_hz == pytest.approx(abs(pole) / (2 * np.pi), rel=1e-9)
        else:
            assert mode.frequency_hz == pytest.approx(s["freq"], rel=1e-9)
        x_coords = [i for i, c in enumerate(model.modeset.coordinates) if c.endswith("+x")]
        nodes = [int(model.modeset.coordinates[i][:-2]) for i in x_coords]
        order = np.argsort(s["node_nums"])
        np.testing.assert_array_equal(np.sort(s["node_nums"]).astype(int), nodes)
        np.testing.assert_allclose(mode.shape[x_coords], np.asarray(s["r1"])[order], rtol=1e-9)
