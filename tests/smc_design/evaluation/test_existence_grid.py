"""The discrete existence condition over a state grid: holds for the design, fails without it."""

import dataclasses

import numpy as np
import pytest

from smcid.smc_design.design._gains import Branches, GainDesign
from smcid.smc_design.evaluation._existence_grid import _one_sample, existence_grid
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._axis import AxisPlant
from smcid.smc_design.plant._trajectory import Trajectory, TrajectorySample


def _box(design, factor):
    """Half-widths: ``factor`` times each axis' band in s, the error one sample of that moves."""
    s_max = [factor * a.sampled_band for a in design.axes]
    return [s / a.c for s, a in zip(s_max, design.axes, strict=True)], s_max


def test_the_design_meets_the_discrete_condition_outside_its_band(two_axis):
    _, plant, design = two_axis
    e_max, s_max = _box(design, 20.0)
    checks = existence_grid(design, plant.axes, e_max=e_max, s_max=s_max, n_points=21)
    assert [(c.axis, c.variant) for c in checks] == [
        ("arm", "smc-plain"), ("arm", "smc"), ("slide", "smc-plain"), ("slide", "smc"),
    ]  # fmt: skip
    for check in checks:
        # 21 e x 42 s x (2 J x 2 B x 2 F x 3 x 3 reference corners), all outside the band
        assert check.n_states == 21 * 42 * 72
        assert check.n_violations == 0 and check.worst is None
        assert check.to_dict()["band"] == pytest.approx(design.axis(check.axis).sampled_band)


def test_a_switching_term_below_the_disturbance_fails_it(two_axis):
    _, plant, design = two_axis
    weak = []
    for axis in design.axes:
        half = 0.3 * (axis.F_max - axis.F_min) / axis.k  # M1 inside the envelope: Eq. 15 fails
        center = 0.5 * (axis.F_max + axis.F_min) / axis.k
        pair = Branches(center - half, center + half)
        weak.append(dataclasses.replace(axis, M1L=pair, M1S=pair))
    e_max, s_max = _box(design, 5.0)
    checks = existence_grid(
        GainDesign(tuple(weak), design.margin), plant.axes, e_max=e_max, s_max=s_max,
        n_points=11, variants=("smc-plain",),
    )  # fmt: skip
    for check in checks:
        assert check.n_violations > 0
        worst = check.worst
        assert worst["growth"] >= 1.0 and abs(worst["s"]) > check.band
        assert worst["F"] in (design.axis(check.axis).F_min, design.axis(check.axis).F_max)


def test_one_sample_is_the_exact_held_response(two_axis):
    """The grid's one-sample map against the event-accurate axis loop, on a moving reference."""
    _, _, design = two_axis
    axis = design.axis("slide")
    dqd, ddqd, u = 0.3, -2.0, 1.5

    def sampler(t):
        return TrajectorySample(
            np.array([dqd * t + 0.5 * ddqd * t**2]),
            np.array([dqd + ddqd * t]),
            np.full((1, t.size), ddqd),
        )

    class Held:
        def reset(self, n_batch=None):
            pass

        def __call__(self, t_s, q, dq, qd, dqd_, ddqd_):
            return np.full(np.shape(q), u)

    J, B, F = 4.4, 38.0, 3.0
    run = simulate_axes(
        [[AxisPlant(J=J, B=B, k=axis.k)]], Held(), Trajectory("line", 1e-3, "", sampler),
        names=("slide",), disturbance=lambda *a: np.full((1, 1), F), t_end_s=1e-3,
    )  # fmt: skip
    s1 = axis.c * (run.q[0, 0, 1] - run.qd[0, 1]) + (run.dq[0, 0, 1] - run.dqd[0, 1])
    columns = {k: np.array([v]) for k, v in dict(J=J, B=B, F=F, dqd=dqd, ddqd=ddqd).items()}
    mapped = _one_sample(axis, np.zeros(1), np.zeros(1), np.array([u]), columns)
    assert mapped[0] == pytest.approx(s1, rel=1e-9, abs=1e-14)
