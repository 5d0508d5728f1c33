"""The torque-mode axis (B/J = 2 1/s): c = 15 with the term in s, against the best c < B/J."""

from dataclasses import replace

import numpy as np
import pytest

from smcid._common.errors import DesignInfeasibleError
from smcid.smc_design.control._smc import SlidingModeController, claimed_band
from smcid.smc_design.design._existence import ROUNDING_GUARD, existence_terms
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.evaluation._metrics import existence_violation_fraction
from smcid.smc_design.workflows._torque_axis import (
    FAST_SLOPE,
    TorqueAxis,
    design_torque_axis,
    draw_axes,
    simulate_axis,
    torque_axis_example,
)

AXIS = TorqueAxis()


@pytest.fixture(scope="module")
def fast():
    return design_torque_axis(AXIS, c=FAST_SLOPE, s_gain="auto")


@pytest.fixture(scope="module")
def rows():
    return {(r.label.startswith("c = 15"), r.law): r for r in torque_axis_example(AXIS)}


def test_c_15_is_infeasible_without_the_term_in_s_and_names_the_numbers():
    with pytest.raises(DesignInfeasibleError) as info:
        design_torque_axis(AXIS, c=FAST_SLOPE, s_gain=0.0)
    message = str(info.value)
    assert "torque: c < B/J fails: c=15 >= B/J=1.88" in message and "would need K=0.76" in message


def test_the_term_in_s_is_the_smallest_k_with_the_margin(fast):
    g = fast.axes[0]
    (_, j_max), (b_min, _) = g.J_design_range, g.B_range
    assert b_min / j_max == pytest.approx(2.0 * 0.97 / 1.03)  # B/J = 2 with the 3σ box
    assert g.s_gain == pytest.approx((15.0 * j_max / 0.9 * ROUNDING_GUARD - b_min) / g.k)
    assert g.margins["c_all"] == pytest.approx(0.1) and g.margins["c_all"] >= 0.1
    row = next(r for r in g.inequalities() if r.term == "c")
    assert row.inequality == "c < (B + k K)/J" and row.bound == pytest.approx(15.0 / 0.9)


def _grid(g, n_e=11, n_de=21):
    (j_lo, j_hi), (b_lo, b_hi) = g.J_design_range, g.B_range
    dqd_max, ddqd_max = g.band_rates.dqd_max, g.band_rates.ddqd_max
    phi = g.boundary_layer.phi
    grid = np.meshgrid(
        np.linspace(j_lo, j_hi, 5),
        np.linspace(b_lo, b_hi, 5),
        np.linspace(-5 * phi / g.c, 5 * phi / g.c, n_e),
        np.linspace(-5 * phi, 5 * phi, n_de),
        np.linspace(-dqd_max, dqd_max, 5),
        np.linspace(-ddqd_max, ddqd_max, 5),
        np.linspace(g.F_min, g.F_max, 5),
        indexing="ij",
    )
    return (x.ravel() for x in grid)


def test_eq15_with_k_holds_term_by_term_on_a_dense_grid_and_fails_without_k(fast):
    g = fast.axes[0]
    J, B, e, de, dqd, ddqd, F = _grid(g)
    s = g.c * e + de
    outside = np.abs(s) > g.sampled_band
    assert outside.sum() > 200_000
    terms = existence_terms(g, J=J, B=B, e=e, de=de, dqd=dqd, ddqd=ddqd, F=F)
    for name, term in terms.items():
        assert np.all(term[outside] <= 1e-12), name
    assert np.all(terms.total()[outside] < 0)
    # the same gains without K: the s² term (c J - B) s² is positive everywhere off the line
    without = existence_terms(replace(g, s_gain=0.0), J=J, B=B, e=e, de=de, dqd=dqd, ddqd=ddqd, F=F)
    assert np.count_nonzero(without.c[outside] > 0) == outside.sum()
    # and the other terms' margins do not make up for it everywhere: s·ṡ >= 0 on some states
    assert np.count_nonzero(without.total()[outside] >= 0) > 1000


def test_the_layer_law_meets_the_condition_outside_its_layer_for_any_estimate(fast):
    """J s ṡ from the dynamics under the controller itself, w anywhere in its clamp."""
    g = fast.axes[0]
    J, B, e, de, dqd, ddqd, F = _grid(g, n_e=9, n_de=17)
    estimate = g.load_estimate
    for w in (estimate.w_min, 0.5 * (estimate.w_min + estimate.w_max), estimate.w_max):
        design = GainDesign(axes=(replace(g, load_estimate=replace(estimate, w0=w)),), margin=0.1)
        law = SlidingModeController(design, hierarchy=False)
        law.reset(e.size)
        col = lambda x: x[:, None]  # noqa: E731 - one axis as a column
        u = law(0.0, col(e), col(de + dqd), col(0 * e), col(dqd), col(ddqd))[:, 0]
        s = g.c * e + de
        ddq = (g.k * u - B * (de + dqd) - F) / J
        s_sdot = s * (g.c * de + ddq - ddqd)
        outside = np.abs(s) >= g.existence_band
        assert outside.sum() > 100_000
        assert np.all(s_sdot[outside] < 0), f"w={w}"


def test_closed_loop_on_the_drawn_axes_has_no_violation_outside_the_band(fast):
    draws = draw_axes(AXIS, 20, seed=16)
    runs = simulate_axis(AXIS, SlidingModeController(fast), draws, e0_rad=0.01)
    g = fast.axes[0]
    s = g.c * runs.error + (runs.dq - AXIS.reference(runs.t_s)[1])
    fractions = existence_violation_fraction(s, claimed_band(fast, "smc") * len(s))
    assert np.all(fractions == 0.0)
    assert np.max(np.abs(s[:, 0])) > 5 * g.existence_band  # the start is outside: not vacuous


def test_c_15_tracks_10x_better_than_the_best_slope_the_relay_law_allowed(rows):
    """The acceptance figure: against the best c < B/J design under the law it had (Eq. 13-14)."""
    fast, slow_relay = rows[True, "smc"], rows[False, "smc-plain"]
    assert slow_relay.c == pytest.approx(AXIS.best_slow_slope()) and slow_relay.s_gain == 0
    assert fast.max_error_median <= 0.1 * slow_relay.max_error_median
    assert fast.max_error_max <= 0.1 * slow_relay.max_error_max
    assert fast.tv_rest_max <= 0.1 and fast.sign_changes_max <= 2


def test_like_for_like_the_slope_sets_the_recovery_and_not_the_tracking(rows):
    """Same (recommended) law for both slopes: c = 15 recovers c-times faster from an offset,
    while the move's tracking error, set by the load estimate, is about the same."""
    fast, slow = rows[True, "smc"], rows[False, "smc"]
    ratio = slow.c / fast.c
    assert fast.recovery_s_median <= 1.2 * ratio * slow.recovery_s_median
    assert fast.recovery_s_median >= 0.8 * ratio * slow.recovery_s_median
    assert 0.5 * slow.max_error_median <= fast.max_error_median <= slow.max_error_median
    assert fast.end_error_max < slow.end_error_max
