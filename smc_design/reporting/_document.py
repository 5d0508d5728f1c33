"""The report as a list of blocks, and its two renderings: self-contained HTML and Markdown.

A report section is built as plain data (headings, paragraphs, lists, tables, equations,
figures, grouped sections); :func:`render_html` and :func:`render_markdown` turn the same
blocks into the two files, so they cannot disagree. The HTML embeds every figure as a base64
PNG data URI and loads nothing from elsewhere; the Markdown links PNG files by name.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from smcid.smc_design.reporting._style import REPORT_WIDTH_PX

_CSS = (
    f"body{{font-family:sans-serif;max-width:{REPORT_WIDTH_PX}px;margin:2em auto;color:#222;"
    "line-height:1.4;padding:0 1em}"
    "table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}"
    "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left}"
    "th{background:#eee}.num{text-align:right}"
    "figure{margin:1em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#444}"
    ".summary{border:2px solid #888;padding:0.2em 1em 0.6em;margin:1em 0}"
    ".summary.pass{border-color:#009E73}.summary.fail{border-color:#D55E00}"
    ".verdict{font-size:1.15em;font-weight:bold}"
    ".pending{border:2px dashed #888;padding:0.2em 1em;background:#fafafa}"
    ".equation{font-family:serif;font-size:1.1em;text-align:center;margin:0.8em 0}"
    "code{background:#f3f3f3;padding:0 0.2em}"
)


@dataclass(frozen=True)
class Heading:
    """A section heading; ``level`` 1 is the title."""

    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    """Plain text; ``css_class`` styles it in HTML (e.g. ``"verdict"``)."""

    text: str
    css_class: str = ""


@dataclass(frozen=True)
class BulletList:
    """An unordered list of plain-text items."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class Code:
    """Command lines, shown verbatim."""

    text: str


@dataclass(frozen=True)
class Equation:
    """One displayed equation, written in Unicode (no markup language)."""

    text: str


@dataclass(frozen=True)
class Table:
    """A table of text cells; ``headers`` name the columns (units in parentheses)."""

    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Image:
    """A rendered figure: ``name`` is its file stem, ``caption`` also its alt text."""

    name: str
    caption: str
    png: bytes


@dataclass(frozen=True)
class Group:
    """Blocks kept together as one HTML ``<section id=...>`` (e.g. the summary)."""

    anchor: str
    blocks: tuple[Any, ...]
    css_class: str = ""


@dataclass(frozen=True)
class Document:
    """A page: ``title`` (the HTML title) and its blocks (the first is usually the heading)."""

    title: str
    blocks: tuple[Any, ...] = field(default=())

    def images(self) -> list[Image]:
        """Every figure, in reading order (inside groups too)."""
        return [b for b in _flatten(self.blocks) if isinstance(b, Image)]


def _flatten(blocks: Sequence[Any]) -> list[Any]:
    out: list[Any] = []
    for block in blocks:
        if isinstance(block, Group):
            out += _flatten(block.blocks)
        else:
            out.append(block)
    return out


def render_html(document: Document) -> str:
    """The self-contained HTML page of ``document``."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(document.title)}</title>",
        f"<style>{_CSS}</style></head><body>",
        *(_html_block(block) for block in document.blocks),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _html_block(block: Any) -> str:
    if isinstance(block, Group):
        inner = "\n".join(_html_block(b) for b in block.blocks)
        css = f' class="{html.escape(block.css_class)}"' if block.css_class else ""
        return f'<section id="{html.escape(block.anchor)}"{css}>\n{inner}\n</section>'
    if isinstance(block, Heading):
        return f"<h{block.level}>{html.escape(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        css = f' class="{html.escape(block.css_class)}"' if block.css_class else ""
        return f"<p{css}>{html.escape(block.text)}</p>"
    if isinstance(block, BulletList):
        items = "".join(f"<li>{html.escape(item)}</li>" for item in block.items)
        return f"<ul>{items}</ul>"
    if isinstance(block, Code):
        return f"<pre><code>{html.escape(block.text)}</code></pre>"
    if isinstance(block, Equation):
        return f'<p class="equation">{html.escape(block.text)}</p>'
    if isinstance(block, Table):
        numeric = _numeric_columns(block)
        head = "".join(
            f"<th{_NUM if numeric[i] else ''}>{html.escape(h)}</th>"
            for i, h in enumerate(block.headers)
        )
        body = "".join(
            "<tr>"
            + "".join(
                f"<td{_NUM if numeric[i] else ''}>{html.escape(c)}</td>" for i, c in enumerate(row)
            )
            + "</tr>"
            for row in block.rows
        )
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    if isinstance(block, Image):
        data = base64.b64encode(block.png).decode("ascii")
        caption = html.escape(block.caption)
        return (
            f'<figure><img src="data:image/png;base64,{data}" alt="{caption}">'
            f"<figcaption>{caption}</figcaption></figure>"
        )
    raise TypeError(f"not a report block: {type(block).__name__}")


_NUM = ' class="num"'
#: A cell that holds a number (optionally ± an interval, with a unit after it) or nothing.
_NUMBER = re.compile(r"^([−+-]?\d[\d.]*(e[+-]?\d+)?( ± [\d.e+-]+)?( [^\d\s]\S*)?|–)$")


def _numeric_columns(table: Table) -> list[bool]:
    """Which columns hold only numbers (right-aligned); the first column never does."""
    columns = list(zip(*table.rows, strict=True)) if table.rows else []
    return [
        i > 0 and any(c != "–" for c in column) and all(_NUMBER.match(c) for c in column)
        for i, column in enumerate(columns)
    ] or [False] * len(table.headers)


def render_markdown(document: Document, image_files: Mapping[str, str]) -> str:
    """The Markdown twin of ``document``; ``image_files`` maps a figure name to its file."""
    parts = [_markdown_block(block, image_files) for block in document.blocks]
    return "\n\n".join(p for p in parts if p) + "\n"


def _markdown_block(block: Any, image_files: Mapping[str, str]) -> str:
    if isinstance(block, Group):
        return "\n\n".join(_markdown_block(b, image_files) for b in block.blocks)
    if isinstance(block, Heading):
        return f"{'#' * block.level} {block.text}"
    if isinstance(block, Paragraph):
        return f"**{block.text}**" if block.css_class == "verdict" else block.text
    if isinstance(block, BulletList):
        return "\n".join(f"- {item}" for item in block.items)
    if isinstance(block, Code):
        return f"```\n{block.text}\n```"
    if isinstance(block, Equation):
        return f"> {block.text}"
    if isinstance(block, Table):
        lines = [
            "| " + " | ".join(_md_cell(h) for h in block.headers) + " |",
            "|" + "---|" * len(block.headers),
        ]
        lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block.rows]
        return "\n".join(lines)
    if isinstance(block, Image):
        alt = block.caption.replace("[", "(").replace("]", ")")
        return f"![{alt}]({image_files[block.name]})"
    raise TypeError(f"not a report block: {type(block).__name__}")


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|")
