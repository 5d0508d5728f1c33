"""The drive's input unit (``identify --input-unit``) carried to model.json, gains.json, the
design report's tables, the plots' u axes and the C header, through click's CliRunner."""

import json

import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._signals import oatsp, signal_to_json
from smcid.smc_design.design._gains_json import load_gains
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.reporting._design_tables import design_section
from smcid.smc_design.reporting._document import Paragraph, Table
from smcid.smc_design.reporting._plots import input_units, plot_control_input
from tests.cli.conftest import tsp_log_text

COLS = ["--time-col", "time_s", "--input-col", "u", "--output-col", "q"]


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def log_file(tmp_path_factory):
    """An open-loop position log of J q'' + B q' = u driven by a biased OATSP, with its sidecar."""
    root = tmp_path_factory.mktemp("input_unit_log")
    signal = oatsp(2048, 512, periods=2, warmup=1, bias=0.5)
    (root / "log.csv").write_text(tsp_log_text(signal), encoding="utf-8")
    (root / "log.signal.json").write_text(signal_to_json(signal), encoding="utf-8")
    return root / "log.csv"


@pytest.mark.parametrize("gain", [None, 2.0])
def test_identify_records_the_input_unit_with_and_without_a_gain(log_file, tmp_path, gain):
    out = tmp_path / "model.json"
    extra = [] if gain is None else ["--gain", gain]
    result = _run("identify", log_file, *COLS, "--input-unit", "A", *extra, "-o", out)
    assert result.exit_code in (0, 3), result.stderr
    axis = json.loads(out.read_text())["axes"][0]
    assert axis["input_unit"] == "A"
    assert axis["units"]["Fc"] == ("A" if gain is None else "N*m")
    merged = tmp_path / "merged.json"
    assert _run("merge", out, "-o", merged).exit_code == 0
    assert json.loads(merged.read_text())["axes"][0]["input_unit"] == "A"


def _model_in(model_dict, unit, tmp_path):
    data = json.loads(json.dumps(model_dict))
    for axis in data["axes"]:
        if unit is None:
            del axis["input_unit"]
        else:
            axis["input_unit"] = unit
    path = tmp_path / "model.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _texts(blocks):
    """Every string of the report blocks: paragraphs and table headers and cells."""
    out = []
    for block in blocks:
        if isinstance(block, Paragraph):
            out.append(block.text)
        elif isinstance(block, Table):
            out += [*block.headers, *(str(cell) for row in block.rows for cell in row)]
    return out


@pytest.fixture(scope="module")
def ampere_gains(scara_truth_model, tmp_path_factory):
    """gains.json designed from the SCARA reference model with its drives commanded in A."""
    root = tmp_path_factory.mktemp("ampere")
    model = _model_in(scara_truth_model.to_dict(), "A", root)
    out = root / "gains.json"
    result = _run("design", model, "-o", out)
    assert result.exit_code == 0, result.stderr
    return out


def test_a_design_in_amperes_says_a_in_gains_report_plots_and_c(ampere_gains, tmp_path):
    data = json.loads(ampere_gains.read_text())
    assert {a["input_unit"] for a in data["axes"]} == {"A"}
    design = load_gains(ampere_gains)
    texts = _texts(design_section(design))
    joined = "\n".join(texts)
    assert "Inputs are in A." in joined
    assert "φα (A/rad)" in texts and "φβ (A·s/rad)" in texts and "M1L (A)" in texts
    assert "φα (A/m)" in joined  # the prismatic axis 3
    assert "V/" not in joined and "(V)" not in joined and "in V" not in joined
    assert input_units(design, AXIS_NAMES) == ["A"] * 4
    result = _run("export-c", ampere_gains, "-o", tmp_path / "c")
    assert result.exit_code == 0, result.stderr
    header = (tmp_path / "c" / "smcid_controller.h").read_text()
    source = (tmp_path / "c" / "smcid_controller.c").read_text()
    assert "u comes out unsaturated, in\n * A." in header
    assert "load estimate / k, A," in header
    assert "A/rad" in source and "A*s^2/rad" in source
    for text in (header, source):
        assert "V/rad" not in text and "in V" not in text and ", V" not in text


def test_plot_u_axes_take_the_unit(scara_design):
    runs = {"pd": type("Run", (), {"t_s": [0.0, 0.001, 0.002], "u": [[0.0, 1.0, 2.0]] * 4})()}
    handle = plot_control_input(runs, units=["A", "A", "N", "A"])
    assert [a.get_ylabel() for a in handle.axes] == ["u1 (A)", "u2 (A)", "u3 (N)", "u4 (A)"]
    default = plot_control_input(runs, axis_indices=(0,))
    assert default.axes[0].get_ylabel() == "u1 (V)"


@pytest.mark.parametrize("unit", [None, "V"])
def test_an_old_or_a_volt_model_designs_in_volts(scara_truth_model, tmp_path, unit):
    model = _model_in(scara_truth_model.to_dict(), unit, tmp_path)
    result = _run("design", model)
    assert result.exit_code == 0, result.stderr
    assert {a["input_unit"] for a in json.loads(result.stdout)["axes"]} == {"V"}


def test_a_bad_input_unit_in_model_json_is_one_line_exit_1(scara_truth_model, tmp_path):
    model = _model_in(scara_truth_model.to_dict(), "mA", tmp_path)
    out = tmp_path / "gains.json"
    result = _run("design", model, "-o", out)
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert "axis 'axis1': input_unit='mA' must be one of V, A, N*m, N" in lines[0]
    assert str(model) in lines[0]
    assert not out.exists()
