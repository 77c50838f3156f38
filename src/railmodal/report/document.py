"""The report document: sections of text, figures, tables and settings → one HTML file.

A :class:`Report` holds :class:`Section` objects; each section holds, in order, paragraphs
of text, interactive figures (plotly figure dicts from :mod:`railmodal.report.figures`),
figure galleries (several figures shown one at a time in one place, chosen from a list),
static PNG images, tables and settings blocks. :meth:`Report.render` writes **one**
self-contained HTML file, atomically:

* plotly.js is taken from the installed ``plotly`` package and inlined exactly once;
* the page requests nothing: no CDN, no web fonts, no external images (PNG images are
  embedded as ``data:`` URLs), MathJax is switched off, the plotly logo link is hidden;
* a small inline script renders the figures, wires up pole picking (picked-poles table with
  CSV/JSON download through ``data:`` URLs), loops mode-shape animations, switches gallery
  figures and sorts tables by a click on their header.

Figures near the viewport are drawn when the page opens, the others when they are scrolled
into view (or all at once before printing). The page exposes ``window.railmodal``
(``ready``: the first figures are drawn; ``drawAll()``: promise that draws the rest;
``figures``, ``picked``, ``togglePole(id, index)``, ``pickedRows(id)``) for scripting and
tests.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import importlib.metadata
import json
import math
import platform
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from railmodal.errors import InputError
from railmodal.io.atomic import atomic_write_text
from railmodal.modal import jsonable
from railmodal.report.assets import REPORT_CSS, REPORT_JS
from railmodal.report.figures import Table, table

__all__ = ["Report", "Section", "plotly_js", "software_versions"]


# -- page assets ---------------------------------------------------------------------------
def plotly_js() -> str:
    """Return the minified plotly.js bundled with the installed ``plotly`` Python package.

    Returns
    -------
    str
        The JavaScript source.

    Raises
    ------
    InputError
        If ``plotly`` is not installed (``pip install 'railmodal[report]'``).
    """
    try:
        from plotly.offline import get_plotlyjs
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError(
            "the HTML report needs plotly: pip install 'railmodal[report]'", field="report"
        ) from None
    return get_plotlyjs()


def _plotly_js_version(source: str) -> str:
    match = re.search(r"plotly\.js v(\d+\.\d+\.\d+)", source[:2000])
    return match.group(1) if match else "unknown"


def software_versions(extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return the versions of Python, railmodal and the numerical packages in use.

    Parameters
    ----------
    extra : mapping, optional
        Further ``name → version`` entries (e.g. a solver binary).

    Returns
    -------
    dict of str to str
        Package name → version (installed packages only), ``python``, ``platform``
        (system and machine), then the ``extra`` entries.
    """
    from railmodal._version import __version__

    versions = {"railmodal": __version__, "python": platform.python_version()}
    for package in ("numpy", "scipy", "plotly", "matplotlib", "scikit-fem", "pydantic"):
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            continue
    versions["platform"] = f"{platform.system()} {platform.machine()}"
    versions.update({str(k): str(v) for k, v in (extra or {}).items()})
    return versions


def _script_json(value: Any) -> str:
    """JSON that is safe inside a ``<script type="application/json">`` element."""
    try:  # the builders already produce plain JSON; convert only what is not
        text = json.dumps(value, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError):
        text = json.dumps(
            jsonable(value), separators=(",", ":"), ensure_ascii=False, allow_nan=False
        )
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _slug(text: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return slug or "section"


def _inline_markup(text: str) -> str:
    """Escape ``text``; ```code``` spans become ``<code>``, ``**bold**`` becomes ``<b>``."""
    escaped = html.escape(text)
    escaped = re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", escaped)


def _flatten(settings: Mapping[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    for key, value in settings.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            rows.extend(_flatten(value, f"{name}."))
            continue
        value = jsonable(value)
        if isinstance(value, float):
            text = f"{value:.6g}" if math.isfinite(value) else str(value)
        elif isinstance(value, str):
            text = value
        else:
            text = json.dumps(value, ensure_ascii=False, default=str)  # paths, enums → str
        rows.append((name, text))
    return rows


def _check_figure(figure: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(figure, Mapping) or not isinstance(figure.get("data"), list):
        raise InputError("expected a plotly figure dict with a 'data' list", field="figure")
    return dict(figure)


# -- section items -------------------------------------------------------------------------
@dataclass(frozen=True)
class _Text:
    text: str


@dataclass(frozen=True)
class _Figure:
    figure: dict[str, Any]
    caption: str


@dataclass(frozen=True)
class _Gallery:
    figures: tuple[dict[str, Any], ...]
    labels: tuple[str, ...]
    caption: str


@dataclass(frozen=True)
class _Image:
    png: bytes
    alt: str
    caption: str


@dataclass(frozen=True)
class _Table:
    table: Table


@dataclass(frozen=True)
class _Settings:
    title: str
    rows: tuple[tuple[str, str], ...]


@dataclass
class Section:
    """One section of a report; the ``add_*`` methods append in display order.

    Parameters
    ----------
    title : str
        Section heading (also its anchor in the table of contents).
    items : list
        The content, in order (filled by the ``add_*`` methods).
    """

    title: str
    items: list[Any] = field(default_factory=list)

    def add_text(self, text: str) -> Section:
        """Add paragraphs of plain text.

        Parameters
        ----------
        text : str
            Plain text, HTML-escaped; blank lines separate paragraphs, ```code``` and
            ``**bold**`` are the only markup.

        Returns
        -------
        Section
            This section (calls chain).
        """
        self.items.append(_Text(str(text)))
        return self

    def add_figure(self, figure: Mapping[str, Any], caption: str = "") -> Section:
        """Add an interactive plotly figure.

        Parameters
        ----------
        figure : mapping
            A figure dict from :mod:`railmodal.report.figures` (or any plotly figure dict
            with ``data``, ``layout`` and optionally ``frames``).
        caption : str
            Text under the figure (same markup as :meth:`add_text`).

        Returns
        -------
        Section
            This section (calls chain).

        Raises
        ------
        InputError
            If ``figure`` is not a figure dict.
        """
        self.items.append(_Figure(_check_figure(figure), str(caption)))
        return self

    def add_gallery(
        self,
        figures: Sequence[Mapping[str, Any]],
        labels: Sequence[str],
        caption: str = "",
    ) -> Section:
        """Add several figures shown one at a time in one place, chosen from a list.

        Use it for mode shapes (one 3-D figure per mode, see
        :func:`~railmodal.report.figures.mode_shape_animations`): the page keeps a single
        3-D (WebGL) view per gallery, however many modes there are (browsers allow only
        about 16 WebGL views per page).

        Parameters
        ----------
        figures : sequence of mapping
            The figure dicts.
        labels : sequence of str
            One entry of the chooser per figure.
        caption : str
            Text under the gallery.

        Returns
        -------
        Section
            This section (calls chain).

        Raises
        ------
        InputError
            If there is no figure, not one label per figure, a figure is not a figure
            dict, or one is a stabilization diagram.
        """
        if not figures or len(figures) != len(labels):
            raise InputError("needs one label per figure and at least one figure", field="gallery")
        checked = tuple(_check_figure(f) for f in figures)
        if any((f.get("railmodal") or {}).get("kind") == "stabilization" for f in checked):
            raise InputError(
                "a stabilization diagram needs its own place (add_figure) for its picked table",
                field="gallery",
            )
        self.items.append(_Gallery(checked, tuple(str(s) for s in labels), str(caption)))
        return self

    def add_image_png(self, png: bytes, alt: str, caption: str = "") -> Section:
        """Add a static PNG image, embedded in the page as a ``data:`` URL.

        Parameters
        ----------
        png : bytes
            The PNG file content (e.g. a matplotlib figure saved to ``io.BytesIO``).
        alt : str
            Alternative text.
        caption : str
            Text under the image.

        Returns
        -------
        Section
            This section (calls chain).

        Raises
        ------
        InputError
            If ``png`` does not start with the PNG signature.
        """
        if not bytes(png[:8]) == b"\x89PNG\r\n\x1a\n":
            raise InputError("is not PNG data", field="png")
        self.items.append(_Image(bytes(png), str(alt), str(caption)))
        return self

    def add_table(
        self,
        content: Table | Sequence[Mapping[str, Any]],
        columns: Sequence[tuple[str, str]] | Sequence[str] | None = None,
        caption: str = "",
    ) -> Section:
        """Add a table.

        Parameters
        ----------
        content : Table or sequence of mapping
            A :class:`~railmodal.report.figures.Table` (from ``table``, ``mode_table``,
            ``verdict_table``) or plain row mappings.
        columns : sequence of (key, header) or of key, optional
            Columns for plain rows (default: the first row's keys).
        caption : str
            Caption for plain rows.

        Returns
        -------
        Section
            This section (calls chain).
        """
        if isinstance(content, Table):
            self.items.append(_Table(content))
            return self
        rows = list(content)
        cols = columns if columns is not None else (list(rows[0]) if rows else [])
        self.items.append(_Table(table(cols, rows, caption=caption)))
        return self

    def add_settings(self, settings: Mapping[str, Any], title: str = "Settings") -> Section:
        """Add a block of settings (e.g. the workflow's validated configuration).

        Parameters
        ----------
        settings : mapping
            Names (with units, ``band_hz``) to values; nested mappings are shown with
            dotted keys, lists as JSON.
        title : str
            Heading of the block.

        Returns
        -------
        Section
            This section (calls chain).
        """
        self.items.append(_Settings(str(title), tuple(_flatten(settings))))
        return self


# -- the report ----------------------------------------------------------------------------
@dataclass
class Report:
    """An offline, interactive HTML report.

    Parameters
    ----------
    title : str
        Report title.
    subtitle : str
        One line under the title (e.g. the input file or the vehicle).
    created : str, optional
        Creation time shown in the header; default: now, UTC, ISO 8601 to the second.
    settings : mapping, optional
        Run-wide settings shown with the software versions at the end.
    versions : mapping, optional
        Extra software versions to list.
    sections : list of Section
        The sections (use :meth:`add_section`).
    """

    title: str
    subtitle: str = ""
    created: str | None = None
    settings: Mapping[str, Any] = field(default_factory=dict)
    versions: Mapping[str, str] = field(default_factory=dict)
    sections: list[Section] = field(default_factory=list)

    def add_section(self, title: str, text: str = "") -> Section:
        """Append a new section and return it.

        Parameters
        ----------
        title : str
            Section heading.
        text : str
            Optional first paragraph(s), as for :meth:`Section.add_text`.

        Returns
        -------
        Section
            The new, last section of the report.
        """
        section = Section(str(title))
        if text:
            section.add_text(text)
        self.sections.append(section)
        return section

    # -- rendering ---------------------------------------------------------------------
    def to_html(self) -> str:
        """Render the complete, self-contained HTML page.

        Returns
        -------
        str
            The page (plotly.js, figures and tables embedded).

        Raises
        ------
        InputError
            If ``plotly`` is not installed.
        """
        js = plotly_js()
        versions = software_versions(self.versions)
        versions["plotly.js"] = _plotly_js_version(js)
        created = self.created or _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
        body: list[str] = []
        toc: list[str] = []
        used: set[str] = set()
        counter = 0
        for section in self.sections:
            anchor = _slug(section.title)
            n = 2
            while anchor in used:
                anchor, n = f"{_slug(section.title)}-{n}", n + 1
            used.add(anchor)
            toc.append(f'<li><a href="#{anchor}">{html.escape(section.title)}</a></li>')
            body.append(f'<section id="{anchor}"><h2>{html.escape(section.title)}</h2>')
            for item in section.items:
                counter += 1
                body.append(self._item_html(item, f"{anchor}-{counter}"))
            body.append("</section>")
        software = {"created": created, **versions}
        footer = [
            '<section id="software"><h2>Settings and software</h2>',
            self._settings_html("Software", _flatten(software)),
        ]
        if self.settings:
            footer.append(self._settings_html("Run settings", _flatten(self.settings)))
        footer.append("</section>")
        toc.append('<li><a href="#software">Settings and software</a></li>')
        subtitle = f'<p class="subtitle">{html.escape(self.subtitle)}</p>' if self.subtitle else ""
        return _PAGE.format(
            title=html.escape(self.title),
            subtitle=subtitle,
            created=html.escape(created),
            version=html.escape(versions["railmodal"]),
            css=REPORT_CSS,
            plotly_js=js,
            report_js=REPORT_JS,
            toc="".join(toc),
            body="\n".join(body + footer),
        )

    def render(self, path: str | Path) -> Path:
        """Write the report as one HTML file, atomically.

        Parameters
        ----------
        path : path-like
            Destination (its folder is created if needed); on any error an existing file
            is left as it was.

        Returns
        -------
        pathlib.Path
            The written file.
        """
        target = Path(path)
        atomic_write_text(target, self.to_html())
        return target

    # -- items -------------------------------------------------------------------------
    @staticmethod
    def _settings_html(title: str, rows: Sequence[tuple[str, str]]) -> str:
        cells = "".join(
            f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows
        )
        return (
            f'<details class="rm-settings" open><summary>{html.escape(title)}</summary>'
            f'<table class="rm-kv">{cells}</table></details>'
        )

    def _item_html(self, item: Any, ident: str) -> str:
        if isinstance(item, _Text):
            paragraphs = [p.strip() for p in re.split(r"\n\s*\n", item.text) if p.strip()]
            return "".join(
                f"<p>{_inline_markup(p).replace(chr(10), '<br>')}</p>" for p in paragraphs
            )
        if isinstance(item, _Figure):
            return self._figure_html(item.figure, ident, item.caption)
        if isinstance(item, _Gallery):
            specs = "".join(
                f'<script type="application/json" id="{ident}-g{n}">{_script_json(fig)}</script>'
                for n, fig in enumerate(item.figures)
            )
            options = "".join(
                f'<option value="{ident}-g{n}">{html.escape(label)}</option>'
                for n, label in enumerate(item.labels)
            )
            caption = (
                f"<figcaption>{_inline_markup(item.caption)}</figcaption>" if item.caption else ""
            )
            return (
                f'<figure class="rm-gallery" id="{ident}">'
                f'<label class="rm-gallery-choice">show <select>{options}</select></label>'
                f'<div class="rm-plot" id="{ident}-plot" data-gallery="{ident}"></div>'
                f"{specs}{caption}</figure>"
            )
        if isinstance(item, _Image):
            data = base64.b64encode(item.png).decode("ascii")
            caption = (
                f"<figcaption>{_inline_markup(item.caption)}</figcaption>" if item.caption else ""
            )
            return (
                f'<figure class="rm-image"><img alt="{html.escape(item.alt)}" '
                f'src="data:image/png;base64,{data}">{caption}</figure>'
            )
        if isinstance(item, _Table):
            return f'<div class="rm-table-wrap">{item.table.to_html(ident)}</div>'
        if isinstance(item, _Settings):
            return self._settings_html(item.title, item.rows)
        raise TypeError(f"unknown report item {item!r}")  # pragma: no cover

    @staticmethod
    def _figure_html(figure: dict[str, Any], ident: str, caption: str) -> str:
        behaviour = figure.get("railmodal") or {}
        parts = [
            f'<figure class="rm-figure" id="{ident}">',
            f'<div class="rm-plot" id="{ident}-plot" data-spec="{ident}-spec"></div>',
            f'<script type="application/json" id="{ident}-spec">{_script_json(figure)}</script>',
        ]
        if behaviour.get("kind") == "stabilization":
            headers = "".join(
                f"<th>{html.escape(c['header'])}</th>" for c in behaviour.get("columns", [])
            )
            parts.append(
                f'<div class="rm-picked" id="{ident}-plot-picked">'
                '<div class="rm-picked-head"><b>Picked poles</b> '
                '<span class="rm-count">0</span> · click a pole to pick it, again to drop it'
                '<span class="rm-buttons">'
                '<button type="button" data-action="csv">download CSV</button>'
                '<button type="button" data-action="json">download JSON</button>'
                '<button type="button" data-action="clear">clear</button></span></div>'
                f'<table class="rm-table"><thead><tr><th>#</th>{headers}<th>class</th>'
                "<th></th></tr></thead><tbody></tbody></table></div>"
            )
        if caption:
            parts.append(f"<figcaption>{_inline_markup(caption)}</figcaption>")
        parts.append("</figure>")
        return "".join(parts)


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="railmodal {version}">
<title>{title}</title>
<style>
{css}
</style>
<script>window.PlotlyConfig = {{MathJaxConfig: "local"}};</script>
<script>
{plotly_js}
</script>
</head>
<body>
<header><h1>{title}</h1>{subtitle}<p class="meta">railmodal {version} · {created}</p></header>
<nav><ol>{toc}</ol></nav>
<main>
{body}
</main>
<script>
{report_js}
</script>
</body>
</html>
"""
