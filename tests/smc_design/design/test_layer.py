"""The boundary layer and the load estimate of one axis: hand-computed sizing and its limits."""

from dataclasses import replace

import numpy as np
import pytest

from smcid._common.errors import DesignInfeasibleError
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._envelope import AxisEnvelope
from smcid.smc_design.design._gains import BandRates
from smcid.smc_design.design._layer import LayerSettings, design_layer, half
from smcid.smc_design.design._options import DesignOptions
from smcid.smc_design.design._synthesis import design_axis_gains

MOTION = np.linspace(0.0, 1.0, 11)


def _axis(F=(-5.0, 1.0), rest=(-4.0, -2.0), **options):
    envelope = AxisEnvelope.from_bounds(
        "x", *F, dqd=MOTION, ddqd=2 * MOTION, F_rest=rest, dF_de_max=0.5
    )
    estimate = ParameterEstimate(J=2.0, B=10.0, J_stderr=0.01, B_stderr=0.05)
    return design_axis_gains(estimate, 2.0, envelope, c=2.0, options=DesignOptions(**options))


def test_layer_width_and_slope_follow_the_budget_rule():
    g = _axis()
    layer, estimate = g.boundary_layer, g.load_estimate
    j_eff, rates = g.J_design_range[0], g.band_rates
    g0 = sampled.deadbeat_gain(g.k, j_eff, g.B_range, g.ts_s)
    w_min, w_max = g.F_min / g.k, g.F_max / g.k
    f_half = max(w_max - g.M1L.pos, g.M1L.neg - w_min)
    ff_half = half(g.beta) * rates.dqd_max + half(g.gamma) * rates.ddqd_max
    ff_half += (half(g.alpha) + half(g.M2)) * rates.e_max
    assert layer.phi == pytest.approx((f_half + ff_half) / (0.8 * g0))
    assert layer.slope * layer.phi == pytest.approx(f_half)
    assert (estimate.w_min, estimate.w_max) == (w_min, w_max)
    assert rates.dqd_max == 1.0 and rates.ddqd_max == 2.0 and rates.e_max == g.eps / g.c
    # without start conditions w0 is the middle of the at-rest part
    assert estimate.w0 == pytest.approx(-1.5)
    assert g.existence_band == max(layer.phi, g.sampled_band)


def test_clip_reaches_its_branch_exactly_at_the_layer_edge():
    g = _axis()
    layer, w = g.boundary_layer, g.load_estimate
    for estimate in (w.w_min, w.w0, w.w_max):
        assert estimate - layer.slope * layer.phi <= g.M1L.pos + 1e-12
        assert estimate + layer.slope * layer.phi >= g.M1L.neg - 1e-12


def test_a_term_in_s_narrows_the_budget_and_widens_the_layer():
    plain, with_k = _axis(), _axis(s_gain=50.0)
    assert with_k.s_gain == 50.0
    assert with_k.boundary_layer.phi > plain.boundary_layer.phi
    settings = LayerSettings(j_eff=with_k.J_design_range[0], rates=with_k.band_rates, rho=0.8,
                             damping=0.5)  # fmt: skip
    g0 = sampled.deadbeat_gain(with_k.k, settings.j_eff, with_k.B_range, with_k.ts_s)
    with pytest.raises(DesignInfeasibleError, match=r"x: the term in s K=\S+ leaves the boundary"):
        design_layer(replace(with_k, s_gain=0.8 * g0), settings)


def test_the_start_value_minimises_the_worst_start_transient():
    g = _axis()
    settings = LayerSettings(j_eff=g.J_design_range[0], rates=g.band_rates, rho=0.8, damping=0.5)
    # two loads: the lighter inertia (faster, smaller peak per volt) pulls w0 less
    starts = [(-4.0, 2.0), (-2.0, 1.0)]
    _, estimate = design_layer(g, replace(settings, start_states=starts))
    assert -2.0 / g.k > estimate.w0 > -4.0 / g.k
    peaks = [
        sampled.start_transient_peak(g.k, j, g.identified.B, g.ts_s, c=g.c,
                                     alpha=0.5 * (g.alpha.pos + g.alpha.neg),
                                     gain=g.boundary_layer.slope, ki=estimate.ki)
        for _, j in starts
    ]  # fmt: skip
    low, high = (load / g.k for load, _ in starts)
    assert peaks[0] * (estimate.w0 - low) == pytest.approx(peaks[1] * (high - estimate.w0))
    # a start outside the clamp is clamped
    _, clamped = design_layer(g, replace(settings, start_states=[(-50.0, 2.0)]))
    assert clamped.w0 == estimate.w_min


def test_rate_limits_widen_the_band_and_the_layer():
    plain, limited = _axis(), _axis(qd_max=3.0, qdd_max=10.0)
    assert (limited.band_rates.dqd_max, limited.band_rates.ddqd_max) == (3.0, 10.0)
    assert limited.sampled_band > plain.sampled_band
    assert limited.boundary_layer.phi > plain.boundary_layer.phi
    # limits below the moves' own rates change nothing
    assert _axis(qd_max=0.1, qdd_max=0.1).band_rates == plain.band_rates


def test_measurement_step_is_recorded_and_changes_nothing_else():
    plain, encoder = _axis(), _axis(measurement_step=1e-5)
    assert encoder.load_estimate.resolution == 1e-5 and plain.load_estimate.resolution == 0.0
    assert replace(encoder.load_estimate, resolution=0.0) == plain.load_estimate
    assert BandRates(1.0, 2.0, 0.1).to_dict()["trajectories"] == []
