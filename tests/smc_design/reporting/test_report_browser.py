"""The reports rendered by a real browser (Debian's headless chromium), not just parsed.

``smcid design model.json --report report.html`` on the built-in SCARA's true axis values,
and the report of ``smcid demo``; then chromium (1) takes a screenshot, which must not be
blank, and (2) dumps the DOM of a copy of the report with a small script appended that
records, after the page's load event, every ``<img>``'s ``complete`` / ``naturalWidth`` /
``naturalHeight`` (each must have decoded), where the summary ends on the page, and any
reStructuredText markup in the text the reader sees. A copy with one corrupted image shows
that the check can fail. The demo's rendered DOM must show the summary within one screen,
one Bode figure per axis, units in every gain-table header and existence violations for the
sliding-mode laws only. A missing chromium is a failure, not a skip: the report must be seen
to render.
"""

import html
import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from smcid.cli import main

pytestmark = pytest.mark.browser

WIDTH, HEIGHT = 1200, 3000
#: One screen: the summary must end above this, px from the top, at WIDTH.
SCREEN_HEIGHT = 1080
CHECK_ID = "smcid-image-check"
CHECK_SCRIPT = f"""<script>
window.addEventListener("load", function () {{
  var states = Array.prototype.map.call(document.images, function (img) {{
    return [img.complete, img.naturalWidth, img.naturalHeight];
  }});
  var summary = document.getElementById("summary");
  var text = document.body.innerText;
  var markup = ["``", ":mod:", ":func:", ":class:"].filter(function (m) {{
    return text.indexOf(m) >= 0;
  }});
  var out = document.createElement("pre");
  out.id = "{CHECK_ID}";
  out.textContent = JSON.stringify({{
    images: states,
    summary_bottom: summary ? summary.getBoundingClientRect().bottom : null,
    markup: markup
  }});
  document.body.appendChild(out);
}});
</script>"""


class _Report(HTMLParser):
    def __init__(self):
        super().__init__()
        self.title = ""
        self.images = 0
        self._in_title = False

    def handle_starttag(self, tag, attrs):
        self._in_title = tag == "title"
        self.images += tag == "img"

    def handle_endtag(self, tag):
        self._in_title = False

    def handle_data(self, data):
        if self._in_title:
            self.title += data


@pytest.fixture(scope="module")
def report(tmp_path_factory, scara_files):
    folder = tmp_path_factory.mktemp("report")
    page = folder / "report.html"
    args = ["design", str(scara_files.model), "-o", str(folder / "gains.json")]
    result = CliRunner().invoke(main, [*args, "--report", str(page)])
    assert result.exit_code == 0, result.output
    parsed = _Report()
    parsed.feed(page.read_text(encoding="utf-8"))
    assert parsed.title.strip() and parsed.images >= 3
    return page, parsed


def _rendered(browser, tmp_path, html_text):
    """Load ``html_text`` (with the check script appended) in chromium.

    Returns the check script's record, the page title and the rendered DOM.
    """
    page = tmp_path / "check.html"
    end = html_text.rindex("</body>")
    page.write_text(html_text[:end] + CHECK_SCRIPT + html_text[end:], encoding="utf-8")
    dom = browser(
        tmp_path,
        "--run-all-compositor-stages-before-draw",
        "--virtual-time-budget=5000",
        f"--window-size={WIDTH},{SCREEN_HEIGHT}",
        "--dump-dom",
        page.as_uri(),
    )
    found = re.search(rf'<pre id="{CHECK_ID}">([^<]*)</pre>', dom)
    assert found, "the check script did not run (no load event?)"
    title = re.search(r"<title>([^<]*)</title>", dom)
    record = json.loads(html.unescape(found.group(1)))
    return record, (title.group(1) if title else ""), dom


def test_report_renders_to_a_nonblank_screenshot(tmp_path, report, headless_chromium):
    page, _ = report
    shot = tmp_path / "report.png"
    headless_chromium(
        tmp_path, f"--screenshot={shot}", f"--window-size={WIDTH},{HEIGHT}", page.as_uri()
    )
    with Image.open(shot) as image:
        assert image.size == (WIDTH, HEIGHT)
        gray = np.asarray(image.convert("L"), dtype=float)
    assert gray.std() > 10.0, f"screenshot is nearly uniform (std {gray.std():.2f})"
    inked = np.mean(gray < 128)
    assert 0.005 < inked < 0.5, f"dark-pixel share {inked:.4f}: blank or not a page of text+plots"
    # Text and plots reach down the page, not just a header line.
    rows_inked = np.flatnonzero((gray < 128).any(axis=1))
    assert rows_inked.max() - rows_inked.min() > HEIGHT // 2


def test_every_image_decodes_and_the_title_is_there(tmp_path, report, headless_chromium):
    page, parsed = report
    record, title, _ = _rendered(headless_chromium, tmp_path, page.read_text(encoding="utf-8"))
    states = record["images"]
    assert title == parsed.title
    assert len(states) == parsed.images
    broken = [
        i
        for i, (complete, width, height) in enumerate(states)
        if not (complete and width > 0 and height > 0)
    ]
    assert broken == [], f"images {broken} did not decode"


def test_the_image_check_catches_a_corrupted_image(tmp_path, report, headless_chromium):
    page, parsed = report
    text = page.read_text(encoding="utf-8")
    head, marker, rest = text.partition("data:image/png;base64,")
    assert marker, "the report embeds no base64 PNG"
    corrupted = head + marker + "AAAA" + rest[rest.index('"') :]
    states = _rendered(headless_chromium, tmp_path, corrupted)[0]["images"]
    assert len(states) == parsed.images
    assert states[0][1] == 0 and all(width > 0 for _, width, _ in states[1:])


def test_the_design_report_shows_its_summary_first_and_no_markup(
    tmp_path, report, headless_chromium
):
    page, _ = report
    record, _, _ = _rendered(headless_chromium, tmp_path, page.read_text(encoding="utf-8"))
    assert record["summary_bottom"] is not None
    assert record["summary_bottom"] <= SCREEN_HEIGHT
    assert record["markup"] == []


@pytest.fixture(scope="module")
def demo_dom(demo_run, read_report, headless_chromium):
    """``smcid demo``'s report as chromium renders it: the check record and the DOM read."""
    assert demo_run.exit_code == 0, demo_run.stderr
    folder = demo_run.folder
    text = (folder / "report.html").read_text(encoding="utf-8")
    record, _, dom = _rendered(headless_chromium, folder, text)
    return record, read_report(dom)


@pytest.mark.slow
def test_demo_report_summary_fits_one_screen_and_every_image_decodes(demo_dom):
    record, page = demo_dom
    assert page.sections["summary"] == "summary pass"
    assert "PASS: the gains meet all" in page.section_text["summary"]
    assert 0 < record["summary_bottom"] <= SCREEN_HEIGHT
    assert record["markup"] == []
    # 4 Bode plots, the envelope, 5 validation figures for each of the 5 payloads of the grid
    assert len(record["images"]) == len(page.images) == 4 + 1 + 5 * 5
    assert all(done and w > 0 and h > 0 for done, w, h in record["images"])


@pytest.mark.slow
def test_demo_report_has_one_bode_figure_per_axis_and_the_truth(demo_dom):
    _, page = demo_dom
    for axis in ("axis1", "axis2", "axis3", "axis4"):
        alts = [alt for _, alt in page.images if alt.startswith(f"{axis}: Bode comparison")]
        assert len(alts) == 1, (axis, alts)
        assert "true J and B" in alts[0]
    truth = next(t for t in page.tables if t.heading == "Estimates against the truth")
    assert {row[0] for row in truth.rows} == {"axis1", "axis2", "axis3", "axis4"}
    assert {row[1] for row in truth.rows} == {"J", "B", "Fc", "offset"}
    # the offset is scored where it is not zero: gravity on the quill
    assert [row[0] for row in truth.rows if row[1] == "offset"] == ["axis3"]


@pytest.mark.slow
def test_demo_report_gain_tables_carry_units_and_violations_only_for_smc(demo_dom):
    _, page = demo_dom
    gains = page.tables_under("Switching gains and the existence condition (Eq. 15)")
    assert len(gains) == 12
    for table in gains:
        for header in table.headers:
            if header in ("branch", "term", "inequality", "unit"):
                continue
            assert "unit" in table.headers or re.search(r"\(.+\)$", header), header
    violations = [t for t in page.tables if any("violation" in h for h in t.headers)]
    assert len(violations) == 1
    assert {row[0] for row in violations[0].rows} == {"smc", "smc-deadzone", "smc-plain"}
