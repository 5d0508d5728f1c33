"""The IV's refit check (smcid.identify._iv_check): a move fails only when significant and
material; the model error comes only from significant moves of refits that kept enough rows."""

import pytest

from smcid.identify._iv_check import TOLERANCE, check_iv
from smcid.identify._parameters import ParameterEstimate

FIT = ParameterEstimate(
    J=1.0, B=10.0, Fc=2.0, offset=0.5, J_stderr=1e-3, B_stderr=1e-2, Fc_stderr=1e-2,
    offset_stderr=1e-2,
)  # fmt: skip


def _moved(J=1.0, B=10.0, J_stderr=1e-3, B_stderr=1e-2, **kw):
    values = {**FIT.__dict__, "J": J, "B": B, "J_stderr": J_stderr, "B_stderr": B_stderr, **kw}
    return ParameterEstimate(**values)


def _check(band=None, zero=None, rows=(1000, 1000)):
    outcomes = {"band": band, "zero_velocity": zero}

    def refit(cut, threshold):
        kind = "band" if cut < 40.0 else "zero_velocity"
        other = outcomes[kind]
        return None if other is None else (other, rows[0 if kind == "band" else 1])

    return check_iv(FIT, 1000, refit, cutoff_hz=40.0, zero_velocity=0.1,
                    default_zero_velocity=0.1)  # fmt: skip


def test_an_insignificant_move_adds_nothing():
    check = _check(band=_moved(J=1.002), zero=_moved(J=1.0, J_stderr=2e-3))
    assert not check.failed and check.model_error["J"] == 0.0
    assert check.moved_sigmas["J"] == pytest.approx(2.0)


def test_a_significant_immaterial_move_widens_the_interval_without_failing():
    """0.5 % is 5 sigma of a clean log, but below the 1 % tolerance."""
    check = _check(band=_moved(J=1.005))
    assert not check.failed
    assert check.model_error["J"] == pytest.approx(0.005)
    total = check.to_dict(FIT)["total_stderr"]["J"]
    assert total == pytest.approx((1e-6 + 0.005**2) ** 0.5)


def test_a_significant_material_move_fails_and_names_its_cause():
    check = _check(zero=_moved(B=10.3, B_stderr=0.02))
    assert check.failed and check.causes == ("zero_velocity",)
    assert TOLERANCE["B"] * 10.0 < 0.3
    (warning,) = check.warnings()
    assert "rows near zero velocity" in warning and "B" in warning


def test_a_refit_on_few_rows_adds_no_model_error():
    check = _check(zero=_moved(B=10.3, B_stderr=0.05), rows=(1000, 300))
    assert check.failed and check.model_error["B"] == 0.0


def test_refits_that_cannot_run_are_skipped():
    check = _check()
    assert check.refits == () and not check.failed
    assert check.to_dict(FIT)["total_stderr"]["J"] == FIT.J_stderr


def test_a_failure_names_its_moves_with_their_figures_and_the_tolerance():
    """The warning and model.json name the failing move (its size, share, sigmas, tolerance),
    not the moves that did not fail; the quality message reads the same figures."""
    from smcid.identify._quality import _sensitivity_failure

    check = _check(band=_moved(J=1.02))
    (warning,) = check.warnings()
    assert "J moved by 0.02 (2 % of J, 20.0 standard errors; tolerance 1 %)" in warning
    assert "B moved" not in warning and "offset" not in warning.split("):")[0]
    entry = check.to_dict(FIT)
    assert entry["failures"] == [
        {"kind": "band", "name": "J", "move": pytest.approx(0.02), "sigmas": pytest.approx(20.0),
         "limit": pytest.approx(0.01), "relative_to": "J"}
    ]  # fmt: skip
    assert "J moved by 0.02 (2 % of J, 20.0 standard errors" in _sensitivity_failure(entry)


def test_the_users_tolerance_sets_the_materiality():
    """--tolerance J=0.05: a 2 % move of J passes; Fc and offset are measured against the RMS
    force (2 % of a force of RMS 10: 0.2 N)."""
    from smcid.identify._tolerance import Tolerance

    def refit_with(other):
        return lambda cut, threshold: (other, 1000)

    loose = Tolerance.parse("J=0.05")
    check = check_iv(FIT, 1000, refit_with(_moved(J=1.02)), cutoff_hz=40.0, zero_velocity=0.1,
                     default_zero_velocity=0.1, tolerance=loose, force_rms=10.0)  # fmt: skip
    assert not check.failed and check.to_dict(FIT)["tolerance"]["J"] == 0.05
    moved_fc = _moved(Fc=2.3, Fc_stderr=1e-2)
    check = check_iv(FIT, 1000, refit_with(moved_fc), cutoff_hz=40.0, zero_velocity=0.1,
                     default_zero_velocity=0.1, tolerance=loose, force_rms=10.0)  # fmt: skip
    (failure,) = [f for f in check.failures if f["kind"] == "band"]
    assert failure["name"] == "Fc" and failure["relative_to"] == "the RMS force"
    assert failure["limit"] == pytest.approx(0.01 * 10.0)
