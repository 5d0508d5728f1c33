"""A reader of the report's HTML (as written, or as a browser's DOM) for the report tests."""

from dataclasses import dataclass, field
from html.parser import HTMLParser

import pytest


@dataclass
class ReportTable:
    """One table: its headers, rows, the heading above it and the sections it sits in."""

    headers: list[str]
    rows: list[list[str]]
    heading: str
    sections: tuple[str, ...]
    h2: str


@dataclass
class ReportPage:
    """What a reader sees: headings, tables, images (src, alt), the text, the section ids."""

    headings: list[tuple[int, str]] = field(default_factory=list)
    tables: list[ReportTable] = field(default_factory=list)
    images: list[tuple[str, str]] = field(default_factory=list)
    sections: dict[str, str] = field(default_factory=dict)  # id -> class
    text: str = ""
    section_text: dict[str, str] = field(default_factory=dict)

    def tables_under(self, h2: str) -> list[ReportTable]:
        """The tables below the level-2 heading ``h2`` (until the next one)."""
        return [t for t in self.tables if t.h2 == h2]


class _Reader(HTMLParser):
    def __init__(self):
        super().__init__()
        self.page = ReportPage()
        self._open: list[str] = []  # section ids
        self._heading: list | None = None
        self._last_heading = ""
        self._h2 = ""
        self._table: ReportTable | None = None
        self._cell: list[str] | None = None
        self._row: list[str] | None = None
        self._in_head = False
        self._skip = 0  # inside <script>/<style>/<title>
        self._text: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag in ("script", "style", "title"):
            self._skip += 1
        elif tag == "section":
            self._open.append(attrs.get("id", ""))
            self.page.sections[attrs.get("id", "")] = attrs.get("class", "")
        elif tag in ("h1", "h2", "h3", "h4"):
            self._heading = [int(tag[1]), ""]
        elif tag == "table":
            self._table = ReportTable([], [], self._last_heading, tuple(self._open), self._h2)
        elif tag == "thead":
            self._in_head = True
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "img":
            self.page.images.append((attrs.get("src", ""), attrs.get("alt", "")))

    def handle_endtag(self, tag):
        if tag in ("script", "style", "title"):
            self._skip -= 1
        elif tag == "section" and self._open:
            self._open.pop()
        elif tag in ("h1", "h2", "h3", "h4") and self._heading is not None:
            level, text = self._heading
            self.page.headings.append((level, text.strip()))
            self._last_heading = text.strip()
            if level <= 2:
                self._h2 = text.strip()
            self._heading = None
        elif tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None and self._table is not None:
            if self._in_head:
                self._table.headers = self._row
            else:
                self._table.rows.append(self._row)
            self._row = None
        elif tag == "thead":
            self._in_head = False
        elif tag == "table" and self._table is not None:
            self.page.tables.append(self._table)
            self._table = None

    def handle_data(self, data):
        if self._skip:
            return
        self._text.append(data)
        for section in self._open:
            self.page.section_text[section] = self.page.section_text.get(section, "") + data
        if self._heading is not None:
            self._heading[1] += data
        if self._cell is not None:
            self._cell.append(data)

    def close(self):
        super().close()
        self.page.text = " ".join(" ".join(self._text).split())
        return self.page


def _read(html_text: str) -> ReportPage:
    reader = _Reader()
    reader.feed(html_text)
    return reader.close()


@pytest.fixture(scope="session")
def read_report():
    """``read_report(html_text) -> ReportPage``: the report as a reader sees it."""
    return _read
