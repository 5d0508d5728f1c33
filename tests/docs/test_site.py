"""The documentation site as a reader sees it: the built pages rendered by headless chromium.

``make docs`` builds the site (warnings are errors, every gallery example runs) and then runs
these tests on ``docs/_build/html``. Each page is loaded with a small script appended that
records, after the load event, every image's decoded size and any reStructuredText or numpydoc
markup left in the visible text. A missing site is a failure: these tests judge a build.
"""

import html
import json
import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.docs

SITE = Path(__file__).resolve().parents[2] / "docs" / "_build" / "html"
CHECK_ID = "smcid-page-check"
CHECK_SCRIPT = f"""<script>
window.addEventListener("load", function () {{
  var images = Array.prototype.map.call(document.images, function (img) {{
    return [img.getAttribute("src"), img.complete, img.naturalWidth, img.naturalHeight];
  }});
  var main = document.querySelector("main") || document.body;
  var text = main.innerText;
  var markup = ["``", ":func:", ":class:", ":mod:", "----------"].filter(function (m) {{
    return text.indexOf(m) >= 0;
  }});
  var out = document.createElement("pre");
  out.id = "{CHECK_ID}";
  out.textContent = JSON.stringify({{images: images, markup: markup, text: text}});
  document.body.appendChild(out);
}});
</script>"""


def _page(name: str) -> Path:
    page = SITE / name
    assert page.is_file(), f"{page} is missing: build the site first (make docs)"
    return page


def _rendered(headless_chromium, tmp_path, name):
    """The check script's record for page ``name`` of the site, loaded from its own folder."""
    page = _page(name)
    text = page.read_text(encoding="utf-8")
    end = text.rindex("</body>")
    probe = page.with_name(f"_check_{page.name}")
    probe.write_text(text[:end] + CHECK_SCRIPT + text[end:], encoding="utf-8")
    try:
        dom = headless_chromium(
            tmp_path,
            "--run-all-compositor-stages-before-draw",
            "--virtual-time-budget=5000",
            "--window-size=1280,2000",
            "--dump-dom",
            probe.as_uri(),
        )
    finally:
        probe.unlink()
    found = re.search(rf'<pre id="{CHECK_ID}"[^>]*>([^<]*)</pre>', dom)
    assert found, f"the check script did not run on {name}"
    return json.loads(html.unescape(found.group(1)))


def _gallery_pages():
    return sorted(p.name for p in (SITE / "auto_examples").glob("plot_*.html"))


def test_the_gallery_lists_every_example_with_a_decoded_thumbnail(headless_chromium, tmp_path):
    examples = sorted(p.stem for p in (SITE.parents[1].parent / "examples").glob("plot_*.py"))
    assert examples and [Path(p).stem for p in _gallery_pages()] == examples
    record = _rendered(headless_chromium, tmp_path, "auto_examples/index.html")
    thumbs = [i for i in record["images"] if "thumb" in (i[0] or "")]
    assert len(thumbs) == len(examples)
    assert all(done and w > 0 and h > 0 for _, done, w, h in thumbs), thumbs


@pytest.mark.parametrize("name", _gallery_pages() if SITE.is_dir() else ["<no site built>"])
def test_every_example_page_shows_its_figures(headless_chromium, tmp_path, name):
    record = _rendered(headless_chromium, tmp_path, f"auto_examples/{name}")
    figures = [i for i in record["images"] if "sphx_glr_" in (i[0] or "")]
    assert figures, f"{name} shows no figure"
    assert all(done and w > 100 and h > 100 for _, done, w, h in figures), figures
    assert record["markup"] == []


@pytest.mark.parametrize(
    "name, expected",
    [
        ("api/smcid.identify.html", ["read_log", "identify_axis", "AxisModel"]),
        ("api/generated/smcid.identify.identify_axis.html", ["Parameters", "Returns"]),
        ("api/generated/smcid.sigcomp.compress.html", ["Parameters", "Returns"]),
        ("cli.html", ["smcid identify", "smcid design", "--input-col"]),
        ("formats.html", ["model.json", "total_stderr", "Fc_pos", "F_min", "existence_band"]),
    ],
)
def test_reference_pages_render_without_markup(headless_chromium, tmp_path, name, expected):
    record = _rendered(headless_chromium, tmp_path, name)
    assert record["markup"] == [], record["markup"]
    assert all(word in record["text"] for word in expected), [
        w for w in expected if w not in record["text"]
    ]
