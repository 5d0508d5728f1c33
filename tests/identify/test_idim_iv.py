"""IDIM-IV (smcid.identify._idim_iv): consistent where IDIM-LS is biased by the loop, exact on a
noise-free closed loop, honest standard errors, the real benchmark's published values, and every
error message (the loop's test logs come from the tests' own integrator, conftest.py)."""

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest

from smcid._common.errors import DataError, InsufficientExcitationError, SimulationError
from smcid.identify._controller import Controller, parse_controller
from smcid.identify._estimate import identify_axis
from smcid.identify._idim_iv import identify_idim_iv
from smcid.identify._logs import AxisColumns, OutputScale, read_log

J, B = 0.02, 0.2
EMPS = Path(os.environ.get("SMCID_EMPS_DIR", "/work/shared/benchmarks/emps"))


def trapezoid(n, rng, speeds=(0.5, 1.0, 2.0), ramp=20, hold=(300, 800)):
    """A position reference (rad) of velocity levels of random size and sign held 0.3-0.8 s,
    joined by ramps of ``ramp`` samples, from rest (1 kHz)."""
    v, level = [], 0.0
    while len(v) < n:
        new = rng.choice(speeds) * rng.choice([-1.0, 1.0])
        v += list(np.linspace(level, new, ramp + 1)[1:]) + [new] * int(rng.uniform(*hold))
        level = new
    v = np.array(v[:n]) * np.minimum(np.arange(n) / 500.0, 1.0)
    return np.concatenate([[0.0], np.cumsum(v[:-1])]) / 1000.0


def pd(bandwidth_hz):
    """The tests' simulator's PD law (zeta 0.7, derivative through a 200 Hz low-pass)."""
    wn = 2 * math.pi * bandwidth_hz
    return Controller(kp=J * wn**2, kd=2 * 0.7 * wn * J - B, velocity="lowpass", velocity_hz=200.0)


def loop_log(sim, seed, *, n=20_000, bandwidth_hz=10.0, **plant):
    rng = np.random.default_rng(seed)
    ref = trapezoid(n, rng)
    log = sim.simulate_axis(
        np.zeros(n), J=J, B=B, pd_bandwidth_hz=bandwidth_hz, reference=ref, seed=seed, **plant
    )
    return dataclasses.replace(sim.axis_log(log.u, log.q, "position"), reference=ref)


@pytest.mark.parametrize("bandwidth_hz", [10.0, 50.0])
def test_iv_is_consistent_where_least_squares_are_biased_by_the_loop(sim, bandwidth_hz):
    """A PD loop with white drive noise (not logged), a 1e-4 rad encoder, no friction: over 10
    seeds IDIM-LS's J is off by many of its standard errors (-19 % in a 10 Hz loop, +3.5 % in a
    50 Hz one, measured), the IV's mean error stays within 1 % and its z-scores scatter as
    standard normal ones do."""
    iv_errors, iv_z, ls_z = [], [], []
    for seed in range(10):
        log = loop_log(
            sim, seed, bandwidth_hz=bandwidth_hz, quantum=1e-4, noise_rad=3e-5, drive_noise=0.5
        )
        fit = identify_idim_iv(log, log.reference, controller=pd(bandwidth_hz), friction=False)
        iv_errors.append(fit.J / J - 1)
        iv_z += [(fit.J - J) / fit.J_stderr, (fit.B - B) / fit.B_stderr]
        ls_z.append((fit.ls.J - J) / fit.ls.J_stderr)
    assert abs(np.mean(iv_errors)) < 0.01
    assert 0.6 < np.std(iv_z) < 1.5
    assert abs(np.mean(iv_z)) < 1.0
    assert abs(np.mean(ls_z)) > 3.0


def test_a_noise_free_loop_in_the_model_class_is_identified_exactly(sim):
    """Coulomb friction and an offset: with nothing to bias it, the IV is the least squares on
    the same rows to 1e-5, and the truth within the exclusion's resolution (the rows beside the
    axis' brief sticks at reversals are kept: J within 0.3 %, measured +0.19 %; B, Fc and the
    offset within 0.05 %); without friction, every row, to 1e-4."""
    log = loop_log(sim, 3, bandwidth_hz=25.0, Fc=0.3, offset=-0.1)
    fit = identify_idim_iv(log, log.reference, controller=pd(25.0))
    assert fit.converged and fit.iterations <= 4 and fit.excluded_rows > 0
    truth = {"J": J, "B": B, "Fc": 0.3, "offset": -0.1}
    for name, value in truth.items():
        assert getattr(fit, name) == pytest.approx(getattr(fit.ls, name), rel=1e-5), name
        tolerance = 3e-3 if name == "J" else 5e-4
        assert getattr(fit, name) == pytest.approx(value, rel=tolerance), name
    assert min(fit.correlation.values()) > 0.99
    linear = loop_log(sim, 3, bandwidth_hz=25.0)
    fit = identify_idim_iv(linear, linear.reference, controller=pd(25.0), friction=False)
    assert fit.J == pytest.approx(J, rel=1e-4) and fit.B == pytest.approx(B, rel=1e-4)


def test_reference_instruments_need_no_controller(sim):
    """Without the controller the reference's own derivatives instrument the fit (one step)."""
    log = loop_log(sim, 1, bandwidth_hz=25.0, quantum=1e-4, drive_noise=0.1)
    fit = identify_idim_iv(log, log.reference, friction=False)
    assert (fit.instruments, fit.iterations) == ("reference", 0)
    assert fit.J == pytest.approx(J, rel=0.03) and fit.B == pytest.approx(B, rel=0.03)


def test_the_benchmark_axis_gives_its_published_values():
    """The real positioning axis (identification run; published conventions: force k u[n],
    every row): M, Fv, Fc and offset within 0.5 published sigma, the instruments simulated in
    its described cascade loop."""
    log, reference = read_log(
        EMPS / "DATA_EMPS.mat",
        [AxisColumns("emps", "vir", "qm"), AxisColumns("ref", "vir", "qg")],
        time_col="t",
        output=OutputScale("m"),
    )
    law = parse_controller("cascade:kp=160.18,kv=243.45,velocity=two-tap,saturation=10")
    fit = identify_idim_iv(
        log, reference.y, controller=law, k=35.15065188248547, cutoff_hz=100.0,
        zero_velocity=0.0, input_timing="sample",
    )  # fmt: skip
    published = {
        "J": (95.1089, 0.1085),
        "B": (203.5034, 1.146),
        "Fc": (20.3935, 0.101),
        "offset": (-3.1648, 0.044),
    }
    for name, (value, sigma) in published.items():
        assert abs(getattr(fit, name) - value) < 0.5 * sigma, name
    assert fit.controller["mismatch"] < 0.01
    assert fit.converged
    # Leaving the rows near zero velocity out moves the symmetric Coulomb model (this axis'
    # viscous friction differs by direction): the check may say so, and nothing else.
    assert set(fit.sensitivity["causes"]) <= {"zero_velocity"}


def test_the_model_records_the_estimator_and_the_loop(sim):
    log = loop_log(sim, 2, bandwidth_hz=25.0, Fc=0.3, quantum=1e-4, drive_noise=0.05)
    model = identify_axis(log, method="idim", controller=pd(25.0))
    entry = model.to_dict()
    assert entry["estimator"] == "iv" and entry["method"] == "idim"
    assert entry["diagnostics"]["loop"]["source"] == "reference"
    assert entry["diagnostics"]["iv"]["instruments"] == "simulation"
    assert not any("loop bias" in w for w in model.warnings)
    ls = identify_axis(log, method="idim", estimator="ls")
    assert ls.to_dict()["estimator"] == "ls"
    bias = [w for w in ls.warnings if "loop bias" in w]
    assert len(bias) == 1 and "--estimator auto or iv" in bias[0]


def test_least_squares_on_a_detected_loop_names_the_remedy(sim):
    log = dataclasses.replace(loop_log(sim, 2, bandwidth_hz=25.0, quantum=1e-4), reference=None)
    model = identify_axis(log, method="idim")
    assert model.estimator == "ls"
    assert model.diagnostics["loop"]["source"] == "detected"
    (bias,) = [w for w in model.warnings if "loop bias" in w]
    assert "closed loop detected" in bias and "--reference-col" in bias and "--controller" in bias
    quiet = identify_axis(log, method="idim", loop="open")
    assert not any("loop bias" in w for w in quiet.warnings)


def test_a_wrong_controller_is_warned_with_its_mismatch(sim):
    log = loop_log(sim, 4, bandwidth_hz=25.0, quantum=1e-4, drive_noise=0.05)
    wrong = dataclasses.replace(pd(25.0), kd=0.5 * pd(25.0).kd)
    fit = identify_idim_iv(log, log.reference, controller=wrong, friction=False)
    assert fit.controller["mismatch"] > 0.05
    assert any("reproduces the logged input only to" in w for w in fit.warnings)
    assert fit.J == pytest.approx(J, rel=0.05)  # weaker instruments, still consistent


@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        (lambda log: dict(log=dataclasses.replace(log, output_kind="velocity")), DataError,
         "needs a position log"),
        (lambda log: dict(reference=log.reference[:-1]), DataError,
         "the reference has 19999 samples, the log 20000"),
        (lambda log: dict(reference=np.where(np.arange(log.n_samples) == 7, np.nan,
                                             log.reference)), DataError,
         "the reference is not finite at sample 7"),
        (lambda log: dict(controller=Controller(kp=-50.0, kd=-1.0)), SimulationError,
         "runs away at t ="),
        (lambda log: dict(reference=np.zeros(log.n_samples)), InsufficientExcitationError,
         "column"),
    ],
)  # fmt: skip
def test_iv_errors_name_the_problem(sim, change, error, message):
    log = loop_log(sim, 0, bandwidth_hz=25.0, quantum=1e-4)
    options = {"log": log, "reference": log.reference, "controller": pd(25.0), "friction": False}
    options.update(change(log))
    with pytest.raises(error, match=message):
        identify_idim_iv(options.pop("log"), options.pop("reference"), **options)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            dict(estimator="iv", reference=None),
            "estimator='iv' needs the loop's position reference",
        ),
        (dict(controller=pd(25.0), reference=None), "a controller needs the reference it tracks"),
        (dict(asymmetric=True), "asymmetric friction fit is a diagnostic of least squares"),
        (dict(max_delay_samples=2), "the input-delay search"),
        (dict(estimator="best"), "estimator='best' must be one of auto, iv, ls"),
        (dict(loop="open"), "loop='open' contradicts the reference"),
    ],
)
def test_identify_axis_refuses_options_the_iv_cannot_take(sim, options, message):
    log = loop_log(sim, 0, n=5000, bandwidth_hz=25.0, quantum=1e-4)
    if "reference" in options:
        log = dataclasses.replace(log, reference=options.pop("reference"))
    with pytest.raises(DataError, match=message):
        identify_axis(log, method="idim", **options)
