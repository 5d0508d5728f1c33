"""Validation on the built-in SCARA with the reference design: contract, determinism, figures."""

import dataclasses
import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from smcid._common.errors import DataError
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.evaluation._metrics import RunMetrics, sliding_variable
from smcid.smc_design.evaluation._robot_draws import (
    draw_robots,
    perturbed_params,
    uncertainty_sigmas,
)
from smcid.smc_design.evaluation._validation import (
    DEFAULT_PAYLOADS_KG,
    ValidationReport,
    ValidationRun,
    comparison_checks,
    validate,
)
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._trajectory import paper_trajectory
from smcid.smc_design.reporting._plots import (
    plot_control_input,
    plot_envelope_series,
    plot_phase_plane,
    plot_tracking_errors,
    validation_figures,
)


@pytest.fixture(scope="module")
def params(scara_params):
    return scara_params


@pytest.fixture(scope="module")
def gains(scara_design):
    """The design on the built-in robot's true Eq. 6 values (1 % stderrs): `smcid design`."""
    return scara_design.design


@pytest.fixture(scope="module")
def report(gains, params):
    return validate(gains, params=params)


def _run(report, controller, payload_kg):
    matches = [r for r in report.runs if r.controller == controller and r.payload_kg == payload_kg]
    assert len(matches) == 1
    return matches[0].metrics


def test_runs_follow_the_validation_json_contract(report, run_keys):
    out = report.to_dict()
    assert list(out) == ["schema", "runs", "joint_travel"]
    assert out["schema"] == "smcid.validation/1"
    combos = [(r["controller"], r["payload_kg"]) for r in out["runs"]]
    assert combos == [
        (c, p)
        for p in (0.0, 2.0, 4.0, 6.0, 8.0)  # the default payload grid
        for c in ("smc", "smc-deadzone", "smc-plain", "pd", "ct")
    ]
    for run in out["runs"]:
        assert list(run) == run_keys
        assert run["trajectory"] == "paper-sim"
        for key in run_keys[5:]:
            assert len(run[key]) == 4
    json.dumps(out, allow_nan=False)  # JSON-safe: no NaN, plain types


def test_same_inputs_give_byte_identical_json(gains, params, report):
    again = validate(gains, params=params)
    assert json.dumps(again.to_dict()) == json.dumps(report.to_dict())


# --- the paper's comparison figures (simulation section: 8 kg payload on the simulation move) -


def test_smc_end_effector_error_with_8kg_is_within_1mm_and_robust(report):
    smc8, smc0 = _run(report, "smc", 8.0), _run(report, "smc", 0.0)
    assert smc8.ee_max_error_mm <= 1.0
    assert smc8.ee_max_error_mm <= 1.5 * smc0.ee_max_error_mm


def test_nominal_computed_torque_is_at_least_5x_worse_with_8kg(report):
    assert _run(report, "ct", 8.0).ee_max_error_mm >= 5.0 * _run(report, "smc", 8.0).ee_max_error_mm


def _tv_rate(metrics):
    """TV rate of the input vector u: Σ_k ||u[k+1] - u[k]||_1 / T, the sum over the axes (V/s)."""
    return float(np.sum(metrics.tv_rate))


@pytest.mark.parametrize("payload_kg", [0.0, 8.0])
def test_dead_zone_cuts_tv_rate_5x_against_plain_switching(report, payload_kg):
    plain = _run(report, "smc-plain", payload_kg)
    dead = _run(report, "smc-deadzone", payload_kg)
    assert 5.0 * _tv_rate(dead) <= _tv_rate(plain), (plain.tv_rate, dead.tv_rate)


@pytest.mark.parametrize("payload_kg", [0.0, 8.0])
def test_dead_zone_holds_the_state_at_rest_without_edge_chattering(report, gains, payload_kg):
    """M1d holds the at-rest load: over the hold the state never leaves D (Eq. 16)."""
    sim = report.simulation("smc-deadzone", payload_kg)
    c = np.array([a.c for a in gains.axes])
    hold = sim.t_s >= sim.t_s[-1] - report.hold_s
    s = sliding_variable(sim.q - sim.qd, sim.dq - sim.dqd, c)[:, hold]
    distance = np.abs(s) / np.hypot(c, 1.0)[:, None]
    width = np.array([a.dead_zone_D for a in gains.axes])
    assert np.all(distance.max(axis=1) < width), distance.max(axis=1) / width


@pytest.mark.parametrize("payload_kg", [0.0, 8.0])
def test_continuous_dead_zone_chatters_no_more_and_tracks_within_2x_plain(report, payload_kg):
    smc = _run(report, "smc", payload_kg)
    dead = _run(report, "smc-deadzone", payload_kg)
    plain = _run(report, "smc-plain", payload_kg)
    assert _tv_rate(smc) <= _tv_rate(dead), (smc.tv_rate, dead.tv_rate)
    assert smc.ee_max_error_mm <= 2.0 * plain.ee_max_error_mm


def test_smc_meets_the_discrete_existence_condition(report):
    for payload_kg in (0.0, 8.0):
        assert max(_run(report, "smc-plain", payload_kg).existence_violation_fraction) <= 1e-3


def _synthetic(controller, payload_kg, ee_mm, tv, changes=(0.0,) * 4, final=(0.0,) * 4):
    metrics = RunMetrics(
        ee_mm, ee_mm, (0.0,) * 4, (0.0,) * 4, tv, changes, (0.0,) * 4, (0.0,) * 4, (0.0,) * 4
    )
    return ValidationRun(controller, "paper-sim", payload_kg, metrics, final_error=final)


def test_comparison_checks_measure_the_paper_figures():
    runs = (
        _synthetic("smc", 0.0, 0.6, (1.0, 1.0, 0.0, 0.0), (3.0, 60.0, 0, 0), (0, 0, 1e-5, 0)),
        _synthetic("smc-deadzone", 0.0, 0.7, (2.0, 1.0, 0.0, 0.0)),
        _synthetic("smc-plain", 0.0, 0.5, (10.0, 10.0, 0.0, 0.0)),
        _synthetic("smc", 8.0, 0.8, (3.0, 0.0, 0.0, 0.0), (1.0, 2.0, 0, 0), (1.0, 0, 3e-5, 0)),
        _synthetic("smc-deadzone", 8.0, 0.9, (2.0, 0.0, 0.0, 0.0)),
        _synthetic("smc-plain", 8.0, 0.3, (8.0, 0.0, 0.0, 0.0)),
        _synthetic("ct", 8.0, 20.0, (0.0,) * 4),
    )
    names = ("axis1", "axis2", "axis3", "axis4")
    loaded = (False, False, True, False)  # only axis 3 holds a load at rest
    report = ValidationReport(runs, None, (None,) * len(runs), axis_names=names, rest_loaded=loaded)
    got = {(c.payload_kg, c.description): (c.measured, c.passed) for c in comparison_checks(report)}
    assert got[(8.0, "smc end-effector max error (mm) <= 1")] == (0.8, True)
    assert got[(8.0, "smc error ratio 8 kg / 0 kg <= 1.5")] == (pytest.approx(0.8 / 0.6), True)
    assert got[(8.0, "ct / smc end-effector max error >= 5")] == (25.0, True)
    assert got[(0.0, "TV rate smc-plain / smc-deadzone >= 5")] == (pytest.approx(20 / 3), True)
    assert got[(8.0, "TV rate smc-plain / smc-deadzone >= 5")] == (4.0, False)
    assert got[(8.0, "TV rate smc / smc-deadzone <= 1")] == (1.5, False)
    assert got[(8.0, "end-effector error smc / smc-plain <= 2")] == (pytest.approx(8 / 3), False)
    # the recommended law's chattering: per axis against plain (0 / 0 is no chattering), ...
    assert got[(0.0, "TV rate smc / smc-plain <= 0.2 on every axis")] == (0.1, True)
    assert got[(8.0, "TV rate smc / smc-plain <= 0.2 on every axis")] == (3 / 8, False)
    assert got[(0.0, "smc sign changes per s <= 50 on every axis")] == (60.0, False)
    assert got[(8.0, "smc sign changes per s <= 50 on every axis")] == (2.0, True)
    # ... and the loaded axis at the end of the hold (axis 1's large error is not checked)
    assert got[(0.0, "smc axis3 error at the end (mm, mrad) <= 0.02")] == (
        pytest.approx(0.01),
        True,
    )
    assert got[(8.0, "smc axis3 error at the end (mm, mrad) <= 0.02")] == (
        pytest.approx(0.03),
        False,
    )
    assert got[(0.0, "smc end-effector max error (mm) <= 1")] == (0.6, True)
    assert len(got) == 16


# --- Monte Carlo --------------------------------------------------------------------------------


def test_monte_carlo_is_seeded_and_summarised(gains, params, scara_truth_model):
    options = {"params": params, "controllers": ["pd"], "monte_carlo": 3}
    options["model"] = scara_truth_model
    first = validate(gains, payloads_kg=[8.0], **options)
    again = validate(gains, payloads_kg=[8.0], **options)
    other = validate(gains, payloads_kg=[0.0, 8.0], seed=1, **options)
    assert json.dumps(first.to_dict()) == json.dumps(again.to_dict())
    mc = first.to_dict()["monte_carlo"]
    assert mc["n_draws"] == 3 and mc["payload_range_kg"] == [8.0, 8.0]
    assert mc["uncertainty_source"] == "model"
    (summary,) = mc["summaries"]
    assert summary["controller"] == "pd"
    stats = summary["ee_max_error_mm"]
    assert stats["median"] <= stats["p95"] <= stats["max"]
    assert len(summary["max_error"]["p95"]) == 4
    assert other.to_dict()["monte_carlo"] != mc


def test_monte_carlo_draws_span_the_identified_uncertainty(gains, params, scara_truth_model):
    uncertainty = uncertainty_sigmas(gains, scara_truth_model)
    assert uncertainty.source == "model"
    np.testing.assert_allclose(uncertainty.j_sigma_rel, 0.01, rtol=1e-9)  # the fixture's 1 %
    np.testing.assert_allclose(uncertainty.b_sigma_rel, 0.01, rtol=1e-9)
    robots = draw_robots(params, uncertainty, n_draws=400, payload_range_kg=(0.0, 8.0), seed=3)
    payloads = np.array([r.payload_kg for r in robots])
    assert payloads.min() >= 0.0 and payloads.max() <= 8.0 and abs(payloads.mean() - 4.0) < 0.5
    rotor = np.array([r.params.motor_inertia_kgm2 / params.motor_inertia_kgm2 for r in robots])
    assert np.all(np.abs(rotor - 1.0) <= 3 * 0.01 + 1e-12)
    assert 0.007 < rotor.std(axis=0).min() and rotor.std(axis=0).max() < 0.013


def test_without_a_model_the_spread_comes_from_the_stderrs_in_gains_json(gains):
    reloaded = gains_from_dict(json.loads(json.dumps(gains.to_dict())))
    uncertainty = uncertainty_sigmas(reloaded)
    assert uncertainty.source == "gains_identified"
    np.testing.assert_allclose(uncertainty.j_sigma_rel, 0.01, rtol=1e-9)  # the fixture's 1 %
    np.testing.assert_allclose(uncertainty.b_sigma_rel, 0.01, rtol=1e-9)


def test_gains_without_stderrs_fall_back_to_the_gains_box(gains):
    data = gains.to_dict()
    for entry in data["axes"]:
        del entry["identified"]
    bare = gains_from_dict(data)
    uncertainty = uncertainty_sigmas(bare)
    assert uncertainty.source == "gains_box"
    for a, j_rel, b_rel in zip(
        bare.axes, uncertainty.j_sigma_rel, uncertainty.b_sigma_rel, strict=True
    ):
        j_lo, j_hi = a.J_range
        assert j_rel == pytest.approx((j_hi - j_lo) / (j_hi + j_lo) / 3)
        assert b_rel == pytest.approx(0.01, rel=1e-9)  # the B box is the ±3σ box only


def test_perturbed_params_scale_each_axis_damping_exactly(params):
    b_scale = np.array([1.1, 0.9, 1.05, 1.2])
    nominal = ScaraModel(params)
    scaled = ScaraModel(perturbed_params(params, np.ones(4), b_scale))
    q = paper_trajectory("paper-sim", params).start
    b0 = np.array([a.B for a in nominal.axis_models(q)])
    b1 = np.array([a.B for a in scaled.axis_models(q)])
    np.testing.assert_allclose(b1, b0 * b_scale, rtol=1e-12)
    np.testing.assert_allclose(scaled.input_gain, nominal.input_gain, rtol=1e-15)


# --- bad options ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"payloads_kg": [-1.0]}, "payload_kg=-1.0"),
        ({"payloads_kg": [float("nan")]}, "payload_kg=nan"),
        ({"payloads_kg": []}, "payloads_kg is empty"),
        ({"payloads_kg": [8, 0, 8.0]}, r"payloads_kg=\[8.0, 0.0, 8.0\] lists a payload twice"),
        ({"controllers": ["smc", "lqr"]}, "controller='lqr' must be one of smc, smc-deadzone"),
        ({"controllers": ["pd", "pd"]}, "twice"),
        ({"monte_carlo": -2}, "monte_carlo=-2"),
        ({"trajectories": ["nowhere.csv"]}, "nowhere.csv"),
    ],
)
def test_bad_options_raise_data_error(gains, params, options, match):
    with pytest.raises(DataError, match=match):
        validate(gains, params=params, **options)


# --- plots ----------------------------------------------------------------------------------------


def test_validation_figures_cover_every_payload(report, gains, params):
    figures = validation_figures(report, gains, params)
    stems = ("tracking_errors", "ee_error", "control_input", "chattering", "phase_plane")
    assert list(figures) == [f"{s}_paper-sim_{p}kg" for p in (0, 2, 4, 6, 8) for s in stems]
    for handle in figures.values():
        assert isinstance(handle.figure, Figure) and handle.lines


def test_phase_plane_draws_switching_and_dead_zone_lines(report, gains):
    sim = report.simulation("smc", 8.0)
    a = gains.axes[2]
    handle = plot_phase_plane(sim, c=a.c, axis_index=2, eps=a.eps, dead_zone_d=a.dead_zone_D)
    labels = [line.get_label() for line in handle.lines]
    assert labels[:2] == ["state", "s = 0"]
    switching = handle.lines[1]
    x, y = switching.get_data()
    np.testing.assert_allclose(np.asarray(y), -a.c * np.asarray(x))
    dead = [ln for ln in handle.lines if ln.get_linestyle() == "--"]
    offsets = sorted(float(ln.get_ydata()[0] + a.c * ln.get_xdata()[0]) for ln in dead)
    d_offset = a.dead_zone_D * np.hypot(a.c, 1.0)
    np.testing.assert_allclose(offsets, [-d_offset, d_offset])


def test_plot_functions_draw_into_given_axes(report):
    figure = Figure()
    axes = figure.subplots(2, 1)
    sims = {"smc": report.simulation("smc", 0.0), "pd": report.simulation("pd", 0.0)}
    handle = plot_tracking_errors(sims, axis_indices=(0, 2), ax=axes)
    assert handle.figure is figure and handle.axes == tuple(axes) and len(handle.lines) == 4
    zoom = plot_control_input(sims, axis_indices=(1,), window_s=(1.4, 1.5), ax=axes[0])
    t = zoom.lines[0].get_xdata()
    assert t.min() >= 1.4 and t.max() <= 1.5
    with pytest.raises(ValueError, match="one Axes per panel"):
        plot_tracking_errors(sims, ax=axes)


def test_envelope_plot_marks_the_bounds():
    t = np.linspace(0.0, 1.0, 11)
    series = {0.0: np.zeros((2, 11)), 8.0: np.ones((2, 11))}
    handle = plot_envelope_series(t, series, [-1.0, -2.0], [2.0, 3.0], units=("N·m", "N"))
    bounds = [ln.get_ydata()[0] for ln in handle.lines if ln.get_label() in ("F_min", "F_max")]
    assert bounds == [-1.0, 2.0, -2.0, 3.0]


def test_every_run_reports_its_joint_travel_against_the_ranges(report, scara_params):
    out = report.to_dict()
    travel = out["joint_travel"]
    assert [(t["controller"], t["payload_kg"]) for t in travel] == [
        (r["controller"], r["payload_kg"]) for r in out["runs"]
    ]
    for entry, sim in zip(travel, report.simulations, strict=True):
        assert entry["inside"] is True  # the paper's move lies inside every joint's range
        for axis, row, limits in zip(entry["axes"], sim.q, scara_params.joint_range, strict=True):
            assert axis["min"] == pytest.approx(float(row.min()))
            assert axis["max"] == pytest.approx(float(row.max()))
            assert axis["range"] == list(limits)
    assert all(run["inside_joint_ranges"] for run in report.summary()["runs"])


# --- the recommended law's band, rates and chattering checks ------------------------------------


def test_each_law_is_scored_outside_the_band_it_claims(gains, params):
    from smcid.smc_design.control._smc import claimed_band

    smc, plain = claimed_band(gains, "smc"), claimed_band(gains, "smc-plain")
    assert smc == tuple(a.existence_band for a in gains.axes)
    assert plain == tuple(a.sampled_band for a in gains.axes)
    assert all(s >= p for s, p in zip(smc, plain, strict=True))
    assert any(s > p for s, p in zip(smc, plain, strict=True))  # the layer is wider somewhere


def test_a_3x_faster_move_is_reported_as_warnings(gains, params):
    from smcid.smc_design.plant._kinematics import Pose
    from smcid.smc_design.plant._trajectory import cartesian_line

    start = Pose.from_mm_deg(250.0, 100.0, 20.0, 40.0)
    end = Pose.from_mm_deg(250.0, -100.0, 200.0, -40.0)
    fast = cartesian_line(params, start, end, 1.0 / 3.0, name="paper-sim-3x")
    report = validate(gains, payloads_kg=(0.0,), controllers=("smc",), trajectories=(fast,),
                      params=params)  # fmt: skip
    speed = [w for w in report.warnings if "|dq_d| reaches" in w]
    assert [w.split(":")[0] for w in speed] == ["axis1", "axis2", "axis3", "axis4"]
    assert all("on paper-sim-3x" in w and "(3.00x)" in w for w in speed)
    assert report.to_dict()["warnings"] == list(report.warnings)
    assert report.summary()["warnings"] == list(report.warnings)
    assert validate(gains, payloads_kg=(0.0,), controllers=("pd",), params=params).warnings == ()


def test_the_recommended_law_meets_its_chattering_checks(report):
    targets = ("TV rate smc / smc-plain", "sign changes", "at the end")
    checks = [c for c in comparison_checks(report) if any(t in c.description for t in targets)]
    payloads = {c.payload_kg for c in checks}
    assert payloads == {float(m) for m in DEFAULT_PAYLOADS_KG}
    assert len(checks) == 3 * len(payloads)  # TV ratio, sign changes, axis 3 at the end
    assert all(c.passed for c in checks), [c.to_dict() for c in checks if not c.passed]
    ends = [c for c in checks if "axis3 error at the end" in c.description]
    assert len(ends) == len(payloads) and all(c.measured <= 0.02 for c in ends)


def test_monte_carlo_adds_the_worst_draw_checks(gains, params, scara_truth_model):
    report = validate(
        gains, payloads_kg=(0.0, 8.0), controllers=("smc", "smc-plain"), monte_carlo=4, seed=2,
        params=params, model=scara_truth_model,
    )  # fmt: skip
    checks = [c for c in comparison_checks(report) if c.description.startswith("Monte Carlo")]
    assert [c.description.split(": ", 1)[1] for c in checks] == [
        "TV rate smc / smc-plain <= 0.2 on every axis",
        "smc sign changes per s <= 50 on every axis",
        "smc end-effector max error (mm) <= 1",
    ]
    assert all(c.passed for c in checks) and checks[0].payload_kg == 8.0
    spread = next(s for s in report.monte_carlo.summaries if s.controller == "smc")
    assert max(spread.sign_changes_per_s.max) <= 50


def test_gains_of_axes_1_and_2_run_with_the_others_held(params):
    """The paper's experiment: axes 1-2 under the law on paper-exp, axes 3-4 held by PD."""
    from smcid.smc_design.design._scara_design import design_for_scara
    from smcid.smc_design.workflows._experiments import true_model

    start = paper_trajectory("paper-exp", params).start
    model = true_model(ScaraModel(params), start, rel_stderr=0.01)
    design = design_for_scara(
        model, trajectory="paper-exp", axes=("axis1", "axis2"), slopes=4.0, params=params
    ).design
    report = validate(
        design, payloads_kg=(0.0,), controllers=("smc", "smc-plain", "pd"),
        trajectories=("paper-exp",), params=params, monte_carlo=2,
    )  # fmt: skip
    for run, sim in zip(report.runs, report.simulations, strict=True):
        # the held axes stay at their start: their reference does not move
        np.testing.assert_array_equal(sim.qd[2:], start[2:, None] * np.ones_like(sim.qd[2:]))
        assert np.max(np.abs(sim.q[2:] - sim.qd[2:])) < 1e-3
        m = run.metrics
        if run.controller != "pd":
            assert m.existence_violation_fraction[:2] == (0.0, 0.0)
            assert m.existence_violation_fraction[2:] == (None, None)
            assert m.ee_max_error_mm < 1.5
    mc = report.monte_carlo
    assert mc.uncertainty.j_sigma_rel[2:] == (0.0, 0.0)
    assert mc.summaries[0].existence_violation_fraction.max[:2] == (0.0, 0.0)
    with pytest.raises(DataError, match=r"gains of some axes must name them axis1, axis2"):
        renamed = dataclasses.replace(design.axes[0], name="x")
        validate(dataclasses.replace(design, axes=(renamed,)), params=params)
