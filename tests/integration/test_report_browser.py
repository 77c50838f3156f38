"""Real-browser test of the report: headless Debian Chromium driven by Playwright.

Opens a report through a ``file://`` URL, records every request the page makes and fails on
any that is not ``file:`` or ``data:``, on page errors and on console errors; clicks a pole
of the stabilization diagram with the mouse and checks the picked table; checks that the
mode-shape animation has frames and that *play* moves the drawing (and keeps looping until
*pause*). Skips cleanly without ``/usr/bin/chromium`` or the ``playwright`` package (never
run ``playwright install``: the Debian browser is used).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
if not CHROMIUM.exists():
    pytest.skip("Debian chromium (/usr/bin/chromium) is not installed", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
pytest.importorskip("plotly")

from railmodal.report import (  # noqa: E402
    Report,
    Wireframe,
    campbell_chart,
    mode_shape_animation,
    node_displacements,
    stabilization_diagram,
    surface_mode_animation,
)

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # opt in to software WebGL explicitly (the automatic fallback is deprecated) so the
    # 3-D mode shapes render without a GPU
    "--enable-unsafe-swiftshader",
]
POLE_F = [12.0, 12.01, 12.005, 30.0, 30.02, 47.5, 61.0]
POLE_Z = [0.02, 0.015, 0.0151, 0.01, 0.0102, 0.2, 0.05]
POLE_ORDER = [8, 10, 12, 10, 12, 12, 14]
POLE_STATUS = ["new", "frequency", "stable", "new", "stable", "new", "damping"]


def _build_report(path: Path) -> Path:
    frame = Wireframe(
        ("a", "b", "c", "d"),
        np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 1, 0], [0.0, 1, 0]]),
        ((0, 1), (1, 2), (2, 3), (3, 0)),
    )
    dofs = [("a", "+z"), ("b", "+z"), ("c", "-z"), ("d", "+y")]
    f = np.linspace(1, 70, 400)
    spectrum = 1e-3 + sum(1 / ((1 - (f / f0) ** 2) ** 2 + 0.001) for f0 in (12.0, 30.0))
    report = Report("Browser test report", created="2026-01-01 00:00 UTC")
    oma = report.add_section("OMA", "Pick poles.")
    oma.add_figure(
        stabilization_diagram(
            POLE_F, POLE_Z, POLE_ORDER, POLE_STATUS,
            spectrum_frequencies_hz=f, spectrum=spectrum, extra_columns={"MPC": POLE_Z},
        )
    )
    shapes = [np.array([1.0, -1.0, 0.5, 0.25j]), np.array([0.0, 1.0, 1.0, 0.0])]
    oma.add_gallery(
        [mode_shape_animation(frame, node_displacements(s, dofs, frame.node_names),
                              title=f"mode {n + 1}", n_frames=12, frame_ms=40)
         for n, s in enumerate(shapes)],
        ["mode 1", "mode 2"],
    )
    xyz = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    fe_disp = np.array([[0, 0, 0], [0, 0.3j, 1], [0.2, 0, 2], [0, 0, 1 - 0.5j]])
    fe = report.add_section("FE")
    for embed in (True, False):
        fe.add_figure(surface_mode_animation(xyz, tri, fe_disp, title=f"embedded {embed}",
                                             embed_frames=embed, precision=None))
    v = np.linspace(80, 140, 61)
    fe.add_figure(campbell_chart(
        v, {"order 4": v * 4 / (3.6 * math.pi * 0.84)},
        [{"label": "frame", "frequency_hz": 43.8, "band_low_hz": 37.2, "band_high_hz": 50.4}],
    ))
    return report.render(path)


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    """One headless Chromium (fresh profile) for the module; requests other than ``file:``
    and ``data:`` are aborted and recorded in ``context.blocked``."""
    tmp = tmp_path_factory.mktemp("chromium")
    blocked: list[str] = []
    with sync_api.sync_playwright() as playwright:
        # A persistent context is how Playwright takes a fresh user-data directory.
        context = playwright.chromium.launch_persistent_context(
            str(tmp / "profile"),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1280, "height": 900},
            accept_downloads=True,
        )
        try:
            def guard(route):
                url = route.request.url
                if url.startswith(("file:", "data:")):
                    route.continue_()
                else:
                    blocked.append(url)
                    route.abort()

            context.route("**/*", guard)
            yield context, blocked
        finally:
            context.close()


def _open_report(browser_context, report_path: Path):
    """Open ``report_path`` in a new page; return ``(page, log)``."""
    context, blocked = browser_context
    log = {"requests": [], "blocked": blocked, "page_errors": [], "console_errors": []}
    page = context.new_page()
    page.on("request", lambda request: log["requests"].append(request.url))
    page.on("pageerror", lambda error: log["page_errors"].append(str(error)))
    page.on(
        "console",
        lambda message: log["console_errors"].append(message.text)
        if message.type == "error"
        else None,
    )
    page.goto(report_path.as_uri())
    page.wait_for_function("window.railmodal && window.railmodal.ready === true",
                           timeout=60_000)
    log["drawn_at_open"] = page.evaluate("Object.keys(railmodal.figures).length")
    log["drawn"] = page.evaluate("railmodal.drawAll()")  # the rest, off-screen
    return page, log


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory, browser_context):
    tmp = tmp_path_factory.mktemp("browser")
    return _open_report(browser_context, _build_report(tmp / "report.html"))


def _stab_id(page):
    return page.evaluate(
        "Object.keys(railmodal.figures).find(k => railmodal.figures[k].kind === 'stabilization')"
    )


def _pole_screen_position(page, plot_id, pole_index):
    """Viewport position of pole ``pole_index``'s marker, from plotly's own axis mapping."""
    page.locator(f"#{plot_id}").scroll_into_view_if_needed()
    return page.evaluate(
        """([id, pole]) => {
            const gd = document.getElementById(id);
            const xa = gd._fullLayout.xaxis, ya = gd._fullLayout.yaxis;
            for (const trace of gd._fullData) {
                if (!trace.meta || trace.meta.role !== 'poles') continue;
                const k = trace.customdata.findIndex(row => row[0] === pole);
                if (k < 0) continue;
                const box = gd.getBoundingClientRect();
                return [box.left + xa._offset + xa.l2p(trace.x[k]),
                        box.top + ya._offset + ya.l2p(trace.y[k])];
            }
            return null;
        }""",
        [plot_id, pole_index],
    )


def _click_pole(page, plot_id, pole_index):
    """Move the mouse onto the pole, wait until plotly hovers it, then click (a real click)."""
    x, y = _pole_screen_position(page, plot_id, pole_index)
    page.mouse.move(x - 3, y)
    page.mouse.move(x, y)
    page.wait_for_function(
        """([id, pole]) => {
            const hover = document.getElementById(id)._hoverdata;
            return !!hover && hover.some(p => p.customdata && p.customdata[0] === pole);
        }""",
        arg=[plot_id, pole_index],
        timeout=15_000,
    )
    page.mouse.click(x, y)


def _picked_rows(page, plot_id):
    return page.evaluate("id => railmodal.pickedRows(id)", plot_id)


def test_report_renders_without_errors_or_network(browser_page):
    page, log = browser_page
    assert log["page_errors"] == []
    assert log["console_errors"] == []
    assert log["blocked"] == []
    assert log["requests"], "the page load itself must be recorded"
    assert all(url.startswith(("file:", "data:")) for url in log["requests"]), log["requests"]
    assert page.evaluate("railmodal.errors") == []
    assert 1 <= log["drawn_at_open"] <= log["drawn"] == 5
    kinds = sorted(v["kind"] for v in page.evaluate("railmodal.figures").values())
    assert kinds == ["animation", "animation", "animation", "plot", "stabilization"]
    # every plot really drew something
    assert page.locator("div.rm-plot .main-svg").count() >= 4


def test_mouse_click_on_a_pole_picks_and_unpicks_it(browser_page):
    page, log = browser_page
    plot_id = _stab_id(page)
    assert _picked_rows(page, plot_id) == []
    pole = 2  # the stable pole at 12.005 Hz, order 12
    _click_pole(page, plot_id, pole)
    page.wait_for_function(f"railmodal.picked['{plot_id}'].length === 1", timeout=15_000)
    rows = _picked_rows(page, plot_id)
    assert len(rows) == 1
    number, frequency, damping, order, mpc, status, _ = rows[0]
    assert (number, frequency, damping, order, status) == ("1", "12.005", "1.51", "12", "stable")
    assert float(mpc) == pytest.approx(POLE_Z[pole])
    count = page.locator(f"#{plot_id}-picked .rm-count").inner_text()
    assert count == "1"
    # the picked overlay marks it on the diagram
    overlay = page.evaluate(
        "id => document.getElementById(id).data.find(t => t.meta && t.meta.role === 'picked').x",
        plot_id,
    )
    assert overlay == [POLE_F[pole]]

    # a second pole, then download the table as CSV through the data: URL
    _click_pole(page, plot_id, 4)
    page.wait_for_function(f"railmodal.picked['{plot_id}'].length === 2", timeout=15_000)
    with page.expect_download() as info:
        page.locator(f"#{plot_id}-picked button[data-action=csv]").click()
    download = info.value
    assert download.suggested_filename == "picked_poles.csv"
    lines = Path(download.path()).read_text("utf-8").splitlines()
    assert lines[0] == "pole,frequency_hz,damping_ratio,order,MPC,status"
    assert lines[1:] == ["2,12.005,0.0151,12,0.0151,stable", "4,30.02,0.0102,12,0.0102,stable"]
    with page.expect_download() as info:
        page.locator(f"#{plot_id}-picked button[data-action=json]").click()
    picked = json.loads(Path(info.value.path()).read_text("utf-8"))["picked_poles"]
    assert picked == [
        {"pole": i, "frequency_hz": POLE_F[i], "damping_ratio": POLE_Z[i],
         "order": POLE_ORDER[i], "MPC": POLE_Z[i], "status": POLE_STATUS[i]}
        for i in (2, 4)
    ]

    # clicking the first pole again drops it
    _click_pole(page, plot_id, pole)
    page.wait_for_function(f"railmodal.picked['{plot_id}'].length === 1", timeout=15_000)
    assert _picked_rows(page, plot_id)[0][1] == "30.02"
    page.locator(f"#{plot_id}-picked button[data-action=clear]").click()
    assert _picked_rows(page, plot_id) == []
    assert log["blocked"] == [] and log["page_errors"] == []


def _animation_id(page):
    return page.evaluate(
        "Object.keys(railmodal.figures).find(k => railmodal.figures[k].kind === 'animation'"
        " && document.getElementById(k).dataset.gallery)"
    )


def _moving_x(page, plot_id):
    """Displayed node positions (x, y, z lists of the moving node trace)."""
    return page.evaluate(
        "id => ['x', 'y', 'z'].map(c => Array.from(document.getElementById(id).data[2][c]))",
        plot_id,
    )


def test_mode_shape_animation_has_frames_and_play_moves_it(browser_page):
    page, log = browser_page
    plot_id = _animation_id(page)
    frames = page.evaluate(
        "id => document.getElementById(id)._transitionData._frames.map(f => f.name)", plot_id
    )
    assert frames == [str(k) for k in range(12)]
    # the 3-D scene really got a WebGL canvas
    assert page.evaluate(
        "id => Array.from(document.querySelectorAll('#' + id + ' canvas'))"
        ".some(c => c.width > 0 && c.height > 0)",
        plot_id,
    )
    page.locator(f"#{plot_id}").scroll_into_view_if_needed()
    before = _moving_x(page, plot_id)
    page.locator(f"#{plot_id} .updatemenu-button").filter(has_text="play").click()
    page.wait_for_timeout(300)
    during = _moving_x(page, plot_id)
    assert during != before
    # still moving after more than one full cycle (12 frames × 40 ms): the page loops it
    page.wait_for_timeout(1200)
    a = _moving_x(page, plot_id)
    page.wait_for_timeout(250)
    b = _moving_x(page, plot_id)
    assert a != b
    page.locator(f"#{plot_id} .updatemenu-button").filter(has_text="pause").click()
    page.wait_for_timeout(200)
    c = _moving_x(page, plot_id)
    page.wait_for_timeout(300)
    assert _moving_x(page, plot_id) == c
    assert log["page_errors"] == [] and log["console_errors"] == []


def test_gallery_switches_mode(browser_page):
    page, log = browser_page
    plot_id = _animation_id(page)
    title = "id => document.getElementById(id).layout.title.text"
    assert page.evaluate(title, plot_id) == "mode 1"
    page.locator(f"#{plot_id}").locator("xpath=..").locator("select").select_option(index=1)
    page.wait_for_function(
        f"document.getElementById('{plot_id}').layout.title.text === 'mode 2'", timeout=10_000
    )
    assert page.evaluate(
        "id => document.getElementById(id)._transitionData._frames.length", plot_id
    ) == 12
    assert log["page_errors"] == [] and log["console_errors"] == [] and log["blocked"] == []


def test_page_computed_surface_frames_equal_the_embedded_ones(browser_page):
    page, log = browser_page
    frames = page.evaluate(
        """() => {
            const out = {};
            for (const div of document.querySelectorAll('div.rm-plot')) {
                const title = div.layout && div.layout.title && div.layout.title.text;
                if (title && title.startsWith('embedded')) {
                    out[title] = div._transitionData._frames.map(f => f.data[0]);
                }
            }
            return out;
        }"""
    )
    embedded, computed = frames["embedded True"], frames["embedded False"]
    assert len(embedded) == len(computed) == 16
    for a, b in zip(embedded, computed, strict=True):
        for key in ("x", "y", "z"):
            np.testing.assert_allclose(b[key], a[key], rtol=0, atol=1e-12)
        np.testing.assert_allclose(b["intensity"], a["intensity"], atol=1e-4)  # 4 decimals
    assert log["page_errors"] == [] and log["console_errors"] == []


# -- a workflow report: vehicle modes, OMA with its automatic selection, a frequency plan ---
def _workflow_report(path: Path):
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model
    from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon
    from railmodal.report.sections import oma_section, plan_section, vehicle_modes_section
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.modes import vehicle_modes
    from railmodal.vehicle.presets import load_preset

    model = build_vehicle_model(load_preset("metro"))
    modes = vehicle_modes(model)
    record = ambient_accelerations(bogie_frame_model(6, rng=0),
                                   AmbientSettings(duration_s=12.0, sample_rate_hz=400.0), rng=21)
    oma = operational_modal_analysis(record, settings=OmaSettings(fmin_hz=30.0, fmax_hz=130.0,
                                                                  max_order=20))
    crit = builtin_criteria()
    plan = FrequencyPlan((wheel_polygon((1, 2, 3, 4, 5)),),
                         (PlanCase("frame", "AW0", np.array([43.829]), (crit["eq10"],)),),
                         np.arange(100.0, 121.0), np.array([0.84])).evaluate()
    report = Report("Workflow sections", created="2026-01-01 00:00 UTC")
    vehicle_modes_section(report, model, modes)
    oma_section(report, oma)
    plan_section(report, plan)
    return report.render(path), modes, oma


@pytest.fixture(scope="module")
def workflow_page(tmp_path_factory, browser_context):
    tmp = tmp_path_factory.mktemp("workflow")
    path, modes, oma = _workflow_report(tmp / "workflow.html")
    page, log = _open_report(browser_context, path)
    return page, log, modes, oma


def test_workflow_report_animates_the_vehicle_and_preselects_the_oma_modes(workflow_page):
    page, log, modes, oma = workflow_page
    assert log["page_errors"] == [] and log["console_errors"] == [] and log["blocked"] == []
    assert page.evaluate("railmodal.errors") == []
    figures = page.evaluate("railmodal.figures")
    animation = next(k for k, v in figures.items() if v["kind"] == "animation")
    first = next(m for m in modes.damped if not m.overdamped)
    assert page.evaluate("id => document.getElementById(id).layout.title.text",
                         animation).startswith(f"mode 1: {first.label}")
    assert page.evaluate(
        "id => document.getElementById(id)._transitionData._frames.length", animation) == 24
    page.locator(f"#{animation}").scroll_into_view_if_needed()
    before = _moving_x(page, animation)[:2]
    z = "id => document.getElementById(id).data[1].z.slice()"
    z0 = page.evaluate(z, animation)
    page.locator(f"#{animation} .updatemenu-button").filter(has_text="play").click()
    page.wait_for_timeout(400)
    assert page.evaluate(z, animation) != z0  # the vehicle moves vertically ...
    assert _moving_x(page, animation)[:2] == before  # ... and only vertically
    page.locator(f"#{animation} .updatemenu-button").filter(has_text="pause").click()
    stab = _stab_id(page)
    rows = _picked_rows(page, stab)
    assert len(rows) == len(oma.modes) == 6
    picked_f = sorted(float(r[1]) for r in rows)
    np.testing.assert_allclose(picked_f, oma.modes.frequencies_hz, rtol=5e-3)
    assert any(v["kind"] == "plot" for v in figures.values())  # the Campbell chart drew
