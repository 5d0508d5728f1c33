"""`smcid identify` through click's CliRunner: results, warnings, exit codes and every error."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid.cli import main


def _good_rows(n=3000, seed=0):
    """An open-loop position log of J q'' + B q' = u (exact ZOH), as CSV text lines."""
    rng = np.random.default_rng(seed)
    fs = 1000.0
    u = signal.sosfiltfilt(signal.butter(4, 40.0, fs=fs, output="sos"), rng.standard_normal(n))
    J, B = 0.02, 0.2
    a = math.exp(-B / (J * fs))
    v = signal.lfilter([0.0, (1 - a) / B], [1.0, -a], u)
    vss = u / B
    dq = vss / fs + (v - vss) * (J / B) * (1 - a)
    q = np.concatenate([[0.0], np.cumsum(dq[:-1])])
    t = np.arange(n) / fs
    return ["time_s,u,q"] + [
        f"{ti:.6f},{ui:.17g},{qi:.17g}" for ti, ui, qi in zip(t, u, q, strict=True)
    ]


@pytest.fixture(scope="module")
def good_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "good.csv"
    path.write_text("\n".join(_good_rows()) + "\n")
    return path


def _run(args):
    return CliRunner().invoke(main, args, catch_exceptions=False)


def _identify(log, *options, output="q"):
    """``smcid identify log --input-col u --output-col <output> <options>``."""
    args = ["identify", str(log), "--input-col", "u", "--output-col", output]
    return _run([*args, *map(str, options)])


def test_identify_writes_model_json_and_stdout(good_csv, tmp_path):
    out = tmp_path / "model.json"
    res = _identify(good_csv, "--no-friction", "--method", "idim", "-o", out)
    assert res.exit_code == 0, res.stderr
    model = json.loads(out.read_text())
    assert json.loads(res.stdout) == model
    axis = model["axes"][0]
    assert model["schema"] == "smcid.model/1"
    assert axis["name"] == "axis1" and axis["method"] == "idim"
    assert axis["J"] == pytest.approx(0.02, rel=1e-2)
    assert axis["B"] == pytest.approx(0.2, rel=1e-2)
    assert axis["Fc"] == 0.0 and axis["Fc_stderr"] is None
    assert axis["fs_hz"] == 1000.0 and axis["n_samples"] == 3000
    assert "method idim" in res.stderr


def test_gain_and_axis_name_and_output_units(good_csv):
    res = _identify(
        good_csv, "--axis", "shoulder", "--gain", "2", "--no-friction", "--output-unit", "deg"
    )
    assert res.exit_code == 0, res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert axis["name"] == "shoulder" and axis["k"] == 2.0
    # q recorded in deg is read as rad * pi/180, so J and B (for k = 2) scale by 2 * 180/pi
    assert axis["J"] == pytest.approx(0.02 * 2 * 180 / math.pi, rel=1e-2)
    assert axis["units"]["J"] == "kg*m^2"


def test_two_axes_from_one_file(tmp_path):
    rows = _good_rows(n=2000)
    path = tmp_path / "two.csv"
    path.write_text(
        "\n".join(["time_s,u1,q1,u2,q2"] + [f"{r},{r.split(',', 1)[1]}" for r in rows[1:]]) + "\n"
    )
    res = _run(
        [
            "identify",
            str(path),
            "--input-col",
            "u1",
            "--output-col",
            "q1",
            "--input-col",
            "u2",
            "--output-col",
            "q2",
            "--axis",
            "a",
            "--axis",
            "b",
            "--no-friction",
        ]
    )
    assert res.exit_code == 0, res.stderr
    axes = json.loads(res.stdout)["axes"]
    assert [a["name"] for a in axes] == ["a", "b"]
    assert axes[0]["J"] == axes[1]["J"]


def test_axis_name_alone_selects_suffixed_columns(tmp_path):
    rows = _good_rows(n=2000)
    path = tmp_path / "named.csv"
    path.write_text("\n".join(["time_s,elbow_u,elbow_y", *rows[1:]]) + "\n")
    res = _run(["identify", str(path), "--axis", "elbow", "--no-friction"])
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["axes"][0]["name"] == "elbow"


def test_quality_failure_exits_3_after_writing(good_csv, tmp_path):
    out = tmp_path / "model.json"
    res = _identify(good_csv, "--no-friction", "--min-fit", "100", "-o", out)
    assert res.exit_code == 3
    assert out.exists()
    assert "Quality check failed" in res.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--input-col", "u"], "1 input column(s) but 0 output column(s)"),
        (["--input-col", "u", "--output-col", "q", "--axis", "a", "--axis", "b"], "2 axis name(s)"),
        ([], "give --input-col/--output-col pairs or --axis NAME"),
        (["--input-col", "u", "--output-col", "q", "--method", "magic"], "'magic' is not one of"),
        (
            ["--input-col", "u", "--output-col", "q", "--output-unit", "furlong"],
            "'furlong' is not one of",
        ),
        # An output unit is given once (every axis) or once per axis: twice for one axis used
        # to keep the last one, silently.
        (
            [
                "--input-col",
                "u",
                "--output-col",
                "q",
                "--output-unit",
                "mm",
                "--output-unit",
                "deg",
            ],
            "--output-unit given 2 times for 1 axis: give it once (all of them) or once per axis",
        ),
        (
            ["--input-col", "u", "--output-col", "q", "--time-unit", "ms", "--time-unit", "s"],
            "--time-unit given 2 times",
        ),
    ],
)
def test_usage_errors_exit_2(good_csv, args, message):
    res = _run(["identify", str(good_csv), *args])
    assert res.exit_code == 2
    assert message in res.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--output-unit", "counts"], "output_unit='counts' needs counts_per_unit"),
        (["--output-unit", "counts", "--counts-per-unit", "-3"], "counts_per_unit=-3.0 must be"),
        (
            ["--output-kind", "velocity", "--output-unit", "rad"],
            "output_kind='velocity' contradicts",
        ),
        (["--gain", "0"], "gain=0.0 must be a finite nonzero number"),
        (["--cutoff-hz", "900"], "cutoff_hz=900.0 must be in"),
        (["--jitter-tol", "2"], "jitter_tol=2.0 must be in (0, 0.5)"),
    ],
)
def test_option_errors_exit_1_with_one_line(good_csv, args, message):
    res = _identify(good_csv, *args)
    assert res.exit_code == 1
    assert res.stderr.count("\n") == 1 and message in res.stderr


def test_counts_are_scaled_to_radians(tmp_path):
    rows = _good_rows(n=2000)
    path = tmp_path / "counts.csv"
    path.write_text(
        "\n".join(
            [rows[0]]
            + [f"{t},{u},{float(q) * 1000.0!r}" for t, u, q in (r.split(",") for r in rows[1:])]
        )
        + "\n"
    )
    res = _identify(path, "--no-friction", "--output-unit", "counts", "--counts-per-unit", "1000")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["axes"][0]["J"] == pytest.approx(0.02, rel=1e-2)


@pytest.fixture(scope="module")
def tsp_dir(tmp_path_factory):
    """`smcid excite` output plus a velocity-biased log of a frictional axis, as an engineer has."""
    root = tmp_path_factory.mktemp("tsp")
    res = _run(
        [
            "excite",
            "-o",
            str(root / "signal.csv"),
            "--n-samples",
            "2048",
            "--stretch",
            "512",
            "--bias",
            "2",
            "--periods",
            "3",
            "--warmup",
            "1",
        ]
    )
    assert res.exit_code == 0, res.stderr
    sig = np.loadtxt(root / "signal.csv", delimiter=",", skiprows=1)
    t, u = sig[:, 0], sig[:, 1]
    J, B, fc, fs = 0.01, 0.1, 0.2, 1000.0
    # One-sign velocity: friction is a constant force, so the exact ZOH response of u - fc/1.
    a = math.exp(-B / (J * fs))
    v = signal.lfilter([0.0, (1 - a) / B], [1.0, -a], u - fc)
    (root / "log.csv").write_text(
        "time_s,u,v\n"
        + "".join(f"{ti:.6f},{ui:.17g},{vi:.17g}\n" for ti, ui, vi in zip(t, u, v, strict=True))
    )
    return root


def test_identify_uses_the_excitation_sidecar(tsp_dir):
    res = _identify(tsp_dir / "log.csv", "--output-kind", "velocity", output="v")
    assert res.exit_code == 0, res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert axis["method"] == "sigcomp"
    assert "sidecar" in res.stderr and "excitation known" in axis["method_reason"]
    # Fc comes from the DC balance F0 = k mean(u) - B mean(v) with the fitted B
    assert axis["J"] == pytest.approx(0.01, rel=1e-3)
    assert axis["B"] == pytest.approx(0.1, rel=1e-3)
    assert axis["Fc"] == pytest.approx(0.2, rel=1e-2)


def test_method_idim_ignores_the_sidecar(tsp_dir):
    res = _identify(
        tsp_dir / "log.csv",
        "--output-kind",
        "velocity",
        "--method",
        "idim",
        "--no-friction",
        output="v",
    )
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["axes"][0]["method"] == "idim"


def test_the_output_error_estimator_on_a_velocity_log_keeps_idim_with_a_warning(tsp_dir):
    args = ("--output-kind", "velocity", "--method", "idim", "--no-friction")
    res = _identify(tsp_dir / "log.csv", *args, "--estimator", "output-error", output="v")
    assert res.exit_code == 0, res.stderr
    axis = json.loads(res.stdout)["axes"][0]
    assert axis["estimator"] == "ls" and "output_error" not in axis["diagnostics"]
    assert (
        "estimator='output-error' kept the idim estimate: the output-error refinement "
        "simulates the position, and this is a velocity log"
    ) in res.stderr
    plain = json.loads(_identify(tsp_dir / "log.csv", *args, output="v").stdout)["axes"][0]
    assert axis["J"] == plain["J"] and axis["B"] == plain["B"]


def test_sigcomp_without_excitation_is_an_error(good_csv, tmp_path):
    res = _identify(good_csv, "--method", "sigcomp", "-o", tmp_path / "m.json")
    assert res.exit_code == 1
    assert res.stderr == "Error: method='sigcomp' needs the excitation signal (signal.json)\n"
    assert not (tmp_path / "m.json").exists()


def test_sigcomp_with_a_foreign_log_is_an_error(good_csv, tsp_dir):
    res = _identify(good_csv, "--method", "sigcomp", "--excitation", tsp_dir / "signal.json")
    assert res.exit_code == 1
    assert "method='sigcomp' impossible" in res.stderr and res.stderr.count("\n") == 1


def test_broken_sidecar_is_ignored_with_a_warning(tmp_path):
    rows = _good_rows(n=2000)
    (tmp_path / "log.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "signal.json").write_text("{broken")
    res = _identify(tmp_path / "log.csv", "--no-friction")
    assert res.exit_code == 0, res.stderr
    assert "Warning: ignoring the sidecar" in res.stderr
    assert json.loads(res.stdout)["axes"][0]["method"] == "idim"


def test_a_time_column_in_ms_read_as_seconds_exits_3(tmp_path):
    """The log's time in ms, --time-unit left at s: 1 Hz, J 1e6 too large; written, exit 3."""
    rows = _good_rows()
    path = tmp_path / "drive.csv"
    lines = [f"{1e3 * float(r.split(',')[0]):.3f},{r.split(',', 1)[1]}" for r in rows[1:]]
    path.write_text("\n".join(["time_ms,u,q", *lines]) + "\n")
    out = tmp_path / "model.json"
    res = _run(["identify", str(path), "--time-col", "time_ms", "--input-col", "u",
                "--output-col", "q", "--no-friction", "-o", str(out)])  # fmt: skip
    assert res.exit_code == 3, res.stderr
    assert json.loads(out.read_text())["axes"][0]["fs_hz"] == 1.0
    (error,) = [line for line in res.stderr.splitlines() if line.startswith("Error: ")]
    assert "fs_hz=1 Hz is below 50 Hz" in error and "--time-unit ms" in error
    res = _run(["identify", str(path), "--time-col", "time_ms", "--time-unit", "ms",
                "--input-col", "u", "--output-col", "q", "--no-friction"])  # fmt: skip
    assert res.exit_code == 0, res.stderr


@pytest.fixture(scope="module")
def mixed_units_csv(tmp_path_factory):
    """One log, three axes with the same motion logged as a drive would: counts of a rotary
    encoder (1e5 per rad), degrees, and counts of a linear scale (2000 per mm, the motion in m)."""
    rows = [line.split(",") for line in _good_rows()[1:]]
    t, u, q = (np.array([float(r[i]) for r in rows]) for i in range(3))
    table = np.column_stack([t, u, q * 1e5, u, np.degrees(q), u, q * 1e3 * 2000.0])
    path = tmp_path_factory.mktemp("mixed") / "mixed.csv"
    header = "time_s,a_u,a_y,b_u,b_y,c_u,c_y"
    np.savetxt(path, table, fmt="%.17g", delimiter=",", header=header, comments="")
    return path


MIXED = ["--axis", "a", "--axis", "b", "--axis", "c", "--method", "idim", "--no-friction"]


def test_each_axis_may_have_its_own_output_unit(mixed_units_csv):
    res = _run(["identify", str(mixed_units_csv), *MIXED,
                "--output-unit", "counts", "--output-unit", "deg", "--output-unit", "counts",
                "--counts-per-unit", "1e5", "--counts-per-unit", "2000",
                "--counts-unit", "rad", "--counts-unit", "mm"])  # fmt: skip
    assert res.exit_code == 0, res.stderr
    axes = {a["name"]: a for a in json.loads(res.stdout)["axes"]}
    for name in "abc":
        assert axes[name]["J"] == pytest.approx(0.02, rel=1e-2)
        assert axes[name]["B"] == pytest.approx(0.2, rel=1e-2)
    assert axes["a"]["units"]["J"] == axes["b"]["units"]["J"] == "V*s^2/rad"
    assert axes["c"]["units"]["J"] == "V*s^2/m"
    # The same as each axis read on its own with one unit.
    alone = _run(["identify", str(mixed_units_csv), "--axis", "c", "--method", "idim",
                  "--no-friction", "--output-unit", "counts", "--counts-per-unit", "2000",
                  "--counts-unit", "mm"])  # fmt: skip
    assert alone.exit_code == 0, alone.stderr
    assert json.loads(alone.stdout)["axes"][0] == axes["c"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            ["--output-unit", "deg", "--output-unit", "rad"],
            "--output-unit given 2 times for 3 axes",
        ),
        (
            ["--output-unit", "counts", "--output-unit", "deg", "--output-unit", "counts",
             "--counts-per-unit", "1", "--counts-per-unit", "2", "--counts-per-unit", "3"],
            "--counts-per-unit given 3 times for 2 axes in counts",
        ),
        (
            ["--output-unit", "counts", "--counts-per-unit", "1e5", "--counts-unit", "rad",
             "--counts-unit", "mm"],
            "--counts-unit given 2 times for 3 axes: give it once (all of them) or once per axis",
        ),
    ],
)  # fmt: skip
def test_per_axis_unit_options_of_the_wrong_count_are_usage_errors(
    mixed_units_csv, options, message
):
    res = _run(["identify", str(mixed_units_csv), *MIXED, *options])
    assert res.exit_code == 2
    assert message in res.stderr and "Traceback" not in res.stderr


def test_a_bad_unit_of_one_axis_is_named_with_the_axis(mixed_units_csv):
    res = _run(["identify", str(mixed_units_csv), *MIXED,
                "--output-unit", "counts", "--output-unit", "deg", "--output-unit", "rad/s",
                "--counts-per-unit", "1e5", "--output-kind", "position"])  # fmt: skip
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "Error: axis 'c': output_kind='position' contradicts output_unit='rad/s' (velocity)"
    )
    res = _run(["identify", str(mixed_units_csv), *MIXED,
                "--output-unit", "counts", "--output-unit", "deg", "--output-unit", "counts",
                "--counts-per-unit", "1e5", "--counts-per-unit", "-2"])  # fmt: skip
    assert res.exit_code == 1
    assert res.stderr.strip() == "Error: axis 'c': counts_per_unit=-2.0 must be a finite number > 0"
