"""plant.json's measurement and actuator: strict reading, lag, and the simulated loop with them."""

import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._axis import AxisPlant
from smcid.smc_design.plant._description import plant_from_dict
from smcid.smc_design.plant._instruments import Actuator, Measurement, lag_rho_limit
from smcid.smc_design.plant._trajectory import Trajectory, TrajectorySample


def _doc(**changes):
    axis = {"name": "slide", "linear": True, "F_min": -10.0, "F_max": 10.0, "qd_max": 0.3,
            "qdd_max": 2.0, "u_max": 5.0, "range": [0.0, 0.5]}  # fmt: skip
    return {"schema": "smcid.plant/1", "axes": [{**axis, **changes}]}


def test_measurement_and_actuator_round_trip():
    doc = _doc(
        measurement={"encoder_step": 1e-5, "velocity_filter_hz": 200.0, "delay_samples": 1},
        actuator={"resolution": 0.001, "bandwidth_hz": 800.0, "delay_samples": 0},
    )
    axis = plant_from_dict(doc).axes[0]
    assert axis.measurement == Measurement(1e-5, 200.0, 1)
    assert axis.actuator == Actuator(0.001, 800.0, 0)
    assert plant_from_dict(axis and plant_from_dict(doc).to_dict()).axes[0] == axis
    counts = plant_from_dict(_doc(measurement={"counts_per_unit": 100000})).axes[0]
    assert counts.measurement.encoder_step == pytest.approx(1e-5)
    # absent: ideal, and not written back
    ideal = plant_from_dict(_doc()).axes[0]
    assert ideal.measurement.ideal and ideal.actuator.ideal
    assert "measurement" not in ideal.to_dict() and "actuator" not in ideal.to_dict()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"u_mx": 8}, "p.json: axis 'slide': unknown key(s) 'u_mx'; valid: name, linear"),
        ({"dF_dq_mx": 1.0}, "p.json: axis 'slide': unknown key(s) 'dF_dq_mx'"),
        ({"u_max": None}, "p.json: axis 'slide': u_max=None must be a finite number"),
        ({"comment": 3}, "p.json: axis 'slide': comment=3 must be a string"),
        ({"measurement": {"encoder_stp": 1e-5}},
         "p.json: axis 'slide': measurement: unknown key(s) 'encoder_stp'; valid: comment, "),
        ({"measurement": {"encoder_step": -1e-5}},
         "p.json: axis 'slide': measurement: encoder_step=-1e-05 must be >= 0"),
        ({"measurement": {"encoder_step": 1e-5, "counts_per_unit": 1e5}},
         "p.json: axis 'slide': measurement: give encoder_step or counts_per_unit, not both"),
        ({"measurement": {"delay_samples": 1.5}},
         "p.json: axis 'slide': measurement: delay_samples=1.5 must be an integer"),
        ({"measurement": {"delay_samples": 11}},
         "p.json: axis 'slide': measurement: delay_samples=11 must be in [0, 10]"),
        ({"measurement": {"encoder_step": 0.1}},
         "p.json: axis 'slide': measurement={'encoder_step': 0.1} must be an encoder step <= a "
         "tenth of the range [0.0, 0.5]"),
        ({"measurement": 1e-5}, "p.json: axis 'slide': measurement=1e-05 must be an object"),
        ({"actuator": {"bandwidth": 500}},
         "p.json: axis 'slide': actuator: unknown key(s) 'bandwidth'; valid: comment, resolution"),
        ({"actuator": {"resolution": "fine"}},
         "p.json: axis 'slide': actuator: resolution='fine' must be a finite number"),
        ({"actuator": {"bandwidth_hz": 0}},
         "p.json: axis 'slide': actuator: bandwidth_hz=0 must be > 0"),
    ],
)  # fmt: skip
def test_bad_keys_and_values_are_one_line_errors_naming_the_key(changes, message):
    with pytest.raises(DataError) as err:
        plant_from_dict(_doc(**changes), source="p.json")
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_an_unknown_top_level_key_is_refused():
    doc = {**_doc(), "axis": []}
    with pytest.raises(DataError, match=r"^p.json: unknown key\(s\) 'axis'; valid: schema"):
        plant_from_dict(doc, source="p.json")
    json.dumps(plant_from_dict({**_doc(), "comment": "mine"}).to_dict())


def test_lag_limit_is_the_real_double_root_gain():
    assert lag_rho_limit(0) == 1.0
    assert lag_rho_limit(1) == pytest.approx(0.25)
    assert lag_rho_limit(2) == pytest.approx(4 / 27)
    # at that gain z^d (z - 1) + a has a double real root at d / (d + 1), its dominant pole
    for d in (1, 2, 3):
        a = lag_rho_limit(d)
        poly = np.array([1.0, -1.0] + [0.0] * (d - 1) + [a])
        z0 = d / (d + 1)
        assert np.polyval(poly, z0) == pytest.approx(0.0, abs=1e-12)
        assert np.polyval(np.polyder(poly), z0) == pytest.approx(0.0, abs=1e-12)
        assert np.max(np.abs(np.roots(poly))) == pytest.approx(z0, rel=1e-6)
    assert Measurement(0.0, 100.0, 1).lag_samples(1e-3) == pytest.approx(1 + 1 / (0.2 * np.pi))


class _Hold:
    """u = constant command; records what it is asked with."""

    def __init__(self, u):
        self.u, self.readings = u, []

    def reset(self, n_batch=None):
        self.readings = []

    def __call__(self, t, q, dq, qd, dqd, ddqd):
        self.readings.append((np.array(q), np.array(dq)))
        return np.full(np.shape(q), self.u)


def _rest(duration_s=0.05):
    def sample(t):
        zero = np.zeros((1, np.size(t)))
        return TrajectorySample(zero, zero, zero)

    return Trajectory("rest", duration_s, "rest", sample)


def test_the_drive_applies_the_command_rounded_late_and_through_its_lag():
    plant = AxisPlant(J=1.0, B=1e-4, k=1.0)
    ts = 1e-3
    n = 11
    run = simulate_axes([[plant]], _Hold(0.0104), _rest(), names=("a",), ts_s=ts,
                        t_end_s=(n - 1) * ts, actuators=[Actuator(0.001, None, 2)])  # fmt: skip
    # rounded to 0.010, applied from the third sample on: v = 0.010 * (i - 2) * ts
    v = run.dq[0, 0]
    assert v[:3] == pytest.approx(0.0, abs=1e-12)
    assert v[3:] == pytest.approx(0.010 * ts * np.arange(1, n - 2), rel=1e-4)
    lagged = simulate_axes([[plant]], _Hold(1.0), _rest(), names=("a",), ts_s=ts,
                           t_end_s=(n - 1) * ts, actuators=[Actuator(0.0, 100.0, 0)])  # fmt: skip
    tau = 1 / (2 * np.pi * 100.0)
    t = np.arange(n) * ts
    exact = t - tau * (1 - np.exp(-t / tau))  # v of a mass driven by a first-order lag's output
    assert lagged.dq[0, 0] == pytest.approx(exact, rel=1e-4, abs=1e-12)


def test_the_law_reads_the_encoder_late_and_filtered():
    plant = AxisPlant(J=1.0, B=1e-4, k=1.0)
    law = _Hold(1.0)
    ts = 1e-3
    run = simulate_axes([[plant]], law, _rest(), names=("a",), ts_s=ts, t_end_s=0.02,
                        measurements=[Measurement(0.7e-6, None, 1)])  # fmt: skip
    q = run.q[0, 0]
    read = np.array([r[0][0, 0] for r in law.readings])
    assert read[0] == read[1] == 0.0  # one sample late: the start position twice
    assert read[1:] == pytest.approx(np.round(q[:-1] / 0.7e-6) * 0.7e-6, abs=1e-12)
    with pytest.raises(DataError, match="give quantization or measurements, not both"):
        simulate_axes([[plant]], law, _rest(), names=("a",), quantization=[1e-6],
                      measurements=[Measurement()])  # fmt: skip
