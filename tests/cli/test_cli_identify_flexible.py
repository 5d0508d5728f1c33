"""`smcid identify --model auto|rigid|two-mass` on a two-mass axis and on a rigid one."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify._friction import FrictionCurve
from smcid.identify._twomass_sim import TwoMassAxis, simulate_two_mass
from smcid.sigcomp import signal_to_json
from smcid.sigcomp._signals import oatsp

FS = 1000.0
#: docs/identification.md's example: rigid J 0.02, anti-resonance 30 Hz, resonance 60 Hz.
AXIS = TwoMassAxis.from_modal(
    J=0.02, f_ar_hz=30.0, f_r_hz=60.0, zeta=0.05, friction=FrictionCurve.coulomb(B=0.1, Fc=0.0)
)


def _write_log(folder, q_of_u, name):
    """``name.csv`` (time_s,u,q) of a velocity-biased TSP and its ``name.signal.json``."""
    sig = oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, bias=2.0, periods=4, warmup=1)
    u = sig.waveform()
    q = q_of_u(u)
    t = np.arange(u.size) / FS
    rows = "".join(f"{a:.6f},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, u, q, strict=True))
    path = folder / f"{name}.csv"
    path.write_text("time_s,u,q\n" + rows)
    (folder / f"{name}.signal.json").write_text(signal_to_json(sig))
    return path


def _flexible_q(u):
    """Motor encoder of the two-mass axis, white noise 40 dB below the position's first
    difference, quantized at that noise's standard deviation."""
    clean = simulate_two_mass(AXIS, u, fs_hz=FS).q_motor[0]
    sigma = float(np.std(np.diff(clean[4096:])) / (np.sqrt(2.0) * 100.0))
    run = simulate_two_mass(AXIS, u, fs_hz=FS, noise_std=sigma, encoder_step=sigma, seeds=[3])
    return run.q_meas[0]


def _rigid_q(u):
    """The same axis made rigid (J 0.02, B 0.1): a stiff coupling far above the band."""
    rigid = TwoMassAxis.from_modal(
        J=0.02, f_ar_hz=2000.0, f_r_hz=2001.0, zeta=0.5, friction=AXIS.friction
    )
    clean = simulate_two_mass(rigid, u, fs_hz=FS).q_motor[0]
    sigma = float(np.std(np.diff(clean[4096:])) / (np.sqrt(2.0) * 100.0))
    run = simulate_two_mass(rigid, u, fs_hz=FS, noise_std=sigma, encoder_step=sigma, seeds=[4])
    return run.q_meas[0]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("flex")
    return _write_log(folder, _flexible_q, "flex"), _write_log(folder, _rigid_q, "rigid")


def _identify(log, *options):
    args = ["identify", str(log), "--input-col", "u", "--output-col", "q", *map(str, options)]
    return CliRunner().invoke(main, args, catch_exceptions=False)


def test_a_rigid_fit_of_the_two_mass_axis_exits_3_naming_the_resonance(logs):
    res = _identify(logs[0], "--model", "rigid", "--no-friction")
    assert res.exit_code == 3, res.stderr
    found = re.search(r"misses a resonance at ([\d.]+) Hz with an anti-resonance at ([\d.]+) Hz",
                      res.stderr)  # fmt: skip
    assert found, res.stderr
    assert float(found.group(1)) == pytest.approx(60.0, rel=0.02)
    assert float(found.group(2)) == pytest.approx(30.0, rel=0.02)
    assert "--model two-mass" in res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert "flexible" not in axis
    rigidity = axis["diagnostics"]["rigidity"]
    assert rigidity["rigid_chi2_reduced"] > 100 and rigidity["delay_s"] < 0


def test_auto_fits_the_two_mass_model_and_writes_its_block(logs, tmp_path):
    out = tmp_path / "model.json"
    res = _identify(logs[0], "--no-friction", "-o", out, "--bode", tmp_path / "bode.png")
    assert res.exit_code == 0, res.stderr
    axis = json.loads(out.read_text())["axes"][0]
    flexible = axis["flexible"]
    assert flexible["model"] == "two-mass"
    assert flexible["f_ar_hz"] == pytest.approx(30.0, rel=0.02)
    assert flexible["f_r_hz"] == pytest.approx(60.0, rel=0.02)
    truth = AXIS.modal()
    assert flexible["zeta_ar"] == pytest.approx(truth.zeta_ar, rel=0.2)
    assert flexible["zeta_r"] == pytest.approx(truth.zeta_r, rel=0.2)
    assert axis["J"] == pytest.approx(0.02, rel=0.01) and axis["J"] == flexible["J"]
    for name in ("J_motor", "J_load", "stiffness", "coupling_damping"):
        assert flexible[f"{name}_stderr"] > 0
    assert axis["diagnostics"]["rigidity"]["model"] == "two-mass"
    assert (tmp_path / "bode.png").stat().st_size > 0


def test_a_rigid_axis_is_not_flagged_and_stays_rigid(logs):
    res = _identify(logs[1], "--no-friction")
    assert res.exit_code == 0, res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert "flexible" not in axis
    assert axis["diagnostics"]["rigidity"]["model"] == "rigid"
    assert axis["J"] == pytest.approx(0.02, rel=0.01)


def test_two_mass_on_a_log_without_the_test_signal_is_named(logs, tmp_path):
    bare = tmp_path / "bare.csv"
    bare.write_text(logs[0].read_text())  # no sidecar signal.json: IDIM
    res = _identify(bare, "--model", "two-mass", "--no-friction")
    assert res.exit_code == 1
    assert res.stderr.count("\n") == 1
    assert "--model two-mass needs a compressed response" in res.stderr
