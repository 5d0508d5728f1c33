"""Eq. 15 on the designed gains: every sufficient inequality holds with its margin, on a grid."""

import numpy as np
import pytest

from smcid.smc_design.design._existence import (
    above,
    below,
    existence_terms,
    relative_margin,
    term_bounds,
)


def test_every_inequality_row_has_the_required_margin(scara):
    _, _, design = scara
    rows = design.inequalities()
    assert {r.axis for r in rows} == {"axis1", "axis2", "axis3", "axis4"}
    for row in rows:
        assert row.margin is not None and row.margin >= design.margin, row


def test_eq15_terms_negative_with_margin_on_a_dense_grid(scara):
    """Re-evaluate Eq. 15 term by term (written out here, not via the library)."""
    model, env, design = scara
    m = design.margin
    for ax, g in zip(model.axes, design.axes, strict=True):
        envelope = env.axis(ax.name)
        (j_lo, j_hi), (b_lo, b_hi) = g.J_design_range, g.B_range
        assert g.J_range == pytest.approx((ax.J - 3 * ax.J_stderr, ax.J + 3 * ax.J_stderr))
        true_lo, true_hi = envelope.J_true_range
        assert j_lo == pytest.approx(min(ax.J, true_lo) - 3 * ax.J_stderr)
        assert j_hi == pytest.approx(max(ax.J, true_hi) + 3 * ax.J_stderr)
        assert b_hi == pytest.approx(ax.B + 3 * ax.B_stderr)
        dqd_max = np.max(np.abs(envelope.dqd))
        ddqd_max = np.max(np.abs(envelope.ddqd))
        grid = np.meshgrid(
            np.linspace(j_lo, j_hi, 5),
            np.linspace(b_lo, b_hi, 5),
            np.linspace(-1e-2, 1e-2, 7),  # e
            np.linspace(-0.3, 0.3, 7),  # de
            np.linspace(-dqd_max, dqd_max, 5),
            np.linspace(-ddqd_max, ddqd_max, 5),
            np.linspace(g.F_min, g.F_max, 5),
            indexing="ij",
        )
        J, B, e, de, dqd, ddqd, F = (x.ravel() for x in grid)
        c, k = g.c, g.k
        s = c * e + de
        assert np.all(s * s * (c * J - B) <= -m * s * s * c * J)  # c < B/J with margin
        phi_a = np.where(s * e > 0, g.alpha.pos, g.alpha.neg)
        bound_a = c * (J * c - B)
        assert np.all(s * e * (k * phi_a - bound_a) <= -m * np.abs(s * e * bound_a) + 1e-12)
        phi_b = np.where(s * dqd > 0, g.beta.pos, g.beta.neg)
        assert np.all(s * dqd * (k * phi_b - B) <= -m * np.abs(s * dqd) * B + 1e-12)
        phi_g = np.where(s * ddqd > 0, g.gamma.pos, g.gamma.neg)
        assert np.all(s * ddqd * (k * phi_g - J) <= -m * np.abs(s * ddqd) * J + 1e-12)
        for m1 in (g.M1L, g.M1S):
            phi_f = np.where(s > 0, m1.pos, m1.neg) + np.where(s > 0, g.M2.pos, g.M2.neg) * abs(e)
            bound_f = np.where(s > 0, g.F_min, g.F_max)
            assert np.all(s * (k * phi_f - F) <= -m * np.abs(s * bound_f) + 1e-12)
        terms = existence_terms(g, J=J, B=B, e=e, de=de, dqd=dqd, ddqd=ddqd, F=F)
        assert all(np.all(v <= 1e-12) for _, v in terms.items())
        assert np.all(terms.total() <= 1e-12)


def test_terms_sum_to_j_s_sdot_of_the_closed_loop(scara):
    """Eq. 15 is an identity: its five terms add up to J·s·ṡ of the axis under the law."""
    _, _, design = scara
    g = design.axis("axis3")
    rng = np.random.default_rng(3)
    J, B, F = rng.uniform(2.0, 3.0, 50), rng.uniform(300.0, 500.0, 50), rng.normal(0, 50, 50)
    e, de = rng.normal(0, 1e-3, 50), rng.normal(0, 1e-2, 50)
    dqd, ddqd = rng.normal(0, 0.3, 50), rng.normal(0, 3.0, 50)
    s = g.c * e + de
    branch = {
        "alpha": np.where(s * e > 0, g.alpha.pos, g.alpha.neg),
        "beta": np.where(s * dqd > 0, g.beta.pos, g.beta.neg),
        "gamma": np.where(s * ddqd > 0, g.gamma.pos, g.gamma.neg),
    }
    m1 = np.where(
        s * e > 0, np.where(s > 0, g.M1L.pos, g.M1L.neg), np.where(s > 0, g.M1S.pos, g.M1S.neg)
    )
    phi_f = m1 + np.where(s > 0, g.M2.pos, g.M2.neg) * np.abs(e)
    u = branch["alpha"] * e + phi_f + branch["beta"] * dqd + branch["gamma"] * ddqd
    ddq = (g.k * u - B * (de + dqd) - F) / J  # the axis model of Eq. 6
    s_dot = g.c * de + (ddq - ddqd)
    terms = existence_terms(g, J=J, B=B, e=e, de=de, dqd=dqd, ddqd=ddqd, F=F)
    assert terms.total() == pytest.approx(J * s * s_dot, rel=1e-9, abs=1e-12)
    assert [name for name, _ in terms.items()] == ["c", "alpha", "f", "beta", "gamma"]


def test_term_bounds_are_the_worst_corners_of_the_box():
    """c = 2, k = 4, J in [1, 3], B in [10, 20]: the bounds of Eq. 15, worked by hand."""
    bound = term_bounds(2.0, 4.0, (1.0, 3.0), (10.0, 20.0))
    assert bound.c == pytest.approx(10.0 / 3.0)  # B_min / J_max
    assert bound.alpha == pytest.approx((2.0 * (2.0 - 20.0) / 4.0, 2.0 * (6.0 - 10.0) / 4.0))
    assert bound.beta == pytest.approx((2.5, 5.0)) and bound.gamma == pytest.approx((0.25, 0.75))


def test_placed_values_have_the_margin_relative_to_the_bound():
    for bound in (-4.0, 2.5):
        assert relative_margin(bound, below(bound, 0.1), "<") == pytest.approx(0.1)
        assert relative_margin(bound, above(bound, 0.1), ">") == pytest.approx(0.1)
        assert relative_margin(bound, below(bound, 0.1), "<") >= 0.1  # the rounding guard
    assert relative_margin(2.0, 3.0, "<") == pytest.approx(-0.5)  # a failed inequality
    assert relative_margin(0.0, -1.0, "<") is None  # no relative measure at a zero bound


def test_the_layer_law_meets_the_condition_outside_its_layer_on_a_dense_grid(scara):
    """J·s·ṡ from the dynamics under the controller itself (written out here), every SCARA
    axis, the estimate at both ends and the middle of its clamp: negative wherever |s| >= phi,
    where the law equals Eq. 13-14."""
    from dataclasses import replace

    from smcid.smc_design.control._smc import SlidingModeController
    from smcid.smc_design.design._gains import GainDesign

    _, _, design = scara
    for g in design.axes:
        (j_lo, j_hi), (b_lo, b_hi) = g.J_design_range, g.B_range
        phi, rates, w = g.boundary_layer.phi, g.band_rates, g.load_estimate
        grid = np.meshgrid(
            np.linspace(j_lo, j_hi, 5),
            np.linspace(b_lo, b_hi, 5),
            np.linspace(-5 * phi / g.c, 5 * phi / g.c, 9),  # e
            np.linspace(-5 * phi, 5 * phi, 17),  # de
            np.linspace(-rates.dqd_max, rates.dqd_max, 5),
            np.linspace(-rates.ddqd_max, rates.ddqd_max, 5),
            np.linspace(g.F_min, g.F_max, 5),
            indexing="ij",
        )
        J, B, e, de, dqd, ddqd, F = (x.ravel()[:, None] for x in grid)
        s = (g.c * e + de)[:, 0]
        outside = np.abs(s) >= phi
        assert outside.sum() > 200_000
        plain = SlidingModeController(GainDesign(axes=(g,), margin=0.1), variant="smc-plain",
                                      hierarchy=False)  # fmt: skip
        u_plain = plain(0.0, e, de + dqd, 0 * e, dqd, ddqd)[:, 0]
        for start in (w.w_min, 0.5 * (w.w_min + w.w_max), w.w_max):
            one = GainDesign(axes=(replace(g, load_estimate=replace(w, w0=start)),), margin=0.1)
            u = SlidingModeController(one, hierarchy=False)(0.0, e, de + dqd, 0 * e, dqd, ddqd)
            u = u[:, 0]
            assert np.max(np.abs(u - u_plain)[outside]) <= 1e-12
            ddq = (g.k * u - B[:, 0] * (de + dqd)[:, 0] - F[:, 0]) / J[:, 0]
            s_sdot = s * (g.c * de[:, 0] + ddq - ddqd[:, 0])
            assert np.all(s_sdot[outside] < 0), (g.name, start)
