"""`smcid excite --resolve-hz`: the period chosen for a resonance, stated; its errors."""

import json

import pytest
from click.testing import CliRunner

from smcid.cli import main


def _excite(tmp_path, *args, name="signal"):
    out = tmp_path / f"{name}.csv"
    return CliRunner().invoke(main, ["excite", "-o", str(out), *map(str, args)]), out


def test_the_tsp_period_is_chosen_and_stated(tmp_path):
    res, out = _excite(tmp_path, "--resolve-hz", 60, "--resolve-damping", 0.05, "--bias", 2)
    assert res.exit_code == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["n_samples"] == 1024 and summary["stretch"] == 256
    assert summary["resolution"]["half_power_width_hz"] == pytest.approx(6.0)
    assert summary["resolution"]["bins_across"] >= 4
    assert "resolving 60 Hz (damping 0.05, half-power width 6 Hz)" in res.stderr
    assert json.loads(out.with_suffix(".json").read_text())["n_samples"] == 1024


def test_the_protocol_period_is_chosen_and_the_stroke_must_hold_it(tmp_path):
    args = ("--protocol", "reciprocating", "--speed", 0.25, "--resolve-hz", 40)
    res, _ = _excite(tmp_path, *args, "--stroke", 2.0, "--resolve-damping", 0.1)
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["n_samples"] == 512
    res, out = _excite(tmp_path, *args, "--stroke", 1.0, name="short")  # 0.02: 8192 samples
    assert res.exit_code == 1 and "lengthen the stroke" in res.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["--resolve-hz", 15, "--n-samples", 4096], 1, "give --n-samples 8192 or more"),
        (["--resolve-hz", 700], 1, "resolve_hz=700.0 must be in (0, fs/2 = 500) Hz"),
        (["--resolve-damping", 0.1], 2, "--resolve-damping applies with --resolve-hz only"),
        (
            ["--kind", "log", "--f-start", 1, "--f-stop", 50, "--resolve-hz", 60],
            1,
            "outside the sweep's band 1 to 50 Hz",
        ),
    ],
)
def test_what_cannot_be_resolved_is_one_line_and_writes_nothing(tmp_path, args, code, message):
    res, out = _excite(tmp_path, *args)
    assert res.exit_code == code
    assert message in res.stderr
    if code == 1:
        assert res.stderr.count("\n") == 1
    assert not out.exists()
