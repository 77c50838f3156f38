"""HTML tables of the report: generic, mode and verdict tables (figure family 7)."""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import ModeSet

# -- (7) tables ----------------------------------------------------------------------------
_VERDICT_CLASSES = {
    "pass": "ok",
    "ok": "ok",
    "clear": "ok",
    "yes": "ok",
    "true": "ok",
    "fail": "bad",
    "violates": "bad",
    "violation": "bad",
    "conflict": "bad",
    "no": "bad",
    "false": "bad",
    "warn": "warn",
    "warning": "warn",
    "marginal": "warn",
}


def _format_cell(value: Any, digits: int | None, percent: bool) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            return "—"
        if percent:
            x *= 100
        return f"{x:.{digits or 4}g}"
    if isinstance(value, complex | np.complexfloating):
        return f"{complex(value):.4g}"
    return str(value)


@dataclass(frozen=True)
class Table:
    """A table for the report, rendered as a (sortable) HTML table.

    Parameters
    ----------
    columns : tuple of (str, str)
        ``(key, header)`` pairs in display order; the header names the unit.
    rows : tuple of dict
        One mapping per row, keyed like ``columns`` (missing keys show ``—``).
    caption : str
        Caption above the table.
    digits : dict
        Significant digits per float column (default 4).
    percent : tuple of str
        Keys of columns holding fractions that are shown in percent.
    verdict_key : str, optional
        Column whose value (``pass``/``fail``/``warn``/``clear``/``violates``, ...) colours its
        row.
    """

    columns: tuple[tuple[str, str], ...]
    rows: tuple[Mapping[str, Any], ...]
    caption: str = ""
    digits: Mapping[str, int] = field(default_factory=dict)
    percent: tuple[str, ...] = ()
    verdict_key: str | None = None

    def to_html(self, table_id: str | None = None) -> str:
        """Render the table as an HTML fragment.

        Parameters
        ----------
        table_id : str, optional
            ``id`` attribute of the ``<table>`` element (none by default).

        Returns
        -------
        str
            The ``<table>`` element; values escaped, numbers' raw values in ``data-value``.
        """
        ident = f' id="{html.escape(table_id)}"' if table_id else ""
        out = [f'<table class="rm-table sortable"{ident}>']
        if self.caption:
            out.append(f"<caption>{html.escape(self.caption)}</caption>")
        out.append("<thead><tr>")
        out.extend(f"<th>{html.escape(header)}</th>" for _, header in self.columns)
        out.append("</tr></thead><tbody>")
        for row in self.rows:
            css = ""
            if self.verdict_key is not None:
                verdict = str(row.get(self.verdict_key, "")).strip().lower()
                cls = _VERDICT_CLASSES.get(verdict)
                css = f' class="verdict-{cls}"' if cls else ""
            out.append(f"<tr{css}>")
            for key, _ in self.columns:
                value = row.get(key)
                text = _format_cell(value, self.digits.get(key), key in self.percent)
                raw = ""
                if isinstance(value, int | float | np.integer | np.floating) and not isinstance(
                    value, bool | np.bool_
                ):
                    raw = f' data-value="{float(value)!r}"'
                css_cell = ' class="num"' if raw else ""
                out.append(f"<td{css_cell}{raw}>{html.escape(text)}</td>")
            out.append("</tr>")
        out.append("</tbody></table>")
        return "".join(out)


def table(
    columns: Sequence[tuple[str, str]] | Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    caption: str = "",
    digits: Mapping[str, int] | None = None,
    percent: Sequence[str] = (),
    verdict_key: str | None = None,
) -> Table:
    """Build a generic table from row mappings.

    Parameters
    ----------
    columns : sequence of (key, header) or of key
        Columns in display order; a bare key is its own header.
    rows : sequence of mapping
        The rows.
    caption : str
        Caption.
    digits : mapping of str to int, optional
        Significant digits per float column.
    percent : sequence of str
        Columns shown in percent (values are fractions).
    verdict_key : str, optional
        Column that colours its row (see :class:`Table`).

    Returns
    -------
    Table
        The table, its rows copied.
    """
    cols = tuple((c, c) if isinstance(c, str) else (str(c[0]), str(c[1])) for c in columns)
    return Table(
        columns=cols,
        rows=tuple(dict(r) for r in rows),
        caption=caption,
        digits=dict(digits or {}),
        percent=tuple(percent),
        verdict_key=verdict_key,
    )


def mode_table(modes: ModeSet, *, caption: str = "", extra_keys: Sequence[str] = ()) -> Table:
    """Build the table of a :class:`ModeSet`: number, label, f_n, f_d (Hz), ζ (%), extras.

    Parameters
    ----------
    modes : ModeSet
        The modes (in their order).
    caption : str
        Caption (default: the set's ``source``).
    extra_keys : sequence of str
        Scalar keys of ``Mode.extra`` / ``dominant_share`` to add as columns.

    Returns
    -------
    Table
        One row per mode; frequencies in Hz (5 digits), damping ratio shown in percent.
    """
    columns: list[tuple[str, str]] = [
        ("mode", "#"),
        ("label", "label"),
        ("frequency_hz", "f (Hz)"),
        ("damped_frequency_hz", "f_d (Hz)"),
        ("damping_ratio", "ζ (%)"),
    ]
    columns += [(k, k) for k in extra_keys]
    return table(
        columns,
        modes.table_rows(),
        caption=caption or modes.source,
        digits={"frequency_hz": 5, "damped_frequency_hz": 5, "damping_ratio": 3},
        percent=("damping_ratio",),
    )


def verdict_table(
    columns: Sequence[tuple[str, str]] | Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    verdict_key: str = "verdict",
    caption: str = "",
    digits: Mapping[str, int] | None = None,
) -> Table:
    """Build a table whose rows are coloured by a verdict column (pass, fail, warn ...).

    Parameters
    ----------
    columns : sequence of (key, header) or of key
        Columns in display order, as for :func:`table`.
    rows : sequence of mapping
        The rows.
    verdict_key : str
        The verdict column (must be among ``columns``).
    caption : str
        Caption.
    digits : mapping of str to int, optional
        Significant digits per float column.

    Returns
    -------
    Table
        The table with ``verdict_key`` set.

    Raises
    ------
    InputError
        If ``verdict_key`` is not among the columns (field ``verdict_key``).
    """
    cols = table(columns, rows).columns
    if verdict_key not in {k for k, _ in cols}:
        raise InputError(
            f"verdict column {verdict_key!r} is not among the columns", field="verdict_key"
        )
    return table(columns, rows, caption=caption, digits=digits, verdict_key=verdict_key)
