"""The sensitivity check after the fallback to every row: no false alarm on a resting axis.

A closed-loop log of point-to-point moves with dwells rests over most of its length, so the
default zero-velocity exclusion would drop most rows: identify first fits every row, finds
Coulomb friction significant and then drops the rows near zero velocity. The check must then
refit at a wider threshold, as it does when the rows were dropped from the start; putting the
resting rows back instead (where the axis sticks and obeys no friction curve) moved B by
7-19 % on accurate estimates and failed every such log. The logs come from the fleet's
synthetic robots (stick-slip, PD loop, encoder counts), whose truth is known.
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify.fleet import _synthetic as syn

FS_HZ = 1000.0


def _identify(tmp_path, spec, seed, *extra):
    u, counts = syn.simulate_axis(spec, seconds=20.0, fs_hz=FS_HZ, seed=seed)
    path = tmp_path / f"{spec.name}-{seed}.csv"
    t = np.arange(u.size) / FS_HZ
    np.savetxt(path, np.column_stack([t, u, counts]), delimiter=",", fmt=["%.6f", "%.6g", "%d"],
               header="time_s,u,y", comments="")  # fmt: skip
    out = tmp_path / f"{spec.name}-{seed}.json"
    args = [
        "identify", path, "--input-col", "u", "--output-col", "y", "--gain", spec.k,
        "--output-unit", "counts", "--counts-per-unit", spec.counts_per_rad, "--input-unit", "V",
        "--axis", spec.name, "-o", out, *extra,
    ]  # fmt: skip
    result = CliRunner().invoke(main, [str(a) for a in args])
    model = json.loads(out.read_text())["axes"][0] if out.exists() else None
    return result, model


@pytest.mark.parametrize("index", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_resting_axis_identified_accurately_is_not_flagged(tmp_path, index, seed):
    spec = syn.SyntheticFleet(1).axes[index]
    result, model = _identify(tmp_path, spec, seed)
    assert "are dropped" in result.stderr  # the fallback then the exclusion: the path tested
    assert result.exit_code == 0, result.stderr
    for name in ("J", "B", "Fc"):
        assert model[name] == pytest.approx(getattr(spec, name), rel=0.02), name


def test_the_same_log_without_its_friction_term_is_still_flagged(tmp_path):
    spec = syn.SyntheticFleet(1).axes[1]
    result, _ = _identify(tmp_path, spec, 0, "--friction", "none")
    assert result.exit_code == 3, result.stderr
