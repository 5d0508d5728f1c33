"""The report tells its story: verdict first, evidence per axis, units everywhere, no markup.

The report of the built-in SCARA's design (the shared fixtures), written once per module with
a Monte Carlo, Bode figures and true values for two axes and a residual test for one; then
read back as a reader sees it (``read_report``).
"""

import base64
import dataclasses
import re
import subprocess
import sys
from types import SimpleNamespace

import pytest
from matplotlib.figure import Figure

from smcid._common.errors import DataError
from smcid.identify._compare_json import compare_from_dict
from smcid.identify._model import IdentifiedModel
from smcid.smc_design.evaluation._validation import validate
from smcid.smc_design.reporting._identification import (
    AxisEvidence,
    TruthValue,
    grouped_warnings,
)
from smcid.smc_design.reporting._report import write_report

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
WARNING = "velocity keeps one sign: Coulomb friction and offset act as one constant force"
GAIN_SECTION = "Switching gains and the existence condition (Eq. 15)"


def _compare(white=True):
    return {
        "schema": "smcid.compare/1",
        "axes": [
            {
                "name": "axis2",
                "force_fit_percent": 97.5,
                "simulation_fit_percent": None,
                "simulation_note": "closed-loop log: no free-run simulation",
                "residual": {
                    "autocorrelation_outside_99": 0.04,
                    "input_crosscorrelation_outside_99": 0.0,
                    "white": white,
                },
            }
        ],
    }


def _bode_stub():
    figure = Figure(figsize=(4, 3))
    figure.subplots().plot([1, 2, 3], [0, -3, -9])
    return SimpleNamespace(figure=figure)


@pytest.fixture(scope="module")
def model(scara_truth_model):
    # As identified: Coulomb friction with a stderr, an undefined offset stderr, a fit below
    # 100 %, and the same warning on every axis (which the report must list once).
    return IdentifiedModel(
        tuple(
            dataclasses.replace(
                a,
                method="sigcomp",
                parameters=dataclasses.replace(
                    a.parameters, Fc_stderr=0.05 * a.Fc, offset_stderr=None
                ),
                fit_percent=98.5,
                warnings=(WARNING,),
                method_reason="excitation known: oatsp found at sample 0",
            )
            for a in scara_truth_model.axes
        )
    )


@pytest.fixture(scope="module")
def validation(scara_design, scara_params):
    return validate(scara_design.design, payloads_kg=(0.0, 8.0), params=scara_params, monte_carlo=2)


@pytest.fixture(scope="module")
def written(tmp_path_factory, model, validation, scara_params, scara_design):
    design, envelope = scara_design.design, scara_design.envelope
    evidence = {
        name: AxisEvidence(
            name,
            bode=_bode_stub(),
            bode_note="measured against the model.",
            truth=(TruthValue("J", 1.01, 0.005, 1.0, "kg*m^2"),),
        )
        for name in ("axis1", "axis2")
    }
    out = tmp_path_factory.mktemp("report") / "report.html"
    files = write_report(
        design,
        envelope,
        validation,
        out,
        model=model,
        params=scara_params,
        evidence=evidence,
        compare=compare_from_dict(_compare()),
    )
    return files, design


@pytest.fixture(scope="module")
def page(written, read_report):
    files, _ = written
    return read_report(files.html_path.read_text(encoding="utf-8"))


def test_the_report_opens_with_a_summary_verdict_key_figures_and_next_steps(page, validation):
    assert [h for h in page.headings if h[0] <= 2][:3] == [
        (1, "smcid gain-design report"),
        (2, "Summary"),
        (2, "Identification evidence"),
    ]
    assert page.sections["summary"] in ("summary pass", "summary fail")
    summary = page.section_text["summary"]
    assert re.search(r"(PASS|NOT READY): ", summary)
    assert "What to do next" in summary
    key = next(t for t in page.tables if t.sections == ("summary",))
    assert key.headers[0] == "controller" and all(
        "(mm)" in h or "(V/s)" in h for h in key.headers[1:]
    )
    assert [r[0] for r in key.rows] == ["smc", "smc-deadzone", "smc-plain", "pd", "ct"]
    smc_8kg = next(r for r in validation.runs if r.controller == "smc" and r.payload_kg == 8.0)
    assert f"{smc_8kg.metrics.ee_max_error_mm:.3g}" in key.rows[0]


def test_every_section_is_there(page, written):
    _, design = written
    for section in (
        "Summary",
        "Identification evidence",
        GAIN_SECTION,
        "Disturbance envelope",
        "Validation in simulation",
        "What the results say",
        "Existence condition in simulation (sliding-mode laws)",
        "Comparison with the paper's figures",
        "Monte Carlo",
        "Sign convention",
    ):
        assert section in [text for _, text in page.headings], section
    for name in design.names:
        assert any(text.startswith(f"{name}: c = ") for _, text in page.headings)
        assert any(text.startswith(f"{name}: sigcomp, fit ") for _, text in page.headings)


def test_every_gain_table_header_carries_units(page):
    tables = page.tables_under(GAIN_SECTION)
    assert len(tables) == 3 * 4
    for table in tables:
        numeric = [h for h in table.headers if h not in ("branch", "term", "inequality", "unit")]
        has_unit_column = "unit" in table.headers
        for header in numeric:
            assert has_unit_column or re.search(r"\(.+\)$", header), (header, table.headers)
        if has_unit_column:
            units = [row[table.headers.index("unit")] for row in table.rows]
            assert all(units), table.rows
    by_axis = {t.heading: t for t in tables if t.headers[0] == "branch"}
    assert "φα (V/rad)" in by_axis["axis1: c = 15 1/s"].headers
    assert "φβ (V·s/m)" in by_axis["axis3: c = 12 1/s"].headers  # m on the linear axis
    assert "φγ (V·s²/rad)" in by_axis["axis4: c = 20 1/s"].headers


def test_existence_violations_are_shown_for_the_sliding_mode_laws_only(page):
    for table in page.tables:
        if any("violation" in h for h in table.headers):
            assert {row[0] for row in table.rows} <= {"smc", "smc-deadzone", "smc-plain"}
            assert len(table.rows) == 3 * 2 + 3  # runs at 0 and 8 kg, and the Monte Carlo
        for row in table.rows:
            if row and row[0] in ("pd", "ct"):
                assert not any("violation" in h for h in table.headers)
    assert "violation" not in " ".join(page.tables_under("Summary")[0].headers)


def test_no_restructuredtext_markup_reaches_the_reader(written, page):
    files, _ = written
    for text in (page.text, files.markdown_path.read_text(encoding="utf-8")):
        for markup in ("``", ":mod:", ":func:", ":class:", "::"):
            assert markup not in text, markup


def test_each_warning_is_listed_once_with_its_axes(page, model):
    assert page.text.count(WARNING) == 1
    assert grouped_warnings(model) == [f"{WARNING} (axis1, axis2, axis3, axis4)"]


def test_identification_evidence_per_axis(page):
    alts = [alt for _, alt in page.images]
    assert sum(alt.startswith("axis1: Bode comparison") for alt in alts) == 1
    assert sum(alt.startswith("axis2: Bode comparison") for alt in alts) == 1
    assert "No log was given with the model" in page.section_text["identification-axis3"]
    truth = next(t for t in page.tables if t.heading == "Estimates against the truth")
    assert truth.rows[0][:5] == ["axis1", "J", "1.01 ± 0.0098", "1", "kg·m²"]
    assert truth.rows[0][5:] == ["+1.00", "+2.0"]
    # the residual test where smcid compare was run, a marked place where it was not
    assert page.sections["residual-axis2"] == "residual"
    assert "white" in page.section_text["residual-axis2"]
    assert page.sections["residual-axis1"] == "pending"
    assert "Not run for this report" in page.section_text["residual-axis1"]


def test_the_results_are_explained_from_the_data(page, validation):
    said = page.text
    smc = {
        r.payload_kg: r.metrics.ee_max_error_mm for r in validation.runs if r.controller == "smc"
    }
    assert f"from {smc[0.0]:.3g} mm at 0 kg to {smc[8.0]:.3g} mm at 8 kg" in said
    ct = {r.payload_kg: r.metrics.ee_max_error_mm for r in validation.runs if r.controller == "ct"}
    assert f"ct {ct[8.0]:.3g} mm, smc {smc[8.0]:.3g} mm" in said
    assert "the dead zone (smc-deadzone) cuts the input's total variation" in said


def test_every_image_is_an_embedded_png_and_nothing_is_external(written, page):
    files, _ = written
    # 2 Bode figures, the envelope and 10 validation figures
    assert len(page.images) == len(files.image_paths) == 13
    for src, alt in page.images:
        prefix = "data:image/png;base64,"
        assert src.startswith(prefix) and alt
        assert base64.b64decode(src[len(prefix) :], validate=True).startswith(PNG_MAGIC)
    text = files.html_path.read_text(encoding="utf-8")
    assert not re.search(r"https?://", text)
    assert not re.search(r'(href|src)="(?!data:)', text)


def test_markdown_twin_links_pngs_beside_it(written):
    files, _ = written
    assert files.markdown_path == files.html_path.with_suffix(".md")
    text = files.markdown_path.read_text(encoding="utf-8")
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert linked == [p.name for p in files.image_paths]
    for path in files.image_paths:
        assert path.parent == files.html_path.parent
        assert path.read_bytes().startswith(PNG_MAGIC)
    assert text.startswith("# smcid gain-design report\n")
    assert "## Sign convention" in text and "## Summary" in text
    assert "| term | branch | inequality | bound | chosen | unit | margin (%) |" in text


def test_the_sign_convention_is_written_for_the_reader_also_under_python_OO():
    script = (
        "from smcid.smc_design.reporting._design_tables import sign_convention_blocks\n"
        "from smcid.smc_design.reporting._document import Document, render_markdown\n"
        "print(render_markdown(Document('t', tuple(sign_convention_blocks('e = q - q_d'))), {}))"
    )
    done = subprocess.run(
        [sys.executable, "-OO", "-c", script], capture_output=True, text=True, check=True
    )
    text = done.stdout
    assert "e = q − q_d" in text and "s = c·e + ė" in text
    assert "u = φα·e + φβ·q̇d + φγ·q̈d + φf" in text
    assert "| φα | s·e > 0 (alpha.se_pos) | s·e < 0 (alpha.se_neg) |" in text
    assert "``" not in text and ":mod:" not in text


def test_a_failing_check_turns_the_verdict_and_says_what_to_do(
    tmp_path, scara_design, scara_params, validation, read_report
):
    # the same runs, but the final law 1.5 mm off at 8 kg
    runs = tuple(
        dataclasses.replace(r, metrics=dataclasses.replace(r.metrics, ee_max_error_mm=1.5))
        if (r.controller, r.payload_kg) == ("smc", 8.0)
        else r
        for r in validation.runs
    )
    worse = dataclasses.replace(validation, runs=runs, monte_carlo=None)
    files = write_report(
        scara_design.design, scara_design.envelope, worse, tmp_path / "r.html", params=scara_params
    )
    page = read_report(files.html_path.read_text(encoding="utf-8"))
    assert page.sections["summary"] == "summary fail"
    summary = page.section_text["summary"]
    assert "NOT READY: 1 of 4 sign-off checks fail: smc end-effector max error ≤ 1 mm" in summary
    assert "(1.5 mm (paper-sim, 8 kg))" in summary
    assert "a steeper slope c on that axis" in summary
    # without a model: no identification section, and no identification check
    assert "Identification evidence" not in [text for _, text in page.headings]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d.update(schema="smcid.model/1"),
            "schema='smcid.model/1' must be 'smcid.compare/1'",
        ),
        (
            lambda d: d["axes"][0].pop("force_fit_percent"),
            "axis 'axis2' is missing key(s) force_fit_percent",
        ),
        (
            lambda d: d["axes"][0]["residual"].update(white="yes"),
            "white='yes' must be true or false",
        ),
        (
            lambda d: d["axes"][0].update(simulation_fit_percent="n/a"),
            "simulation_fit_percent='n/a'",
        ),
    ],
)
def test_a_bad_compare_result_is_refused_with_the_key(change, message):
    data = _compare()
    change(data)
    with pytest.raises(DataError, match=re.escape(message)):
        compare_from_dict(data, source="compare.json")
