"""Virtual identification experiments: biased TSPs keep the axis moving; the logged truth holds."""

import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._model import load_model
from smcid.sigcomp._signals import load_signal, oatsp
from smcid.smc_design.plant._params import AXIS_NAMES, load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.workflows._experiments import (
    LOG_COLUMNS,
    biased_tsp_for_axis,
    default_start_pose,
    run_axis_experiment,
    true_model,
    write_experiment,
)

SMALL = {"n_samples": 1024, "periods": 2, "warmup": 1}


@pytest.fixture(scope="module")
def model():
    return ScaraModel(load_scara_params())


@pytest.fixture(scope="module")
def clean_runs(model):
    """Noise-free, unquantized runs of every axis (the truth test needs exact data)."""
    return {
        axis: run_axis_experiment(
            model,
            biased_tsp_for_axis(model, axis, **SMALL),
            axis,
            position_noise=0.0,
            velocity_noise=0.0,
            counts_per_motor_rev=None,
        )
        for axis in AXIS_NAMES
    }


@pytest.mark.parametrize("axis", AXIS_NAMES)
def test_biased_tsp_keeps_the_axis_moving_one_way(clean_runs, axis):
    run = clean_runs[axis]
    i = run.axis_index
    measured = run.dq[i, run.signal.n_samples :]
    assert np.min(measured) > 0.2 * np.mean(measured) > 0.0
    if axis == "axis3":
        assert 0.0 <= np.min(run.q[2]) and np.max(run.q[2]) <= 0.4
    if axis == "axis2":  # travel centred on the decoupled elbow angle
        assert np.ptp(run.q[1]) == pytest.approx(0.6, rel=0.1)
    held = [j for j in range(4) if j != i]
    assert np.max(np.abs(run.q[held] - run.q0[held, None])) < 5e-3


@pytest.mark.parametrize("axis", AXIS_NAMES)
def test_logged_truth_matches_a_zoh_exact_fit_of_the_log(clean_runs, axis):
    # dq[n+1] = a dq[n] + (1 - a)(k u[n] - Fc - offset)/B with a = exp(-B Ts / J), fitted by LS
    run = clean_runs[axis]
    i, truth = run.axis_index, run.excited_truth
    start = run.signal.n_samples
    dq, u = run.dq[i, start:], run.u[i, start:]
    regressors = np.column_stack([dq[:-1], u[:-1], np.ones(dq.size - 1)])
    (a, gain, const), *_ = np.linalg.lstsq(regressors, dq[1:], rcond=None)
    ts = 1.0 / run.signal.fs_hz
    b_fit = truth.k * (1.0 - a) / gain
    j_fit = -b_fit * ts / np.log(a)
    force_fit = -const * b_fit / (1.0 - a)
    # coupling to the held axes is the only model error (largest on axis 1)
    assert j_fit == pytest.approx(truth.J, rel=0.02)
    assert b_fit == pytest.approx(truth.B, rel=0.02)
    assert force_fit == pytest.approx(truth.Fc + run.offset[i], abs=0.05 * truth.Fc + 0.5)


def test_default_start_pose_decouples_axes_1_and_2(model):
    q0 = default_start_pose(model)
    assert model.mass_matrix(q0)[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert np.pi / 2 < q0[1] < np.pi
    assert default_start_pose(model, "axis2")[1] == pytest.approx(q0[1] - 0.3)


def test_measurement_noise_and_quantization_are_applied(model):
    sig = biased_tsp_for_axis(model, "axis2", **SMALL)
    run = run_axis_experiment(model, sig, "axis2", position_noise=0.0, velocity_noise=0.0)
    steps = run.q / run.quantization[:, None]
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    noisy = run_axis_experiment(model, sig, "axis2", velocity_noise=0.01, seed=3)
    resid = noisy.dq[0] - run.dq[0]
    assert np.std(resid) == pytest.approx(0.01, rel=0.05)


def test_files_are_deterministic_and_complete(model, tmp_path):
    sig = biased_tsp_for_axis(model, "axis4", **SMALL)
    paths = []
    for name in ("a", "b"):
        run = run_axis_experiment(model, sig, "axis4", seed=7)
        paths.append(write_experiment(run, tmp_path / f"{name}.csv"))
    assert paths[0].csv_path.read_bytes() == paths[1].csv_path.read_bytes()
    assert paths[0].json_path.read_bytes() == paths[1].json_path.read_bytes()
    header = paths[0].csv_path.read_text().splitlines()[0]
    assert header == ",".join(LOG_COLUMNS) == "time_s,u1,u2,u3,u4,q1,q2,q3,q4,dq1,dq2,dq3,dq4"
    data = np.loadtxt(paths[0].csv_path, delimiter=",", skiprows=1)
    assert data.shape == (sig.total_samples, 13)
    np.testing.assert_allclose(data[:, 4], sig.waveform(), rtol=1e-9)  # u4 is the signal
    side = json.loads(paths[0].json_path.read_text())
    assert side["schema"] == "smcid.experiment/1" and side["axis"] == "axis4"
    assert [t["name"] for t in side["truth"]] == list(AXIS_NAMES)
    assert set(side["truth"][3]) == {"name", "J", "B", "k", "Fc", "offset"}
    assert side["truth"][2]["offset"] == pytest.approx(-9.8 * 2.5)
    assert side["signal"]["bias"] == sig.bias


def test_unknown_axis_lists_the_names(model):
    with pytest.raises(DataError, match=r"axis='axis5' must be one of \['axis1', 'axis2'"):
        run_axis_experiment(model, oatsp(256), "axis5")


def test_axis3_without_stroke_is_rejected(model):
    with pytest.raises(DataError, match=r"q0\[2\]=0.4 leaves no range ahead"):
        biased_tsp_for_axis(model, "axis3", q0=np.array([0.0, 1.0, 0.4, 0.0]))


def test_bias_beyond_the_voltage_limit_is_rejected():
    params = load_scara_params()
    weak = ScaraModel(params.replace(voltage_limit_v=np.full(4, 0.4)))
    with pytest.raises(DataError, match=r"axis1: bias 0.249 V \+ amplitude 0.11 V exceeds 80 %"):
        biased_tsp_for_axis(weak, "axis1")


def test_negative_noise_is_echoed(model):
    with pytest.raises(DataError, match=r"velocity_noise=\[-1.0, -1.0, -1.0, -1.0\] must be"):
        run_axis_experiment(model, oatsp(256), "axis1", velocity_noise=-1.0)


def test_signal_json_is_written_for_identify(model, tmp_path):
    sig = biased_tsp_for_axis(model, "axis1", **SMALL)
    run = run_axis_experiment(model, sig, "axis1")
    files = write_experiment(run, tmp_path / "log.csv", signal_path=tmp_path / "signal.json")
    assert load_signal(files.signal_path) == sig


def test_colliding_output_paths_are_rejected(model, tmp_path):
    run = run_axis_experiment(model, oatsp(256, amplitude=0.1), "axis4")
    with pytest.raises(DataError, match=r"output paths .* must all differ"):
        write_experiment(run, tmp_path / "a.csv", signal_path=tmp_path / "a.json")
    assert not (tmp_path / "a.csv").exists()


def test_true_model_is_the_plants_eq6_values_as_a_model(tmp_path):
    robot = ScaraModel(load_scara_params())
    q = np.array([0.1, 0.7, 0.05, -0.2])
    model = true_model(robot, q, rel_stderr=0.02)
    for axis, truth in zip(model.axes, robot.axis_models(q), strict=True):
        assert (axis.name, axis.method) == (truth.name, "reference")
        assert (axis.J, axis.B, axis.k, axis.Fc) == (truth.J, truth.B, truth.k, truth.Fc)
        assert axis.J_stderr == pytest.approx(0.02 * truth.J)
        assert axis.B_stderr == pytest.approx(0.02 * truth.B)
    assert model.axes[2].units["J"] == "kg" and model.axes[0].units["J"] == "kg*m^2"
    path = tmp_path / "truth.json"
    path.write_text(json.dumps(model.to_dict()))
    assert load_model(path) == model
    with pytest.raises(DataError, match="rel_stderr=-1"):
        true_model(robot, q, rel_stderr=-1)
