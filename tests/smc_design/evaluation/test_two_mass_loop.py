"""The designed law on a two-mass slide (smc_design/evaluation/_two_mass_loop.py): the rigid
design's loop, at 127 Hz, rings against a 30/60 Hz spring at rest; the design kept below
f_ar/2 (docs/quiet_law.md "A flexible axis") holds the axis quietly."""

import copy
import dataclasses

import numpy as np
import pytest

from smcid._common.errors import DataError, SimulationError
from smcid.identify._model import model_from_dict
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.smc_design.design._plant_design import design_for_plant
from smcid.smc_design.evaluation._plant_scenarios import plant_moves
from smcid.smc_design.evaluation._two_mass_loop import simulate_two_mass_loop
from tests.smc_design.slide import MODEL, slide_plant

F_AR, F_R = 30.0, 60.0


@pytest.fixture(scope="module")
def slide():
    rigid = model_from_dict(MODEL)
    data = copy.deepcopy(MODEL)
    data["axes"][0]["flexible"] = {"model": "two-mass", "J": 3.2, "B": 18.0, "f_ar_hz": F_AR,
                                   "zeta_ar": 0.05, "f_r_hz": F_R, "zeta_r": 0.05}  # fmt: skip
    plant = slide_plant()
    true = TwoMassAxis.from_modal(J=3.2, f_ar_hz=F_AR, f_r_hz=F_R, zeta=0.05,
                                  friction=rigid.axes[0].friction_curve(), k=10.0)  # fmt: skip
    designs = {
        "rigid": design_for_plant(rigid, plant).design,
        "flexible": design_for_plant(model_from_dict(data), plant).design,
    }
    return designs, true, plant_moves(plant)


def test_the_rigid_design_rings_on_the_spring_and_the_flexible_one_does_not(slide):
    designs, true, move = slide
    runs = {k: simulate_two_mass_loop(d, true, move, u_limit=5.0) for k, d in designs.items()}
    rigid, flexible = runs["rigid"], runs["flexible"]
    # the hold's command (true motor velocity): measured 997 against 2 sign changes/s, TV
    # 2189 against 0.18 A/s
    assert rigid.sign_changes_per_s() > 200 and flexible.sign_changes_per_s() <= 50
    assert flexible.tv_rate() < 0.05 * rigid.tv_rate()
    # both sides are logged: the load follows the motor through the spring (um apart at rest)
    for run in runs.values():
        assert run.swing_rms() < 1e-5 and run.ql.shape == run.qm.shape == run.t_s.shape
        assert run.error_rms("load") == pytest.approx(run.error_rms("motor"), rel=0.2)
        assert run.error_rms("load", hold=True) < run.error_rms("load")
    assert flexible.error_rms("load") < 1e-3


def test_bad_options_and_a_diverging_loop(slide):
    designs, true, move = slide
    design = designs["flexible"]
    two = dataclasses.replace(design, axes=design.axes * 2)
    with pytest.raises(DataError, match="a two-mass run takes a design and a move of one axis"):
        simulate_two_mass_loop(two, true, move)
    with pytest.raises(DataError, match=r"encoder_step=-1e-05 must be a finite number >= 0"):
        simulate_two_mass_loop(design, true, move, encoder_step=-1e-5)
    with pytest.raises(DataError, match=r"hold_s=0.0 must be a finite number > 0"):
        simulate_two_mass_loop(design, true, move, hold_s=0.0)
    with pytest.raises(SimulationError, match=r"diverged at t=0.00[0-9]+ s: run 0 axis 0"):
        simulate_two_mass_loop(design, true, move, controller=_Runaway())


class _Runaway:
    """A controller that commands 1e9 A: the motor leaves any range within a few samples."""

    def reset(self, n_batch=None):
        pass

    def __call__(self, t_s, q, dq, qd, dqd, ddqd):
        return np.full_like(q, 1e9)
