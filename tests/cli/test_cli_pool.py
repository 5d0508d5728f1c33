"""smcid identify RUN... --pool and smcid merge --pool: repeated runs, one model per axis."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from tests.identify import conftest as simulated

COLS = ["--input-col", "u", "--output-col", "q"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    rng = np.random.default_rng(3)
    paths = []
    for seed in range(3):
        b = 0.2 * (1 + 0.03 * rng.standard_normal())
        u = simulated.band_noise(8000, 5.0, rms=0.5, rng=np.random.default_rng(seed)) + 0.05
        run = simulated.simulate_axis(
            u, J=0.02, B=b, Fc=0.1, quantum=1e-5, drive_noise=0.01, seed=seed, substeps=4
        )
        path = folder / f"run{seed}.csv"
        t = np.arange(u.size) / 1000.0
        np.savetxt(path, np.column_stack([t, run.u, run.q]), delimiter=",",
                   header="time_s,u,q", comments="", fmt="%.12g")  # fmt: skip
        paths.append(path)
    return paths


def test_identify_pool_writes_one_axis_with_every_run(tmp_path, runs):
    out = tmp_path / "pooled.json"
    args = ["identify", *map(str, runs), *COLS, "--method", "idim", "--pool", "-o", str(out)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code in (0, 3), result.output
    axis = json.loads(out.read_text())["axes"][0]
    block = axis["diagnostics"]["pool"]
    assert block["runs"] == [str(p) for p in runs]
    assert axis["B"] == pytest.approx(block["parameters"]["B"]["mean"])
    assert len(block["parameters"]["B"]["runs"]) == 3
    assert "pooled from 3 runs" in result.stderr


def test_merge_pool_of_the_per_run_models_gives_the_same_pool(tmp_path, runs):
    files = []
    for path in runs:
        target = tmp_path / f"{path.stem}.json"
        CliRunner().invoke(
            main, ["identify", str(path), *COLS, "--method", "idim", "-o", str(target)]
        )
        files.append(str(target))
    merged = tmp_path / "merged.json"
    result = CliRunner().invoke(main, ["merge", *files, "--pool", "-o", str(merged)])
    assert result.exit_code == 0, result.output
    direct = tmp_path / "direct.json"
    CliRunner().invoke(main, ["identify", *map(str, runs), *COLS, "--method", "idim", "--pool",
                              "-o", str(direct)])  # fmt: skip
    a, b = (json.loads(p.read_text())["axes"][0] for p in (merged, direct))
    for name in ("J", "B", "Fc", "offset"):
        assert a[name] == pytest.approx(b[name], rel=1e-12)
        assert a[f"{name}_stderr"] == pytest.approx(b[f"{name}_stderr"], rel=1e-12)


def test_several_logs_without_pool_is_a_usage_error(runs):
    result = CliRunner().invoke(main, ["identify", str(runs[0]), str(runs[1]), *COLS])
    assert result.exit_code == 2
    assert "2 logs given: pass --pool to pool repeated runs" in result.stderr


def test_pool_of_one_log_is_a_usage_error(runs):
    result = CliRunner().invoke(main, ["identify", str(runs[0]), *COLS, "--pool"])
    assert result.exit_code == 2
    assert "--pool needs at least two logs" in result.stderr


def test_merge_pool_of_one_file_is_one_line(tmp_path, runs):
    target = tmp_path / "one.json"
    CliRunner().invoke(
        main, ["identify", str(runs[0]), *COLS, "--method", "idim", "-o", str(target)]
    )
    result = CliRunner().invoke(main, ["merge", str(target), "--pool"])
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "pooling needs at least two runs, got 1" in result.stderr


def test_pool_with_a_bode_plot_is_a_usage_error(tmp_path, runs):
    args = [
        "identify",
        str(runs[0]),
        str(runs[1]),
        *COLS,
        "--pool",
        "--bode",
        str(tmp_path / "b.png"),
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2
    assert "--bode applies to one log; plot each run with smcid bode" in result.stderr
    assert not (tmp_path / "b.png").exists()
