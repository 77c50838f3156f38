"""Malformed files give a specific InputError (CLI: exit 2, one line), never a traceback.

Each case names what is wrong and the test checks the message says so. A hypothesis test
feeds random corruptions (truncation, flipped bytes, inserted text, zeroed ranges) of a
valid file of every format to :func:`read_recording`: the only acceptable outcomes are a
Recording or an InputError.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from railmodal.errors import InputError
from railmodal.io.readers import read_recording
from railmodal.io.writers import write_recording
from railmodal.recording import Channel, Recording
from tests._helpers import CORRUPTIONS, corrupt, run_cli


def small_recording(n_channels: int = 3, n_samples: int = 256) -> Recording:
    rng = np.random.default_rng(7)
    return Recording(
        data=rng.standard_normal((n_channels, n_samples)),
        sample_rate_hz=512.0,
        channels=tuple(
            Channel(f"c{i}", node=str(i + 1), direction="+z", unit="m/s^2")
            for i in range(n_channels)
        ),
    )


def assert_input_error(path: Path, *fragments: str, **kwargs) -> InputError:
    with pytest.raises(InputError) as info:
        read_recording(path, **kwargs)
    message = str(info.value)
    assert str(path) in message or path.name in message
    for fragment in fragments:
        assert fragment in message, message
    code, _, err = run_cli(["data", "info", str(path)])
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    return info.value


# -- UFF -----------------------------------------------------------------------------------


def test_uff_58b_cut_mid_record(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.uff")
    raw = (tmp_path / "ok.uff").read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[: len(raw) // 2])
    assert_input_error(cut, "58b record 2", "is cut", "declares 2048 bytes")


def test_uff_ascii_truncated(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.uff", binary=False)
    lines = (tmp_path / "ok.uff").read_text().splitlines(keepends=True)
    (tmp_path / "cut.uff").write_text("".join(lines[:40]))
    assert_input_error(tmp_path / "cut.uff", "closing '-1' delimiter missing")


def test_uff_fewer_values_than_declared(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.uff", binary=False)
    lines = (tmp_path / "ok.uff").read_text().splitlines(keepends=True)
    del lines[20]  # one data line of the first record
    (tmp_path / "short.uff").write_text("".join(lines))
    assert_input_error(tmp_path / "short.uff", "record 1 (58)", "declares 256 points", "holds 252")


def test_uff_text_in_numeric_field(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.uff", binary=False)
    lines = (tmp_path / "ok.uff").read_text().splitlines(keepends=True)
    lines[20] = lines[20][:20] + "   abc.def+xyz" + lines[20][34:]
    (tmp_path / "text.uff").write_text("".join(lines))
    assert_input_error(tmp_path / "text.uff", "line 21", "is not a number")


def test_uff_wrong_header(tmp_path):
    (tmp_path / "wrong.uff").write_text("This is not a universal file\n    -1\n    58\n")
    assert_input_error(tmp_path / "wrong.uff", "expected the UFF delimiter '-1'")


def test_uff_mismatched_lengths(tmp_path):
    a = small_recording(2, 256)
    b = small_recording(1, 200)
    write_recording(a, tmp_path / "a.uff")
    write_recording(b.select([0]), tmp_path / "b.uff")
    text = (tmp_path / "a.uff").read_bytes() + (tmp_path / "b.uff").read_bytes()
    (tmp_path / "mixed.uff").write_bytes(text)
    assert_input_error(tmp_path / "mixed.uff", "has 200 samples", "has 256")


def test_uff_mismatched_rates(tmp_path):
    write_recording(small_recording(1), tmp_path / "a.uff")
    other = Recording(np.ones((1, 256)) * np.arange(256), 1024.0, (Channel("d1"),))
    write_recording(other, tmp_path / "b.uff")
    raw = (tmp_path / "a.uff").read_bytes() + (tmp_path / "b.uff").read_bytes()
    (tmp_path / "rates.uff").write_bytes(raw)
    assert_input_error(tmp_path / "rates.uff", "sampled at 1024 Hz", "512 Hz")


def test_uff_records_not_synchronous(tmp_path):
    write_recording(small_recording(1), tmp_path / "a.uff")
    late = Recording(small_recording(1).data, 512.0, (Channel("late"),), start_time_s=2.0)
    write_recording(late, tmp_path / "b.uff")
    raw = (tmp_path / "a.uff").read_bytes() + (tmp_path / "b.uff").read_bytes()
    (tmp_path / "async.uff").write_bytes(raw)
    assert_input_error(tmp_path / "async.uff", "channel late", "starts at 2 s", "not synchronous")


def test_uff_only_frf_records(tmp_path):
    # an FRF (function type 4) is no time history
    write_recording(small_recording(1), tmp_path / "a.uff", binary=False)
    lines = (tmp_path / "a.uff").read_text().splitlines(keepends=True)
    lines[7] = "    4" + lines[7][5:]
    (tmp_path / "frf.uff").write_text("".join(lines))
    assert_input_error(tmp_path / "frf.uff", "no time-history record", "frequency response")


# -- every format -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["e.uff", "e.npz", "e.csv", "e.h5", "e.mat", "e.tdms", "e.wav", "e.mf4"]
)
def test_empty_file(tmp_path, name):
    (tmp_path / name).write_bytes(b"")
    assert_input_error(tmp_path / name, "file is empty")


def test_npz_missing_rate(tmp_path):
    np.savez(tmp_path / "norate.npz", data=np.zeros((2, 10)))
    assert_input_error(tmp_path / "norate.npz", "no sampling rate")


def test_npz_truncated(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.npz")
    raw = (tmp_path / "ok.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 3])
    assert_input_error(tmp_path / "cut.npz", "not a readable NPZ file")


def test_npz_pickled_object_refused(tmp_path):
    np.savez(
        tmp_path / "obj.npz", data=np.zeros((1, 8)), fs=8.0, meta=np.array([{"a": 1}], dtype=object)
    )
    assert_input_error(tmp_path / "obj.npz", "pickled")


def test_npz_wrong_channel_count(tmp_path):
    np.savez(
        tmp_path / "n.npz", data=np.zeros((2, 10)), fs=10.0, channels=np.array(["a", "b", "c"])
    )
    assert_input_error(tmp_path / "n.npz", "3 channel")


def test_csv_text_in_numeric_field(tmp_path):
    (tmp_path / "t.csv").write_text("time,a,b\n0,1,2\n0.1,1,x2\n0.2,3,4\n")
    assert_input_error(tmp_path / "t.csv", "line 3", "'x2' is not a number", "column b")


def test_csv_mismatched_row_length(tmp_path):
    (tmp_path / "r.csv").write_text("time,a,b\n0,1,2\n0.1,1\n0.2,3,4\n")
    assert_input_error(tmp_path / "r.csv", "line 3 has 2 fields", "header has 3")


def test_csv_truncated_mid_line(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.csv")
    raw = (tmp_path / "ok.csv").read_text()
    middle = raw.index(",", len(raw) // 2)  # cut inside a row, after a separator
    (tmp_path / "cut.csv").write_text(raw[: middle + 1])
    assert_input_error(tmp_path / "cut.csv", "fields, the header has 4")


def test_mat_truncated(tmp_path):
    from scipy.io import savemat

    savemat(tmp_path / "ok.mat", {"data": np.ones((3, 500)), "fs": 100.0})
    raw = (tmp_path / "ok.mat").read_bytes()
    (tmp_path / "cut.mat").write_bytes(raw[: len(raw) // 2])
    assert_input_error(tmp_path / "cut.mat", "not a readable MAT file")


@pytest.mark.slow
def test_mdf_truncated(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(512) / 512.0
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(np.sin(t), t, name="a", unit="g")])
    mdf.save(tmp_path / "ok.mf4", overwrite=True)
    mdf.close()
    raw = (tmp_path / "ok.mf4").read_bytes()
    (tmp_path / "cut.mf4").write_bytes(raw[:200])
    assert_input_error(tmp_path / "cut.mf4", "not a readable MDF file")


def test_unknown_reader_option(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.npz")
    with pytest.raises(InputError, match=r"option.s. group not understood by the npz reader"):
        read_recording(tmp_path / "ok.npz", group="x")


def test_csv_uneven_time(tmp_path):
    (tmp_path / "u.csv").write_text("time,a\n0,1\n0.1,1\n0.3,2\n0.4,2\n")
    assert_input_error(tmp_path / "u.csv", "not evenly sampled")


def test_csv_without_rate(tmp_path):
    (tmp_path / "n.csv").write_text("a,b\n1,2\n3,4\n")
    assert_input_error(tmp_path / "n.csv", "no time column")
    assert read_recording(tmp_path / "n.csv", sample_rate_hz=100.0, check=False).n_samples == 2


@pytest.mark.slow
def test_hdf5_truncated(tmp_path):
    write_recording(small_recording(), tmp_path / "ok.h5")
    raw = (tmp_path / "ok.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(raw[: len(raw) // 2])
    assert_input_error(tmp_path / "cut.h5", "not a readable HDF5 file")


@pytest.mark.slow
def test_hdf5_channels_of_different_length(tmp_path):
    import h5py

    with h5py.File(tmp_path / "len.h5", "w") as f:
        f.attrs["fs"] = 100.0
        f["a"] = np.zeros(100)
        f["b"] = np.zeros(90)
    assert_input_error(tmp_path / "len.h5", "channel b", "has 90 samples")


def test_tdms_truncated(tmp_path):
    nptdms = pytest.importorskip("nptdms")
    rec = small_recording()
    objs = [
        nptdms.ChannelObject("g", c.name, rec.data[i], properties={"wf_increment": 1 / 512})
        for i, c in enumerate(rec.channels)
    ]
    with nptdms.TdmsWriter(tmp_path / "ok.tdms") as writer:
        writer.write_segment(objs)
    raw = (tmp_path / "ok.tdms").read_bytes()
    (tmp_path / "cut.tdms").write_bytes(raw[:300])
    assert_input_error(tmp_path / "cut.tdms", "TDMS file is truncated")


def test_tdms_mismatched_lengths_and_missing_rate(tmp_path):
    nptdms = pytest.importorskip("nptdms")
    with nptdms.TdmsWriter(tmp_path / "len.tdms") as writer:
        writer.write_segment(
            [
                nptdms.ChannelObject("g", "a", np.zeros(100), properties={"wf_increment": 0.01}),
                nptdms.ChannelObject("g", "b", np.zeros(80), properties={"wf_increment": 0.01}),
            ]
        )
    assert_input_error(tmp_path / "len.tdms", "channel b", "has 80 samples")
    with nptdms.TdmsWriter(tmp_path / "norate.tdms") as writer:
        writer.write_segment([nptdms.ChannelObject("g", "a", np.arange(100.0))])
    assert_input_error(tmp_path / "norate.tdms", "no sampling rate")


def test_mat_wrong_header(tmp_path):
    (tmp_path / "w.mat").write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 50)
    assert_input_error(tmp_path / "w.mat", "not a readable MAT file")


def test_wav_truncated_header(tmp_path):
    (tmp_path / "w.wav").write_bytes(b"RIFF\x24\x00\x00\x00WAVEfmt ")
    assert_input_error(tmp_path / "w.wav", "not a readable WAV file")


def test_unknown_format(tmp_path):
    (tmp_path / "x.bin").write_bytes(b"\x00\x01\x02binary")
    assert_input_error(tmp_path / "x.bin", "cannot tell the file format")


def test_non_finite_samples_are_fatal_and_named(tmp_path):
    rec = small_recording()
    data = rec.data.copy()
    data[1, 10] = np.nan
    write_recording(Recording(data, rec.sample_rate_hz, rec.channels), tmp_path / "nan.npz")
    error = assert_input_error(tmp_path / "nan.npz", "channel c1", "1 non-finite samples")
    assert "t = 0.0195312 s" in str(error)


# -- random corruption ----------------------------------------------------------------------

_WRITERS = {
    "uff": lambda rec, p: write_recording(rec, p),
    "uff_ascii": lambda rec, p: write_recording(rec, p, binary=False),
    "npz": lambda rec, p: write_recording(rec, p),
    "h5": lambda rec, p: write_recording(rec, p),
    "csv": lambda rec, p: write_recording(rec, p),
}


def _write_tdms(rec, path):
    import nptdms

    with nptdms.TdmsWriter(path) as writer:
        writer.write_segment(
            [
                nptdms.ChannelObject(
                    "g", c.name, rec.data[i], properties={"wf_increment": 1 / rec.sample_rate_hz}
                )
                for i, c in enumerate(rec.channels)
            ]
        )


def _write_mat(rec, path):
    from scipy.io import savemat

    savemat(path, {"data": rec.data, "fs": rec.sample_rate_hz})


def _write_wav(rec, path):
    from scipy.io import wavfile

    wavfile.write(path, int(rec.sample_rate_hz), rec.data.T.astype(np.float32))


def _write_mdf(rec, path):
    import asammdf

    mdf = asammdf.MDF(version="4.10")
    mdf.append(
        [asammdf.Signal(rec.data[i], rec.time_s, name=c.name) for i, c in enumerate(rec.channels)]
    )
    mdf.save(path, overwrite=True)
    mdf.close()


_SUFFIX = {
    "uff": ".uff",
    "uff_ascii": ".uff",
    "npz": ".npz",
    "h5": ".h5",
    "csv": ".csv",
    "tdms": ".tdms",
    "mat": ".mat",
    "wav": ".wav",
    "mdf": ".mf4",
}
_EXTRA = {"tdms": _write_tdms, "mat": _write_mat, "wav": _write_wav, "mdf": _write_mdf}


@pytest.fixture(scope="module")
def valid_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("valid")
    rec = small_recording(2, 128)
    files = {}
    for kind, suffix in _SUFFIX.items():
        path = folder / f"ok_{kind}{suffix}"
        writer = _WRITERS.get(kind) or _EXTRA[kind]
        try:
            writer(rec, path)
        except ImportError:
            continue
        files[kind] = (path.read_bytes(), suffix)
    return files


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(_SUFFIX))
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(how=CORRUPTIONS)
def test_random_corruption_gives_input_error_or_recording(tmp_path, valid_files, kind, how):
    if kind not in valid_files:
        pytest.skip(f"no writer for {kind}")
    raw, suffix = valid_files[kind]
    path = tmp_path / f"bad{suffix}"
    path.write_bytes(corrupt(raw, how))
    try:
        result = read_recording(path)
    except InputError as exc:
        assert str(exc).strip() and "\n" not in str(exc)
    else:
        assert isinstance(result, Recording)
