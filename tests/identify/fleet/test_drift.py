"""The CUSUM's limits against Monte Carlo, and the drift analysis on fabricated series."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.identify.fleet import _cusum as cusum
from smcid.identify.fleet._drift import analyse_drift
from smcid.identify.fleet._store import AxisRow, FleetStore, LogRecord


def test_cusum_limit_keeps_the_false_alarm_probability_below_target():
    assert cusum.false_alarm_probability() <= cusum.FALSE_ALARM_TARGET
    # h is the smallest quarter step that does: a quarter less would not.
    assert cusum.false_alarm_probability(h=cusum.H - 0.25) > cusum.FALSE_ALARM_TARGET
    # One estimate alone can never raise an alarm.
    assert cusum.Z_CLIP - cusum.K < cusum.H


def test_markov_chain_alarm_probability_matches_monte_carlo():
    rng = np.random.default_rng(5)
    h, n, baseline, trials = 2.5, 30, 20, 4000
    variance = cusum.baseline_variance(baseline)
    alarms = 0
    for _ in range(trials):
        mu0 = np.median(rng.standard_normal(baseline))
        z = (rng.standard_normal(n) + 0.5 - mu0) / np.sqrt(1 + variance)
        alarms += cusum.cusum(z, h=h).alarm is not None
    shifts = np.full(n, 0.5)
    predicted = cusum.alarm_probability(shifts, h=h, baseline_variance=variance)[-1]
    assert alarms / trials == pytest.approx(predicted, abs=4 * np.sqrt(predicted / trials))


def test_cusum_onset_is_the_first_estimate_of_a_step():
    z = np.r_[np.zeros(10), np.full(5, 5.0)]
    result = cusum.cusum(z)
    assert (result.onset, result.alarm, result.direction) == (10, 11, 1)
    assert cusum.cusum(-z).direction == -1


def _record(robot, day, values, stderr=0.002):
    axis = AxisRow(
        axis="axis1",
        method="idim",
        k=1.0,
        values=values,
        stderrs={p: stderr * abs(v) + 1e-4 for p, v in values.items()},
        fit_percent=95.0,
        units={"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"},
        warnings=(),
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


@pytest.fixture
def drift_db(tmp_path):
    """Six robots over 30 days; r005's Fc steps +8 % at day 24; 1 % day-to-day scatter."""
    rng = np.random.default_rng(0)
    records = []
    for r in range(6):
        for day in range(30):
            noise = 1 + 0.01 * rng.standard_normal(4)
            fc = 2.0 * (1.08 if (r == 5 and day >= 24) else 1.0)
            values = {"J": 0.4 * noise[0], "B": 0.6 * noise[1], "Fc": fc * noise[2]}
            values["offset"] = 0.05 + 0.001 * rng.standard_normal()
            records.append(_record(f"r{r:03d}", day, values))
    db = tmp_path / "fleet.sqlite"
    with FleetStore(db) as store:
        store.write_batch(records, version="test")
    return db


def test_drift_flags_the_step_with_its_onset_and_size(drift_db):
    with FleetStore(drift_db, readonly=True) as store:
        report = analyse_drift(store.series_rows())
    [alarm] = report.alarms
    assert (alarm.robot, alarm.parameter, alarm.direction) == ("r005", "Fc", "increase")
    assert alarm.onset.startswith("2025-01-25")
    assert alarm.size_percent == pytest.approx(8.0, abs=3.0)
    # The fleet scatter explains the 1 % the standard errors (0.2 %) do not.
    fc = next(s for s in report.scatter if s.parameter == "Fc")
    assert fc.tau == pytest.approx(0.01, rel=0.3)


def test_drift_command_writes_json_and_report(drift_db, tmp_path):
    html, out = tmp_path / "fleet.html", tmp_path / "drift.json"
    result = CliRunner().invoke(
        main, ["fleet", "drift", "--db", str(drift_db), "--report", str(html), "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc == json.loads(out.read_text(encoding="utf-8"))
    assert doc["schema"] == "smcid.fleet-drift/1" and len(doc["alarms"]) == 1
    assert "alarm: r005 axis1 Fc increase" in result.stderr
    page = html.read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") == 2 and "<td>r005</td>" in page


def test_drift_on_a_short_history_is_baseline_only(tmp_path):
    db = tmp_path / "short.sqlite"
    with FleetStore(db) as store:
        store.write_batch(
            [_record("r0", d, {"J": 1, "B": 1, "Fc": 1, "offset": 0}) for d in range(5)],
            version="t",
        )
        report = analyse_drift(store.series_rows())
    assert report.alarms == () and report.to_dict()["series"] == {
        "monitored": 0,
        "baseline_only": 4,
        "not_monitorable": 0,
    }


def test_drift_errors_are_one_line(tmp_path):
    result = CliRunner().invoke(main, ["fleet", "drift", "--db", str(tmp_path / "none.sqlite")])
    assert result.exit_code == 1 and "no such file" in result.stderr
    empty = tmp_path / "empty.sqlite"
    FleetStore(empty).close()
    result = CliRunner().invoke(main, ["fleet", "drift", "--db", str(empty)])
    assert result.exit_code == 1 and "holds no identified logs" in result.stderr
    with pytest.raises(DataError, match="baseline_logs=3 must be >= 5"):
        analyse_drift([], baseline_logs=3)
