"""The synthetic fleet: realistic closed-loop logs whose identification recovers the truth."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid._common.jsonio import dumps_json
from smcid.identify._estimate import identify_axis
from smcid.identify.fleet import _synthetic as syn
from smcid.identify.fleet._config import load_fleet_config, read_model_log
from smcid.identify.fleet._manifest import parse_timestamp


@pytest.mark.parametrize("spec", syn.SCARA_AXES, ids=lambda s: s.name)
def test_moves_stay_in_the_joint_range_and_the_drive_below_its_limit(spec):
    u, counts = syn.simulate_axis(spec, seconds=20.0, seed=1)
    q = counts / spec.counts_per_rad
    low, high = spec.range_rad
    assert low <= q.min() and q.max() <= high
    assert np.abs(u).max() < 10.0
    # Point-to-point moves with dwells: the axis is at rest a good part of the time.
    still = np.mean(np.abs(np.diff(counts)) <= 1)
    assert 0.1 < still < 0.8


def test_idim_on_a_synthetic_log_recovers_the_truth(tmp_path):
    fleet = syn.SyntheticFleet(2, seed=4)
    path, robot, _ = syn.write_robot_day(tmp_path, fleet, "r001", 3, seconds=20.0)
    (tmp_path / "fleet.json").write_text(dumps_json(syn.fleet_config(fleet).to_dict()))
    model = load_fleet_config(tmp_path / "fleet.json").model_of(robot)
    logs = read_model_log(tmp_path / path, model)
    for log, axis, truth in zip(logs, model.axes, fleet.truth("r001", 3), strict=True):
        estimate = identify_axis(log, **model.identify_options(axis))
        for name in ("J", "B", "Fc"):
            assert getattr(estimate, name) == pytest.approx(getattr(truth, name), rel=0.02), name


def test_drifts_change_only_their_parameter_from_their_day():
    drifts = syn.reference_drifts(["r000", "r001", "r002", "r003"])
    fleet = syn.SyntheticFleet(4, drifts=drifts, daily_friction_scatter=0.0)
    before, ramp_end = fleet.truth("r000", 29), fleet.truth("r000", 60)
    assert ramp_end[0].Fc / before[0].Fc == pytest.approx(1.30)
    assert ramp_end[0].J == before[0].J and ramp_end[1].Fc == before[1].Fc
    assert fleet.truth("r003", 40)[2].J / fleet.truth("r003", 39)[2].J == pytest.approx(1.10)
    with pytest.raises(DataError, match="drift kind='jump' must be one of ramp, step"):
        syn.Drift("r0", "axis1", "J", "jump", 1, 0.1)


def test_timestamps_without_offset_are_utc_and_offsets_are_kept():
    assert parse_timestamp("2025-03-01").isoformat() == "2025-03-01T00:00:00+00:00"
    assert parse_timestamp("2025-03-01T06:00:00+01:00").utcoffset().total_seconds() == 3600
    with pytest.raises(ValueError):
        parse_timestamp("01/03/2025")
