"""`smcid merge`, repeated `--gain`, `--input-timing` and the `bode` summary through CliRunner."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid.cli import main
from smcid.smc_design.plant._params import AXIS_NAMES, load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.workflows._experiments import (
    biased_tsp_for_axis,
    run_axis_experiment,
    write_experiment,
)


def _run(args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def demo_logs(tmp_path_factory):
    """The demo's experiment: one velocity-biased TSP log per axis with its signal sidecar."""
    root = tmp_path_factory.mktemp("demo_logs")
    robot = ScaraModel(load_scara_params())
    logs = []
    for index, axis in enumerate(AXIS_NAMES):
        excitation = biased_tsp_for_axis(robot, axis)
        experiment = run_axis_experiment(robot, excitation, axis, seed=index)
        write_experiment(
            experiment,
            root / f"{axis}.csv",
            json_path=root / f"{axis}.truth.json",
            signal_path=root / f"{axis}.signal.json",
        )
        logs.append((axis, root / f"{axis}.csv", experiment.excited_truth.k))
    return root, logs


@pytest.mark.slow
def test_merge_of_the_demo_per_axis_models_feeds_design(demo_logs, tmp_path):
    _, logs = demo_logs
    models = []
    for index, (axis, path, k) in enumerate(logs):
        unit = "m" if index == 2 else "rad"
        out = tmp_path / f"{axis}.json"
        cols = ["--input-col", f"u{index + 1}", "--output-col", f"q{index + 1}"]
        result = _run(
            ["identify", path, *cols, "--axis", axis, "--output-unit", unit, "--gain", k, "-o", out]
        )
        assert result.exit_code in (0, 3), result.stderr
        models.append(out)
    merged = tmp_path / "model.json"
    result = _run(["merge", *models, "-o", merged])
    assert result.exit_code == 0, result.stderr
    data = json.loads(merged.read_text())
    assert [a["name"] for a in data["axes"]] == list(AXIS_NAMES)
    design = _run(["design", merged, "-o", tmp_path / "gains.json"])
    assert design.exit_code == 0, design.stderr
    gains = json.loads((tmp_path / "gains.json").read_text())
    assert [a["name"] for a in gains["axes"]] == list(AXIS_NAMES)


def _two_axis_log(path):
    """Two open-loop first-order axes, velocity output, drive gains 2 and 5."""
    rng = np.random.default_rng(3)
    n, fs = 8000, 1000.0
    sos = signal.butter(4, 30.0, fs=fs, output="sos")
    columns = {"time_s": np.arange(n) / fs}
    for i, (J, B, k) in enumerate(((0.02, 0.2, 2.0), (0.05, 0.4, 5.0)), start=1):
        u = signal.sosfiltfilt(sos, rng.standard_normal(n))
        a = math.exp(-B / (J * fs))
        columns[f"u{i}"] = u
        columns[f"v{i}"] = signal.lfilter([0.0, k / B * (1 - a)], [1.0, -a], u)
    pd.DataFrame(columns).to_csv(path, index=False, float_format="%.17g")
    return path


COLS2 = ["--input-col", "u1", "--output-col", "v1", "--input-col", "u2", "--output-col", "v2"]
VELOCITY = ["--output-kind", "velocity", "--no-friction", "--method", "idim"]


@pytest.fixture(scope="module")
def two_axis_log(tmp_path_factory):
    return _two_axis_log(tmp_path_factory.mktemp("gains") / "two.csv")


def test_one_gain_per_axis_pairs_by_order(two_axis_log):
    result = _run(["identify", two_axis_log, *COLS2, *VELOCITY, "--gain", 2, "--gain", 5])
    assert result.exit_code == 0, result.stderr
    axes = json.loads(result.stdout)["axes"]
    assert [a["k"] for a in axes] == [2.0, 5.0]
    assert axes[0]["J"] == pytest.approx(0.02, rel=1e-3)
    assert axes[1]["J"] == pytest.approx(0.05, rel=1e-3)
    assert axes[1]["units"]["J"] == "kg*m^2"


def test_one_gain_applies_to_every_axis(two_axis_log):
    result = _run(["identify", two_axis_log, *COLS2, *VELOCITY, "--gain", 2])
    assert result.exit_code == 0, result.stderr
    assert [a["k"] for a in json.loads(result.stdout)["axes"]] == [2.0, 2.0]


def test_another_number_of_gains_is_a_usage_error(two_axis_log):
    result = _run(["identify", two_axis_log, *COLS2, *VELOCITY, *["--gain", 1] * 3])
    assert result.exit_code == 2
    assert "--gain given 3 times for 2 axes" in result.stderr


@pytest.mark.parametrize("timing", ["held", "sample"])
def test_input_timing_is_recorded_in_the_model(two_axis_log, timing):
    result = _run(["identify", two_axis_log, *COLS2, *VELOCITY, "--input-timing", timing])
    # The textbook timing on a drive that holds u is a model error the sensitivity check sees.
    assert result.exit_code == (0 if timing == "held" else 3), result.stderr
    axes = json.loads(result.stdout)["axes"]
    assert {a["input_timing"] for a in axes} == {timing}
    assert {a["diagnostics"]["input_timing"] for a in axes} == {timing}


def test_sample_timing_on_a_held_input_biases_j_by_half_a_sample(two_axis_log):
    """The textbook convention on a drive that holds u: J + B Ts / 2 (docs/method.md §6.6)."""
    held, sample = (
        json.loads(_run(["identify", two_axis_log, *COLS2, *VELOCITY, "--input-timing", t]).stdout)[
            "axes"
        ][0]
        for t in ("held", "sample")
    )
    assert held["J"] == pytest.approx(0.02 / 2.0, rel=2e-3)  # per unit input, k = 2
    assert sample["J"] - held["J"] == pytest.approx(0.5e-3 * held["B"], rel=0.05)


def _model_files(tmp_path, two_axis_log):
    paths = []
    for i, gain in ((1, ["--gain", 2]), (2, [])):
        out = tmp_path / f"axis{i}.json"
        cols = ["--input-col", f"u{i}", "--output-col", f"v{i}", "--axis", f"axis{i}"]
        result = _run(["identify", two_axis_log, *cols, *VELOCITY, *gain, "-o", out])
        assert result.exit_code == 0, result.stderr
        paths.append(out)
    return paths


def test_merge_refuses_mixed_units_and_duplicates(tmp_path, two_axis_log):
    physical, per_unit = _model_files(tmp_path, two_axis_log)
    mixed = _run(["merge", physical, per_unit, "-o", tmp_path / "m.json"])
    assert mixed.exit_code == 1
    assert "different force units (physical: axis 'axis1'" in mixed.stderr
    assert "per V: axis 'axis2'" in mixed.stderr
    twice = _run(["merge", physical, physical, "-o", tmp_path / "m.json"])
    assert twice.exit_code == 1 and "axis 'axis1' is in both" in twice.stderr
    assert not (tmp_path / "m.json").exists()


def test_bode_finds_the_sidecar_and_prints_json(tmp_path):
    excite = _run(["excite", "-o", tmp_path / "sig.csv", "--n-samples", 1024, "--periods", 3])
    assert excite.exit_code == 0, excite.stderr
    data = np.loadtxt(tmp_path / "sig.csv", delimiter=",", skiprows=1)
    t, u = data[:, 0], data[:, 1]
    J, B = 0.01, 0.1
    a = math.exp(-B / (J * 1000.0))
    v = signal.lfilter([0.0, (1 - a) / B], [1.0, -a], u)
    log = tmp_path / "run.csv"
    pd.DataFrame({"time_s": t, "u": u, "v": v}).to_csv(log, index=False, float_format="%.17g")
    (tmp_path / "run.signal.json").write_text((tmp_path / "sig.json").read_text())
    cols = ["--input-col", "u", "--output-col", "v", "--output-kind", "velocity"]
    model = tmp_path / "model.json"
    assert _run(["identify", log, *cols, "--no-friction", "-o", model]).exit_code == 0
    result = _run(["bode", model, log, *cols, "-o", tmp_path / "bode.png"])
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["axes"][0]["source"] == "compression"
    assert summary["axes"][0]["file"] == str(tmp_path / "bode.png")
    assert "using the excitation sidecar" in result.stderr
