"""Tests of the report document: one self-contained HTML file that requests nothing."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("plotly")

from railmodal.errors import InputError
from railmodal.report import (
    Report,
    Wireframe,
    mac_heatmap,
    mode_shape_animation,
    plotly_js,
    stabilization_diagram,
    table,
)
from railmodal.report.assets import REPORT_CSS, REPORT_JS

URL_ATTRIBUTES = {
    "src", "href", "srcset", "poster", "data", "action", "formaction", "background",
    "xlink:href", "manifest", "ping", "cite", "longdesc", "icon",
}
PNG_1X1 = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360000002000154a24f5d0000000049454e44ae426082"
)


class _Scanner(HTMLParser):
    """Collect what a browser would fetch: URL attributes, <link>/<base>, styles, scripts."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.urls: list[tuple[str, str, str]] = []
        self.tags: list[str] = []
        self.scripts: list[tuple[dict[str, str], str]] = []
        self.styles: list[str] = []
        self._in: tuple[str, dict[str, str]] | None = None
        self._buffer: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        values = {k: v or "" for k, v in attrs}
        for name, value in values.items():
            if name in URL_ATTRIBUTES or name.startswith("on"):
                self.urls.append((tag, name, value))
            if name == "style":
                self.styles.append(value)
        if tag in ("script", "style"):
            self._in = (tag, values)
            self._buffer = []

    def handle_data(self, data):
        if self._in is not None:
            self._buffer.append(data)

    def handle_endtag(self, tag):
        if self._in is not None and tag == self._in[0]:
            text = "".join(self._buffer)
            if tag == "script":
                self.scripts.append((self._in[1], text))
            else:
                self.styles.append(text)
            self._in = None


def _allowed(url: str) -> bool:
    return url.startswith(("#", "data:")) or url == ""


def _sample_report(tmp_path: Path) -> tuple[Report, dict]:
    frame = Wireframe(("a", "b", "c"), np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.0]]),
                      ((0, 1), (1, 2)))
    stab = stabilization_diagram(
        [10.0, 10.02, 25.0], [0.01, 0.012, 0.03], [10, 12, 12], ["new", "stable", "frequency"],
        spectrum_frequencies_hz=[0, 10, 20, 30], spectrum=[1e-3, 1.0, 1e-2, 1e-3],
    )
    report = Report("Test </script> report & <co>", subtitle="sub", created="2026-01-01 00:00 UTC",
                    settings={"solver": {"tolerance": 1e-9, "orders": [2, 40]},
                              "inputs": [Path("/data/run 1.h5")]})
    section = report.add_section("OMA", "First **bold** paragraph with `code`.\n\nSecond.")
    section.add_figure(stab, caption="diagram")
    section.add_gallery(
        [mode_shape_animation(frame, np.array([[0, 0, 1], [0, 0, -1], [0, 0, 0.5j]])),
         mode_shape_animation(frame, np.array([[0, 1, 0], [0, 1, 0], [0, 0, 0]]))],
        ["mode 1", "mode 2"],
    )
    section.add_table(table([("a", "A (Hz)")], [{"a": 1.5}], caption="numbers"))
    section.add_image_png(PNG_1X1, "a pixel")
    section.add_settings({"band_hz": [0.5, 128.0], "method": "polymax"})
    report.add_section("OMA").add_figure(mac_heatmap([[1.0]], ["m1"]))
    return report, stab


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("report")
    report, stab = _sample_report(tmp_path)
    path = report.render(tmp_path / "out" / "report.html")
    return path, path.read_text("utf-8"), stab


def test_plotly_js_is_inlined_exactly_once(rendered):
    _path, text, _ = rendered
    js = plotly_js()
    assert text.count(js) == 1
    header = re.search(r"plotly\.js v\d+\.\d+\.\d+", js).group(0)
    assert text.count(header) == 1
    scanner = _Scanner()
    scanner.feed(text)
    assert all("src" not in attrs for attrs, _ in scanner.scripts)  # no script file
    assert [s for _, s in scanner.scripts].count(f"\n{js}\n") == 1


def test_page_references_no_external_resource(rendered):
    _, text, _ = rendered
    scanner = _Scanner()
    scanner.feed(text)
    bad = [u for u in scanner.urls if not _allowed(u[2])]
    assert bad == []
    assert "link" not in scanner.tags and "base" not in scanner.tags
    assert "iframe" not in scanner.tags and "object" not in scanner.tags
    assert any(v.startswith("data:image/png;base64,") for _, n, v in scanner.urls if n == "src")
    for style in scanner.styles:
        assert "@import" not in style
        for url in re.findall(r"url\(\s*['\"]?([^'\")]*)", style):
            assert url.startswith("data:")
    assert "MathJaxConfig" in text  # plotly is told not to look for MathJax
    # our own script and style sheet name no URL at all
    assert not re.search(r"https?:", REPORT_JS + REPORT_CSS)


def test_figure_specs_round_trip_exactly(rendered):
    _, text, stab = rendered
    scanner = _Scanner()
    scanner.feed(text)
    specs = [json.loads(body) for attrs, body in scanner.scripts
             if attrs.get("type") == "application/json"]
    assert len(specs) == 4  # diagram, 2 gallery figures, MAC
    assert specs[0] == json.loads(json.dumps(stab))
    assert len(specs[1]["frames"]) == 24 and specs[1]["railmodal"]["kind"] == "animation"


def test_text_is_escaped_and_sections_are_anchored(rendered):
    _, text, _ = rendered
    assert "<title>Test &lt;/script&gt; report &amp; &lt;co&gt;</title>" in text
    assert "<b>bold</b>" in text and "<code>code</code>" in text
    assert 'href="#oma"' in text and 'href="#oma-2"' in text  # duplicate titles get new anchors
    assert 'id="software"' in text and ">railmodal<" in text
    assert "solver.tolerance" in text and "1e-09" in text
    assert "&quot;/data/run 1.h5&quot;" in text  # a Path in the settings is shown as text
    assert 'class="rm-picked"' in text and "download CSV" in text


def test_render_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "report.html"
    target.write_text("old", encoding="utf-8")
    report = Report("x")

    def broken(self):
        raise RuntimeError("boom")

    monkeypatch.setattr(Report, "to_html", broken)
    with pytest.raises(RuntimeError):
        report.render(target)
    assert target.read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]


def test_bad_items_are_refused():
    section = Report("x").add_section("s")
    with pytest.raises(InputError):
        section.add_figure({"layout": {}})
    with pytest.raises(InputError):
        section.add_gallery([{"data": []}], ["a", "b"])
    with pytest.raises(InputError):
        section.add_image_png(b"GIF89a", "not a png")
    stab = stabilization_diagram([1.0], [0.01], [2], ["new"])
    with pytest.raises(InputError):
        section.add_gallery([stab], ["diagram"])


def test_hand_made_figures_with_numpy_and_nan_are_made_json(tmp_path):
    figure = {"data": [{"type": "scatter", "x": np.arange(3), "y": [1.0, float("nan"), 2.0]}],
              "layout": {}}
    report = Report("x", created="now")
    report.add_section("s").add_figure(figure)
    text = report.render(tmp_path / "r.html").read_text("utf-8")
    scanner = _Scanner()
    scanner.feed(text)
    (spec,) = [json.loads(body) for attrs, body in scanner.scripts
               if attrs.get("type") == "application/json"]
    assert spec["data"][0]["x"] == [0, 1, 2] and spec["data"][0]["y"] == [1.0, None, 2.0]


@settings(max_examples=15, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("<>/&'\"!-[]ascript ÄΩ\u2028\n")), max_size=40))
def test_any_text_survives_the_page_exactly(text):
    report = Report(text, created="now")
    section = report.add_section(text or "s", text)
    section.add_figure({"data": [{"type": "scatter", "name": text, "x": [1], "y": [2]}],
                       "layout": {"title": {"text": text}}})
    page = report.to_html()
    scanner = _Scanner()
    scanner.feed(page)
    specs = [json.loads(body) for attrs, body in scanner.scripts
             if attrs.get("type") == "application/json"]
    assert len(specs) == 1  # the text never closed or opened a script element
    assert specs[0]["data"][0]["name"] == text
    assert specs[0]["layout"]["title"]["text"] == text
    assert scanner.tags.count("script") == 4  # config, plotly.js, figure spec, page script
