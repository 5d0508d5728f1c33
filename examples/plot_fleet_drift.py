"""
A fleet over days: the axis whose friction drifts
=================================================

Three robots of one model each log a routine closed-loop move of their first axis once a day.
One robot's Coulomb friction rises by 30 % from day 8 to day 16 (lubrication ageing); every
robot's friction also scatters by 0.5 % from day to day (temperature). The truths come from
:class:`smcid.identify.fleet.SyntheticFleet` with one :class:`~smcid.identify.fleet.Drift`; each
daily log is simulated with the public simulator (a PD loop, stick-slip friction, a 16-bit
encoder) and written as a CSV with a manifest and a fleet.json (docs/formats.md), as a plant's
logger would leave them.

:func:`smcid.identify.fleet.identify_fleet` identifies every log by IDIM into the SQLite
database (:class:`~smcid.identify.fleet.FleetStore`), and
:func:`smcid.identify.fleet.analyse_drift` follows J, B, Fc and the offset of every robot
against its own baseline with a CUSUM scaled by each estimate's standard error and the fleet's
day-to-day scatter (docs/fleet.md §3). The example uses a 6-log baseline to stay short; the
detector's false-alarm limits are derived for the default 20.
"""

import json
import tempfile
from datetime import UTC, datetime, timedelta
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from smcid.identify import fleet
from smcid.smc_design import plant

DAYS, FS_HZ, SECONDS = 16, 1000.0, 6.0
drift = fleet.Drift("r002", "axis1", "Fc", "ramp", start_day=8, size=0.30, end_day=16)
robots = fleet.SyntheticFleet(n_robots=3, seed=4, drifts=(drift,))
first_day = datetime(2025, 3, 3, 6, 0, tzinfo=UTC)


def daily_log(spec, rng):
    """(time_s, u in V, q in rad) of one day's moves of the axis spec in its PD loop."""
    t = np.arange(round(FS_HZ * SECONDS)) / FS_HZ
    freqs = (0.3, 0.7, 1.3)
    amplitudes = 0.25 * np.diff(spec.range_rad)[0] / np.arange(1, 4) ** 1.5  # rad
    phases = rng.uniform(0, 2 * np.pi, 3)
    q_ref = sum(
        a * (np.sin(2 * np.pi * f * t + p) - np.sin(p))
        for a, f, p in zip(amplitudes, freqs, phases, strict=True)
    )
    axis = plant.AxisPlant(
        J=spec.J, B=spec.B, k=spec.k, Fc=spec.Fc, offset=spec.offset, joint_range=spec.range_rad
    )
    wn = 2 * np.pi * 4.0  # the loop's natural frequency, rad/s
    loop = plant.PositionLoop(kp=spec.J * wn**2 / spec.k, kd=2 * 0.7 * spec.J * wn / spec.k)
    run = plant.simulate_axis(
        axis,
        0.05 * rng.standard_normal(t.size),  # a small drive dither, V
        fs_hz=FS_HZ,
        loop=loop,
        q_ref=q_ref,
        dq_ref=np.gradient(q_ref, t),
        encoder_step=2 * np.pi / 2**16,
        seed=int(rng.integers(2**31)),
    )
    return run.t_s, run.u, run.q_meas


with tempfile.TemporaryDirectory() as folder:
    root = Path(folder)
    rows = ["path,robot,recorded_at"]
    for robot in robots.robot_names():
        for day in range(DAYS):
            spec = robots.truth(robot, day)[0]  # axis1 on that day
            rng = np.random.default_rng([4, int(robot[1:]), day])
            name = f"{robot}/day{day:02d}.csv"
            (root / robot).mkdir(exist_ok=True)
            table = np.column_stack(daily_log(spec, rng))
            np.savetxt(root / name, table, delimiter=",", header="time_s,u,q", comments="")
            when = first_day + timedelta(days=day, minutes=int(robot[1:]))
            rows.append(f"{name},{robot},{when.isoformat()}")
    (root / "manifest.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    config = {
        "schema": "smcid.fleet/1",
        "models": {
            robots.model: {
                "time_col": "time_s",
                "input_unit": "V",
                "output_unit": "rad",
                "method": "idim",
                "axes": [{"name": "axis1", "input_col": "u", "output_col": "q", "gain": 10.0}],
            }
        },
        "default_model": robots.model,
    }
    (root / "fleet.json").write_text(json.dumps(config, indent=1), encoding="utf-8")

    tasks = fleet.plan(
        fleet.read_manifest(root / "manifest.csv"), fleet.load_fleet_config(root / "fleet.json")
    )
    with fleet.FleetStore(root / "fleet.sqlite") as store:
        summary = fleet.identify_fleet(tasks, store)
        rows = store.series_rows()
print(f"{len(tasks)} logs identified, {sum(r['flags'] != '[]' for r in rows)} flagged")

report = fleet.analyse_drift(rows, baseline_logs=6)
# An alarm's size is the mean change from its onset to the alarm, in % of the baseline
# (docs/fleet.md §3): the ramp had reached a few % of its 30 % when the detector flagged it.
for alarm in report.alarms:
    print(
        f"ALARM {alarm.robot} {alarm.axis} {alarm.parameter} {alarm.direction}: onset"
        f" {alarm.onset[:10]}, flagged {alarm.alarm_at[:10]}, size {alarm.size_percent:+.1f} %"
    )
alarmed = {(a.robot, a.parameter) for a in report.alarms}
print("no alarm on the robots without drift:", not any(r != "r002" for r, _ in alarmed))

fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
for robot in robots.robot_names():
    own = [r for r in rows if r["robot"] == robot]
    days = [(r["recorded_at_s"] - own[0]["recorded_at_s"]) / 86400 for r in own]
    ax.errorbar(
        days,
        [r["Fc"] for r in own],
        yerr=[r["Fc_stderr"] for r in own],
        marker="o",
        ms=3,
        capsize=2,
        label=robot,
    )
for alarm in report.alarms:
    when = datetime.fromisoformat(alarm.alarm_at) - first_day
    ax.axvline(when.total_seconds() / 86400, color="r", ls=":", label=f"alarm {alarm.robot}")
ax.axvspan(drift.start_day, drift.end_day, color="0.9", label="r002: true +30 % ramp")
ax.set(xlabel="day", ylabel="Fc of axis1 (N·m)", title="identified Coulomb friction per day")
ax.legend(fontsize=8, ncols=2)
plt.show()
