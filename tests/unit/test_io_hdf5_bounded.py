"""A corrupt HDF5 header that hangs the HDF5 library is refused in bounded time."""

from __future__ import annotations

import time

import pytest

pytest.importorskip("h5py")

from railmodal.errors import InputError
from railmodal.io.readers import hdf5_probe, read_recording


@pytest.mark.slow
def test_attribute_loop_is_refused_within_the_limit(monkeypatch, data_dir):
    # This file (a valid railmodal HDF5 recording with 5 flipped bytes, found by fuzzing) makes
    # h5py spin forever on its first root attribute.
    monkeypatch.setattr(hdf5_probe, "PROBE_BASE_TIMEOUT_S", 3.0)
    start = time.monotonic()
    with pytest.raises(InputError) as info:
        read_recording(data_dir / "corrupt_attribute_loop.h5")
    assert time.monotonic() - start < 30.0
    message = str(info.value)
    assert "corrupt_attribute_loop.h5" in message and "\n" not in message
    assert "could not be read within 3 s" in message


@pytest.mark.slow
def test_probe_passes_a_valid_file(tmp_path):
    import h5py
    import numpy as np

    path = tmp_path / "ok.h5"
    with h5py.File(path, "w") as handle:
        handle.create_dataset("data", data=np.zeros((2, 10)))
        handle.attrs["sample_rate_hz"] = 100.0
    hdf5_probe.probe_hdf5(path, timeout_s=60)
    assert read_recording(path).sample_rate_hz == 100.0


@pytest.mark.slow
def test_probe_reports_h5py_error_in_one_line(tmp_path):
    path = tmp_path / "text.h5"
    path.write_text("not hdf5 at all\n")
    with pytest.raises(InputError) as info:
        hdf5_probe.probe_hdf5(path, timeout_s=60)
    assert "not a readable HDF5 file" in str(info.value) and "\n" not in str(info.value)
