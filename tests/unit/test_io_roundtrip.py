"""Round trips through every format: 18 channels × 30 s at 1024 Hz.

Files are written by railmodal's writers (NPZ, HDF5, UFF 58/58b, CSV) or, for formats
railmodal only reads, by the format's reference library (npTDMS, scipy.io, h5py as MATLAB
7.3, asammdf, scipy wavfile); then read back with :func:`read_recording` and compared
with the original samples and channel table. UFF files are also cross-read with pyuff, an
independent parser.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.io.readers import detect_format, read_recording
from railmodal.io.writers import write_channel_table, write_recording
from railmodal.recording import Channel, Recording

FS = 1024.0
N_CH = 18
DURATION_S = 30.0


def bogie_recording(dtype=np.float64, seed: int = 4) -> Recording:
    """18 accelerometers on a bogie frame: nodes 101..109, vertical and lateral."""
    rng = np.random.default_rng(seed)
    n = int(DURATION_S * FS)
    t = np.arange(n) / FS
    data = np.empty((N_CH, n), dtype=dtype)
    channels = []
    for i in range(N_CH):
        node = str(101 + i // 2)
        direction = "+z" if i % 2 == 0 else ("-y" if i % 4 == 1 else "+y")
        unit = "m/s^2" if i % 3 else "g"
        data[i] = np.sin(2 * np.pi * (43.8 + i) * t) * (1 + 0.1 * i) + 0.2 * rng.standard_normal(n)
        channels.append(
            Channel(
                name=f"A{node}{direction[1].upper()}{'n' if direction[0] == '-' else ''}",
                node=node,
                direction=direction,
                unit=unit,
                sensitivity=None if i % 5 == 0 else 0.0102 * (1 + i / 100),
            )
        )
    return Recording(
        data=data,
        sample_rate_hz=FS,
        channels=tuple(channels),
        start_time_s=0.0,
        metadata={"vehicle": "metro bogie", "load_condition": "AW0", "speed_kmh": 80.0},
    )


def assert_same(a: Recording, b: Recording, *, rtol: float = 0.0, sensitivity: bool = True) -> None:
    assert b.n_channels == a.n_channels
    assert b.n_samples == a.n_samples
    assert b.sample_rate_hz == pytest.approx(a.sample_rate_hz, rel=1e-12)
    assert b.start_time_s == pytest.approx(a.start_time_s, abs=1e-12)
    assert [c.name for c in b.channels] == [c.name for c in a.channels]
    assert [c.node for c in b.channels] == [c.node for c in a.channels]
    assert [c.direction for c in b.channels] == [c.direction for c in a.channels]
    assert [c.unit for c in b.channels] == [c.unit for c in a.channels]
    if sensitivity:
        for ca, cb in zip(a.channels, b.channels, strict=True):
            assert (ca.sensitivity is None) == (cb.sensitivity is None)
            if ca.sensitivity is not None:
                assert cb.sensitivity == pytest.approx(ca.sensitivity, rel=1e-12)
    if rtol == 0.0:
        np.testing.assert_array_equal(b.data, a.data)
    else:
        np.testing.assert_allclose(b.data, a.data, rtol=rtol, atol=rtol * np.max(np.abs(a.data)))


@pytest.fixture(scope="module")
def recording() -> Recording:
    return bogie_recording()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("suffix", "options", "rtol"),
    [
        (".npz", {}, 0.0),
        (".h5", {}, 0.0),
        (".uff", {"binary": True}, 0.0),
        (".uff", {"binary": False}, 1e-12),
        (".csv", {}, 0.0),
    ],
    ids=["npz", "hdf5", "uff58b", "uff58-ascii", "csv"],
)
def test_railmodal_writers_round_trip(tmp_path, recording, suffix, options, rtol):
    path = tmp_path / f"run{suffix}"
    write_recording(recording, path, **options)
    back = read_recording(path)
    assert_same(recording, back, rtol=rtol)
    assert back.checks is not None and not back.checks.fatal
    if suffix in (".npz", ".h5"):
        assert back.metadata["load_condition"] == "AW0"
        assert back.metadata["speed_kmh"] == 80.0


def test_float32_survives_58b_bit_exactly(tmp_path):
    rec = bogie_recording(np.float32)
    write_recording(rec, tmp_path / "f32.uff")
    back = read_recording(tmp_path / "f32.uff")
    assert back.data.dtype == np.float32
    assert_same(rec, back)


def test_pyuff_reads_what_we_write(tmp_path, recording):
    pyuff = pytest.importorskip("pyuff")
    write_recording(recording, tmp_path / "run.uff")
    sets = pyuff.UFF(str(tmp_path / "run.uff")).read_sets()
    assert len(sets) == N_CH
    for row, s in enumerate(sets):
        assert s["type"] == 58
        np.testing.assert_array_equal(s["data"], recording.data[row])
        assert s["rsp_node"] == int(recording.channels[row].node)
        assert 1 / s["abscissa_inc"] == pytest.approx(FS, rel=1e-6)


def test_we_read_what_pyuff_writes(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    rec = bogie_recording().select(list(range(4)))
    path = tmp_path / "pyuff.uff"
    writer = pyuff.UFF(str(path))
    for row, ch in enumerate(rec.channels):
        dataset = pyuff.prepare_58(
            binary=1,
            id1=ch.name,
            func_type=1,
            rsp_node=int(ch.node),
            rsp_dir={"+z": 3, "-y": -2, "+y": 2}[ch.direction],
            rsp_ent_name=ch.name[:10],
            ref_node=0,
            ref_dir=0,
            ref_ent_name="NONE",
            ord_data_type=4,
            num_pts=rec.n_samples,
            abscissa_spacing=1,
            abscissa_min=0.0,
            abscissa_inc=1 / FS,
            abscissa_spec_data_type=17,
            ordinate_spec_data_type=12,
            ordinate_axis_units_lab=ch.unit,
            data=rec.data[row],
            x=rec.time_s,
        )
        # prepare_58 fills no defaults (REFERENCES.md §7): complete the record by hand
        import inspect

        for key in inspect.signature(pyuff.prepare_58).parameters:
            if key not in dataset and key not in ("return_full_dict", "spec_data_type"):
                text = key.startswith("id") or key.endswith(("_lab", "_name"))
                dataset[key] = "NONE" if text else 0
        writer.write_sets(dataset, mode="add")
    back = read_recording(path)
    np.testing.assert_array_equal(back.data, rec.data)
    assert back.sample_rate_hz == FS
    assert [c.node for c in back.channels] == [c.node for c in rec.channels]
    assert [c.direction for c in back.channels] == [c.direction for c in rec.channels]
    assert [c.unit for c in back.channels] == [c.unit for c in rec.channels]
    assert [c.name for c in back.channels] == [c.name for c in rec.channels]


def test_tdms_written_by_nptdms(tmp_path, recording):
    nptdms = pytest.importorskip("nptdms")
    path = tmp_path / "run.tdms"
    channels = []
    for row, ch in enumerate(recording.channels):
        props = {
            "wf_increment": 1 / FS,
            "wf_start_offset": 0.0,
            "unit_string": ch.unit,
            "node": ch.node,
            "direction": ch.direction,
        }
        if ch.sensitivity is not None:
            props["sensitivity"] = ch.sensitivity
        channels.append(
            nptdms.ChannelObject("bogie", ch.name, recording.data[row], properties=props)
        )
    with nptdms.TdmsWriter(path) as writer:
        writer.write_segment([nptdms.RootObject({"vehicle": "metro bogie"}), *channels])
    assert detect_format(path) == "tdms"
    back = read_recording(path)
    assert_same(recording, back)
    assert back.metadata["tdms.vehicle"] == "metro bogie"
    subset = read_recording(path, channels=["A105Z", 3])
    np.testing.assert_array_equal(subset.data, recording.data[[8, 3]])


def _matlab_layout(recording):
    return {
        "data": recording.data.T,  # MATLAB users store samples × channels
        "fs": recording.sample_rate_hz,
        "channels": np.array([c.name for c in recording.channels], dtype=object),
        "nodes": np.array([c.node for c in recording.channels], dtype=object),
        "directions": np.array([c.direction for c in recording.channels], dtype=object),
        "units": np.array([c.unit for c in recording.channels], dtype=object),
        "sensitivities": np.array(
            [np.nan if c.sensitivity is None else c.sensitivity for c in recording.channels]
        ),
    }


def test_mat_v5_written_by_scipy(tmp_path, recording):
    from scipy.io import savemat

    savemat(tmp_path / "run.mat", _matlab_layout(recording))
    back = read_recording(tmp_path / "run.mat")
    assert back.metadata["mat_version"] == "5"
    assert_same(recording, back)


def _write_mat73(path, variables):
    """A MATLAB 7.3 file as MATLAB writes it: HDF5 with a 512-byte header, column-major."""
    h5py = pytest.importorskip("h5py")
    header = (
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Sat Dec 12 09:00:00 2026 "
        b"HDF5 schema 1.00 ."
    )
    with h5py.File(path, "w", userblock_size=512) as f:
        refs = f.create_group("#refs#")
        counter = 0
        for key, value in variables.items():
            if isinstance(value, np.ndarray) and value.dtype == object:
                ref_list = []
                for text in value:
                    codes = np.array([ord(c) for c in str(text)] or [0], dtype=np.uint16)
                    ds = refs.create_dataset(f"r{counter}", data=codes.reshape(-1, 1))
                    ds.attrs["MATLAB_class"] = np.bytes_(b"char")
                    if not str(text):
                        ds.attrs["MATLAB_empty"] = np.uint8(1)
                    counter += 1
                    ref_list.append(ds.ref)
                cell = f.create_dataset(
                    key, data=np.array(ref_list, dtype=h5py.ref_dtype).reshape(-1, 1)
                )
                cell.attrs["MATLAB_class"] = np.bytes_(b"cell")
            else:
                array = np.atleast_2d(np.asarray(value, dtype=float))
                ds = f.create_dataset(key, data=array.T)  # column-major as MATLAB
                ds.attrs["MATLAB_class"] = np.bytes_(b"double")
    with open(path, "r+b") as handle:
        handle.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM" + b"\x00" * 384)


@pytest.mark.slow
def test_mat_v73_written_as_matlab_does(tmp_path, recording):
    variables = _matlab_layout(recording)
    variables["sensitivities"] = np.array(
        [np.nan if c.sensitivity is None else c.sensitivity for c in recording.channels]
    )
    _write_mat73(tmp_path / "run73.mat", variables)
    assert detect_format(tmp_path / "run73.mat") == "mat"
    back = read_recording(tmp_path / "run73.mat")
    assert back.metadata["mat_version"] == "7.3"
    assert_same(recording, back)


@pytest.mark.slow
def test_mat_v73_written_by_hdf5storage(tmp_path, recording):
    """An independent MATLAB 7.3 writer (hdf5storage, matlab_compatible=True)."""
    hdf5storage = pytest.importorskip("hdf5storage")
    variables = _matlab_layout(recording)
    hdf5storage.savemat(str(tmp_path / "hs.mat"), variables, format="7.3", matlab_compatible=True)
    back = read_recording(tmp_path / "hs.mat")
    assert back.metadata["mat_version"] == "7.3"
    assert_same(recording, back)


@pytest.mark.slow
def test_hdf5_one_dataset_per_channel(tmp_path, recording):
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp_path / "chan.h5", "w") as f:
        group = f.create_group("acquisition")
        group.attrs["sample_rate_hz"] = FS
        for row, ch in enumerate(recording.channels):
            ds = group.create_dataset(ch.name, data=recording.data[row])
            ds.attrs.update({"unit": ch.unit, "node": ch.node, "direction": ch.direction})
            if ch.sensitivity is not None:
                ds.attrs["sensitivity"] = ch.sensitivity
    back = read_recording(tmp_path / "chan.h5")
    # HDF5 groups list members alphabetically: compare by name
    reordered = recording.select(sorted(recording.channel_names))
    assert_same(reordered, back)


@pytest.mark.slow
def test_mdf4_written_by_asammdf(tmp_path, recording):
    asammdf = pytest.importorskip("asammdf")
    t = recording.time_s
    signals = []
    for row, ch in enumerate(recording.channels):
        comment = f"node={ch.node}; direction={ch.direction}"
        if ch.sensitivity is not None:
            comment += f"; sensitivity={ch.sensitivity!r}"
        signals.append(
            asammdf.Signal(recording.data[row], t, name=ch.name, unit=ch.unit, comment=comment)
        )
    mdf = asammdf.MDF(version="4.10")
    mdf.append(signals)
    mdf.save(tmp_path / "run.mf4", overwrite=True)
    mdf.close()
    assert detect_format(tmp_path / "run.mf4") == "mdf"
    back = read_recording(tmp_path / "run.mf4")
    assert_same(recording, back)


@pytest.mark.slow
def test_mdf_duplicate_names_made_unique(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(2048) / FS
    mdf = asammdf.MDF(version="4.10")
    rng = np.random.default_rng(1)
    mdf.append([asammdf.Signal(rng.standard_normal(t.size), t, name="acc", unit="g")])
    mdf.append([asammdf.Signal(rng.standard_normal(t.size), t, name="acc", unit="g")])
    mdf.save(tmp_path / "dup.mf4", overwrite=True)
    mdf.close()
    back = read_recording(tmp_path / "dup.mf4")
    assert back.channel_names == ["acc", "acc (2)"]
    assert back.metadata["mdf_locations"]["acc (2)"][0] == 1


def test_wav_with_channel_table(tmp_path, recording):
    from scipy.io import wavfile

    path = tmp_path / "run.wav"
    wavfile.write(path, int(FS), recording.data.T.astype(np.float32))
    write_channel_table(recording, tmp_path / "run.wav.channels.csv")
    back = read_recording(path)
    expected = Recording(
        data=recording.data.astype(np.float32),
        sample_rate_hz=FS,
        channels=recording.channels,
    )
    assert_same(expected, back)


def test_wav_int16_scaled_to_full_scale(tmp_path):
    from scipy.io import wavfile

    samples = np.array([[0, 16384], [-32768, 32767]], dtype=np.int16)
    wavfile.write(tmp_path / "i16.wav", 8000, samples)
    back = read_recording(tmp_path / "i16.wav", check=False)
    np.testing.assert_array_equal(back.data, [[0, -1.0], [0.5, 32767 / 32768]])
    assert back.metadata["wav_full_scale"] == 32768


def test_npz_sample_layout_from_issue(tmp_path):
    rng = np.random.default_rng(0)
    data = rng.standard_normal((3, 4096))
    np.savez(tmp_path / "plain.npz", data=data, fs=2048.0, channels=np.array(["a", "b", "c"]))
    back = read_recording(tmp_path / "plain.npz")
    np.testing.assert_array_equal(back.data, data)
    assert back.sample_rate_hz == 2048.0
    assert back.channel_names == ["a", "b", "c"]
    assert back.checks.kinds() == {"unknown_unit"}


def test_csv_time_column_gives_rate_and_start(tmp_path):
    t = 12.5 + np.arange(2000) / 500.0
    rows = "\n".join(f"{ti:.6f},{np.sin(ti):.6f},{np.cos(ti):.6f}" for ti in t)
    (tmp_path / "t.csv").write_text("Time (s),acc1 [m/s2],acc2 (g)\n" + rows + "\n")
    back = read_recording(tmp_path / "t.csv")
    assert back.sample_rate_hz == 500.0
    assert back.start_time_s == pytest.approx(12.5)
    assert [c.unit for c in back.channels] == ["m/s^2", "g"]
    np.testing.assert_allclose(back.data[0], np.sin(t), atol=1e-6)


def test_csv_semicolon_decimal_comma_units_row(tmp_path):
    text = "t;a1;a2\ns;m/s²;g\n0,000;1,5;2\n0,001;1,25;-2\n0,002;1;0,5\n"
    (tmp_path / "eu.csv").write_text(text, encoding="utf-8")
    back = read_recording(tmp_path / "eu.csv", check=False)
    assert back.sample_rate_hz == 1000.0
    np.testing.assert_array_equal(back.data, [[1.5, 1.25, 1.0], [2.0, -2.0, 0.5]])
    assert [c.unit for c in back.channels] == ["m/s^2", "g"]


@pytest.mark.slow
def test_hdf5_metadata_json_round_trip(tmp_path, recording):
    write_recording(recording, tmp_path / "m.h5")
    back = read_recording(tmp_path / "m.h5", channels=["A101Z"])
    assert back.n_channels == 1
    assert json.loads(json.dumps(back.metadata))["vehicle"] == "metro bogie"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("suffix", "options"),
    [
        (".npz", {}),
        (".h5", {}),
        (".uff", {"binary": True}),
        (".uff", {"binary": False}),
        (".csv", {}),
    ],
    ids=["npz", "hdf5", "uff58b", "uff58-ascii", "csv"],
)
def test_nan_and_inf_are_never_written_as_zero(tmp_path, suffix, options):
    data = np.arange(40.0).reshape(2, 20)
    data[0, 3] = np.nan
    data[1, 7] = np.inf
    data[1, 8] = -np.inf
    rec = Recording(data, 100.0, (Channel("a", unit="g"), Channel("b", unit="g")))
    write_recording(rec, tmp_path / f"nan{suffix}", **options)
    back = read_recording(tmp_path / f"nan{suffix}", check=False)
    np.testing.assert_array_equal(back.data, data)  # NaN == NaN in assert_array_equal
    assert np.isnan(back.data[0, 3]) and back.data[1, 7] == np.inf and back.data[1, 8] == -np.inf
    with pytest.raises(Exception, match="non-finite"):
        read_recording(tmp_path / f"nan{suffix}")


def test_mat_struct_variable(tmp_path):
    from scipy.io import savemat

    data = np.random.default_rng(2).standard_normal((4096, 2))
    savemat(
        tmp_path / "s.mat",
        {
            "rec": {
                "data": data,
                "fs": 512.0,
                "channels": np.array(["x1", "x2"], dtype=object),
                "units": np.array(["g", "g"], dtype=object),
            }
        },
    )
    back = read_recording(tmp_path / "s.mat")
    assert back.channel_names == ["x1", "x2"]
    np.testing.assert_array_equal(back.data, data.T)
    assert back.sample_rate_hz == 512.0


def test_sidecar_channel_table_overrides_and_selects(tmp_path, recording):
    rec = recording.select(list(range(3)))
    write_recording(rec, tmp_path / "r.npz")
    (tmp_path / "r.npz.channels.csv").write_text(
        "name,node,direction,unit,sensitivity\nL1,9,-z,mm/s^2,\nL2,9,+x,g,0.5\nL3,,,,\n"
    )
    back = read_recording(tmp_path / "r.npz", channels=["L2"])
    assert back.channel_names == ["L2"]
    (channel,) = back.channels
    assert (channel.node, channel.direction, channel.unit, channel.sensitivity) == (
        "9",
        "+x",
        "g",
        0.5,
    )
    np.testing.assert_array_equal(back.data[0], rec.data[1])
