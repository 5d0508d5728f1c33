"""The standard error of the move between nested least-squares fits
(smcid.identify._sensitivity.nested_move_stderr) against a Monte Carlo of the move itself."""

import numpy as np
import pytest

from smcid.identify._leastsq import least_squares
from smcid.identify._sensitivity import nested_move_stderr

NAMES = ["J", "B", "Fc", "offset"]


def _regressor(sim):
    """The columns q'', q', sign(q'), 1 of a seeded simulated axis whose velocity reverses
    (open loop, band-limited input, Coulomb friction), and the rows near zero velocity."""
    rng = np.random.default_rng(3)
    u = sim.band_noise(6000, 5.0, rms=1.0, rng=rng)
    log = sim.simulate_axis(u, J=0.02, B=0.2, Fc=0.1, offset=0.02, substeps=5, seed=3)
    v = log.v_true
    a = np.gradient(v, 1e-3)
    columns = [a[::5], v[::5], np.sign(v[::5]), np.ones(v[::5].size)]
    slow = np.abs(v[::5]) <= 0.3 * np.std(v)
    return columns, slow


def test_the_move_between_nested_fits_has_the_stderr_of_the_difference(sim):
    columns, slow = _regressor(sim)
    theta = np.array([0.02, 0.2, 0.1, 0.02])
    clean = sum(t * c for t, c in zip(theta, columns, strict=True))
    rng = np.random.default_rng(0)
    moves, predicted, own = [], [], []
    for _ in range(400):
        force = clean + 0.05 * rng.standard_normal(clean.size)
        every = least_squares(columns, force, NAMES, "axis1")
        fast = least_squares([c[~slow] for c in columns], force[~slow], NAMES, "axis1")
        moves.append(fast.theta - every.theta)
        predicted.append([
            nested_move_stderr(
                every.error(n), every.residual_variance, fast.error(n), fast.residual_variance
            )
            for n in NAMES
        ])  # fmt: skip
        own.append(every.stderr)
    spread = np.std(moves, axis=0)
    assert np.mean(predicted, axis=0) == pytest.approx(spread, rel=0.1)
    # The fit's own standard error is not the move's: here it overstates J's by far.
    assert np.mean(own, axis=0)[0] > 1.5 * spread[0]


def test_a_shared_residual_variance_keeps_rows_off_the_model_from_hiding_the_move(sim):
    """Rows that do not obey the model inflate the fit on every row's own residual variance;
    the move's standard error takes the fit without them, so it does not shrink to zero."""
    columns, slow = _regressor(sim)
    theta = np.array([0.02, 0.2, 0.1, 0.02])
    force = sum(t * c for t, c in zip(theta, columns, strict=True))
    force = force + 0.05 * np.random.default_rng(1).standard_normal(force.size)
    force[slow] += 0.5 * np.random.default_rng(2).standard_normal(int(slow.sum()))
    every = least_squares(columns, force, NAMES, "axis1")
    fast = least_squares([c[~slow] for c in columns], force[~slow], NAMES, "axis1")
    for name in NAMES:
        naive = np.sqrt(abs(fast.error(name) ** 2 - every.error(name) ** 2))
        shared = nested_move_stderr(
            every.error(name), every.residual_variance, fast.error(name), fast.residual_variance
        )
        assert shared > 0
        assert shared != pytest.approx(naive, rel=0.1)
