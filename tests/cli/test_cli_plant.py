"""`smcid plant scara` and `smcid design --plant / --axes` through click's CliRunner."""

import json

import pytest
from click.testing import CliRunner

from smcid.cli import main


def _run(*args):
    return CliRunner().invoke(main, [*map(str, args)])


@pytest.fixture(scope="module")
def scara_plant(tmp_path_factory, scara_files):
    """plant.json of the built-in robot with the reference model's units and uncertainty."""
    path = tmp_path_factory.mktemp("plant") / "plant.json"
    result = _run("plant", "scara", "--model", scara_files.model, "-o", path)
    assert result.exit_code == 0, result.output
    return path


def test_plant_scara_writes_the_contract(scara_plant):
    data = json.loads(scara_plant.read_text())
    assert data["schema"] == "smcid.plant/1"
    assert [a["name"] for a in data["axes"]] == ["axis1", "axis2", "axis3", "axis4"]
    for axis in data["axes"]:
        assert list(axis)[:6] == ["name", "linear", "F_min", "F_max", "qd_max", "qdd_max"]
        assert axis["F_min"] <= axis["F_max"] and axis["qd_max"] > 0 and axis["u_max"] == 10.0
    stdout = _run("plant", "scara").stdout  # the robot's own values, exactly known
    assert json.loads(stdout)["axes"][2]["force_unit"] == "N"


def test_design_through_the_scara_plant_json_gives_the_built_in_gains(
    scara_files, scara_plant, tmp_path
):
    built_in, through = tmp_path / "a.json", tmp_path / "b.json"
    assert _run("design", scara_files.model, "-o", built_in).exit_code == 0
    slopes = [arg for c in (15, 15, 12, 20) for arg in ("--slope", c)]
    result = _run("design", scara_files.model, "--plant", scara_plant, *slopes, "-o", through)
    assert result.exit_code == 0, result.output
    a, b = (json.loads(p.read_text()) for p in (built_in, through))
    keys = ("alpha", "beta", "gamma", "M1L", "M1S", "M2", "M1d", "continuous_dead_zone")
    keys += ("boundary_layer", "load_estimate")
    for mine, theirs in zip(a["axes"], b["axes"], strict=True):
        # a plant records no start poses: the load estimate starts at the at-rest middle
        rest = theirs["rest_bound"]
        start = 0.5 * (rest["F_min"] + rest["F_max"]) / theirs["k"]
        assert theirs["load_estimate"]["w0"] == theirs["continuous_dead_zone"]["center"]
        assert theirs["load_estimate"]["w0"] == pytest.approx(start, abs=1e-15)
        for key in keys:
            for branch, value in mine[key].items():
                if branch not in ("w0", "center"):
                    assert theirs[key][branch] == pytest.approx(value, rel=1e-12, abs=1e-15)
        assert theirs["sampled_band"] == pytest.approx(mine["sampled_band"], rel=1e-12)
        assert theirs["existence_band"] == pytest.approx(mine["existence_band"], rel=1e-12)


def test_design_with_plant_of_one_axis_and_axes(scara_files, scara_plant, tmp_path):
    plant = json.loads(scara_plant.read_text())
    plant["axes"] = [plant["axes"][1]]
    path = tmp_path / "one.json"
    path.write_text(json.dumps(plant))
    result = _run("design", scara_files.model, "--plant", path)
    assert result.exit_code == 0, result.output
    assert [a["name"] for a in json.loads(result.stdout)["axes"]] == ["axis2"]
    for name in ("axis1", "axis3", "axis4"):
        assert f"Warning: model axis '{name}' is not designed: {path} does not describe it" in (
            result.stderr
        )
    chosen = _run("design", scara_files.model, "--axes", "axis1,axis2", "--trajectory", "paper-exp")
    assert chosen.exit_code == 0, chosen.output
    assert [a["name"] for a in json.loads(chosen.stdout)["axes"]] == ["axis1", "axis2"]


def test_design_of_a_one_axis_model(scara_files, tmp_path):
    """A model of one identified axis (what identify writes) designs that axis."""
    model = json.loads(scara_files.model.read_text())
    model["axes"] = [model["axes"][2]]
    path = tmp_path / "axis3.json"
    path.write_text(json.dumps(model))
    result = _run("design", path)
    assert result.exit_code == 0, result.output
    (axis,) = json.loads(result.stdout)["axes"]
    assert axis["name"] == "axis3" and axis["c"] == 12.0


@pytest.mark.parametrize(
    ("edit", "fragments"),
    [
        (lambda a: a.update(F_min=a["F_max"] + 1), ["axis 'axis1': F_max=", "must be >= F_min="]),
        (lambda a: a.update(qdd_max=0), ["axis 'axis1': qdd_max=0 must be > 0"]),
        (lambda a: a.pop("qd_max"), ["axis 'axis1' is missing key(s) qd_max"]),
        (lambda a: a.update(linear=True), ["axis 'axis1': linear=True (linear, per m)"]),
        (lambda a: a.update(force_unit="V"), ["force_unit='V' does not match"]),
    ],
)
def test_bad_plant_files_are_one_line_errors(
    scara_files, scara_plant, tmp_path, assert_clean_failure, edit, fragments
):
    plant = json.loads(scara_plant.read_text())
    edit(plant["axes"][0])
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(plant))
    assert_clean_failure(_run("design", scara_files.model, "--plant", path), str(path), *fragments)


def test_axes_missing_from_the_plant_or_the_model(
    scara_files, scara_plant, tmp_path, assert_clean_failure
):
    result = _run("design", scara_files.model, "--plant", scara_plant, "--axes", "axis5")
    assert_clean_failure(result, f"{scara_plant}: axis 'axis5' is missing (plant axes: axis1")
    model = json.loads(scara_files.model.read_text())
    model["axes"] = model["axes"][:1]
    path = tmp_path / "one.json"
    path.write_text(json.dumps(model))
    result = _run("design", path, "--plant", scara_plant, "--axes", "axis2")
    assert_clean_failure(result, "the model has no axis 'axis2' (model axes: axis1)")
    assert_clean_failure(
        _run("design", path, "--axes", "axis3"), "axes: 'axis3' is not in the model"
    )


@pytest.fixture(scope="module")
def machine(tmp_path_factory, axis_model):
    """A two-axis machine's model.json, plant.json and gains.json (designed through the CLI)."""
    from smcid.identify._model import IdentifiedModel

    folder = tmp_path_factory.mktemp("machine")
    model = IdentifiedModel(
        (
            axis_model("arm", 0.05, 0.5, k=0.5, J_stderr=5e-4, B_stderr=5e-3),
            axis_model("slide", 4.0, 40.0, k=20.0, J_stderr=0.04, B_stderr=0.4),
        )
    )
    plant = {
        "schema": "smcid.plant/1",
        "axes": [
            {"name": "arm", "linear": False, "F_min": -0.4, "F_max": 0.6, "qd_max": 2.0,
             "qdd_max": 20.0, "u_max": 10.0, "range": [-1.5, 1.5]},
            {"name": "slide", "linear": True, "F_min": -8.0, "F_max": 12.0, "qd_max": 0.4,
             "qdd_max": 4.0, "u_max": 10.0, "range": [0.0, 0.5]},
        ],
    }  # fmt: skip
    paths = {name: folder / f"{name}.json" for name in ("model", "plant", "gains")}
    paths["model"].write_text(json.dumps(model.to_dict()))
    paths["plant"].write_text(json.dumps(plant))
    result = _run("design", paths["model"], "--plant", paths["plant"], "-o", paths["gains"])
    assert result.exit_code == 0, result.output
    return paths


def test_validate_on_the_plant_writes_json_and_figures(machine, tmp_path, run_keys):
    out = tmp_path / "val"
    result = _run(
        "validate", machine["gains"], "--plant", machine["plant"], "--controllers", "smc,pd",
        "--monte-carlo", 2, "-o", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    checks = {c["check"]: c["passed"] for c in summary["checks"]}
    # existence (nominal, Monte Carlo, grid) and, with smc run, its sign changes at rest
    assert len(checks) == 4 and all(checks.values()), checks
    assert any(name.startswith("steady load: smc sign changes") for name in checks)
    assert summary["files"][0] == "validation.json"
    data = json.loads((out / "validation.json").read_text())
    # two controllers, three disturbances, three loads (0, 50, 100 % of the load range)
    assert [list(r) for r in data["runs"]] == [[*run_keys, "disturbance", "load_share"]] * 18
    assert sorted(p.name for p in out.glob("*.png")) == sorted(summary["files"][1:])


def test_validate_on_a_harsher_plant_exits_3_when_the_law_does_not_dominate(machine, tmp_path):
    """The gains meet the plant they are validated on: an F range three times as wide as the
    one they were designed for breaks the existence condition (exit 3, files written)."""
    plant = json.loads(machine["plant"].read_text())
    for axis in plant["axes"]:
        span = axis["F_max"] - axis["F_min"]
        axis["F_min"], axis["F_max"] = axis["F_min"] - span, axis["F_max"] + span
    path = tmp_path / "harsh.json"
    path.write_text(json.dumps(plant))
    out = tmp_path / "val"
    result = _run("validate", machine["gains"], "--plant", path, "--controllers", "smc-plain",
                  "-o", out)  # fmt: skip
    assert result.exit_code == 3, result.output
    assert "Error: Quality check failed: largest existence-violation share" in result.stderr
    assert (out / "validation.json").is_file()  # written, then the check failed


def test_validate_refuses_gains_whose_law_does_not_dominate(
    machine, tmp_path, assert_clean_failure
):
    gains = json.loads(machine["gains"].read_text())
    for axis in gains["axes"]:
        center = 0.5 * (axis["disturbance_bound"]["F_min"] + axis["disturbance_bound"]["F_max"])
        for key in ("M1L", "M1S"):
            axis[key] = {"s_pos": center / axis["k"], "s_neg": center / axis["k"]}
    path = tmp_path / "weak.json"
    path.write_text(json.dumps(gains))
    out = tmp_path / "val"
    result = _run("validate", path, "--plant", machine["plant"], "-o", out)
    assert_clean_failure(result, "fails over the file's J/B box and envelope", code=1)
    assert not out.exists()


def test_validate_plant_usage_errors(machine, tmp_path, assert_clean_failure):
    out = tmp_path / "val"
    args = ("validate", machine["gains"], "--plant", machine["plant"], "-o", out)
    assert_clean_failure(_run(*args, "--payload", 8), "--payload applies to the built-in", code=2)
    two = ("--trajectory", "a.csv", "--trajectory", "b.csv")
    assert_clean_failure(_run(*args, *two), "at most one --trajectory", code=2)
    plant = json.loads(machine["plant"].read_text())
    plant["axes"] = plant["axes"][:1]
    path = tmp_path / "one.json"
    path.write_text(json.dumps(plant))
    result = _run("validate", machine["gains"], "--plant", path, "-o", out)
    assert_clean_failure(result, f"{path}: axis 'slide' of the gains is missing")


def test_design_from_a_disturbance_log_with_plant_and_report(arm_work_log, tmp_path):
    gains, plant, report = tmp_path / "gains.json", tmp_path / "plant.json", tmp_path / "r.html"
    result = _run(
        "design", arm_work_log.model_file, "--disturbance-log", arm_work_log.csv_file,
        "--input-col", "u", "--output-col", "q", "--axis", "arm",
        "--write-plant", plant, "--report", report, "-o", gains,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    described = json.loads(plant.read_text())["axes"][0]
    true_min, true_max = arm_work_log.true_range
    assert described["F_min"] < true_min and described["F_max"] > true_max
    assert described["force_unit"] == "N*m" and "u_max" not in described
    (axis,) = json.loads(gains.read_text())["axes"]
    assert axis["name"] == "arm"
    assert axis["disturbance_bound"] == {"F_min": described["F_min"], "F_max": described["F_max"]}
    assert "arm: F measured in [" in result.stderr and "Report: " in result.stderr
    html = report.read_text()
    for section in ("Measured disturbance", "Plant", "Validation in simulation", "state grid"):
        assert section in html
    assert (tmp_path / "r_disturbance_arm.png").read_bytes().startswith(b"\x89PNG")
    # the plant it wrote validates the gains
    again = _run("validate", gains, "--plant", plant, "--controllers", "smc", "-o", tmp_path / "v")
    assert again.exit_code == 0, again.output


def test_sweep_writes_the_table_the_figure_and_warns(scara_files, tmp_path):
    out = tmp_path / "sweep"
    result = _run(
        "sweep", scara_files.gains, "--param", "M1d", "--values", "0.2,0.6", "--axes", "axis3",
        "--payload", 0, "--payload", 8, "-o", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["files"] == ["sweep.json", "tradeoff.png", "sweep.html", "sweep.md"]
    assert json.loads((out / "sweep.json").read_text())["points"][0]["value"] == 0.2
    assert "Warning: M1d=0.2: axis3: M1d_s_pos has margin" in result.stderr
    assert "M1d=0.6" not in result.stderr
    markdown = (out / "sweep.md").read_text()
    assert "](tradeoff.png)" in markdown and "Replayed against the designer's choice" in markdown


def test_sweep_usage_errors(scara_files, machine, tmp_path, assert_clean_failure):
    out = tmp_path / "sweep"
    base = ("sweep", scara_files.gains, "-o", out)
    assert_clean_failure(
        _run(*base, "--param", "M2", "--values", "1"), "'M2' is not one of", code=2
    )
    result = _run(*base, "--param", "D", "--values", "1,x")
    assert_clean_failure(result, "--values '1,x' must be a comma list of numbers", code=2)
    assert_clean_failure(_run(*base, "--param", "D", "--values", "-1"), "value=-1.0 of D must be")
    plant = ("--plant", machine["plant"], "--payload", 8)
    result = _run("sweep", machine["gains"], "--param", "D", "--values", "1", *plant, "-o", out)
    assert_clean_failure(result, "--payload and --trajectory apply to the built-in SCARA", code=2)


def test_validate_without_plots_writes_the_json_and_the_same_checks(machine, tmp_path):
    out = tmp_path / "quick"
    result = _run("validate", machine["gains"], "--plant", machine["plant"], "--controllers",
                  "smc,smc-plain", "--no-plots", "-o", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["files"] == ["validation.json"]
    assert sorted(p.name for p in out.iterdir()) == ["validation.json"]
    assert summary["checks"] and all(c["passed"] for c in summary["checks"])
