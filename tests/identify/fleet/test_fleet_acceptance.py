"""A synthetic fleet with injected drift, identified on a LocalCluster, must raise the right alarms.

Friction rises +30 % linearly over days 30-60 on one axis of three robots and inertia steps
+10 % at day 40 on a fourth; each must be flagged within 5 days of its onset, with at most one
false alarm among the other robots. Logs arrive in chunks of days, as a fleet's do, and are
deleted once stored (the database is what the drift analysis reads).
"""

import json
import shutil
from datetime import datetime, timedelta

import pytest

from smcid.identify.fleet import _synthetic as syn
from smcid.identify.fleet._drift import analyse_drift
from smcid.identify.fleet._manifest import read_manifest
from smcid.identify.fleet._runner import dask_client, identify_fleet, plan
from smcid.identify.fleet._store import FleetStore

DAYS = 60
MAX_DELAY_DAYS = 5


def _run_fleet(tmp_path, *, n_robots, seconds, drifted, chunk_days=10):
    names = syn.SyntheticFleet(n_robots).robot_names()
    fleet = syn.SyntheticFleet(n_robots, seed=7, drifts=syn.reference_drifts(drifted(names)))
    config = syn.fleet_config(fleet)
    logs = tmp_path / "logs"
    with dask_client(workers=2) as client, FleetStore(tmp_path / "fleet.sqlite") as store:
        for first in range(0, DAYS, chunk_days):
            days = range(first, min(first + chunk_days, DAYS))
            futures = [
                client.submit(syn.write_robot_day, logs, fleet, robot, day, seconds=seconds)
                for robot in names
                for day in days
            ]
            manifest = logs / "manifest.csv"
            manifest.write_text(syn.manifest_text(client.gather(futures)))
            summary = identify_fleet(plan(read_manifest(manifest), config), store, client=client)
            assert summary.identified == len(futures) and summary.failed_logs == 0
            shutil.rmtree(logs)
        report = analyse_drift(store.series_rows())
    return fleet, report


def _score(fleet, report):
    """Per injected drift its detection delay (days, None if missed); the false alarms."""
    delays = {}
    for drift in fleet.drifts:
        onset = syn.recorded_at(fleet, drift.robot, int(drift.start_day))
        hits = [
            a
            for a in report.alarms
            if (a.robot, a.axis, a.parameter) == (drift.robot, drift.axis, drift.parameter)
            and a.direction == "increase"
            and datetime.fromisoformat(a.alarm_at) >= onset
        ]
        delays[f"{drift.robot}/{drift.axis}/{drift.parameter}"] = (
            (datetime.fromisoformat(hits[0].alarm_at) - onset) / timedelta(days=1) if hits else None
        )
    drifted = {(d.robot, d.axis, d.parameter) for d in fleet.drifts}
    false = [a.to_dict() for a in report.alarms if (a.robot, a.axis, a.parameter) not in drifted]
    clean_robots = {d.robot for d in fleet.drifts}
    false_clean = [a for a in false if a["robot"] not in clean_robots]
    print(json.dumps({"delays_days": delays, "false_alarms": false}, indent=1))
    return delays, false_clean


def _check(fleet, report):
    delays, false_clean = _score(fleet, report)
    assert all(d is not None and d <= MAX_DELAY_DAYS for d in delays.values()), delays
    assert len(false_clean) <= 1, false_clean


# The fleet stores only what identify passes (docs/fleet.md §4): a false alarm of identify's
# checks on these logs would leave drift nothing to watch, so these tests also guard against one.


@pytest.mark.slow
def test_small_fleet_drifts_are_flagged_within_five_days(tmp_path):
    # 8 robots, 20-s logs (the full acceptance below has 100 robots and 60-s logs).
    fleet, report = _run_fleet(
        tmp_path, n_robots=8, seconds=20.0, drifted=lambda names: names[1:5], chunk_days=30
    )
    _check(fleet, report)


@pytest.mark.scale
def test_hundred_robots_sixty_days_drifts_flagged_with_at_most_one_false_alarm(tmp_path):
    fleet, report = _run_fleet(
        tmp_path,
        n_robots=100,
        seconds=60.0,
        drifted=lambda names: (names[7], names[31], names[58], names[83]),
    )
    _check(fleet, report)
