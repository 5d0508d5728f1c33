"""Drift never standardizes by a zero sigma, and leaves flagged or unreadable estimates out,
saying how many. Each test fails on the commit before the fix."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify.fleet._drift import analyse_drift
from smcid.identify.fleet._store import AxisRow, FleetStore, LogRecord

UNITS = {"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"}


def _record(robot, day, values, stderrs, flags=()):
    axis = AxisRow(
        axis="axis1",
        method="idim",
        k=1.0,
        values=values,
        stderrs=stderrs,
        fit_percent=95.0,
        units=UNITS,
        warnings=(),
        flags=tuple(flags),
    )
    return LogRecord(
        path=f"/{robot}/{day}.csv",
        robot=robot,
        model="m",
        recorded_at=f"2025-01-{day + 1:02d}T06:00:00+00:00",
        recorded_at_s=1735711200.0 + 86400 * day,
        notes="",
        content_hash=f"{robot}-{day}",
        n_samples=1000,
        fs_hz=1000.0,
        axes=(axis,),
    )


def _fleet_db(tmp_path, *, scatter, stderr, flagged_days=(), robots=4, days=30, jump_day=24):
    """``robots`` robots whose J doubles from ``jump_day``; ``scatter`` the relative day-to-day
    scatter of every value (0: constant baselines); ``stderr`` None stores NULL errors."""
    rng = np.random.default_rng(1)
    records = []
    for r in range(robots):
        for day in range(days):
            noise = 1 + scatter * rng.standard_normal(4)
            values = {
                "J": 0.4 * noise[0] * (2.0 if day >= jump_day else 1.0),
                "B": 0.6 * noise[1],
                "Fc": 2.0 * noise[2],
                "offset": 0.05 * noise[3],
            }
            errors = {p: None if stderr is None else stderr * abs(v) for p, v in values.items()}
            flags = ("axis 'axis1': fit_percent=12 below 50.0 %",) if day in flagged_days else ()
            records.append(_record(f"r{r:03d}", day, values, errors, flags))
    db = tmp_path / "fleet.sqlite"
    with FleetStore(db) as store:
        store.write_batch(records, version="test")
    return db


def _drift(db):
    return CliRunner().invoke(main, ["fleet", "drift", "--db", str(db)])


def test_no_standard_errors_and_a_constant_baseline_is_not_monitorable(tmp_path):
    """Before: sigma = 0 set z = 0, so J doubling on every robot raised no alarm (exit 0)."""
    db = _fleet_db(tmp_path, scatter=0.0, stderr=None)
    with FleetStore(db, readonly=True) as store:
        report = analyse_drift(store.series_rows())
    blind = report.unmonitorable()
    assert {(s.robot, s.parameter) for s in blind} == {
        (f"r{r:03d}", p) for r in range(4) for p in ("J", "B", "Fc", "offset")
    }
    assert all("sigma is zero" in s.unmonitorable and s.z is None for s in blind)
    result = _drift(db)
    assert result.exit_code == 3, result.output
    assert "Drift check failed: 16 series not monitorable (r000 axis1 J" in result.stderr
    assert json.loads(result.stdout)["series"]["not_monitorable"] == 16


def test_no_standard_errors_take_the_fleet_scatter(tmp_path):
    """Without standard errors the fleet's scatter is the sigma: the doubling is caught."""
    db = _fleet_db(tmp_path, scatter=0.01, stderr=None)
    with FleetStore(db, readonly=True) as store:
        report = analyse_drift(store.series_rows())
    assert report.unmonitorable() == ()
    jumps = {(a.robot, a.parameter, a.direction) for a in report.alarms}
    assert jumps == {(f"r{r:03d}", "J", "increase") for r in range(4)}
    j = next(s for s in report.series if s.parameter == "J")
    # sigma is the whole scatter, about 1 % of J.
    assert np.median(j.sigma / j.baseline) == pytest.approx(0.01, rel=0.35)
    assert _drift(db).exit_code == 0


def test_flagged_estimates_are_left_out_and_counted(tmp_path):
    """Before: every stored estimate took part in the baselines and the detector."""
    db = _fleet_db(tmp_path, scatter=0.01, stderr=0.002, flagged_days=(3, 9), jump_day=99)
    with FleetStore(db, readonly=True) as store:
        report = analyse_drift(store.series_rows())
    assert report.flagged == 8 and report.unreadable == 0
    assert {s.values.size for s in report.series} == {28}
    result = _drift(db)
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["left_out"] == {"flagged": 8, "unreadable": 0}
    assert "Warning: 8 estimate(s) stored with quality flags left out" in result.stderr


def test_a_database_of_only_flagged_estimates_is_one_line(tmp_path):
    db = _fleet_db(tmp_path, scatter=0.01, stderr=0.002, robots=1, days=3, flagged_days=(0, 1, 2))
    result = _drift(db)
    assert result.exit_code == 1 and result.stderr.count("\n") == 1
    assert "no estimates drift can use: 3 flagged by the quality checks" in result.stderr
