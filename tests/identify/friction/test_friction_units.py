"""The pieces of the friction families: their fits' meaning, the Stribeck search, the
selection rule, the tolerance, model.json's friction block and the friction plot."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.identify import FrictionCurve, Tolerance, plot_friction
from smcid.identify._friction_families import (
    FamilyFit,
    friction_family,
    physical_violations,
    stribeck_columns,
    stribeck_slope_column,
)
from smcid.identify._friction_selection import Candidate, blocks_for, paired_gain, select
from smcid.identify._idim_rows import near_zero_rows
from smcid.identify._leastsq import least_squares
from smcid.identify._model import load_model, model_from_dict
from smcid.identify._stribeck_fit import nonnegative_rises


def _fit(names, theta, covariance=None):
    """A LeastSquaresFit with these estimates (from an exact least squares)."""
    rng = np.random.default_rng(0)
    columns = [rng.standard_normal(200) for _ in names]
    target = sum(t * c for t, c in zip(theta, columns, strict=True))
    target = target + 1e-3 * rng.standard_normal(200)
    return least_squares(columns, target, names, "a")


def test_the_asymmetric_levels_carry_the_offset():
    fit = _fit(["J", "B", "Fc", "offset", "dB"], [0.1, 2.0, 1.0, 0.25, -0.5])
    family = FamilyFit("asymmetric", fit)
    p = {k: v for k, (v, _) in family.parameters().items()}
    assert p["Fv_pos"] == pytest.approx(1.5, abs=1e-2) and p["Fv_neg"] == pytest.approx(
        2.5, abs=1e-2
    )
    assert p["Fc_pos"] == pytest.approx(1.25, abs=1e-2) and p["Fc_neg"] == pytest.approx(
        0.75, abs=1e-2
    )
    curve = family.curve()
    assert curve.offset == 0.0 and curve.Fc_pos == pytest.approx(p["Fc_pos"])
    # The same force as the Coulomb model's form with its offset, moving and at rest.
    v = np.array([-0.3, -0.01, 0.01, 0.3])
    b, db, fc, off = (fit.value(n) for n in ("B", "dB", "Fc", "offset"))
    expected = b * v + db * np.abs(v) + fc * np.sign(v) + off
    assert curve.force(v) == pytest.approx(expected)
    assert curve.holding_range() == pytest.approx((off - fc, off + fc))
    # The combinations' standard errors come from the covariance (B and dB are independent
    # columns here, so they add in quadrature).
    errors = {k: e for k, (_, e) in family.parameters().items()}
    assert errors["Fv_pos"] == pytest.approx(math.hypot(fit.error("B"), fit.error("dB")), rel=0.1)


def test_a_level_below_zero_moves_into_the_smallest_offset():
    fit = _fit(["J", "B", "Fc", "offset", "dB"], [0.1, 2.0, 0.5, 0.8, 0.0])
    curve = FamilyFit("asymmetric", fit).curve()
    # Fc - offset < 0: the backward level is 0 and the offset takes the rest.
    assert curve.Fc_neg == pytest.approx(0.0, abs=1e-9)
    assert curve.offset == pytest.approx(0.3, abs=1e-2)
    assert curve.holding_range() == pytest.approx((0.3, 1.3), abs=1e-2)


def test_physical_limits_are_reported_not_clipped():
    fit = _fit(["J", "B", "Fc", "offset", "dB"], [0.1, 1.0, 0.5, 0.0, 1.5])
    violations = physical_violations("asymmetric", fit)
    assert violations == ("Fv_neg < 0",)
    with pytest.raises(ValueError, match="the asymmetric fit is not a friction curve: Fv_neg < 0"):
        FamilyFit("asymmetric", fit, violations=violations).curve()


def test_friction_family_names_and_errors():
    assert friction_family(True) == "coulomb" and friction_family(False) == "none"
    assert friction_family("stribeck") == "stribeck"
    with pytest.raises(ValueError, match="friction='lugre' must be one of auto, coulomb"):
        friction_family("lugre")


def test_stribeck_columns_and_their_slope():
    v = np.linspace(-1.0, 1.0, 401)
    pos, neg = stribeck_columns(v, 0.2)
    assert np.all(pos[v <= 0] == 0) and np.all(neg[v >= 0] == 0)
    assert pos[v > 0][0] == pytest.approx(math.exp(-((v[v > 0][0] / 0.2) ** 2)))
    step = 1e-6
    up, down = stribeck_columns(v, 0.2 + step), stribeck_columns(v, 0.2 - step)
    numeric = (0.7 * (up[0] - down[0]) + 0.4 * (up[1] - down[1])) / (2 * step)
    assert stribeck_slope_column(v, 0.2, 0.7, 0.4) == pytest.approx(numeric, abs=1e-6)


def test_a_negative_rise_is_held_at_its_bound():
    rng = np.random.default_rng(1)
    base = rng.standard_normal((300, 2))
    rises = rng.standard_normal((300, 2))
    target = base @ [1.0, 2.0] + rises @ [0.5, -0.8] + 1e-3 * rng.standard_normal(300)
    theta, free = nonnegative_rises(np.column_stack([base, rises]), target)
    assert free.tolist() == [True, False] and theta[3] == 0.0
    assert theta[2] > 0.0


def _candidate(family, sse, **kw):
    return Candidate(family, 4, 1.0, float(np.sqrt(np.mean(sse))), tuple(sse), **kw)


def test_the_rule_takes_a_richer_family_only_when_significant_and_material():
    rng = np.random.default_rng(2)
    simple = 1.0 + 0.1 * rng.random(40)
    # 30 % better in every block: taken.
    better = _candidate("asymmetric", simple * (0.7 + 0.01 * rng.random(40)))
    assert select([_candidate("coulomb", simple), better]).chosen == "asymmetric"
    # 0.5 % better in every block: significant but immaterial.
    slight = _candidate("asymmetric", simple * 0.995)
    assert select([_candidate("coulomb", simple), slight]).chosen == "coulomb"
    # Better on average (by 2 %), from two blocks only: not significant.
    ratios = np.full(40, 1.02)
    ratios[[5, 30]] = 0.2
    noise = _candidate("asymmetric", simple * ratios)
    selection = select([_candidate("coulomb", simple), noise])
    assert selection.chosen == "coulomb"
    judged = selection.candidate("asymmetric")
    assert judged.compared_with == "coulomb" and not judged.taken
    # An ineligible family is recorded but never compared.
    unphysical = _candidate("asymmetric", simple * 0.5, eligible=False, why_not="not physical")
    out = select([_candidate("coulomb", simple), unphysical])
    assert out.chosen == "coulomb" and out.candidate("asymmetric").gain is None
    assert "block cross-validation over 40" in out.to_dict()["rule"]


def test_paired_gain_and_blocks():
    gain, t = paired_gain(np.full(10, 2.0), np.full(10, 1.0))
    assert gain == pytest.approx(0.5) and t == math.inf
    assert blocks_for(40 * 3 * 8, 8) == 40 and blocks_for(100, 8) == 4 and blocks_for(50, 8) == 0


def test_tolerance_parse_and_limits():
    assert Tolerance.parse("0.02") == Tolerance(0.02, 0.02, 0.02, 0.02)
    assert Tolerance.parse("J=0.05, offset=0.1") == Tolerance(J=0.05, offset=0.1)
    tol = Tolerance()
    assert tol.limit("J", -2.0, 10.0) == pytest.approx(0.02)
    assert tol.limit("Fc", 0.001, 10.0) == pytest.approx(0.1)  # of the RMS force
    assert tol.limit("dB", 1.0, 10.0) == math.inf


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("X=0.1", "tolerance entry 'X=0.1' must be NAME=SHARE with NAME one of J, B, Fc, offset"),
        ("J=abc", "tolerance J='abc' is not a number"),
        ("J=2", "tolerance J=2.0 must be in (0, 1), a share"),
        ("0", "tolerance J=0.0 must be in (0, 1), a share"),
    ],
)
def test_tolerance_errors_name_the_entry(text, message):
    with pytest.raises(DataError) as info:
        Tolerance.parse(text)
    assert message in str(info.value)


def test_near_zero_rows_widen_only_around_stops():
    nd = 10
    velocity = np.ones(2000)
    velocity[500:503] = 0.0  # a reversal: three samples
    velocity[1500:1560] = 0.0  # a stop: 60 samples
    rows = near_zero_rows(velocity, 0.1, nd // 2, nd, stop_width=100)
    flagged = np.flatnonzero(rows)
    reversal = flagged[(flagged > 40) & (flagged < 60)]
    assert reversal.tolist() == [50]  # its own cell only
    stop = flagged[flagged > 100]
    assert stop.min() == (1500 - 100) // nd and stop.max() == (1559 + 100) // nd


def _model_dict(friction=None):
    axis = {
        "name": "axis1", "method": "idim", "k": 1.0, "J": 0.05, "J_stderr": 1e-4, "B": 0.5,
        "B_stderr": 1e-3, "Fc": 1.0, "Fc_stderr": 0.01, "offset": 0.1, "offset_stderr": 0.01,
        "delay_s": 0.0, "fit_percent": 95.0, "fs_hz": 1000.0, "n_samples": 1000,
        "units": {"J": "V*s^2/rad", "B": "V*s/rad", "Fc": "V", "offset": "V"}, "warnings": [],
    }  # fmt: skip
    if friction is not None:
        axis["friction"] = friction
    return {"schema": "smcid.model/1", "axes": [axis]}


def test_an_old_model_reads_as_coulomb():
    axis = model_from_dict(_model_dict()).axes[0]
    assert axis.friction is None and axis.friction_family == "coulomb"
    assert axis.friction_curve() == FrictionCurve.coulomb(B=0.5, Fc=1.0, offset=0.1)


def test_a_model_with_a_friction_block_returns_its_curve(tmp_path):
    curve = FrictionCurve(1.1, 0.9, 0.4, 0.6, Fs_pos=1.5, Fs_neg=1.2, vs=0.2)
    block = {"family": "stribeck", "parameters": {}, "curve": curve.to_dict()}
    path = tmp_path / "model.json"
    path.write_text(json.dumps(_model_dict(block)))
    axis = load_model(path).axes[0]
    assert axis.friction_family == "stribeck" and axis.friction_curve() == curve
    assert axis.to_dict()["friction"]["curve"] == curve.to_dict()


@pytest.mark.parametrize(
    ("block", "message"),
    [
        ({"family": "lugre"}, "friction.family"),
        ({"family": "coulomb", "curve": [1, 2]}, "friction.curve"),
        ({"family": "stribeck", "curve": {"Fc_pos": -1.0, "Fc_neg": 1, "Fv_pos": 0, "Fv_neg": 0}},
         "Fc_pos=-1.0 must be finite and >= 0"),
    ],
)  # fmt: skip
def test_a_bad_friction_block_is_refused_naming_it(block, message):
    with pytest.raises(DataError) as info:
        model_from_dict(_model_dict(block))
    assert message in str(info.value)


def test_plot_friction_draws_the_curve_band_and_data(friction_sim):
    import matplotlib

    matplotlib.use("Agg")
    from smcid.identify._estimate import identify_axis

    run = friction_sim.friction_log(friction_sim.truths["asymmetric"], seed=1, seconds=20.0)
    log = friction_sim.as_log(run)
    model = identify_axis(log, friction="asymmetric")
    handle = plot_friction(model, log)
    assert handle.ax.figure is handle.figure
    x, y = handle.curve.get_data()
    assert np.all(np.diff(x) > 0) and y[x > 0].min() > 0 and y[x < 0].max() < 0
    assert handle.data is not None and handle.band is not None
    assert "velocity [rad/s]" in handle.ax.get_xlabel()
    bare = plot_friction(model)
    assert bare.data is None


def test_the_cli_takes_a_family_and_refuses_contradictions(friction_sim, tmp_path):
    run = friction_sim.friction_log(friction_sim.truths["asymmetric"], seed=2, seconds=20.0)
    path = tmp_path / "log.csv"
    rows = [
        "t,u,q",
        *(
            f"{t:.6f},{float(u)!r},{float(q)!r}"
            for t, u, q in zip(run.time_s, run.u, run.q, strict=True)
        ),
    ]
    path.write_text("\n".join(rows) + "\n")
    base = ["identify", str(path), "--time-col", "t", "--input-col", "u", "--output-col", "q"]
    res = CliRunner().invoke(main, [*base, "--friction", "asymmetric"], catch_exceptions=False)
    assert res.exit_code in (0, 3), res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert axis["friction"]["family"] == "asymmetric" and "selection" not in axis["friction"]
    res = CliRunner().invoke(main, [*base, "--friction", "stribeck", "--no-friction"])
    assert res.exit_code == 2
    assert "--no-friction contradicts --friction stribeck: give one" in res.stderr
    res = CliRunner().invoke(main, [*base, "--tolerance", "B=1.5"])
    assert res.exit_code == 2 and "--tolerance: tolerance B=1.5 must be in (0, 1)" in res.stderr
