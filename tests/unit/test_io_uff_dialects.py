"""UFF dialects seen in vendor exports, built from a known file so the truth is exact."""

from __future__ import annotations

import re

import numpy as np
import pytest

from railmodal.io.readers import read_recording
from railmodal.io.writers import write_recording
from railmodal.recording import Channel, Recording


@pytest.fixture()
def recording():
    rng = np.random.default_rng(11)
    return Recording(
        data=rng.standard_normal((2, 300)),
        sample_rate_hz=2048.0,
        channels=(Channel("p1", "7", "+x", "g"), Channel("p2", "8", "-z", "g")),
    )


def split_58b(raw: bytes):
    """(header text, payload, rest) of the first 58b record of a railmodal file."""
    lines_end = 0
    for _ in range(13):  # delimiter, 58b line, 11 header lines
        lines_end = raw.index(b"\n", lines_end) + 1
    n_bytes = int(raw.split(b"\n")[1].split()[4])
    return raw[:lines_end], raw[lines_end : lines_end + n_bytes], raw[lines_end + n_bytes :]


def test_big_endian_58b(tmp_path, recording):
    one = recording.select([0])
    write_recording(one, tmp_path / "le.uff")
    head, payload, rest = split_58b((tmp_path / "le.uff").read_bytes())
    lines = head.split(b"\n")
    fields = lines[1].split()
    assert fields[1] == b"1"
    lines[1] = lines[1].replace(b"     1     2", b"     2     2", 1)
    swapped = np.frombuffer(payload, "<f8").astype(">f8").tobytes()
    (tmp_path / "be.uff").write_bytes(b"\n".join(lines) + swapped + rest)
    back = read_recording(tmp_path / "be.uff")
    np.testing.assert_array_equal(back.data, one.data)


def test_stray_newlines_after_58b_block(tmp_path, recording):
    write_recording(recording, tmp_path / "ok.uff")
    raw = (tmp_path / "ok.uff").read_bytes()
    head, payload, rest = split_58b(raw)
    (tmp_path / "stray.uff").write_bytes(head + payload + b"\r\n\n" + rest)
    back = read_recording(tmp_path / "stray.uff")
    np.testing.assert_array_equal(back.data, recording.data)


def test_crlf_d_exponents_and_touching_fields(tmp_path, recording):
    write_recording(recording, tmp_path / "ok.uff", binary=False)
    lines = (tmp_path / "ok.uff").read_text().splitlines()
    for k, line in enumerate(lines):
        if len(line) == 80 and line.count("E") == 4:  # a data line of 4E20.12
            # Fortran double exponents, and blanks removed so negative fields touch
            lines[k] = line.replace("E", "D").replace(" -", "-")
    assert any(re.search(r"D[+-]\d\d-\d\.", line) for line in lines)  # fields do touch
    (tmp_path / "dialect.uff").write_bytes("\r\n".join(lines).encode() + b"\r\n")
    back = read_recording(tmp_path / "dialect.uff")
    np.testing.assert_allclose(back.data, recording.data, rtol=1e-12)
    assert back.sample_rate_hz == 2048.0
    assert [c.direction for c in back.channels] == ["+x", "-z"]


def test_entity_name_with_node_and_direction(tmp_path):
    # Testlab-style "Point:+Z" entity, node field 0, direction field 0
    rec = Recording(np.arange(64.0)[None, :] % 7, 100.0, (Channel("x", unit="m/s^2"),))
    write_recording(rec, tmp_path / "e.uff", binary=False)
    lines = (tmp_path / "e.uff").read_text().splitlines(keepends=True)
    lines[1 + 1] = "Accel 12\n"  # ID line 1
    lines[2 + 1] = "Testlab export\n"  # ID line 2: not railmodal
    lines[7] = lines[7][:31] + "12:+Z     " + f"{0:10d}{0:4d}" + lines[7][55:]
    (tmp_path / "tl.uff").write_text("".join(lines))
    back = read_recording(tmp_path / "tl.uff")
    (channel,) = back.channels
    assert (channel.node, channel.direction) == ("12", "+z")
    assert channel.name == "12:+Z"


def test_rate_snapped_from_printed_increment():
    from railmodal.io.readers.uff import snap_rate

    assert snap_rate(9.76562e-4, 6) == 1024.0  # 1/1024 printed with 6 digits
    assert snap_rate(3.33333e-4, 6) == 3000.0
    assert snap_rate(1.52588e-05, 6) == 65536.0
    assert snap_rate(6.056202e-4, 7) == pytest.approx(1651.2)
    assert snap_rate(1 / 1000.3, 17) == pytest.approx(1000.3, rel=1e-12)
