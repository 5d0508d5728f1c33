"""The loop's controller described once (smcid.identify._controller) and the model simulated in
that loop (smcid.identify._loop_sim): the law against the logged input of a real closed-loop
benchmark, the simulation against an independent integrator, and every error message."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from smcid._common.errors import DataError, SimulationError
from smcid.identify._controller import Controller, load_controller, parse_controller
from smcid.identify._friction import FrictionCurve
from smcid.identify._loop_sim import simulate_loop

EMPS = Path(os.environ.get("SMCID_EMPS_DIR", "/work/shared/benchmarks/emps"))


def _pd(J=0.02, B=0.2, bandwidth_hz=15.0, **kw):
    wn = 2 * math.pi * bandwidth_hz
    return Controller(kp=J * wn**2, kd=2 * 0.7 * wn * J - B, **kw)


def test_the_benchmark_controller_reproduces_its_logged_input():
    """The positioning benchmark's cascade (published gains, two-tap velocity, +/-10 V) gives
    its logged controller output from its logged reference and position to 1 % RMS."""
    from scipy.io import loadmat

    data = loadmat(EMPS / "DATA_EMPS.mat")
    q, r, u = (data[key].ravel() for key in ("qm", "qg", "vir"))
    law = parse_controller("cascade:kp=160.18,kv=243.45,velocity=two-tap,saturation=10")
    assert law.kp == pytest.approx(160.18 * 243.45) and law.kd == 243.45
    mismatch = np.sqrt(np.mean((u - law.output(r, q, 1000.0)) ** 2) / np.mean(u**2))
    assert mismatch < 0.01
    # The plain backward difference is a different law, and it shows.
    other = parse_controller("cascade:kp=160.18,kv=243.45,velocity=difference,saturation=10")
    worse = np.sqrt(np.mean((u - other.output(r, q, 1000.0)) ** 2) / np.mean(u**2))
    assert worse > 3 * mismatch


@pytest.mark.parametrize(
    "law",
    [
        _pd(velocity="lowpass", velocity_hz=200.0),
        _pd(velocity="two-tap", ki=5.0, derivative="error", u_min=-2.0, u_max=1.5),
        _pd(velocity="difference", delay_samples=2),
    ],
)
def test_the_simulated_loop_commands_what_the_law_says(law, sim):
    """The compiled loop's input is the vectorised law of its own simulated position."""
    rng = np.random.default_rng(1)
    ref = sim.band_noise(5000, 2.0, rms=0.5, rng=rng)
    run = simulate_loop(0.02, FrictionCurve.coulomb(0.2, 0.3, -0.1), law, ref, fs_hz=1000.0)
    np.testing.assert_allclose(run.input, law.output(ref, run.position, 1000.0), atol=1e-9)
    assert np.sqrt(np.mean((ref - run.position) ** 2)) < 0.25 * np.std(ref)  # it tracks


def test_the_simulated_loop_matches_an_independent_integrator(sim):
    """The project's stick-slip kernel in the loop against the tests' fine-step integrator
    (same PD law, Coulomb friction, offset): positions within 1e-5 rad."""
    rng = np.random.default_rng(0)
    n = 10_000
    ref = sim.band_noise(n, 2.0, rms=1.0, rng=rng) * np.minimum(np.arange(n) / 1e3, 1) ** 2
    log = sim.simulate_axis(
        np.zeros(n), J=0.02, B=0.2, Fc=0.3, offset=-0.1, pd_bandwidth_hz=15.0, reference=ref,
        substeps=200,
    )  # fmt: skip
    law = _pd(velocity="lowpass", velocity_hz=200.0)
    run = simulate_loop(0.02, FrictionCurve.coulomb(0.2, 0.3, -0.1), law, ref, fs_hz=1000.0)
    assert np.max(np.abs(run.position - log.q)) < 1e-5


def test_a_loop_that_runs_away_names_the_time():
    law = Controller(kp=-50.0, kd=-1.0)  # positive feedback
    ref = np.sin(np.arange(4000) / 200.0)
    with pytest.raises(SimulationError, match=r"runs away at t = [0-9.]+ s"):
        simulate_loop(0.02, FrictionCurve.coulomb(0.2, 0.0), law, ref, fs_hz=1000.0)


def test_a_controller_file_round_trips(tmp_path):
    law = _pd(velocity="lowpass", velocity_hz=150.0, ki=3.0, u_min=-5.0, u_max=6.0)
    path = tmp_path / "controller.json"
    path.write_text(json.dumps(law.to_dict()))
    assert load_controller(path) == law
    assert parse_controller(str(path)) == law
    cascade = {"schema": "smcid.controller/1", "form": "cascade", "kp": 10.0, "kv": 2.0}
    path.write_text(json.dumps(cascade))
    assert load_controller(path) == Controller(kp=20.0, kd=2.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("pid:kp=1,kx=2", r"unknown key\(s\) kx for form 'pid'; known: kp, ki, kd"),
        ("pid:kp=0", "kp, ki and kd are all 0"),
        ("pid:kp=a", r"kp='a' must be a number"),
        ("pid:kp=1,kp=2", "key 'kp' given twice"),
        ("pid:kp", "item 'kp' must be key=value"),
        ("p:kp=1", "must be a JSON file or FORM:key=value"),
        ("pid:kp=1,velocity=lowpass", "velocity='lowpass' needs velocity_hz > 0"),
        ("pid:kp=1,velocity_hz=100", "velocity_hz=100.0 applies to velocity='lowpass' only"),
        ("pid:kp=1,velocity=filtered", "velocity='filtered' must be one of"),
        ("pid:kp=1,derivative=both", "derivative='both' must be one of measurement, error"),
        ("pid:kp=1,saturation=-1", r"saturation=-1.0 must be > 0"),
        ("pid:kp=1,saturation=1,u_max=2", "give saturation or u_min/u_max, not both"),
        ("pid:kp=1,u_min=2,u_max=1", "u_min=2.0 must be below u_max=1.0"),
        ("pid:kp=1,delay_samples=500", r"delay_samples=500 must be in \[0, 100\]"),
        ("pid:kp=inf", "kp=inf must be a finite number"),
        ("cascade:kp=1", "is missing key"),
        ("cascade:kp=1,kv=2,derivative=error", "a cascade's velocity loop acts on the measurement"),
    ],
)
def test_bad_controllers_are_one_line_errors(text, message):
    with pytest.raises(DataError, match=message):
        parse_controller(text)


def test_a_bad_controller_file_names_the_file(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"schema": "smcid.gains/1"}))
    with pytest.raises(DataError, match=r"c.json: schema='smcid.gains/1' must be"):
        load_controller(path)
    path.write_text(json.dumps({"schema": "smcid.controller/1", "form": "lqr", "kp": 1}))
    with pytest.raises(DataError, match="form='lqr' must be one of pid, cascade"):
        load_controller(path)


def test_a_lowpass_corner_above_nyquist_is_refused():
    law = Controller(kp=1.0, velocity="lowpass", velocity_hz=600.0)
    with pytest.raises(DataError, match=r"velocity_hz=600 must be below fs/2 = 500 Hz"):
        law.output(np.zeros(10), np.zeros(10), 1000.0)


@pytest.mark.parametrize(
    "law",
    [
        _pd(velocity="lowpass", velocity_hz=200.0, ki=2.0),
        _pd(velocity="two-tap", derivative="error", u_min=-1.0, u_max=1.0, delay_samples=3),
    ],
)
def test_the_compiled_replay_is_the_law(law, sim):
    """The one-pass law the IV checks the log with equals the vectorised law."""
    from smcid.identify._loop_sim import replay_law

    rng = np.random.default_rng(3)
    ref = sim.band_noise(3000, 3.0, rms=0.5, rng=rng)
    y = ref + 0.01 * rng.standard_normal(3000)
    np.testing.assert_allclose(
        replay_law(law, ref, y, fs_hz=1000.0), law.output(ref, y, 1000.0), atol=1e-9
    )
