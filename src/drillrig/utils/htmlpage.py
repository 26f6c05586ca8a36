"""One HTML page: how every report of drillrig is written.

The page's head and style, text escaped for it, numbers as a reader reads them, a table, a figure,
and the page written beside its figures atomically (:func:`drillrig.utils.outputs.write_file`: the
earlier page or the new one, never half of one).  ``compare``, ``compare --reference``, ``diagnose``
(runs and ``--reference``) and the study report differ in what they say, not in how a page is made.
"""
from __future__ import annotations

import html
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from drillrig.utils.outputs import write_file

STYLE = ("body{font-family:sans-serif;max-width:1300px;margin:1em auto;line-height:1.35;color:#222}"
         "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
         "td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top}th{background:#f3f3f3}"
         "td.ok{background:#e3f4e3}td.near{background:#f6f3d8}td.bad{background:#f8dede}"
         "img{max-width:100%}small{color:#555}li{margin:0.3em 0}.note{color:#555;font-size:0.9em}"
         ".warning{color:#a00;font-weight:bold}")


def esc(text) -> str:
    """``text`` (anything, as ``str``) safe inside an HTML element or attribute."""
    return html.escape(str(text))


def number(v) -> str:
    """A value as the tables show it: four significant digits, "—" for nothing or not a number."""
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "—"
    return esc(v)


def cell(content: str, cls: str = "") -> str:
    """A table cell of HTML ``content``, with a class of the style (``ok``, ``near``, ``bad``) when given."""
    return f"<td class='{cls}'>{content}</td>" if cls else f"<td>{content}</td>"


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A table: ``header`` plain text (escaped here), ``rows`` of cells in HTML, each a cell's content
    or a cell made by :func:`cell`."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(c if c.startswith("<td") else cell(c) for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def figure(path: str | os.PathLike, alt: str = "") -> str:
    """A figure beside the page, by its file name."""
    name = Path(path).name
    return f'<p><img src="{esc(name)}" alt="{esc(alt or Path(name).stem)}"></p>'


def page(title: str, body: str | Iterable[str], style: str = "") -> str:
    """The whole page: ``title`` in the head, the common style and the page's own, then ``body`` (HTML)."""
    body = body if isinstance(body, str) else "\n".join(body)
    return (f'<!doctype html>\n<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>\n'
            f"<style>{STYLE}{style}</style></head><body>\n{body}\n</body></html>\n")


def write_page(directory: str | os.PathLike, title: str, body: str | Iterable[str], style: str = "") -> Path:
    """``directory/index.html`` (the folder made), written atomically; returns its path."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    return write_file(out / "index.html", page(title, body, style))
