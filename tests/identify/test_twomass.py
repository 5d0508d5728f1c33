"""The two-mass axis model against analytic truth (smcid.identify._twomass)."""

import json
import math

import numpy as np
import pytest
from scipy import signal

from smcid._common.errors import DataError
from smcid._common.jsonio import Fields
from smcid.identify._fit import zoh_response
from smcid.identify._twomass import (
    TwoMassFit,
    TwoMassParameters,
    continuous_response,
    flexible_units,
    physical_problems,
    two_mass_from_fields,
    two_mass_response,
)

FS = 1000.0
PHYSICAL = dict(
    J_motor=0.006, J_load=0.014, stiffness=600.0, coupling_damping=0.3, B_motor=0.08, B_load=0.02
)


def _state_space(p, k):
    """(A, B) of the physical two-mass axis, state (qm, qm', ql, ql'), input u."""
    jm, jl, kk, c = p["J_motor"], p["J_load"], p["stiffness"], p["coupling_damping"]
    bm, bl = p["B_motor"], p["B_load"]
    a = np.array(
        [
            [0, 1, 0, 0],
            [-kk / jm, -(bm + c) / jm, kk / jm, c / jm],
            [0, 0, 0, 1],
            [kk / jl, c / jl, -kk / jl, -(bl + c) / jl],
        ]
    )
    return a, np.array([[0.0], [k / jm], [0.0], [0.0]])


@pytest.mark.parametrize("kind", ["velocity", "position-difference"])
def test_zoh_response_equals_the_exact_discretisation_of_the_state_space_model(kind):
    k = 2.5
    modal = TwoMassParameters.from_physical(**PHYSICAL, k=k)
    a, b = _state_space(PHYSICAL, k)
    c = np.array([[0, 1, 0, 0]]) if kind == "velocity" else np.array([[1, 0, 0, 0]])
    ad, bd, cd, _, _ = signal.cont2discrete((a, b, c, np.zeros((1, 1))), 1 / FS, method="zoh")
    f = np.linspace(0.7, 499.0, 97)
    z = np.exp(2j * np.pi * f / FS)
    exact = np.array([(cd @ np.linalg.solve(zz * np.eye(4) - ad, bd))[0, 0] for zz in z])
    if kind != "velocity":
        exact *= (1 - 1 / z) * FS
    ours = two_mass_response(f, modal, fs_hz=FS, kind=kind)
    np.testing.assert_allclose(ours, exact, rtol=1e-7)


@pytest.mark.parametrize("kind", ["velocity", "position-difference"])
def test_a_cancelled_pair_is_the_rigid_zoh_response(kind):
    p = TwoMassParameters(J=0.02, B=0.1, f_ar_hz=40.0, zeta_ar=0.1, f_r_hz=40.0, zeta_r=0.1)
    f = np.linspace(0.5, 499.0, 200)
    rigid = zoh_response(f, J=0.02, B=0.1, fs_hz=FS, kind=kind)
    ours = two_mass_response(f, p, fs_hz=FS, kind=kind)
    np.testing.assert_allclose(ours, rigid, rtol=1e-9, atol=1e-11 * np.abs(rigid).max())


def test_physical_and_modal_forms_map_one_to_one():
    modal = TwoMassParameters.from_physical(**PHYSICAL)
    back = modal.physical()
    for name, value in PHYSICAL.items():
        assert back[name] == pytest.approx(value, rel=1e-9, abs=1e-12)
    # The textbook relations of the undamped pair.
    w_ar = math.sqrt(PHYSICAL["stiffness"] / PHYSICAL["J_load"])
    assert modal.f_ar_hz == pytest.approx(w_ar / (2 * math.pi))
    assert modal.J * (modal.f_ar_hz / modal.f_r_hz) ** 2 == pytest.approx(PHYSICAL["J_motor"])
    assert modal.B == pytest.approx(PHYSICAL["B_motor"] + PHYSICAL["B_load"])
    assert modal.J == pytest.approx(PHYSICAL["J_motor"] + PHYSICAL["J_load"], rel=0.01)
    assert physical_problems(back) == []


def test_the_continuous_response_is_the_transfer_function():
    modal = TwoMassParameters.from_physical(**PHYSICAL, k=3.0)
    fit = TwoMassFit(modal, {}, 0.0, None, 0)
    f = np.logspace(-1, 2.5, 50)
    tf = fit.transfer_function()
    np.testing.assert_allclose(tf(2j * np.pi * f), continuous_response(f, modal), rtol=1e-10)
    # Far below the pair and fs/2 the sampled velocity response lags by half a sample.
    low = f[f < 5]
    sampled = two_mass_response(low, modal, fs_hz=FS)
    half = np.exp(-1j * np.pi * low / FS)
    np.testing.assert_allclose(sampled, continuous_response(low, modal) * half, rtol=2e-3)


def test_modal_numbers_no_axis_has_are_named():
    with pytest.raises(DataError, match=r"two-mass zeta_r=-0.1 must be a finite number > 0"):
        TwoMassParameters(J=1.0, B=1.0, f_ar_hz=10.0, zeta_ar=0.1, f_r_hz=20.0, zeta_r=-0.1)
    with pytest.raises(DataError, match=r"two-mass k=0.0 must be a finite nonzero number"):
        TwoMassParameters(J=1.0, B=1.0, f_ar_hz=10.0, zeta_ar=0.1, f_r_hz=20.0, zeta_r=0.1, k=0.0)
    with pytest.raises(DataError, match=r"two-mass stiffness=0 must be a finite number > 0"):
        TwoMassParameters.from_physical(**{**PHYSICAL, "stiffness": 0})
    with pytest.raises(DataError, match=r"two-mass B_load=-1 must be a finite number >= 0"):
        TwoMassParameters.from_physical(**{**PHYSICAL, "B_load": -1})
    with pytest.raises(DataError, match=r"B_motor \+ B_load must be > 0"):
        TwoMassParameters.from_physical(**{**PHYSICAL, "B_load": 0.0, "B_motor": 0.0})
    # A load heavier than the rigid inertia: the decomposition says what is wrong.
    odd = TwoMassParameters(J=0.02, B=0.1, f_ar_hz=60.0, zeta_ar=0.05, f_r_hz=30.0, zeta_r=0.05)
    assert any("<= 0" in p for p in physical_problems(odd.physical()))


def test_the_flexible_block_reads_back_what_it_wrote():
    modal = TwoMassParameters.from_physical(**PHYSICAL, k=2.0)
    errors = {name: 0.01 for name in ("J", "B", "f_ar_hz", "zeta_ar", "f_r_hz", "zeta_r")}
    fit = TwoMassFit(modal, {**errors, "delay_s": 1e-5}, 2e-4, 1.02, 1000, {"J_B": -0.2})
    units = flexible_units({"J": "kg*m^2", "B": "N*m*s/rad"})
    assert units["stiffness"] == "N*m/rad" and units["f_r_hz"] == "Hz"
    block = json.loads(json.dumps({**fit.to_dict(), "units": units}))
    back = two_mass_from_fields(Fields(block, "model.json: axis 'a': flexible"), k=2.0)
    assert back.parameters == modal
    assert back.delay_s == 2e-4 and back.chi2_reduced == 1.02 and back.n_bins == 1000
    assert back.stderr["f_r_hz"] == 0.01 and back.stderr["delay_s"] == 1e-5
    assert back.correlation == {"J_B": -0.2}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"model": "three-mass"}, r"flexible: model='three-mass' must be one of two-mass"),
        ({"f_r_hz": -1.0}, r"flexible: f_r_hz=-1.0 must be > 0"),
        ({"f_r_hz": 10.0}, r"flexible: f_r_hz=10.0 must be above f_ar_hz="),
        ({"zeta_ar_stderr": -1.0}, r"flexible: zeta_ar_stderr=-1.0 must be >= 0 or null"),
        ({"delay_s": 1e9}, r"flexible: delay_s=1000000000.0 must be at most 1000 s in size"),
        ({"n_bins": 1.5}, r"flexible: n_bins=1.5 must be an integer"),
    ],
)
def test_a_bad_flexible_block_is_named(change, message):
    modal = TwoMassParameters.from_physical(**PHYSICAL)
    block = {**TwoMassFit(modal, {}, 0.0, None, 10).to_dict(), **change}
    with pytest.raises(DataError, match=message):
        two_mass_from_fields(Fields(block, "model.json: axis 'a': flexible"), k=1.0)


def test_a_missing_modal_value_is_named():
    block = TwoMassFit(TwoMassParameters.from_physical(**PHYSICAL), {}, 0.0, None, 10).to_dict()
    del block["zeta_r"]
    with pytest.raises(DataError, match=r"flexible is missing key\(s\) zeta_r"):
        two_mass_from_fields(Fields(block, "model.json: axis 'a': flexible"), k=1.0)


def test_a_fit_whose_damping_runs_to_zero_is_no_two_mass_fit():
    # A rigid axis' log: the search drives ln(zeta_ar) towards -inf, exp underflows to 0. That
    # is "no pair found" (which the rigidity check reads as no two-mass fit), not an invalid
    # parameter error that would stop identify.
    from types import SimpleNamespace

    from smcid._common.errors import InsufficientExcitationError
    from smcid.identify._twomass_fit import _to_two_mass_fit

    x = np.array([0.0, 2.0, -1.0, -800.0, -0.5, -3.0, 0.0])
    sol = SimpleNamespace(x_full=x, fun=np.zeros(40), cost=0.0, jac=np.eye(40, 7))
    with pytest.raises(InsufficientExcitationError, match=r"diverged \(zeta_ar left"):
        _to_two_mass_fit(sol, k=1.0, fs_hz=1000.0, fit_delay=True, weighted=True)
