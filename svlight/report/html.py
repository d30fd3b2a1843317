"""A self-contained HTML page: sections of PNG figures (relative paths) and the tables of numbers behind them.

The page carries a small inline script that, once everything has loaded, appends
``[images-ok K/N]`` (or ``[images-broken K/N]``) to ``document.title``, so a headless
browser can tell whether every figure loaded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from html import escape
from typing import Sequence

IMAGE_CHECK_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (im) { return im.complete && im.naturalWidth > 0; });
  var verdict = (ok.length === imgs.length ? "images-ok " : "images-broken ") + ok.length + "/" + imgs.length;
  document.title = document.title + " [" + verdict + "]";
  document.body.setAttribute("data-images", verdict);
  imgs.forEach(function (im) { if (ok.indexOf(im) < 0) { im.classList.add("broken"); } });
});
"""

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 0 auto; max-width: 1240px;
       padding: 0 20px 40px; color: #222; line-height: 1.45; }
header { border-bottom: 2px solid #4363d8; margin-bottom: 8px; }
h1 { margin: 18px 0 4px; font-size: 26px; }
h2 { margin-top: 34px; border-bottom: 1px solid #ddd; padding-bottom: 4px; font-size: 20px; }
p.sub { color: #555; margin: 0 0 12px; }
nav a { margin-right: 14px; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 14px; }
caption { text-align: left; font-weight: 600; padding: 4px 0; }
th, td { border: 1px solid #ccc; padding: 4px 10px; }
th { background: #f0f3fa; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.bad td { background: #fde8e8; }
figure { margin: 12px 0 22px; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 14px; }
h3 { margin: 26px 0 6px; font-size: 17px; }
.row { display: flex; flex-wrap: wrap; gap: 0 28px; align-items: flex-start; }
.row figure { margin: 6px 0; }
.row > div { flex: 0 1 auto; max-width: 100%; }
td.key { font-weight: 600; }
.warn { background: #fff4e0; border-left: 4px solid #f58231; padding: 8px 12px; }
img.broken { outline: 3px solid red; }
"""


@dataclass(frozen=True)
class Picture:
    src: str  # relative to index.html
    caption: str = ""
    alt: str = ""


@dataclass(frozen=True)
class Table:
    caption: str
    header: Sequence[str]
    rows: Sequence[Sequence[object]]
    bad_rows: frozenset[int] = frozenset()  # row indices drawn highlighted (failures, mismatches)


@dataclass(frozen=True)
class Row:
    """Tables and pictures side by side (wrapping on narrow windows)."""

    items: Sequence[Table | Picture]


@dataclass(frozen=True)
class Heading:
    text: str


Block = Table | Picture | Row | Heading


@dataclass
class Section:
    title: str
    anchor: str
    intro: str = ""
    warnings: list[str] = field(default_factory=list)
    blocks: list[Block] = field(default_factory=list)  # shown in order


def _cell(value: object) -> str:
    if isinstance(value, bool) or value is None:
        return f"<td>{escape('-' if value is None else str(value))}</td>"
    if isinstance(value, int):
        return f'<td class="num">{value}</td>'
    if isinstance(value, float):
        return f'<td class="num">{value:.4g}</td>'
    return f"<td>{escape(str(value))}</td>"


def table_html(t: Table) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in t.header)
    body = "\n".join(
        ('<tr class="bad">' if i in t.bad_rows else "<tr>") + "".join(_cell(v) for v in row) + "</tr>"
        for i, row in enumerate(t.rows))
    if not t.rows:
        body = f'<tr><td colspan="{len(t.header)}">none</td></tr>'
    return f"<table>\n<caption>{escape(t.caption)}</caption>\n<tr>{head}</tr>\n{body}\n</table>"


def picture_html(p: Picture) -> str:
    cap = f"<figcaption>{escape(p.caption)}</figcaption>" if p.caption else ""
    return f'<figure><img src="{escape(p.src)}" alt="{escape(p.alt or p.caption or p.src)}">{cap}</figure>'


def block_html(b: Block) -> str:
    if isinstance(b, Table):
        return table_html(b)
    if isinstance(b, Picture):
        return picture_html(b)
    if isinstance(b, Heading):
        return f"<h3>{escape(b.text)}</h3>"
    return '<div class="row">' + "\n".join(f"<div>{block_html(i)}</div>" for i in b.items) + "</div>"


def section_html(s: Section) -> str:
    parts = [f'<section id="{escape(s.anchor)}">', f"<h2>{escape(s.title)}</h2>"]
    if s.intro:
        parts.append(f"<p>{escape(s.intro)}</p>")
    parts += [f'<p class="warn">{escape(w)}</p>' for w in s.warnings]
    parts += [block_html(b) for b in s.blocks]
    parts.append("</section>")
    return "\n".join(parts)


def page_html(title: str, subtitle: str, sections: Sequence[Section]) -> str:
    """The whole page; sections appear in order with a navigation bar to each."""
    nav = " ".join(f'<a href="#{escape(s.anchor)}">{escape(s.title)}</a>' for s in sections)
    body = "\n".join(section_html(s) for s in sections)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{escape(title)}</title>\n<style>{STYLE}</style>\n<script>{IMAGE_CHECK_SCRIPT}</script>\n"
            f"</head>\n<body>\n<header><h1>{escape(title)}</h1><p class=\"sub\">{escape(subtitle)}</p>"
            f"<nav>{nav}</nav></header>\n{body}\n</body>\n</html>\n")
