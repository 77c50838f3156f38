"""Unit tests of the report's figure builders (plain plotly figure dicts)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from railmodal.errors import InputError
from railmodal.modal import Mode, ModeSet
from railmodal.report import (
    POLE_STATUSES,
    Wireframe,
    automac_heatmap,
    campbell_chart,
    energy_share_curves,
    mac_heatmap,
    mode_shape_animation,
    mode_shape_animations,
    mode_table,
    node_displacements,
    spectra_with_peaks,
    stabilization_diagram,
    surface_mode_animation,
    table,
    verdict_table,
)

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


def _role(figure, role):
    return [t for t in figure["data"] if (t.get("meta") or {}).get("role") == role]


def _square_frame():
    names = ("a", "b", "c", "d")
    xyz = np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 1, 0], [0.0, 1, 0]])
    return Wireframe(names, xyz, ((0, 1), (1, 2), (2, 3), (3, 0)))


# -- stabilization diagram -------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(0.1, 500, allow_nan=False),
            st.floats(0.0, 0.2, allow_nan=False),
            st.integers(1, 80),
            st.sampled_from(list(POLE_STATUSES)),
        ),
        min_size=1,
        max_size=60,
    )
)
def test_stabilization_carries_every_pole_exactly(poles):
    f, z, order, status = (list(v) for v in zip(*poles, strict=True))
    fig = stabilization_diagram(f, z, order, status, extra_columns={"MPC": z})
    json.dumps(fig, allow_nan=False)  # plain JSON
    seen = {}
    for trace in _role(fig, "poles"):
        assert trace["meta"]["status"] in POLE_STATUSES
        for x, y, cd in zip(trace["x"], trace["y"], trace["customdata"], strict=True):
            index = cd[0]
            assert (x, y) == (f[index], order[index])
            assert cd[1:] == [f[index], z[index], order[index], z[index]]
            assert status[index] == trace["meta"]["status"]
            seen[index] = True
    assert sorted(seen) == list(range(len(f)))  # every pole drawn exactly once
    assert len(_role(fig, "poles")) == len(set(status))
    behaviour = fig["railmodal"]
    assert behaviour["kind"] == "stabilization"
    assert behaviour["poles"]["frequency_hz"] == f
    assert behaviour["poles"]["MPC"] == z


def test_stabilization_spectrum_on_secondary_log_axis_and_preselection():
    f = [10.0, 10.1, 20.0, 35.5]
    fig = stabilization_diagram(
        f, [0.01, 0.011, 0.02, 0.3], [10, 12, 12, 14], ["new", "stable", "frequency", "new"],
        spectrum_frequencies_hz=[0.0, 10.0, 20.0, 40.0],
        spectrum=[1e-6, 1e-2, 1e-3, 1e-7],
        preselected=[1, 2],
    )
    spectrum = _role(fig, "spectrum")
    assert len(spectrum) == 1 and spectrum[0]["yaxis"] == "y2"
    assert spectrum[0]["y"] == [1e-6, 1e-2, 1e-3, 1e-7]
    assert spectrum[0]["hoverinfo"] == "skip"  # clicks go to poles, not the curve
    assert fig["layout"]["yaxis2"]["type"] == "log"
    assert fig["layout"]["yaxis2"]["overlaying"] == "y"
    picked = _role(fig, "picked")[0]
    assert picked["x"] == [10.1, 20.0] and picked["y"] == [12, 12]
    assert fig["railmodal"]["preselected"] == [1, 2]
    # 1 spectrum + 3 classes present + picked overlay
    assert len(fig["data"]) == 5


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"statuses": ["stable", "bogus"]}, "statuses"),
        ({"orders": [1]}, "orders"),
        ({"preselected": [5]}, "preselected"),
        ({"spectrum": [1.0, 2.0]}, "spectrum_frequencies_hz"),
        ({"extra_columns": {"status": [1.0, 2.0]}}, "extra_columns"),
        ({"extra_columns": {"MPC": [1.0]}}, "extra_columns.MPC"),
    ],
)
def test_stabilization_bad_input_names_the_field(kwargs, field):
    args = {
        "frequencies_hz": [1.0, 2.0],
        "damping_ratios": [0.01, 0.02],
        "orders": [2, 4],
        "statuses": ["stable", "new"],
    }
    args.update(kwargs)
    with pytest.raises(InputError) as info:
        stabilization_diagram(**args)
    assert info.value.field == field


# -- mode shapes -----------------------------------------------------------------------
complex_disp = arrays(
    np.complex128,
    (4, 3),
    elements=st.complex_numbers(max_magnitude=10.0, allow_nan=False, allow_infinity=False),
)


@settings(max_examples=30, deadline=None)
@given(complex_disp)
def test_mode_shape_frames_follow_the_harmonic_motion(disp):
    frame = _square_frame()
    fig = mode_shape_animation(frame, disp, n_frames=8, precision=None)
    assert [f["name"] for f in fig["frames"]] == [str(k) for k in range(8)]
    assert all(f["traces"] == [1, 2] for f in fig["frames"])
    scale = fig["layout"]["meta"]["scale"]
    xyz = frame.coordinates_m
    diag = math.hypot(2.0, 1.0)
    peak = np.max(np.linalg.norm(np.abs(disp), axis=1))
    if peak == 0:
        assert scale == 0.0
    else:
        assert scale == pytest.approx(0.12 * diag / peak)

    def nodes(k):
        node_trace = fig["frames"][k]["data"][1]
        return np.column_stack([node_trace["x"], node_trace["y"], node_trace["z"]])

    # closed forms: phase 0 → +Re u, 90° → -Im u, 180° → -Re u
    np.testing.assert_allclose(nodes(0), xyz + scale * disp.real, atol=1e-9)
    np.testing.assert_allclose(nodes(2), xyz - scale * disp.imag, atol=1e-9)
    np.testing.assert_allclose(nodes(4), xyz - scale * disp.real, atol=1e-9)
    # the first frame is what is drawn before play
    assert fig["data"][2]["x"] == fig["frames"][0]["data"][1]["x"]
    # the undeformed wireframe carries the geometry exactly, segments split by None
    undeformed = fig["data"][0]
    assert undeformed["x"] == [0.0, 2.0, None, 2.0, 2.0, None, 2.0, 0.0, None, 0.0, 0.0, None]
    # the fixed scene covers every frame
    scene = fig["layout"]["scene"]
    for k in range(8):
        for axis, column in zip("xyz", nodes(k).T, strict=True):
            low, high = scene[f"{axis}axis"]["range"]
            assert low <= column.min() + 1e-12 and column.max() - 1e-12 <= high


def test_mode_shape_precision_rounds_frames_only():
    frame = _square_frame()
    disp = np.array([[0, 0, 1 / 3], [0, 0, -1 / 3], [0, 0, 1 / 7], [0, 0, 0.0]], dtype=complex)
    fig = mode_shape_animation(frame, disp, precision=4)
    z = fig["frames"][0]["data"][1]["z"]
    scale = fig["layout"]["meta"]["scale"]
    np.testing.assert_allclose(z, scale * disp[:, 2].real, rtol=1e-3, atol=1e-4)
    assert all(len(repr(v).split(".")[-1]) <= 6 for v in z)
    assert fig["railmodal"] == {"kind": "animation", "loop": True, "frame_ms": 60}
    buttons = fig["layout"]["updatemenus"][0]["buttons"]
    assert {b["label"] for b in buttons} == {"▶ play", "❚❚ pause"}
    assert len(fig["layout"]["sliders"][0]["steps"]) == 24


def test_node_displacements_signs_directions_and_averaging():
    shape = np.array([1 + 1j, 2.0, 3.0, 5.0, 7.0])
    dofs = [("a", "+z"), ("b", "-y"), ("a", "+x"), ("a", "+x"), ("", "")]
    out = node_displacements(shape, dofs, ["a", "b"])
    expected = np.zeros((2, 3), dtype=complex)
    expected[0, 2] = 1 + 1j
    expected[1, 1] = -2.0
    expected[0, 0] = (3.0 + 5.0) / 2
    np.testing.assert_array_equal(out, expected)
    with pytest.raises(InputError):
        node_displacements([1.0], [("zz", "+x")], ["a"])
    with pytest.raises(InputError):
        node_displacements([1.0], [("a", "+w")], ["a"])


def test_mode_shape_animations_from_a_sensor_modeset():
    frame = _square_frame()
    modes = ModeSet(
        (Mode(43.829, 0.012, [1.0, -1.0], label="torsion"), Mode(64.4, 0.02, [0.0, 2.0])),
        ("a:z", "c:y"),
    )
    dofs = [("a", "+z"), ("c", "-y")]
    figures, labels = mode_shape_animations(frame, modes, dofs, n_frames=4, precision=None)
    assert labels == ["mode 1: torsion (43.83 Hz)", "mode 2 (64.4 Hz)"]
    assert figures[0]["layout"]["title"]["text"] == "mode 1: torsion, 43.83 Hz, ζ = 1.2 %"
    # mode 2 moves node c by -2 in y (the channel points along -y) and nothing else
    fig = figures[1]
    scale = fig["layout"]["meta"]["scale"]
    nodes = fig["frames"][0]["data"][1]
    assert nodes["y"][2] == pytest.approx(1.0 + scale * -2.0)
    assert nodes["z"] == [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(InputError):
        mode_shape_animations(frame, modes, dofs[:1])


def test_wireframe_rejects_bad_geometry():
    with pytest.raises(InputError):
        Wireframe(("a", "b"), np.zeros((3, 3)))
    with pytest.raises(InputError):
        Wireframe(("a", "b"), np.zeros((2, 3)), ((0, 2),))


def test_surface_animation_is_a_mesh3d_with_frames():
    xyz = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    disp = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 1]], dtype=float)
    fig = surface_mode_animation(xyz, tri, disp, n_frames=4, precision=None,
                                 wireframe=_square_frame())
    mesh = fig["data"][0]
    assert mesh["type"] == "mesh3d"
    assert (mesh["i"], mesh["j"], mesh["k"]) == ([0, 0], [1, 2], [2, 3])
    assert len(fig["frames"]) == 4 and all(f["traces"] == [0] for f in fig["frames"])
    scale = fig["layout"]["meta"]["scale"]
    assert scale == pytest.approx(0.08 * math.sqrt(2) / 2)
    np.testing.assert_allclose(fig["frames"][0]["data"][0]["z"], scale * disp[:, 2])
    np.testing.assert_allclose(fig["frames"][2]["data"][0]["z"], -scale * disp[:, 2])
    # intensity = |u(θ)| / max|u|: 0.5 and 1 at phase 0, 0 at 90° for a real mode
    assert fig["frames"][0]["data"][0]["intensity"] == [0.0, 0.5, 1.0, 0.5]
    assert fig["frames"][1]["data"][0]["intensity"] == [0.0, 0.0, 0.0, 0.0]
    assert fig["data"][1]["type"] == "scatter3d"  # sensor points
    with pytest.raises(InputError):
        surface_mode_animation(xyz, np.array([[0, 1, 9]]), disp)
    with pytest.raises(InputError):
        surface_mode_animation(xyz, tri.astype(float), disp)


def test_surface_animation_can_leave_the_frames_to_the_page():
    xyz = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    disp = np.array([[0, 0, 0], [0, 1j, 1], [0.5, 0, 2], [0, 0, 1 - 1j]])
    fig = surface_mode_animation(xyz, tri, disp, precision=None, embed_frames=False)
    assert fig["frames"] == []
    h = fig["railmodal"]["harmonic"]
    scale = fig["layout"]["meta"]["scale"]
    assert h["n_frames"] == 16 and h["trace"] == 0
    assert [h["base"][a] for a in "xyz"] == xyz.T.tolist()
    np.testing.assert_allclose([h["re"][a] for a in "xyz"], scale * disp.real.T)
    np.testing.assert_allclose([h["im"][a] for a in "xyz"], scale * disp.imag.T)
    assert h["peak"] == pytest.approx(scale * np.max(np.linalg.norm(np.abs(disp), axis=1)))
    # the default embeds small surfaces and leaves large ones to the page
    assert surface_mode_animation(xyz, tri, disp)["frames"]
    big = np.zeros((3000, 3))
    big[:, 0] = np.arange(3000)
    assert surface_mode_animation(big, np.array([[0, 1, 2]]), big * 0 + 1j)["frames"] == []


# -- MAC -------------------------------------------------------------------------------
def test_mac_heatmap_carries_matrix_and_labels():
    mac = np.array([[1.0, 0.25, 0.0], [0.125, 0.875, 0.5]])
    fig = mac_heatmap(mac, ["r1", "r2"], ["c1", "c2", "c3"], title="MAC test")
    (trace,) = fig["data"]
    assert trace["type"] == "heatmap" and trace["z"] == mac.tolist()
    assert trace["y"] == ["r1", "r2"] and trace["x"] == ["c1", "c2", "c3"]
    assert (trace["zmin"], trace["zmax"]) == (0.0, 1.0)
    assert fig["layout"]["yaxis"]["autorange"] == "reversed"
    with pytest.raises(InputError):
        mac_heatmap(mac, ["r1"], ["c1", "c2", "c3"])


def test_automac_of_orthogonal_modes_is_identity():
    modes = ModeSet(
        (Mode(1.0, 0.01, [1, 0, 0], label="a"), Mode(2.0, 0.01, [0, 1j, 0], label="b"),
         Mode(3.0, 0.01, [0, 1, 1], label="c")),
        ("p", "q", "r"),
        source="test",
    )
    fig = automac_heatmap(modes)
    z = np.array(fig["data"][0]["z"])
    # independent: |φ_iᴴφ_j|² / (|φ_i|²|φ_j|²) by hand
    expected = np.array([[1, 0, 0], [0, 1, 0.5], [0, 0.5, 1]])
    np.testing.assert_allclose(z, expected, atol=1e-15)
    assert fig["data"][0]["x"][0] == "1: a 1 Hz"
    assert fig["layout"]["title"]["text"] == "AutoMAC: test"
    # MAC against another set over the common coordinates only (q, r), sources as titles
    other = ModeSet((Mode(5.0, 0.0, [1, 1], label="x"),), ("r", "q"), source="FE")
    cross = automac_heatmap(modes, other)
    np.testing.assert_allclose(np.array(cross["data"][0]["z"]).ravel(), [0, 0.5, 1])
    assert cross["layout"]["xaxis"]["title"]["text"] == "FE"
    assert cross["layout"]["yaxis"]["title"]["text"] == "test"


# -- energy, spectra, Campbell -----------------------------------------------------------
def test_energy_share_curves_stacked_and_lines():
    t = [0.0, 0.5, 1.0]
    shares = np.array([[0.5, 0.25, 0.125], [0.5, 0.75, 0.875]])
    fig = energy_share_curves(t, shares, ["bounce", "pitch"])
    assert [tr["name"] for tr in fig["data"]] == ["bounce", "pitch"]
    assert fig["data"][1]["y"] == [0.5, 0.75, 0.875] and fig["data"][0]["x"] == t
    assert all(tr["stackgroup"] == "energy" for tr in fig["data"])
    lines = energy_share_curves(t, shares, ["bounce", "pitch"], stacked=False)
    assert all("stackgroup" not in tr for tr in lines["data"])
    with pytest.raises(InputError):
        energy_share_curves(t, shares, ["only one"])


def test_spectra_peaks_sit_on_the_curve():
    f = np.linspace(0.0, 10.0, 101)
    spectra = np.vstack([2 * f + 1, 100 - f])
    fig = spectra_with_peaks(f, spectra, ["a", "b"], peaks_hz=[[2.05, 7.5], []], log_y=False)
    peaks = _role(fig, "peaks")
    assert len(fig["data"]) == 3 and len(peaks) == 1
    np.testing.assert_allclose(peaks[0]["y"], [2 * 2.05 + 1, 2 * 7.5 + 1])
    assert peaks[0]["text"] == ["2.05 Hz", "7.5 Hz"]
    assert len(spectra_with_peaks(f, spectra, ["a", "b"], peaks_hz=[])["data"]) == 2
    shared = spectra_with_peaks(f, spectra, ["a", "b"], peaks_hz=[3.0])
    np.testing.assert_allclose([p["y"][0] for p in _role(shared, "peaks")], [7.0, 97.0])
    assert shared["layout"]["yaxis"]["type"] == "log"


def test_campbell_marks_exactly_the_samples_inside_the_bands():
    diameter_m = 0.84
    v = np.linspace(60.0, 140.0, 81)  # 1 km/h steps
    excitations = {f"order {r}": v * r / (3.6 * math.pi * diameter_m) for r in (3, 4)}
    f0 = 43.829
    fig = campbell_chart(
        v, excitations,
        [{"label": "frame", "frequency_hz": f0, "band_low_hz": 0.85 * f0,
          "band_high_hz": 1.15 * f0}],
        conflicts=[{"speed_kmh": 100.0, "frequency_hz": 42.10, "label": "order 4"}],
        operating_speeds_kmh=(100, 120),
    )
    roles = [(t.get("meta") or {}).get("role") for t in fig["data"]]
    assert roles == ["band", "mode", "excitation", "excitation", "in_band", "conflicts"]
    in_band = _role(fig, "in_band")[0]
    points = [(x, y) for x, y in zip(in_band["x"], in_band["y"], strict=True) if x is not None]
    # independent: order r is inside [0.85, 1.15]·f0 for speeds 3.6·π·D·f / r in that band
    expected = []
    for r in (3, 4):
        lo = 3.6 * math.pi * diameter_m * 0.85 * f0 / r
        hi = 3.6 * math.pi * diameter_m * 1.15 * f0 / r
        expected += [(s, s * r / (3.6 * math.pi * diameter_m)) for s in v if lo <= s <= hi]
    assert len(points) == len(expected)
    np.testing.assert_allclose(points, expected)
    assert any(x is None for x in in_band["x"])  # the two orders are separate segments
    assert _role(fig, "conflicts")[0]["x"] == [100.0]
    assert fig["layout"]["shapes"][0]["x0"] == 100.0
    assert _role(fig, "band")[0]["y"][:3] == [0.85 * f0, 0.85 * f0, 1.15 * f0]
    with pytest.raises(InputError):
        campbell_chart([100.0, 90.0], {}, [])
    with pytest.raises(InputError):
        campbell_chart(v, {}, [{"frequency_hz": 40.0, "band_low_hz": 41.0, "band_high_hz": 50}])


def test_user_labels_cannot_inject_plotly_markup():
    link = "<a href='https://example.org'>x</a> & <b>"
    fig = energy_share_curves([0.0, 1.0], [[1.0, 1.0]], [link], title=link)
    expected = "&lt;a href='https://example.org'&gt;x&lt;/a&gt; &amp; &lt;b&gt;"
    assert fig["data"][0]["name"] == expected
    assert "<" not in fig["layout"]["title"]["text"]
    mac = mac_heatmap([[1.0]], ["<i>m</i>"], row_title="<b>")
    assert mac["data"][0]["y"] == ["&lt;i&gt;m&lt;/i&gt;"]
    assert mac["layout"]["yaxis"]["title"]["text"] == "&lt;b&gt;"


# -- tables ----------------------------------------------------------------------------
def test_table_html_escapes_formats_and_colours_verdicts():
    rows = [
        {"name": "<b>x</b>", "f": 43.829123, "z": 0.0123, "ok": "pass"},
        {"name": "y", "f": float("nan"), "z": None, "ok": "violates"},
    ]
    t = verdict_table([("name", "name"), ("f", "f (Hz)"), ("z", "ζ (%)"), ("ok", "verdict")],
                      rows, verdict_key="ok", digits={"f": 5})
    html_text = t.to_html("t1")
    assert "&lt;b&gt;x&lt;/b&gt;" in html_text and "<b>x</b>" not in html_text
    assert '<tr class="verdict-ok">' in html_text and '<tr class="verdict-bad">' in html_text
    assert ">43.829<" in html_text and 'data-value="43.829123"' in html_text
    assert html_text.count("—") == 2
    pct = table(["z"], [{"z": 0.0123}], percent=["z"]).to_html()
    assert ">1.23<" in pct
    with pytest.raises(InputError):
        verdict_table(["a"], [{"a": 1}], verdict_key="verdict")


def test_mode_table_lists_the_modes():
    modes = ModeSet((Mode(43.829, 0.012, [1.0], label="torsion", extra={"MPC": 0.99}),), ("s",))
    t = mode_table(modes, extra_keys=("MPC",))
    assert [k for k, _ in t.columns] == [
        "mode", "label", "frequency_hz", "damped_frequency_hz", "damping_ratio", "MPC"]
    text = t.to_html()
    assert ">43.829<" in text and ">1.2<" in text and ">torsion<" in text and ">0.99<" in text


# -- static PNG counterpart ------------------------------------------------------------
def test_mac_heatmap_png_is_a_png_of_the_requested_size():
    from railmodal.plots.report_figures import mac_heatmap_png

    png = mac_heatmap_png(np.eye(3), ["a", "b", "c"], dpi=50)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    # figsize (1.6 + 0.45·3 + 1.8, 1.6 + 0.45·3 + 1.0) inches at 50 dpi, to the pixel
    assert abs(width - 4.75 * 50) <= 1 and abs(height - 3.95 * 50) <= 1
    with pytest.raises(InputError):
        mac_heatmap_png(np.eye(2), ["a"])
