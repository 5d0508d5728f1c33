"""Same inputs and seed give byte-identical JSON, run in separate processes .

Each command runs twice as its own ``python -c "from smcid.cli import main; main()"`` process, with
different ``PYTHONHASHSEED`` values so that any dependence on set or dict-of-str ordering, or
on state left in one interpreter, shows up as a difference.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps

REPO = Path(__file__).resolve().parents[2]


def _smcid(*args, hash_seed, code=0):
    env = {**os.environ, "PYTHONHASHSEED": str(hash_seed)}
    done = subprocess.run(
        [sys.executable, "-c", "from smcid.cli import main; main()", *map(str, args)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == code, done.stderr
    return done.stdout


def _twice(tmp_path, make_args, output_name, code=0):
    """Run ``make_args(folder)`` in two fresh folders; return both outputs' bytes."""
    texts = []
    for run, hash_seed in (("a", 1), ("b", 2)):
        folder = tmp_path / run
        folder.mkdir(exist_ok=True)
        _smcid(*make_args(folder), hash_seed=hash_seed, code=code)
        texts.append((folder / output_name).read_bytes())
    return texts


def test_excite_is_byte_identical(tmp_path):
    args = ["--n-samples", 1024, "--stretch", 200, "--periods", 3, "--bias", 0.5, "--seed", 4]
    texts = _twice(tmp_path, lambda d: ["excite", "-o", d / "signal.csv", *args], "signal.json")
    assert texts[0] == texts[1]
    assert json.loads(texts[0])["seed"] == 4
    assert (tmp_path / "a" / "signal.csv").read_bytes() == (
        tmp_path / "b" / "signal.csv"
    ).read_bytes()


@pytest.fixture(scope="module")
def open_loop_log(tmp_path_factory):
    """signal.csv/json from excite and a noisy velocity log of k/(J s + B) driven by it."""
    folder = tmp_path_factory.mktemp("log")
    _smcid("excite", "-o", folder / "signal.csv", "--n-samples", 1024, "--periods", 3, hash_seed=0)
    table = np.loadtxt(folder / "signal.csv", delimiter=",", skiprows=1)
    t, u = table[:, 0], table[:, 1]
    J, B, fs = 0.01, 0.2, 1000.0
    a = math.exp(-B / (J * fs))
    v = sps.lfilter([0.0, (1 - a) / B], [1.0, -a], u)
    v = v + np.random.default_rng(3).normal(scale=1e-3 * np.std(v), size=v.size)
    rows = [f"{ti:.6f},{ui:.17g},{vi:.17g}" for ti, ui, vi in zip(t, u, v, strict=True)]
    (folder / "log.csv").write_text("time_s,u,v\n" + "\n".join(rows) + "\n")
    return folder


def test_identify_is_byte_identical(tmp_path, open_loop_log):
    log = open_loop_log / "log.csv"
    options = ["--input-col", "u", "--output-col", "v", "--output-kind", "velocity"]
    options += ["--excitation", open_loop_log / "signal.json", "--no-friction"]
    texts = _twice(
        tmp_path, lambda d: ["identify", log, *options, "-o", d / "model.json"], "model.json"
    )
    assert texts[0] == texts[1]
    axis = json.loads(texts[0])["axes"][0]
    assert axis["method"] == "sigcomp"
    assert axis["J"] == pytest.approx(0.01, rel=0.02) and axis["B"] == pytest.approx(0.2, rel=0.02)


@pytest.fixture(scope="module")
def scara_model_json(tmp_path_factory, scara_params):
    """The built-in robot's true axis values at the paper-sim start, with 2 % stderrs."""
    from smcid.smc_design.plant._scara import ScaraModel
    from smcid.smc_design.plant._trajectory import paper_trajectory
    from smcid.smc_design.workflows._experiments import true_model

    start = paper_trajectory("paper-sim", scara_params).start
    model = true_model(ScaraModel(scara_params), start, rel_stderr=0.02, n_samples=5000)
    path = tmp_path_factory.mktemp("scara") / "model.json"
    path.write_text(json.dumps(model.to_dict(), indent=2))
    return path


@pytest.fixture(scope="module")
def gains_texts(tmp_path_factory, scara_model_json):
    tmp_path = tmp_path_factory.mktemp("design")
    return _twice(
        tmp_path,
        lambda d: ["design", scara_model_json, "--payload-max", 6, "-o", d / "gains.json"],
        "gains.json",
    )


def test_design_is_byte_identical(gains_texts):
    assert gains_texts[0] == gains_texts[1]
    assert json.loads(gains_texts[0])["schema"] == "smcid.gains/1"


@pytest.mark.slow
def test_validate_with_monte_carlo_is_byte_identical(
    tmp_path, gains_texts, scara_model_json, scara_files
):
    gains = tmp_path / "gains.json"
    gains.write_bytes(gains_texts[0])
    short = scara_files.short_log
    options = ["--controllers", "smc,pd", "--payload", 2, "--trajectory", short]
    options += ["--monte-carlo", 3, "--seed", 11, "--model", scara_model_json]
    # Exit 3: 0.3 s of the move end before SMC is within the paper's 1 mm, so validate's own
    # check fails; the files are written all the same.
    texts = _twice(
        tmp_path,
        lambda d: ["validate", gains, *options, "-o", d / "out"],
        "out/validation.json",
        code=3,
    )
    assert texts[0] == texts[1]
    data = json.loads(texts[0])
    assert data["monte_carlo"]["n_draws"] == 3
    # A different seed draws different robots: the seed is really used.
    other = tmp_path / "c"
    _smcid(
        "validate",
        gains,
        *options[:-4],
        "--seed",
        12,
        "--model",
        scara_model_json,
        "-o",
        other,
        hash_seed=1,
        code=3,
    )
    assert (other / "validation.json").read_bytes() != texts[0]
