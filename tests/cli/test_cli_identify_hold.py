"""`smcid identify` on a closed-loop hold: a PD loop holds the axis, the TSP is added at the
drive input, the encoder quantizes and the reading is noisy. The velocity dithers about zero
all the time, so nearly every row is near zero velocity: a frictionless axis must pass (J, B
right, nothing holds it), an axis with even a little Coulomb friction must fail (exit 3): the
dither turns its friction into viscous damping and B comes out too high."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify._tolerance import RESOLUTION
from smcid.sigcomp._signals import oatsp
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis_batch

J, B, FS = 0.02, 0.2, 1000.0
SEEDS = 20


def _hold_logs(tmp_path, *, Fc, seeds):
    """CSV logs of the hold, one per seed (the seeds draw the encoder noise)."""
    plant = AxisPlant(J=J, B=B, Fc=Fc, Fs=1.3 * Fc)
    loop = PositionLoop.for_bandwidth(AxisPlant(J=J, B=B), 10.0, derivative_cutoff_hz=200.0)
    tsp = oatsp(4096, 1024, amplitude=1.0, periods=4, warmup=1)
    runs = simulate_axis_batch(
        plant, tsp.waveform(), loop=loop, encoder_step=1e-5, noise_std=1e-5, seeds=seeds
    )
    paths = []
    for i, seed in enumerate(seeds):
        run = runs.run(i)
        path = tmp_path / f"hold{seed}.csv"
        table = np.column_stack([np.arange(run.u.size) / FS, run.u, run.q_meas])
        np.savetxt(path, table, delimiter=",", header="time_s,u,q", comments="", fmt="%.17g")
        paths.append(path)
    return paths


def _identify(path):
    res = CliRunner().invoke(
        main, ["identify", str(path), "--input-col", "u", "--output-col", "q"],
        catch_exceptions=False,
    )  # fmt: skip
    return res, json.loads(res.stdout)["axes"][0]


def _total(axis, name):
    """The total standard error, at least half the method's resolution: the model error
    comes from significant moves only, so on a clean hold the interval can be narrower than
    the method resolves (an error below RESOLUTION counts as within 2 sigma)."""
    model_error = axis["diagnostics"]["sensitivity"]["model_error"][name]
    total = float(np.hypot(axis[f"{name}_stderr"], model_error))
    return max(total, 0.5 * RESOLUTION * abs(axis[name]))


def test_a_frictionless_hold_passes_with_j_and_b_in_their_intervals(tmp_path):
    within_2 = 0
    for path in _hold_logs(tmp_path, Fc=0.0, seeds=range(SEEDS)):
        res, axis = _identify(path)
        assert res.exit_code == 0, (path.name, res.stderr)
        assert axis["diagnostics"]["rest_check"]["friction_negligible"] is True
        assert not axis["diagnostics"]["rest_check"]["failed"]
        errors = [abs(axis[n] - truth) / _total(axis, n) for n, truth in (("J", J), ("B", B))]
        assert max(errors) <= 3.0, (path.name, errors)
        within_2 += max(errors) <= 2.0
        assert abs(axis["J"] / J - 1) < 0.01 and abs(axis["B"] / B - 1) < 0.01
    assert within_2 >= 0.9 * SEEDS  # the 95 % intervals


@pytest.mark.parametrize("Fc", [5e-4, 2e-3])
def test_a_hold_against_a_little_coulomb_friction_fails(tmp_path, Fc):
    """Fc at 0.7 % and 3 % of the filtered drive force: B comes out 0.5 % and 3 % high."""
    for path in _hold_logs(tmp_path, Fc=Fc, seeds=range(4)):
        res, axis = _identify(path)
        assert res.exit_code == 3, (path.name, axis["B"] / B - 1)
        assert axis["diagnostics"]["sensitivity"]["friction_negligible"] is False
        assert "the axis sticks" in res.stderr or "sensitivity check failed" in res.stderr
