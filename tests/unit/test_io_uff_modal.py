"""Mode shapes to UFF 55 with nodes (2411 or 15) and trace lines (82), and back.

Truths: the written ModeSet itself (round trip) and pyuff, an independent reader of the
same data sets.
"""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.errors import InputError
from railmodal.io.readers.uff_modal import read_uff_model
from railmodal.io.writers import write_modeset_uff
from railmodal.modal import Mode, ModeSet


def bogie_modes() -> tuple[ModeSet, dict, list]:
    coordinates = [f"{n}{d}" for n in range(101, 110) for d in ("+z", "+y")]  # 18 sensors
    rng = np.random.default_rng(5)
    modes = []
    for k, (f, zeta) in enumerate([(43.8, 0.008), (62.0, 0.012), (82.8, 0.025)]):
        shape = rng.standard_normal(18) + 1j * 0.05 * rng.standard_normal(18)
        modes.append(
            Mode(frequency_hz=f, damping_ratio=zeta, shape=shape, label=f"frame mode {k + 1}")
        )
    modeset = ModeSet(modes=tuple(modes), coordinates=tuple(coordinates), source="polymax")
    nodes = {101 + i: (0.5 * (i % 3), 0.8 * (i // 3) - 0.8, 0.6) for i in range(9)}
    traces = [[101, 102, 103, 0, 104, 105, 106], [107, 108, 109, 107]]
    return modeset, nodes, traces


@pytest.mark.parametrize("node_dataset", [2411, 15])
def test_round_trip(tmp_path, node_dataset):
    modeset, nodes, traces = bogie_modes()
    path = tmp_path / "modes.uff"
    write_modeset_uff(modeset, path, nodes=nodes, trace_lines=traces, node_dataset=node_dataset)
    model = read_uff_model(path)
    assert model.datasets == {node_dataset: 1, 82: 2, 55: 3}
    back = model.modeset
    assert list(back.coordinates) == sorted(modeset.coordinates, key=lambda c: (int(c[:3]), c[3:]))
    np.testing.assert_array_equal(back.frequencies_hz, modeset.frequencies_hz)
    np.testing.assert_array_equal(back.damping_ratios, modeset.damping_ratios)
    assert back.labels == modeset.labels
    order = [modeset.coordinates.index(c) for c in back.coordinates]
    # shapes are single precision (6E13.5): 6 significant digits
    np.testing.assert_allclose(back.shapes, modeset.shapes[order], rtol=1e-5, atol=1e-5)
    assert model.trace_lines == traces
    for number, xyz in nodes.items():
        np.testing.assert_allclose(model.nodes[number], xyz, rtol=1e-6, atol=1e-12)


def test_pyuff_reads_modal_file(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    modeset, nodes, traces = bogie_modes()
    write_modeset_uff(modeset, tmp_path / "m.uff", nodes=nodes, trace_lines=traces)
    sets = pyuff.UFF(str(tmp_path / "m.uff")).read_sets()
    by_type: dict[int, list] = {}
    for s in sets:
        by_type.setdefault(int(s["type"]), []).append(s)
    assert len(by_type[55]) == 3 and len(by_type[82]) == 2 and len(by_type[2411]) == 1
    for mode, s in zip(modeset.modes, by_type[55], strict=True):
        assert abs(s["eig"]) / (2 * np.pi) == pytest.approx(mode.frequency_hz, rel=1e-5)
        assert -s["eig"].real / abs(s["eig"]) == pytest.approx(mode.damping_ratio, rel=1e-4)
        z_index = [modeset.coordinates.index(f"{n}+z") for n in s["node_nums"].astype(int)]
        np.testing.assert_allclose(s["r3"], mode.shape[z_index], rtol=1e-5, atol=1e-5)
        assert np.all(np.isnan(s["r1"]))  # x not measured: NaN, not 0
    np.testing.assert_allclose(by_type[2411][0]["x"], [nodes[k][0] for k in sorted(nodes)])


def test_negative_direction_is_sign_flipped(tmp_path):
    modeset = ModeSet(
        modes=(Mode(10.0, 0.01, np.array([1.0 + 0j, 2.0 + 0j])),),
        coordinates=("1-y", "2+z"),
    )
    write_modeset_uff(modeset, tmp_path / "s.uff")
    back = read_uff_model(tmp_path / "s.uff").modeset
    assert back.coordinates == ("1+y", "2+z")
    np.testing.assert_allclose(back.shapes[:, 0], [-1.0, 2.0], rtol=1e-6)


def test_bad_coordinate_names(tmp_path):
    modeset = ModeSet(modes=(Mode(10.0, 0.01, np.array([1.0])),), coordinates=("carbody.bounce",))
    with pytest.raises(InputError, match="not 'node\\+direction'"):
        write_modeset_uff(modeset, tmp_path / "x.uff")
    assert not (tmp_path / "x.uff").exists()  # nothing half-written
