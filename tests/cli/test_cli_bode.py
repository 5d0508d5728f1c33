"""`smcid bode` and `smcid identify --bode` through click's CliRunner."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bode")
    rng = np.random.default_rng(4)
    n, fs, J, B = 6000, 1000.0, 0.02, 0.2
    u = rng.standard_normal(n)
    a = math.exp(-B / (J * fs))
    v = signal.lfilter([0.0, (1 - a) / B], [1.0, -a], u) + 0.01 * rng.standard_normal(n)
    t = np.arange(n) / fs
    log = root / "log.csv"
    log.write_text(
        "time_s,u,v\n"
        + "".join(f"{ti:.6f},{ui:.17g},{vi:.17g}\n" for ti, ui, vi in zip(t, u, v, strict=True))
    )
    model = root / "model.json"
    res = CliRunner().invoke(
        main,
        [
            "identify",
            str(log),
            "--input-col",
            "u",
            "--output-col",
            "v",
            "--output-kind",
            "velocity",
            "--no-friction",
            "-o",
            str(model),
        ],
    )
    assert res.exit_code == 0, res.stderr
    return root, log, model


def _run(args):
    return CliRunner().invoke(main, args, catch_exceptions=False)


COLS = ["--input-col", "u", "--output-col", "v", "--output-kind", "velocity"]


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_bode_writes_png_and_svg(files, tmp_path, suffix):
    _, log, model = files
    out = tmp_path / f"bode{suffix}"
    res = _run(["bode", str(model), str(log), *COLS, "-o", str(out), "--reference", str(model)])
    assert res.exit_code == 0, res.stderr
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG") if suffix == ".png" else b"<svg" in data[:2000]


def test_identify_bode_option_writes_plot_and_model(files, tmp_path):
    _, log, _ = files
    out = tmp_path / "b.png"
    res = _run(["identify", str(log), *COLS, "--no-friction", "--bode", str(out)])
    assert res.exit_code == 0, res.stderr
    assert out.read_bytes().startswith(b"\x89PNG")
    assert json.loads(res.stdout)["schema"] == "smcid.model/1"


def test_bad_suffix_is_a_usage_error(files, tmp_path):
    _, log, model = files
    res = _run(["bode", str(model), str(log), *COLS, "-o", str(tmp_path / "b.jpg")])
    assert res.exit_code == 2
    assert "must end in .png or .svg" in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_axis_missing_from_model_is_an_error(files, tmp_path):
    _, log, model = files
    res = _run(
        ["bode", str(model), str(log), *COLS, "--axis", "wrist", "-o", str(tmp_path / "b.png")]
    )
    assert res.exit_code == 1
    assert res.stderr.strip() == "Error: axis='wrist' not in the model; known axes: axis1"
    assert list(tmp_path.iterdir()) == []


def test_invalid_model_file_is_an_error(files, tmp_path):
    _, log, _ = files
    bad = tmp_path / "model.json"
    bad.write_text(json.dumps({"schema": "smcid.model/1", "axes": [{"name": "axis1"}]}))
    res = _run(["bode", str(bad), str(log), *COLS, "-o", str(tmp_path / "b.png")])
    assert res.exit_code == 1
    assert "is missing key(s) method" in res.stderr and res.stderr.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.json"]


def test_one_file_per_axis_for_several_axes(files, tmp_path):
    _, one, _ = files
    # Two axes need two output columns (one column is one axis): the second a copy of v.
    lines = one.read_text().splitlines()
    log = tmp_path / "two.csv"
    log.write_text("\n".join(f"{line},{line.rsplit(',', 1)[1]}" for line in lines) + "\n")
    log.write_text(log.read_text().replace("time_s,u,v,v", "time_s,u,v,v2", 1))
    res = _run(
        [
            "identify",
            str(log),
            "--input-col",
            "u",
            "--output-col",
            "v",
            "--input-col",
            "u",
            "--output-col",
            "v2",
            "--axis",
            "a",
            "--axis",
            "b",
            "--output-kind",
            "velocity",
            "--no-friction",
            "--bode",
            str(tmp_path / "bode.svg"),
        ]
    )
    assert res.exit_code == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bode_a.svg", "bode_b.svg", "two.csv"]
