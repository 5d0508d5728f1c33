"""The sensitivity check fails only what matters: on logs simulated in the model class (open
and closed loop, clean, noisy, quantized) the defaults exit 0 in >= 95 % of the seeds where
every estimate is within its tolerance (and where one is not, its interval holds the truth:
the noise's error, which no check of the model sees), and exit 3 in >= 95 % of the seeds of a
model error: a drive delay of 2 samples, a friction term left out. (The wrong input timing,
a half-sample shift, is the delay check's, smcid.identify._delay: it estimates 0.47 samples
there, below the half sample that check requires.)
40 seeds per case (the slow test; 3 in the fast one).

Open-loop logs come from the identify tests' exact-ZOH simulator (tests/identify/conftest.py),
closed-loop ones from this folder's fine-step one; both are independent of smcid's kernels.
"""

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._quality import quality_failures

SEEDS = 40
COULOMB = dict(J=0.05, Fv_pos=0.5, Fv_neg=0.5, Fc_pos=1.0, Fc_neg=1.0, offset=0.2)
OPEN = dict(J=0.5, B=10.0, Fc=1.0, offset=0.0)


def _open_log(sim, seed, truth=OPEN, **kw):
    rng = np.random.default_rng(seed)
    u = sim.band_noise(20_000, 2.0, rms=10.0, rng=rng)
    run = sim.simulate_axis(u, J=truth["J"], B=truth["B"], Fc=truth["Fc"], seed=seed, **kw)
    return sim.axis_log(run.u, run.q, "position"), truth


def _closed_log(friction_sim, seed, **kw):
    run = friction_sim.friction_log(COULOMB, seed=seed, seconds=20.0, reference_rad=0.5, **kw)
    truth = dict(J=COULOMB["J"], B=COULOMB["Fv_pos"], Fc=COULOMB["Fc_pos"],
                 offset=COULOMB["offset"])  # fmt: skip
    return friction_sim.as_log(run), truth


#: case -> (log maker, identify options, whether the case is a model error).
CASES = {
    "open-clean": (lambda s, f, seed: _open_log(s, seed), {}, False),
    "open-noisy-quantized": (
        lambda s, f, seed: _open_log(s, seed, quantum=1e-4, noise_rad=2e-5, drive_noise=0.3),
        {},
        False,
    ),
    "closed-clean": (
        lambda s, f, seed: _closed_log(f, seed, snr_db=80, quantum=0, noise=0),
        {},
        False,
    ),
    "closed-noisy-quantized": (lambda s, f, seed: _closed_log(f, seed), {}, False),
    "closed-2-sample-delay": (
        lambda s, f, seed: _closed_log(f, seed, delay_samples=2, snr_db=60),
        {},
        True,
    ),
    "friction-left-out": (lambda s, f, seed: _closed_log(f, seed), {"friction": "none"}, True),
}


def _within_tolerance(model, truth, log):
    force_rms = float(np.sqrt(np.mean(log.u**2)))
    checks = [abs(model.J / truth["J"] - 1) <= 0.01, abs(model.B / truth["B"] - 1) <= 0.01]
    if model.friction_family != "none":
        checks.append(abs(model.Fc - truth["Fc"]) <= 0.01 * force_rms)
        checks.append(abs(model.offset - truth["offset"]) <= 0.01 * force_rms)
    return all(checks)


def _covered(model, truth):
    """J and B within 3 of their total standard errors: an error the interval explains."""
    return all(
        abs(getattr(model, name) - truth[name]) <= 3.0 * model.total_stderr(name)
        for name in ("J", "B")
    )


def _outcomes(sim, friction_sim, case, seeds):
    make, options, _ = CASES[case]
    rows = []
    for seed in range(seeds):
        log, truth = make(sim, friction_sim, seed)
        model = identify_axis(log, **options)
        within = _within_tolerance(model, truth, log)
        rows.append((within, bool(quality_failures(model)), _covered(model, truth)))
    return rows


def _check(rows, case):
    good = [failed for within, failed, _ in rows if within]
    assert sum(not f for f in good) >= 0.95 * len(good), (case, rows)
    if CASES[case][2]:
        # A model error: most seeds are out of tolerance, and they fail the check.
        bad = [failed for within, failed, _ in rows if not within]
        assert len(bad) >= 0.9 * len(rows), (case, rows)
        assert sum(bad) >= 0.95 * len(bad), (case, rows)
    else:
        # In the model class an estimate out of tolerance is mostly the noise's, which no
        # check of the model sees: its interval holds the truth, but for at most 5 % of the
        # seeds (measured: 3 of 160, J 1.1-1.4 % off beyond 3 total standard errors).
        missed = [within or failed or covered for within, failed, covered in rows]
        assert sum(not m for m in missed) <= max(1, 0.05 * len(rows)), (case, rows)


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_exit_3_only_where_an_estimate_is_out_of_tolerance_in_40_seeds(sim, friction_sim, case):
    _check(_outcomes(sim, friction_sim, case, SEEDS), case)


@pytest.mark.parametrize("case", list(CASES))
def test_exit_3_only_where_an_estimate_is_out_of_tolerance(sim, friction_sim, case):
    _check(_outcomes(sim, friction_sim, case, 3), case)
