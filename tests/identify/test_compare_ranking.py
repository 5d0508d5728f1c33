"""compare on one footing: the directed residual test, the open-loop simulation, the ranking.

Logs are simulated with a known friction curve through the exact stick-slip kernel, in a PD
loop tracking a band-limited reference (reversals, stops), with a quantized encoder and a
coloured (low-passed) drive disturbance that the log does not record.
"""

import dataclasses
import math

import numba
import numpy as np
import pytest
from scipy import signal

from smcid._common.errors import DataError
from smcid.identify._compare import compare_axis, compare_models, log_prefilter
from smcid.identify._friction import FrictionCurve
from smcid.identify._logs import AxisLog
from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.identify._parameters import ParameterEstimate
from smcid.identify._ranking import paired_test
from smcid.identify._stickslip import advance, kernel_vector

J = 0.05
TRUTHS = {
    "coulomb": FrictionCurve.coulomb(B=0.4, Fc=0.5, offset=0.1),
    "asymmetric": FrictionCurve(Fc_pos=0.6, Fc_neg=0.4, Fv_pos=0.3, Fv_neg=0.5, offset=0.1),
    "stribeck": FrictionCurve(
        Fc_pos=0.5, Fc_neg=0.5, Fv_pos=0.4, Fv_neg=0.4, offset=0.1, Fs_pos=0.9, Fs_neg=0.9, vs=0.3
    ),
}
SYMMETRIC = FrictionCurve.coulomb(B=0.4, Fc=0.5, offset=0.1)


@numba.njit(cache=False)
def _pd_loop(ref, disturbance, vec, kp, kd, alpha, step, ts):  # pragma: no cover (compiled)
    n = ref.size
    u = np.empty(n)
    q_meas = np.empty(n)
    q = v = previous = dq_f = 0.0
    for i in range(n):
        m = step * math.floor(q / step + 0.5)
        q_meas[i] = m
        dq = 0.0 if i == 0 else (m - previous) / ts
        dq_f = alpha * dq_f + (1.0 - alpha) * dq
        previous = m
        u[i] = kp * (ref[i] - m) - kd * dq_f
        q, v = advance(q, v, u[i] + disturbance[i], vec, ts)
    return u, q_meas


def closed_loop_log(curve, *, seed, seconds=20.0, fs_hz=1000.0, step=2e-5, noise=0.03):
    """A PD loop (8 Hz) tracking a 1.5 Hz band-limited reference of 0.5 rad RMS."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs_hz)
    sos = signal.butter(4, 1.5, fs=fs_hz, output="sos")
    ref = signal.sosfiltfilt(sos, rng.standard_normal(n + 4000))[2000:-2000]
    ref *= 0.5 / np.std(ref)
    a = math.exp(-2 * math.pi * 20.0 / fs_hz)  # the disturbance: white through 20 Hz
    disturbance = signal.lfilter([1 - a], [1, -a], rng.standard_normal(n))
    disturbance *= noise / np.std(disturbance)
    wn = 2 * math.pi * 8.0
    alpha = math.exp(-2 * math.pi * 200.0 / fs_hz)
    vec = kernel_vector(J, curve)
    u, q = _pd_loop(ref, disturbance, vec, J * wn**2, 1.4 * wn * J, alpha, step, 1 / fs_hz)
    return _log(u, q, fs_hz)


def _log(u, y, fs_hz=1000.0, kind="position"):
    return AxisLog(
        name="axis1", u=u, y=y, output_kind=kind, linear=False, input_unit="N*m", fs_hz=fs_hz,
        t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class CurveModel(AxisModel):
    """A model that carries a general friction curve (as model.json's friction block does)."""

    curve: FrictionCurve | None = None

    def friction_curve(self):
        return self.curve


def model(curve, *, inertia=J):
    return CurveModel(
        name="axis1", method="reference", k=1.0,
        parameters=ParameterEstimate(J=inertia, B=curve.Fv_pos), delay_s=0.0, fit_percent=None,
        fs_hz=1000.0, n_samples=0, units={"Fc": "N*m"}, curve=curve,
    )  # fmt: skip


SEEDS = 40
CASES = {
    # name: (truth, model, should fail)
    "coulomb-true": ("coulomb", model(TRUTHS["coulomb"]), False),
    "asymmetric-true": ("asymmetric", model(TRUTHS["asymmetric"]), False),
    "stribeck-true": ("stribeck", model(TRUTHS["stribeck"]), False),
    "J+5%": ("coulomb", model(TRUTHS["coulomb"], inertia=1.05 * J), True),
    "J-5%": ("stribeck", model(TRUTHS["stribeck"], inertia=0.95 * J), True),
    "asymmetry-missing": ("asymmetric", model(SYMMETRIC), True),
    "stribeck-missing": ("stribeck", model(SYMMETRIC), True),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_the_residual_test_passes_true_models_and_fails_wrong_ones_in_95_percent(case):
    truth, candidate, wrong = CASES[case]
    verdicts = [
        compare_axis(candidate, closed_loop_log(TRUTHS[truth], seed=seed)).white
        for seed in range(SEEDS)
    ]
    rate = (SEEDS - sum(verdicts)) / SEEDS if wrong else sum(verdicts) / SEEDS
    assert rate >= 0.95, (case, rate)


def test_the_failing_terms_name_the_error():
    log = closed_loop_log(TRUTHS["asymmetric"], seed=1)
    wrong = compare_axis(model(SYMMETRIC), log)
    assert {"Fv_pos", "Fv_neg"} <= set(wrong.adequacy.failed_terms)
    heavy = compare_axis(model(TRUTHS["asymmetric"], inertia=1.05 * J), log)
    assert heavy.adequacy.failed_terms == ("J",)
    j = next(t for t in heavy.adequacy.terms if t.name == "J")
    assert j.estimate == pytest.approx(-0.05 * J, rel=0.4)  # truth minus model, kg m^2
    failures = heavy.failures(min_fit_percent=50.0)
    assert len(failures) == 1 and "the residual carries model errors: J -" in failures[0]


def _open_loop_log(seed, *, curve=TRUTHS["coulomb"], step=1e-5):
    rng = np.random.default_rng(seed)
    sos = signal.butter(2, 5.0, fs=1000.0, output="sos")
    x = signal.sosfiltfilt(sos, rng.standard_normal(30000))
    u = 1.2 * x / np.std(x) + 0.3  # reverses and sticks, mostly forwards
    from smcid.identify._stickslip import simulate_held

    q, _ = simulate_held(u, kernel_vector(J, curve), ts_s=1e-3)
    return _log(u, step * np.floor(q / step + 0.5))


def test_simulate_exposes_a_10_percent_viscous_error_that_drift_removal_would_hide():
    ratios = []
    for seed in range(5):
        log = _open_loop_log(seed)
        true = compare_axis(model(TRUTHS["coulomb"]), log).simulation
        off = dataclasses.replace(TRUTHS["coulomb"], Fv_pos=0.44, Fv_neg=0.44)  # B 10 % high
        wrong = compare_axis(model(off), log).simulation
        ratios.append(wrong.rmse / true.rmse)
        assert true.unit == "rad" and true.init_samples == 20
        assert true.measured.size == log.n_samples - 20
    assert min(ratios) >= 5.0, ratios


def test_simulation_starts_from_the_first_samples_state_and_scores_after_them():
    log = _open_loop_log(3)
    fine = compare_axis(model(TRUTHS["coulomb"]), log, init_samples=50).simulation
    assert fine.init_samples == 50 and fine.time_s[0] == pytest.approx(0.05)
    assert fine.fit_percent > 90.0
    with pytest.raises(DataError, match=r"init_samples=2 must be >= 3"):
        compare_axis(model(TRUTHS["coulomb"]), log, init_samples=2)
    with pytest.raises(DataError, match=r"init_samples=29995 leaves 5 samples of 30000"):
        compare_axis(model(TRUTHS["coulomb"]), log, init_samples=29995)


def test_every_model_is_scored_on_the_logs_prefilter_not_its_own():
    log = closed_loop_log(TRUTHS["coulomb"], seed=2)
    a = model(TRUTHS["coulomb"])
    b = dataclasses.replace(a, diagnostics={"cutoff_hz": 5.0})  # another recorded band
    result = compare_models([("a.json", _wrap(a)), ("b.json", _wrap(b))], log_list := [log])
    fa, fb = (c.axes[0] for c in result.comparisons)
    assert fa.prefilter == fb.prefilter == log_prefilter(log_list[0])
    assert fa.force_fit_percent == fb.force_fit_percent
    document = result.to_dict()
    assert document["ranking"][0]["pairs"][0]["significant"] is False
    assert document["axes"] == document["models"][0]["axes"]
    assert [m["source"] for m in document["models"]] == ["a.json", "b.json"]


def _wrap(axis):
    return IdentifiedModel(axes=(axis,))


def test_the_ranking_puts_the_true_model_first_and_calls_the_gap_significant():
    log = closed_loop_log(TRUTHS["asymmetric"], seed=4)
    models = [
        ("sym.json", _wrap(model(SYMMETRIC))),
        ("true.json", _wrap(model(TRUTHS["asymmetric"]))),
    ]
    for metric in ("force", "simulation"):
        ranking = compare_models(models, [log], metric=metric).rankings[0]
        assert ranking.order == ("true.json", "sym.json")
        assert ranking.pairs[0].significant and ranking.pairs[0].mean_difference > 0
        assert "true.json" in ranking.describe() and "significant" in ranking.describe()


def test_the_paired_test_holds_its_level_on_autocorrelated_errors_of_equal_size():
    # Two models equally good: their errors are independent AR(1) series (a 50-sample
    # correlation, as a simulation's) of one variance; the test must call them apart at
    # about its 5 % level, not at the rate a sample-wise t-test would.
    rng = np.random.default_rng(0)
    a = math.exp(-1 / 50)
    trials = 400
    e = signal.lfilter([1.0], [1.0, -a], rng.standard_normal((2 * trials, 5000)), axis=-1)
    hits = sum(paired_test(e[2 * i], e[2 * i + 1], a="a", b="b").significant for i in range(trials))
    assert 0.02 <= hits / trials <= 0.09, hits / trials
    # A real difference in size is found.
    big = [paired_test(e[2 * i], 1.3 * e[2 * i + 1], a="a", b="b") for i in range(50)]
    assert np.mean([p.significant and p.mean_difference > 0 for p in big]) > 0.5


def test_paired_test_rejects_mismatched_series():
    with pytest.raises(ValueError, match=r"two series of one shape with >= 10 samples"):
        paired_test(np.zeros(20), np.zeros(19), a="a", b="b")


def test_a_prefilter_outside_the_band_is_refused():
    log = _open_loop_log(0)
    with pytest.raises(DataError, match=r"cutoff_hz=600.0 must be inside \(0, 500\) Hz"):
        log_prefilter(log, 600.0)
    assert log_prefilter(log, 30.0).source == "given"


def test_compare_models_refuses_an_unknown_metric_and_no_model():
    log = _open_loop_log(0)
    with pytest.raises(DataError, match=r"metric='bode' is not one of force, simulation"):
        compare_models([("a", _wrap(model(SYMMETRIC)))], [log], metric="bode")
    with pytest.raises(DataError, match=r"compare needs at least one model"):
        compare_models([], [log])
