"""smcid plant init: a commented template, refused by name until filled in, from a model."""

import json

from click.testing import CliRunner

from smcid.cli import main

MODEL = {"schema": "smcid.model/1", "axes": [{
    "name": "slide", "method": "idim", "k": 10.0, "J": 3.2, "J_stderr": 0.005, "B": 18.0,
    "B_stderr": 0.05, "Fc": 4.0, "Fc_stderr": 0.02, "offset": 0.5, "offset_stderr": 0.01,
    "delay_s": 0.0, "fit_percent": 98.0, "fs_hz": 1000.0, "n_samples": 30000,
    "units": {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"}, "warnings": [],
    "input_timing": "held", "input_unit": "A"}]}  # fmt: skip


def _run(*args):
    return CliRunner().invoke(main, [*map(str, args)])


def test_the_template_names_every_key_and_is_refused_until_filled(tmp_path):
    out = tmp_path / "plant.json"
    result = _run("plant", "init", "--axes", "slide:linear,arm:rotary", "-o", out)
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    slide, arm = doc["axes"]
    assert (slide["name"], slide["linear"], arm["name"], arm["linear"]) == (
        "slide",
        True,
        "arm",
        False,
    )
    assert "positions in m" in slide["comment"] and "positions in rad" in arm["comment"]
    assert slide["force_unit"] == "N" and arm["force_unit"] == "N*m"
    assert slide["F_min"] is None and slide["measurement"]["encoder_step"] is None
    model = tmp_path / "model.json"
    model.write_text(json.dumps(MODEL))
    refused = _run("design", model, "--plant", out)
    assert refused.exit_code == 1
    assert refused.output.startswith(f"Error: {out}: axis 'slide': ")
    assert "=None must be" in refused.output and "Traceback" not in refused.output


def test_from_a_model_the_friction_and_inertia_are_filled_in(tmp_path):
    model = tmp_path / "model.json"
    model.write_text(json.dumps(MODEL))
    result = _run("plant", "init", "--axes", "slide:rotary", "--model", model)
    assert result.exit_code == 0, result.output
    (slide,) = json.loads(result.stdout)["axes"]
    assert slide["linear"] is True  # the model's units (N*s/m) win over the kind given
    assert (slide["F_min"], slide["F_max"]) == (0.5 - 4.0, 0.5 + 4.0)  # holding range
    assert slide["J_range"] == [3.2, 3.2] and slide["force_unit"] == "N"
    # filled in, it designs (with the encoder)
    slide |= {"qd_max": 0.3, "qdd_max": 2.0, "u_max": 5.0, "range": [0.0, 0.5],
              "J_range": [3.2, 6.4]}  # fmt: skip
    slide["measurement"]["encoder_step"] = 1e-5
    plant = tmp_path / "plant.json"
    plant.write_text(json.dumps({"schema": "smcid.plant/1", "axes": [slide]}))
    designed = _run("design", model, "--plant", plant)
    assert designed.exit_code == 0, designed.output
    (axis,) = json.loads(designed.stdout)["axes"]
    assert axis["measurement"]["encoder_step"] == 1e-5
    assert axis["load_estimate"]["resolution"] == 1e-5 and axis["position_unit"] == "m"


def test_bad_axes_are_one_line_errors(tmp_path):
    for text, message in (
        ("slide", "axes entry 'slide' must be name:kind with kind one of linear, rotary"),
        ("a:linear,a:rotary", "axes: 'a' is given twice"),
    ):
        result = _run("plant", "init", "--axes", text)
        assert result.exit_code == 1 and result.output == f"Error: {message}\n"
