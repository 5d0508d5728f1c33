"""A machine of one's own through the CLI: identify, merge, design --plant, validate --plant.

Two axes, one rotary (an arm) and one linear (a slide), each with stick-slip friction and a
load range, are logged in closed loop (their position loop tracking strokes, a band-limited
test signal at the drive input, a quantized encoder), identified with ``smcid identify``,
combined into one model.json (the two identify outputs' axes in one file, as a merge writes
it), described in plant.json (friction and process load in the F range, the load range in J),
designed with ``--plant`` and validated on the plant with a Monte Carlo.
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis
from smcid.smc_design.plant._trajectory import quintic_profile

FS_HZ = 1000.0
#: name: (the true axis, stroke (rad, m), encoder step (rad, m), drive gain k, unit)
MACHINE = {
    "arm": (AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.3, Fs=0.4), 0.8, 1e-5, "rad"),
    "slide": (AxisPlant(J=4.0, B=40.0, k=20.0, Fc=5.0, Fs=6.0, linear=True), 0.3, 1e-6, "m"),
}
#: The plant: F holds the breakaway friction and a process load; J the load range.
PLANT = {
    "schema": "smcid.plant/1",
    "axes": [
        {"name": "arm", "linear": False, "F_min": -0.6, "F_max": 0.6, "qd_max": 2.0,
         "qdd_max": 10.0, "u_max": 10.0, "range": [-1.5, 1.5], "force_unit": "N*m",
         "J_range": [0.05, 0.08]},
        {"name": "slide", "linear": True, "F_min": -9.0, "F_max": 9.0, "qd_max": 0.4,
         "qdd_max": 2.0, "u_max": 10.0, "range": [0.0, 0.5], "force_unit": "N",
         "J_range": [4.0, 7.0]},
    ],
}  # fmt: skip


def _run(*args):
    return CliRunner().invoke(main, [*map(str, args)])


def _log(name, folder):
    """A 30 s closed-loop log of one axis: strokes, a test signal at the drive, an encoder."""
    plant, stroke, step, _ = MACHINE[name]
    n = 30_000
    t = np.arange(n) / FS_HZ
    tau = np.mod(t, 3.0)
    s1, v1, _ = quintic_profile(tau - 0.2, 1.2)
    s2, v2, _ = quintic_profile(tau - 1.7, 1.2)
    kernel = np.exp(-np.arange(40) / 8.0)
    test = 3.0 * np.convolve(np.random.default_rng(7).standard_normal(n), kernel / kernel.sum(),
                             mode="same")  # fmt: skip
    run = simulate_axis(
        plant, test, loop=PositionLoop.for_bandwidth(plant, 5.0), q_ref=stroke * (s1 - s2),
        dq_ref=stroke * (v1 - v2), encoder_step=step, noise_std=0.5 * step, seed=1,
        u_limit=10.0, q0=0.05 if plant.linear else 0.0,
    )  # fmt: skip
    columns = run.log_columns()
    rows = [f"{a:.3f},{b:.9g},{c:.10g}" for a, b, c in zip(*columns.values(), strict=True)]
    path = folder / f"{name}.csv"
    path.write_text("time_s,u,q\n" + "\n".join(rows) + "\n")
    return path


@pytest.mark.slow
def test_own_two_axis_machine_identified_designed_and_validated(tmp_path):
    axes = []
    for name, (plant, _, _, unit) in MACHINE.items():
        out = tmp_path / f"{name}.json"
        result = _run(
            "identify", _log(name, tmp_path), "--input-col", "u", "--output-col", "q",
            "--axis", name, "--output-unit", unit, "--gain", plant.k, "--method", "idim",
            "-o", out,
        )  # fmt: skip
        # Stiction (a breakaway Fs > Fc at rest, Coulomb friction while sliding): the rows at
        # rest are excluded, the sliding friction is Coulomb, so the defaults choose that family
        # and the estimates are accurate: no check may flag them (exit 0).
        assert result.exit_code == 0, result.output
        (axis,) = json.loads(out.read_text())["axes"]
        assert axis["friction"]["family"] == "coulomb"
        assert axis["Fc"] == pytest.approx(plant.Fc, rel=0.02)
        assert axis["J"] == pytest.approx(plant.J, rel=0.01)
        assert axis["B"] == pytest.approx(plant.B, rel=0.01)
        axes.append(axis)
    model, plant, gains = (tmp_path / f"{n}.json" for n in ("model", "plant", "gains"))
    model.write_text(json.dumps({"schema": "smcid.model/1", "axes": axes}))
    plant.write_text(json.dumps(PLANT))
    result = _run("design", model, "--plant", plant, "-o", gains)
    assert result.exit_code == 0, result.output
    designed = json.loads(gains.read_text())
    for axis, described in zip(designed["axes"], PLANT["axes"], strict=True):
        assert axis["disturbance_bound"] == {
            "F_min": described["F_min"],
            "F_max": described["F_max"],
        }
        assert axis["design_box"]["J_max"] > described["J_range"][1]  # the load range is held
    out = tmp_path / "val"
    result = _run(
        "validate", gains, "--plant", plant, "--model", model, "--monte-carlo", 20, "--seed", 1,
        "-o", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    report = json.loads((out / "validation.json").read_text())
    assert [c["passed"] for c in report["checks"]] == [True] * 5  # existence and chattering
    assert all(g["n_violations"] == 0 and g["n_states"] > 0 for g in report["existence_grid"])
    by = {(r["controller"], r["disturbance"]): r for r in report["runs"]}
    for kind in ("worst-case", "random-walk"):
        smc, pd = by[("smc", kind)], by[("pd", kind)]
        assert smc["existence_violation_fraction"] == [0.0, 0.0]
        for axis in range(2):
            assert smc["max_error"][axis] < pd["max_error"][axis]
    assert report["monte_carlo"]["n_draws"] == 20
