"""`smcid design` through click's CliRunner: gains.json contract, options, one-line errors."""

import json

import pytest
from click.testing import CliRunner

from smcid.cli import main


@pytest.fixture(scope="module")
def model_dict(scara_truth_model):
    """The built-in SCARA's true axis values at the paper-sim start, as an identified model."""
    return scara_truth_model.to_dict()


@pytest.fixture
def model_file(scara_files):
    """model.json of ``model_dict``, shared: tests read it and never write it."""
    return scara_files.model


def _run(*args):
    return CliRunner().invoke(main, ["design", *map(str, args)])


def test_design_writes_gains_json(model_file, tmp_path):
    out = tmp_path / "gains.json"
    result = _run(model_file, "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stdout == ""
    data = json.loads(out.read_text())
    assert data["schema"] == "smcid.gains/1"
    assert data["convention"] == "e = q - q_d, s = c*e + de/dt"
    assert [a["name"] for a in data["axes"]] == ["axis1", "axis2", "axis3", "axis4"]
    assert [a["c"] for a in data["axes"]] == [15.0, 15.0, 12.0, 20.0]
    for axis in data["axes"]:
        assert axis["margins"]["required"] == 0.1
        assert all(v is None or v >= 0.1 for k, v in axis["margins"].items())


def test_design_to_stdout_with_slopes_and_payload(model_file):
    result = _run(model_file, "--slope", 10, "--payload-max", 2, "--margin", 0.2)
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert [a["c"] for a in data["axes"]] == [10.0] * 4
    assert data["margin"] == 0.2
    per_axis = json.loads(
        _run(model_file, *("--slope", 5, "--slope", 6, "--slope", 7, "--slope", 8)).stdout
    )
    assert [a["c"] for a in per_axis["axes"]] == [5.0, 6.0, 7.0, 8.0]


def test_design_is_byte_identical_on_rerun(model_file, tmp_path):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    assert _run(model_file, "-o", first).exit_code == 0
    assert _run(model_file, "-o", second).exit_code == 0
    assert first.read_bytes() == second.read_bytes()


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (("--slope", 40), ("axis3", "c < B/J", "c=40")),
        (("--slope", 1, "--slope", 2), ("slopes has 2 values",)),
        (("--payload-max", -1), ("payload_max_kg=-1.0 must be",)),
        (("--trajectory", "nowhere"), ("trajectory='nowhere'", "paper-sim")),
    ],
)
def test_design_errors_are_one_line_and_leave_no_file(
    model_file, tmp_path, args, fragments, assert_clean_failure
):
    out = tmp_path / "gains.json"
    before = model_file.read_bytes()
    assert_clean_failure(_run(model_file, *args, "-o", out), *fragments)
    assert not out.exists()
    assert model_file.read_bytes() == before


def test_actuator_limit_is_a_design_error(tmp_path, model_dict, assert_clean_failure):
    weak = json.loads(json.dumps(model_dict))
    weak["axes"][2]["k"] = 12.0  # a tenth of the real gain: the bound needs more than 10 V
    path = tmp_path / "model.json"
    path.write_text(json.dumps(weak))
    out = tmp_path / "gains.json"
    assert_clean_failure(_run(path, "-o", out), "axis3", "u_limit=10 V")
    assert not out.exists()


def test_model_of_other_axes_or_bad_json(tmp_path, model_dict, assert_clean_failure):
    other = dict(
        model_dict, axes=[dict(a, name=f"x{i}") for i, a in enumerate(model_dict["axes"][:2])]
    )
    path = tmp_path / "other.json"
    path.write_text(json.dumps(other))
    assert_clean_failure(
        _run(path),
        "model axes x0, x1 are not the built-in robot's axes (axis1, axis2, axis3, axis4)",
        "--plant plant.json",
    )
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    assert_clean_failure(_run(bad), "not valid JSON")


def test_usage_errors_exit_2(model_file, tmp_path):
    assert _run(model_file, "--payload-max", "heavy").exit_code == 2
    assert _run(tmp_path / "missing.json").exit_code == 2


def test_design_covers_several_moves_and_records_their_rates(model_file):
    one = json.loads(_run(model_file).stdout)
    both = json.loads(
        _run(model_file, "--trajectory", "paper-sim", "--trajectory", "paper-exp").stdout
    )
    assert both["smc_law"] == "boundary-layer"
    for a, b in zip(one["axes"], both["axes"], strict=True):
        assert a["band_rates"]["trajectories"] == ["paper-sim"]
        assert b["band_rates"]["trajectories"] == ["paper-sim", "paper-exp"]
        assert b["band_rates"]["dqd_max"] >= a["band_rates"]["dqd_max"]
        assert b["disturbance_bound"]["F_min"] <= a["disturbance_bound"]["F_min"]
        assert b["disturbance_bound"]["F_max"] >= a["disturbance_bound"]["F_max"]
    # paper-exp moves axis 2 1.6x faster than paper-sim
    ratio = both["axes"][1]["band_rates"]["dqd_max"] / one["axes"][1]["band_rates"]["dqd_max"]
    assert ratio == pytest.approx(1.6, rel=0.01)
    headroom = json.loads(_run(model_file, "--rate-headroom", 2).stdout)
    for a, b in zip(one["axes"], headroom["axes"], strict=True):
        assert b["band_rates"]["dqd_max"] == pytest.approx(2 * a["band_rates"]["dqd_max"])
        assert b["band_rates"]["ddqd_max"] == pytest.approx(4 * a["band_rates"]["ddqd_max"])
        assert b["sampled_band"] > a["sampled_band"]


def test_slope_beyond_b_over_j_needs_the_term_in_s(model_file, assert_clean_failure):
    result = _run(model_file, "--slope", 60)
    assert_clean_failure(result, "axis3: c < B/J fails: c=60", "s_gain='auto'")
    data = json.loads(_run(model_file, "--slope", 60, "--s-gain", "auto").stdout)
    k_values = {a["name"]: a["s_gain"] for a in data["axes"]}
    assert k_values["axis3"] > 0 and k_values["axis4"] == 0.0  # axis 4's B/J is above 60
    for axis in data["axes"]:
        assert axis["margins"]["c_all"] >= 0.1
    assert_clean_failure(_run(model_file, "--slope", 60, "--s-gain", 0.01), "c < (B + k K)/J fails")
    assert_clean_failure(
        _run(model_file, "--slope", 500, "--s-gain", "auto"), "above its sampled-data limit"
    )


@pytest.mark.parametrize("value", ["fast", "-1", "nan"])
def test_bad_s_gain_is_a_usage_error(model_file, value, assert_clean_failure):
    result = _run(model_file, "--s-gain", value)
    assert_clean_failure(result, "--s-gain", "neither 'auto' nor a finite number >= 0", code=2)
