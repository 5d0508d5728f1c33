"""`smcid identify --input-timing sample --zero-velocity 0 --cutoff-hz 100` is the textbook
IDIM-LS recipe: it agrees with a direct scipy implementation of it within half a sigma."""

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid.cli import main

CUTOFF_HZ = 100.0
DECIMATION = 10
#: Rows dropped at either end: the Butterworth (about 40 samples) and decimation filter (about
#: 100 samples) transients.
EDGE_ROWS = 12


def textbook_idim(q, u, fs_hz):
    """Gautier's IDIM-LS as textbooks give it: 4th-order Butterworth filtfilt of the position,
    central differences, decimation of regressor and force (scipy's zero-phase Chebyshev),
    ordinary least squares; the force at t_n is u[n]; every row used."""
    b, a = signal.butter(4, CUTOFF_HZ, fs=fs_hz)
    qf = signal.filtfilt(b, a, q)
    ts = 1.0 / fs_hz
    dq = np.zeros_like(qf)
    ddq = np.zeros_like(qf)
    dq[1:-1] = (qf[2:] - qf[:-2]) / (2 * ts)
    ddq[1:-1] = (qf[2:] - 2 * qf[1:-1] + qf[:-2]) / ts**2
    columns = [ddq, dq, np.sign(dq), np.ones_like(dq)]
    decimated = [signal.decimate(c, DECIMATION, zero_phase=True) for c in [*columns, u]]
    edge = EDGE_ROWS
    x = np.column_stack(decimated[:4])[edge:-edge]
    y = decimated[4][edge:-edge]
    theta, *_ = np.linalg.lstsq(x, y, rcond=None)
    residual = y - x @ theta
    sigma2 = residual @ residual / (y.size - x.shape[1])
    stderr = np.sqrt(np.diag(sigma2 * np.linalg.inv(x.T @ x)))
    names = ["J", "B", "Fc", "offset"]
    return dict(zip(names, theta, strict=True)), dict(zip(names, stderr, strict=True))


@pytest.fixture(scope="module")
def closed_loop_csv(sim, tmp_path_factory):
    """A PD loop (20 Hz) tracking a 3 Hz random reference from rest; 1e-4 rad encoder steps
    plus 5e-5 rad noise; Coulomb and viscous friction and an offset."""
    rng = np.random.default_rng(21)
    n = 25_000
    reference = sim.band_noise(n, 3.0, rms=1.0, rng=rng) * np.minimum(np.arange(n) / 1e3, 1) ** 2
    run = sim.simulate_axis(
        np.zeros(n), J=0.02, B=0.1, Fc=0.3, offset=-0.12, quantum=1e-4, noise_rad=5e-5,
        pd_bandwidth_hz=20.0, reference=reference, seed=21,
    )  # fmt: skip
    path = tmp_path_factory.mktemp("textbook") / "axis.csv"
    pd.DataFrame({"time_s": run.time_s, "u": run.u, "q": run.q}).to_csv(
        path, index=False, float_format="%.17g"
    )
    return path, run


def test_identify_sample_timing_without_exclusion_is_the_textbook_recipe(closed_loop_csv):
    path, run = closed_loop_csv
    result = CliRunner().invoke(
        main,
        [
            "identify", str(path), "--input-col", "u", "--output-col", "q", "--method", "idim",
            "--input-timing", "sample", "--zero-velocity", "0", "--cutoff-hz", str(CUTOFF_HZ),
        ],
    )  # fmt: skip
    assert result.exit_code in (0, 3), result.stderr
    axis = json.loads(result.stdout)["axes"][0]
    assert axis["input_timing"] == "sample" and axis["diagnostics"]["excluded_rows"] == 0
    reference, stderr = textbook_idim(run.q, run.u, run.fs_hz)
    for name in ("J", "B", "Fc", "offset"):
        assert abs(axis[name] - reference[name]) < 0.5 * stderr[name], (name, axis[name])
    # and both are near the truth (a sanity check of the recipe itself)
    assert reference["J"] == pytest.approx(run.truth["J"], rel=0.01)
    assert reference["B"] == pytest.approx(run.truth["B"], rel=0.05)
