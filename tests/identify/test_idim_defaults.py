"""IDIM defaults on seeded simulated logs: within 1 % of the truth, or a failed quality check
(exit 3) with the warning; the widened intervals contain the truth, or it is within the
method's resolution (smcid.identify._estimate with smcid.identify._bandwidth and
smcid.identify._sensitivity)."""

import math

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._idim import identify_idim
from smcid.identify._quality import quality_failures
from smcid.identify._tolerance import RESOLUTION
from smcid.sigcomp._signals import oatsp

SEEDS = 20
J, B = 0.02, 0.2
TSP = oatsp(4096, 1024, fs_hz=1000.0, amplitude=1.0, periods=4, warmup=1)


def _quantized(sim, step):
    """Open loop, a velocity-biased TSP, an encoder of ``step`` rad (noise of 0.2 step under
    it, so that the seeds differ)."""

    def run(seed):
        u = 0.2 * TSP.waveform() + 0.1
        return sim.simulate_axis(u, J=J, B=B, quantum=step, noise_rad=0.2 * step, seed=seed)

    return run


def _closed_loop_tsp(sim):
    """A PD loop (10 Hz) holding the axis, the TSP added at the drive input, 1e-5 rad noise."""

    def run(seed):
        return sim.simulate_axis(
            TSP.waveform(), J=J, B=B, pd_bandwidth_hz=10.0, noise_rad=1e-5, seed=seed
        )

    return run


def _stribeck(sim):
    """A PD loop (15 Hz) tracking a random reference from rest, noise at the drive input,
    Stribeck friction (static 0.5, Coulomb 0.3 over 0.05 rad/s), a 16384-count encoder."""

    def run(seed):
        rng = np.random.default_rng(seed)
        n = 20_000
        ref = sim.band_noise(n, 2.0, rms=1.0, rng=rng) * np.minimum(np.arange(n) / 1e3, 1) ** 2
        u = sim.band_noise(n, 30.0, rms=0.3, rng=rng)
        return sim.simulate_axis(
            u, J=J, B=B, Fc=0.3, Fs=0.5, vs=0.05, pd_bandwidth_hz=15.0, reference=ref,
            quantum=2 * math.pi / 16384, seed=seed,
        )  # fmt: skip

    return run


CASES = {
    "quantized-1e-5": lambda sim: _quantized(sim, 1e-5),
    "quantized-1e-4": lambda sim: _quantized(sim, 1e-4),
    "quantized-1e-3": lambda sim: _quantized(sim, 1e-3),
    "closed-loop-tsp": _closed_loop_tsp,
    "stribeck": _stribeck,
}


@pytest.fixture(scope="module")
def outcomes(sim):
    """Per case and seed: relative errors of J and B, whether the quality check failed, and
    whether the widened 2-sigma intervals hold the truth."""
    out = {}
    for name, case in CASES.items():
        run = case(sim)
        rows = []
        for seed in range(SEEDS):
            log = run(seed)
            model = identify_axis(sim.axis_log(log.u, log.q, "position"), method="idim")
            entry = model.to_dict()
            total = entry["diagnostics"]["sensitivity"]["total_stderr"]
            rows.append(
                dict(
                    J=model.J / J - 1,
                    B=model.B / B - 1,
                    failed=bool(quality_failures(model)),
                    warned=any("sensitivity check failed" in w for w in model.warnings),
                    # The model error comes from significant moves only, so on a clean log
                    # the interval can be narrower than the method resolves (RESOLUTION):
                    # an error below that counts as held.
                    covered=abs(model.J - J) <= max(2 * total["J"], RESOLUTION * J)
                    and abs(model.B - B) <= max(2 * total["B"], RESOLUTION * B),
                )
            )
        out[name] = rows
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_defaults_are_within_one_percent_or_fail_the_check(outcomes, case):
    for seed, row in enumerate(outcomes[case]):
        accurate = abs(row["J"]) <= 0.01 and abs(row["B"]) <= 0.01
        assert accurate or row["failed"], (case, seed, row)
        if not accurate:
            assert row["warned"], (case, seed, row)


@pytest.mark.parametrize("case", list(CASES))
def test_widened_intervals_contain_the_truth_in_90_percent_of_seeds(outcomes, case):
    covered = sum(row["covered"] for row in outcomes[case])
    assert covered >= 0.9 * SEEDS, (case, covered)


def test_the_former_fixed_cut_off_fails_on_a_coarse_encoder(sim):
    """The case is hard: the former default, a fixed fs/10 cut-off, misses J by far."""
    log = _quantized(sim, 1e-3)(0)
    fixed = identify_idim(sim.axis_log(log.u, log.q, "position"))
    assert abs(fixed.J / J - 1) > 0.1


def test_a_zero_mean_tsp_against_strong_coulomb_friction_says_the_axis_sticks(sim):
    u = 0.5 * TSP.waveform()
    axis = sim.FrictionAxis(J=J, B=B, Fc=0.3, offset=0.0)
    q, _ = axis.run(u)
    model = identify_axis(sim.axis_log(u, q, "position"), method="idim")
    warning = next(w for w in model.warnings if "the axis sticks" in w)
    assert "% of the log is near zero velocity" in warning
    assert "add a velocity bias (smcid excite --bias)" in warning
    assert quality_failures(model)


def test_too_few_rows_of_a_sticking_axis_name_the_remedy(sim):
    u = 0.5 * TSP.waveform()
    axis = sim.FrictionAxis(J=J, B=B, Fc=0.3, offset=0.0)
    q, _ = axis.run(u)
    from smcid._common.errors import InsufficientExcitationError

    with pytest.raises(InsufficientExcitationError, match=r"the axis sticks: \d+ % of the log"):
        identify_idim(sim.axis_log(u, q, "position"), zero_velocity=0.05)


def test_noise_free_closed_loop_is_identified_exactly(sim):
    """A PD loop reverses the velocity all the time; without noise IDIM must be exact (the
    simulator reverses a frictionless axis without sticking it)."""
    clean = sim.simulate_axis(TSP.waveform(), J=J, B=B, pd_bandwidth_hz=10.0, seed=0)
    fit = identify_idim(
        sim.axis_log(clean.u, clean.q, "position"),
        friction=False,
        cutoff_hz=20.0,
        closed_loop_warning=False,
    )
    assert abs(fit.J / J - 1) < 1e-4 and abs(fit.B / B - 1) < 1e-3
