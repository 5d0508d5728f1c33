"""``validate --plant`` on a flexible slide's two-mass plant (smc_design/evaluation/
_flexible_plant.py): J 3.2-6.4 kg, f_ar 30 Hz / f_r 60 Hz at 3.2 kg (19.6 Hz at 6.4 kg), ζ 0.05,
its 1e-5 m encoder. The rigid design's loop (127 Hz) rings against the spring and fails; the
design kept below f_ar_min/2 (docs/quiet_law.md "A flexible axis") passes."""

import copy
import dataclasses
from collections import defaultdict

import pytest

from smcid._common.errors import DataError
from smcid.identify._model import model_from_dict
from smcid.smc_design.design._plant_design import design_for_plant
from smcid.smc_design.evaluation._axis_validation import validate_plant
from smcid.smc_design.evaluation._flexible_plant import FlexibleTruth
from smcid.smc_design.reporting._document import render_markdown
from smcid.smc_design.reporting._plant_report import plant_report_document
from tests.smc_design.slide import ENCODER_STEP, MODEL, slide_plant

FLEXIBLE = {"model": "two-mass", "J": 3.2, "B": 18.0, "f_ar_hz": 30.0, "zeta_ar": 0.05,
            "f_r_hz": 60.0, "zeta_r": 0.05}  # fmt: skip


@pytest.fixture(scope="module")
def slide():
    data = copy.deepcopy(MODEL)
    data["axes"][0]["flexible"] = FLEXIBLE
    flexible = model_from_dict(data)
    plant = slide_plant(measurement={"encoder_step": ENCODER_STEP})
    designs = {
        "rigid": design_for_plant(model_from_dict(MODEL), plant).design,
        "flexible": design_for_plant(flexible, plant).design,
    }
    return designs, flexible, plant


def _steady(report, key):
    return [getattr(r.metrics, key)[0] for r in report.runs if r.disturbance == "steady-load"]


def test_the_rigid_design_fails_on_the_spring_and_the_flexible_one_passes(slide):
    designs, model, plant = slide
    on = {k: validate_plant(d, plant, controllers=("smc",), model=model)
          for k, d in designs.items()}  # fmt: skip
    rigid_model = validate_plant(designs["rigid"], plant, controllers=("smc",), flexible=False)
    rigid, flexible = on["rigid"], on["flexible"]
    # the rigid design's loop lies far above f_ar_min/2 = 9.8 Hz: measured margin -11.95
    assert rigid.to_dict()["resonance"][0]["margin"] < -5
    assert flexible.to_dict()["resonance"][0]["margin"] >= -1e-6
    # on the spring the law loses its sliding: measured existence violated at 40-48 % of the
    # samples outside the band (0 % on the rigid model), the motor's RMS error 13x larger
    assert max(_steady(rigid, "existence_violation_fraction")) > 0.1
    assert max(_steady(rigid_model, "existence_violation_fraction")) == 0.0
    assert min(_steady(rigid, "rms_error")) > 4 * max(_steady(rigid_model, "rms_error"))
    assert not rigid.verdict().ok and rigid_model.verdict().ok
    # the flexible design: no violation, measured 6-42 sign changes/s at rest (<= 50)
    assert max(_steady(flexible, "existence_violation_fraction")) == 0.0
    assert max(_steady(flexible, "sign_changes_per_s")) <= 50
    assert flexible.verdict().ok, flexible.verdict()
    # the load beside the motor: under the flexible design it follows the motor (RMS ratio
    # measured 0.99-1.06); the spring filters the rigid design's ringing motor (0.78-1.01);
    # its oscillation above f_ar_min/2 at rest stays below one encoder step (measured 7.2 µm)
    for name, report in on.items():
        low, high = (0.9, 1.1) if name == "flexible" else (0.6, 1.05)
        for run in report.runs:
            assert low < run.load.rms_error[0] / run.metrics.rms_error[0] < high
            assert run.load.max_error[0] >= run.load.rms_error[0]
        entry = report.to_dict()["runs"][0]
        assert set(entry) >= {"load_rms_error", "load_max_error", "load_oscillation_rms"}
    check = [c for c in flexible.checks() if "load oscillation" in c.description]
    assert len(check) == 1 and 0 < check[0].measured <= 1.0
    bandwidth = {k: next(c for c in r.checks() if "loop bandwidth" in c.description)
                 for k, r in on.items()}  # fmt: skip
    assert not bandwidth["rigid"].passed and bandwidth["rigid"].measured > 5
    assert bandwidth["flexible"].passed


def test_the_report_shows_the_resonance_and_the_load(slide):
    designs, model, plant = slide
    report = validate_plant(designs["rigid"], plant, controllers=("smc",), model=model)
    text = render_markdown(plant_report_document(designs["rigid"], report), defaultdict(str))
    assert "Flexible axes: the two-mass plant" in text and "| f_ar_min (Hz) |" in text
    assert "| load max |e| (mm) | load rms e (mm) |" in text.replace("\\|", "|")
    assert "smcid identify --model two-mass" in text  # the failed bandwidth check's advice


def test_the_observer_is_held_below_the_rule_and_rigid_reports_stay_as_they_were(slide):
    designs, _, plant = slide
    axis = designs["flexible"].axes[0]
    limit = axis.resonance.share * axis.resonance.f_ar_min_hz
    # measured: 9.7 Hz against the 9.8 Hz rule (95 Hz before the cap: 380 sign changes/s)
    assert axis.velocity_observer.bandwidth_hz <= limit
    assert designs["rigid"].axes[0].velocity_observer.bandwidth_hz > limit
    report = validate_plant(designs["rigid"], plant, controllers=("smc",))
    out = report.to_dict()
    assert "resonance" not in out and "load_rms_error" not in out["runs"][0]
    assert all(r.load is None for r in report.runs) and report.simulations[0].q_load is None


def test_a_resonance_without_its_damping_needs_the_model(slide):
    designs, model, plant = slide
    axis = designs["flexible"].axes[0]
    bare = dataclasses.replace(axis.resonance, zeta_ar=None, zeta_r=None)
    gains = dataclasses.replace(
        designs["flexible"], axes=(dataclasses.replace(axis, resonance=bare),)
    )
    message = r"axis 'slide': the gains' resonance records no damping ratio \(zeta_ar\)"
    with pytest.raises(DataError, match=message):
        validate_plant(gains, plant, controllers=("smc",))
    assert validate_plant(gains, plant, controllers=("smc",), model=model).flexible[0] is not None


def test_a_plant_lighter_than_the_motor_is_refused():
    truth = FlexibleTruth(30.0, 60.0, 0.05, 3.2, 19.6, 9.8, 0.0, "model")
    assert truth.plant(6.4, 18.0, 10.0, None).J_load == pytest.approx(6.4 - 0.8)
    with pytest.raises(DataError, match=r"J=0.5 must exceed the motor's inertia 0.8 of the model"):
        truth.plant(0.5, 18.0, 10.0, None)
