"""Verdict: one type decides exit 0 or 3 for every command."""

from smcid._common.verdict import Verdict


def test_an_empty_verdict_passes_with_exit_zero_and_no_message():
    verdict = Verdict()
    assert verdict.ok and verdict.exit_code == 0 and verdict.message == ""
    assert verdict.to_dict() == {"passed": True, "failures": []}


def test_a_failed_check_is_exit_three_with_every_reason_in_the_message():
    verdict = Verdict(["fit 41 % below 90 %", "J moved 5 sigma"], "Validation check(s)")
    assert not verdict.ok and verdict.exit_code == 3
    assert verdict.message == "Validation check(s) failed: fit 41 % below 90 %; J moved 5 sigma"
    assert verdict.failures == ("fit 41 % below 90 %", "J moved 5 sigma")


def test_verdicts_add_up_under_the_first_heading():
    both = Verdict(("a",), "Quality check") + Verdict(("b",), "Fleet run")
    assert both.failures == ("a", "b") and both.heading == "Quality check"
    assert (Verdict() + Verdict()).ok
