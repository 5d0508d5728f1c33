"""Torque steps from rest, one direction per run (a common drive test): the warnings speak of
this log (a two-level input is a step, not clipping; an open loop has no loop bias; a negative
lumped constant is the offset, not reversed wiring), the check passes where the model holds,
and J and B come out within 2 % (the tests' integrator, conftest.py: stiction, Stribeck
friction, an offset, a 1e-4 rad encoder, drive noise; through the CLI from a CSV)."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main

J, B, FC, FS, VS = 0.05, 0.1, 0.3, 0.45, 0.05
SEEDS = range(3)
N = 6000
STEP = (500, 3000)  # on at 0.5 s, off at 3 s: the axis coasts to rest


def step_log(sim, sign, seed, *, offset, level=1.0):
    t = np.arange(N)
    u = np.where((t >= STEP[0]) & (t < STEP[1]), sign * level, 0.0)
    return sim.simulate_axis(
        u, J=J, B=B, Fc=FC, Fs=FS, vs=VS, offset=offset, quantum=1e-4, noise_rad=2e-5,
        drive_noise=0.01, seed=seed,
    )  # fmt: skip


def identify_csv(tmp_path, log, *extra):
    path = tmp_path / "step.csv"
    rows = np.column_stack([log.time_s, log.u, log.q])
    np.savetxt(path, rows, delimiter=",", header="time_s,u,q", comments="", fmt="%.10g")
    out = tmp_path / "model.json"
    args = ["identify", str(path), "--input-col", "u", "--output-col", "q", "-o", str(out)]
    result = CliRunner().invoke(main, [*args, "--input-unit", "A", "--output-unit", "rad", *extra])
    axis = json.loads(out.read_text())["axes"][0] if out.exists() else None
    return result, axis


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("offset", [0.05, 0.4])
def test_torque_steps_from_rest_are_identified_without_false_flags(sim, tmp_path, sign, offset):
    """Both directions, an offset below and above the Coulomb level (the lumped constant
    ``Fc - offset`` of the negative runs is then negative): exit 0 with J and B within 2 %,
    the lumped constant within 5 %, and no clipping, wiring or closed-loop flag."""
    for seed in SEEDS:
        result, axis = identify_csv(tmp_path, step_log(sim, sign, seed, offset=offset))
        assert result.exit_code == 0, result.output
        assert abs(axis["J"] / J - 1) < 0.02 and abs(axis["B"] / B - 1) < 0.02, axis
        assert axis["Fc"] == pytest.approx(FC + sign * offset, rel=0.05, abs=0.005)
        text = result.output + " ".join(axis["warnings"])
        for flag in ("clipped", "wired in reverse", "not physical", "closed loop", "loop bias"):
            assert flag not in text, (flag, text)
        assert axis["diagnostics"]["loop"]["loop"] == "open"
        assert axis["diagnostics"]["velocity_sign"] == int(sign)
        (note,) = [w for w in axis["warnings"] if "velocity keeps one sign" in w]
        assert ("Fc = Fc + offset" if sign > 0 else "Fc = Fc - offset") in note
        # The lumped constant is no negligible friction: it is 30-70 % of the drive force.
        assert axis["diagnostics"]["sensitivity"]["friction_negligible"] is False


def test_a_clipped_input_is_still_called_clipped(sim, tmp_path):
    """A varying input flattened at its limit (not steps) keeps its clipping warning."""
    rng = np.random.default_rng(0)
    u = np.clip(sim.band_noise(N, 20.0, rms=1.0, rng=rng) + 0.8, -np.inf, 1.5)
    log = sim.simulate_axis(u, J=J, B=B, quantum=1e-4, seed=0)
    result, _ = identify_csv(tmp_path, log, "--no-friction")
    assert "looks clipped" in result.output and "maximum 1.5" in result.output
