"""The recommended law over the whole payload range, on both paper moves: the acceptance figures.

The design covers both moves (so neither is replayed beyond its rates). On the payload grid
0..8 kg in 1 kg steps and in a J/B Monte Carlo, validation's own runs must show, per axis, a TV
rate at most 1/5 of smc-plain's and at most 50 sign changes per second, an end-effector error
<= 1 mm, no discrete existence violation outside the claimed band, and the quill within 0.02 mm
at the end of the hold. Quantized runs (8192-count encoders) meet the same figures with the
encoder step in the design.
"""

import numpy as np
import pytest

from smcid.smc_design.control._smc import SlidingModeController, claimed_band
from smcid.smc_design.design._scara_design import design_for_scara
from smcid.smc_design.evaluation._checks import comparison_checks, tv_ratio
from smcid.smc_design.evaluation._metrics import existence_violation_fraction, sign_changes_per_s
from smcid.smc_design.evaluation._validation import validate
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import encoder_quantization, simulate_batch
from smcid.smc_design.plant._trajectory import paper_trajectory

MOVES = ("paper-sim", "paper-exp")
GRID_KG = tuple(float(m) for m in range(9))


@pytest.fixture(scope="module")
def design(scara_params, scara_truth_model):
    return design_for_scara(scara_truth_model, params=scara_params, trajectory=MOVES).design


@pytest.fixture(scope="module")
def grid(design, scara_params, scara_truth_model):
    return validate(
        design, payloads_kg=GRID_KG, controllers=("smc", "smc-plain"), trajectories=MOVES,
        monte_carlo=100, seed=0, params=scara_params, model=scara_truth_model,
    )  # fmt: skip


@pytest.mark.slow
def test_every_payload_and_draw_meets_the_chattering_and_error_figures(grid):
    assert grid.warnings == ()  # both moves are within the rates the band was computed for
    checks = comparison_checks(grid)
    failed = [c.to_dict() for c in checks if not c.passed and c.description.startswith(
        ("TV rate smc / smc-plain", "smc sign changes", "smc end-effector", "smc axis3",
         "Monte Carlo"))]  # fmt: skip
    assert failed == []
    for move in MOVES:
        for payload in GRID_KG:
            smc, plain = (
                next(r for r in grid.runs if (r.trajectory, r.payload_kg, r.controller) == key)
                for key in ((move, payload, "smc"), (move, payload, "smc-plain"))
            )
            m = smc.metrics
            assert tv_ratio(m.tv_rate, plain.metrics.tv_rate) <= 0.2
            assert max(m.sign_changes_per_s) <= 50 and m.ee_max_error_mm <= 1.0
            assert max(m.existence_violation_fraction) == 0.0
            assert smc.final_error[2] <= 2e-5
    assert len([c for c in checks if c.description.startswith("Monte Carlo")]) == 6


@pytest.mark.slow
def test_the_quill_is_quiet_at_rest_after_every_payload(design, scara_params):
    """Axis 3 settles to <= 0.02 mm and its input stops switching: no per-sample jumps."""
    robots = [ScaraModel(scara_params, payload_kg=m) for m in GRID_KG]
    for move_name in MOVES:
        move = paper_trajectory(move_name, scara_params)
        runs = simulate_batch(robots, SlidingModeController(design), move,
                              t_end_s=move.duration_s + 0.5)  # fmt: skip
        last = slice(-300, None)  # the last 0.3 s of the hold
        e3 = np.abs(runs.q[:, 2, last] - runs.qd[2, last])
        assert e3.max() <= 2e-5, move_name
        steps = np.abs(np.diff(runs.u[:, 2, last], axis=-1))
        assert steps.max() <= 1e-3, move_name  # below the 1 mV a sign change is counted at
        assert sign_changes_per_s(runs.u[:, 2, last], 1e-3).max() == 0.0


@pytest.mark.slow
def test_the_discrete_condition_holds_from_starts_outside_the_band(design, scara_params):
    """Not vacuous: every axis starts at s = ±3·phi (the design moves never leave the layer)."""
    robots = [ScaraModel(scara_params, payload_kg=m) for m in (0.0, 4.0, 8.0)]
    phi = np.array([a.boundary_layer.phi for a in design.axes])
    band = np.array(claimed_band(design, "smc"))
    c = np.array([a.c for a in design.axes])[None, :, None]
    for move_name in MOVES:
        move = paper_trajectory(move_name, scara_params)
        for sign in (1.0, -1.0):
            dq0 = move.sample(0.0).dq + sign * 3.0 * phi
            law = SlidingModeController(design, hierarchy=False)
            runs = simulate_batch(robots, law, move, dq0=dq0)
            s = c * (runs.q - runs.qd) + runs.dq - runs.dqd
            outside = np.abs(s[..., :-1]) > band[None, :, None]
            assert outside.sum(axis=(0, 2)).min() >= 5  # every axis spends samples outside
            for run in s:
                assert np.all(existence_violation_fraction(run, band) == 0.0)
            assert np.max(np.abs(runs.q[:, 2, -1] - runs.qd[2, -1])) <= 2e-5


@pytest.mark.slow
def test_quantized_runs_meet_the_figures_with_the_encoder_in_the_design(
    scara_params, scara_truth_model
):
    design = design_for_scara(
        scara_truth_model, params=scara_params, trajectory=MOVES, encoder_counts=8192
    ).design
    steps = encoder_quantization(ScaraModel(scara_params), 8192)
    robots = [ScaraModel(scara_params, payload_kg=m) for m in GRID_KG]
    for move_name in MOVES:
        move = paper_trajectory(move_name, scara_params)
        t_end = move.duration_s + 0.5
        runs = {
            law: simulate_batch(robots, SlidingModeController(design, variant=law), move,
                                t_end_s=t_end, quantization=steps)
            for law in ("smc", "smc-plain")
        }  # fmt: skip
        hold = slice(-501, None)
        tv = {
            law: np.sum(np.abs(np.diff(r.u[..., hold], axis=-1)), axis=-1)
            for law, r in runs.items()
        }
        for i in range(len(robots)):
            assert tv_ratio(tv["smc"][i], tv["smc-plain"][i]) <= 0.2
            assert sign_changes_per_s(runs["smc"].u[i, :, hold], 1e-3).max() <= 50
        e3 = np.abs(runs["smc"].q[:, 2, -100:] - runs["smc"].qd[2, -100:])
        assert e3.max() <= 2e-5
