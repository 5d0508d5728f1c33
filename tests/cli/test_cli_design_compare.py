"""smcid design --report --compare compare.json: the residual test in the report."""

import json

import pytest
from click.testing import CliRunner

from smcid.cli import main


def _compare(path, names, *, white=True):
    axes = [
        {
            "name": name,
            "force_fit_percent": 98.7,
            "simulation_fit_percent": 99.1,
            "simulation_note": "",
            "residual": {
                "autocorrelation_outside_99": 0.04 if white else 0.4,
                "input_crosscorrelation_outside_99": 0.0,
                "white": white,
            },
        }
        for name in names
    ]
    path.write_text(json.dumps({"schema": "smcid.compare/1", "axes": axes}))
    return path


@pytest.mark.slow
def test_the_report_shows_the_residual_test_it_was_given(tmp_path, scara_files):
    compare = _compare(tmp_path / "compare.json", ["axis1", "axis2"], white=False)
    report = tmp_path / "report.html"
    result = CliRunner().invoke(
        main,
        ["design", str(scara_files.model), "--report", str(report), "--compare", str(compare)],
    )
    assert result.exit_code == 0, result.output
    markdown = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert markdown.count("Not run for this report") == 2  # axis3, axis4: not in compare.json
    assert markdown.count("| 98.7 | 99.1 | 40 | 0 | coloured |") == 2
    assert "--compare compare.json shows its result here" in markdown
    assert "residuals white" in markdown  # the sign-off check, failed for axis1 and axis2


def test_compare_without_report_is_a_usage_error(tmp_path, scara_files):
    compare = _compare(tmp_path / "compare.json", ["axis1"])
    result = CliRunner().invoke(main, ["design", str(scara_files.model), "--compare", str(compare)])
    assert result.exit_code == 2
    assert "--compare applies to --report only" in result.stderr


@pytest.mark.parametrize(
    ("names", "schema", "message"),
    [
        (["axis9"], "smcid.compare/1", "axis 'axis9' is not in the model (axes axis1, axis2"),
        (["axis1"], "smcid.model/1", "schema='smcid.model/1' must be 'smcid.compare/1'"),
    ],
)
def test_a_compare_file_that_does_not_fit_is_one_line_and_nothing_written(
    tmp_path, scara_files, names, schema, message
):
    compare = _compare(tmp_path / "compare.json", names)
    compare.write_text(compare.read_text().replace("smcid.compare/1", schema))
    report, gains = tmp_path / "report.html", tmp_path / "gains.json"
    args = ["design", str(scara_files.model), "--report", str(report), "-o", str(gains)]
    result = CliRunner().invoke(main, [*args, "--compare", str(compare)])
    assert result.exit_code == 1, result.output
    assert len(result.stderr.splitlines()) == 1 and message in result.stderr, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["compare.json"]
