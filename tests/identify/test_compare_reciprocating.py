"""compare on closed-loop reciprocating protocol logs: the rows near stroke reversals.

A rotary axis with Coulomb friction and an offset, held by a PD position loop that tracks the
protocol's strokes while the test signal is added to its drive input; a quantized, noisy
encoder and a white drive disturbance (the equation error a correct model leaves).
"""

import math

import numpy as np
import pytest

from identify.compare import compare_axis
from identify.model import AxisModel
from identify.parameters import ParameterEstimate
from sigcomp.protocol import amplitude_for_speed, pd_peak_velocity_gain, reciprocating
from smcid_common.errors import DataError

SEEDS = 10
TRUTH = dict(J=0.02, B=0.15, Fc=0.3, offset=0.5)
K = 2.0
STEP = 2 * math.pi / 2**17  # rad per count
PD_HZ = 15.0


@pytest.fixture(scope="module")
def protocol():
    wn = 2 * math.pi * PD_HZ
    kd = (2 * 0.7 * wn * TRUTH["J"] - TRUTH["B"]) / K
    amplitude = amplitude_for_speed(1.0, pd_peak_velocity_gain(kd, k=K, B=TRUTH["B"]))
    return reciprocating(2.0, 1.0, amplitude=amplitude, periods=16, encoder_step=STEP)


def _log(sim, protocol, seed, *, stiction=1.3, drive_noise=0.004, **defect):
    q_ref, _ = protocol.reference()
    # At rest before the first stroke and after the last, as a drive log would be.
    q_ref = np.concatenate([np.zeros(400), q_ref, np.full(300, q_ref[-1])])
    u_test = np.concatenate([np.zeros(400), protocol.waveform(), np.zeros(300)])
    run = sim.simulate_axis(
        u_test, **TRUTH, Fs=stiction * TRUTH["Fc"], k=K, quantum=STEP, noise_rad=0.3 * STEP,
        drive_noise=drive_noise, pd_bandwidth_hz=PD_HZ, reference=q_ref, seed=seed, **defect,
    )  # fmt: skip
    return sim.axis_log(run.u, run.q, "position")


def _model(**changes):
    return AxisModel(
        name="axis1", method="reference", k=K, parameters=ParameterEstimate(**{**TRUTH, **changes}),
        delay_s=0.0, fit_percent=None, fs_hz=1000.0, n_samples=0,
    )  # fmt: skip


def _fails(result):
    return not result.white or result.force_fit_percent < 50.0


@pytest.mark.parametrize("stiction", [1.0, 1.3], ids=["coulomb", "stiction"])
def test_the_exact_model_leaves_a_white_residual(sim, protocol, stiction):
    results = [
        compare_axis(_model(), _log(sim, protocol, s, stiction=stiction)) for s in range(SEEDS)
    ]
    # Under whiteness a test fails 0.4 % of the time; allow one seed in ten.
    assert sum(_fails(r) for r in results) <= 1, [r.to_dict()["residual"] for r in results]
    result = results[0]
    # The rows near each of the 15 reversals and the rest at both ends are left out, no more.
    share = 1 - result.residual_rows.mean()
    assert 0.2 < share < 0.6, share
    assert result.zero_velocity == pytest.approx(0.05, rel=0.2)  # 5 % of the RMS speed ~1 rad/s


@pytest.mark.parametrize(
    "model_changes, defect",
    [
        pytest.param({}, {"delay_samples": 3}, id="missed-three-sample-delay"),
        pytest.param({}, {"lag_hz": 40.0}, id="unmodelled-current-loop-pole"),
        pytest.param({"Fc": 0.0}, {}, id="friction-omitted"),
    ],
)
def test_a_wrong_model_fails(sim, protocol, model_changes, defect):
    model = _model(**model_changes)
    results = [compare_axis(model, _log(sim, protocol, s, **defect)) for s in range(SEEDS)]
    assert all(_fails(r) for r in results), [r.to_dict()["residual"] for r in results]


def test_the_recorded_zero_velocity_threshold_is_used(sim, protocol):
    log = _log(sim, protocol, 0)
    recorded = _model()
    recorded = AxisModel(**{**recorded.__dict__, "diagnostics": {"zero_velocity": 0.3}})
    wide = compare_axis(recorded, log)
    default = compare_axis(_model(), log)
    assert wide.zero_velocity == 0.3
    assert wide.residual_rows.sum() < default.residual_rows.sum()


def test_a_log_near_zero_velocity_throughout_is_refused(sim, protocol):
    log = _log(sim, protocol, 0)
    stuck = AxisModel(**{**_model().__dict__, "diagnostics": {"zero_velocity": 10.0}})
    with pytest.raises(DataError) as error:
        compare_axis(stuck, log)
    message = str(error.value)
    assert message.startswith("axis 'axis1': the residual tests need 100 pairs")
    assert "(|q'| > 10 within" in message and "leaves 0 such rows of 1435" in message
