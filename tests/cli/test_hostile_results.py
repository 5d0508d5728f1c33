"""Never lie: a result that cannot be right never leaves as a success.

- Physically impossible estimates (J <= 0, B < 0, Fc < 0 beyond its error bar): identify
  writes the model and exits 3 naming the likely cause; design refuses such a model (exit 1)
  naming the same causes.
- validate exits 3 when its own comparison checks fail (the files are written).
- A log whose rate is a power of 1000 away from its excitation's is refused with the
  ``--time-unit`` hint; a compression that finds no decaying response names the axis and why.
- validate with two trajectory files of the same name keeps each one's figures.
- An exception nothing expected still ends as one line (exit 1), not a traceback.
"""

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main

COLS = ["--input-col", "u", "--output-col", "q"]


def _log(folder, name, transform):
    """``log.csv`` of the hostile inputs with its (u, q) columns transformed."""
    lines = (folder / "log.csv").read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    t = np.array([float(r[0]) for r in rows])
    u = np.array([float(r[1]) for r in rows])
    q = np.array([float(r[2]) for r in rows])
    u, q = transform(t, u, q)
    cells = zip(t, u.tolist(), q.tolist(), strict=True)
    text = "".join(f"{a:.6f},{b!r},{c!r}\n" for a, b, c in cells)
    (folder / name).write_text("time_s,u,q\n" + text)
    return folder / name


def _reversed_output(t, u, q):
    return u, -q


def _reversed_input(t, u, q):
    return -u, q


def _plain(t, u, q):
    return u, q


def _velocity_as_position(t, u, q):
    return u, np.gradient(q, t)


#: (log transform, extra options, fragments of the quality-check line).
IMPOSSIBLE = {
    "output sign reversed (IDIM)": (
        _reversed_output,
        ["--method", "idim"],
        ["J=-0.02", "<= 0, B=-0.2", "< 0 is not physical", "opposite signs"],
    ),
    "input sign reversed (IDIM)": (
        _reversed_input,
        ["--method", "idim"],
        ["is not physical", "input and the output have opposite signs"],
    ),
    "a negative --gain": (
        _plain,
        ["--method", "idim", "--gain", "-2"],
        ["J=-0.04", "is not physical: the drive gain k=-2 is negative: check the sign of --gain"],
    ),
    "a velocity column read as a position (IDIM)": (
        _velocity_as_position,
        ["--method", "idim"],
        ["is not physical", "velocity read as a position"],
    ),
    "a negative --gain with the excitation": (
        _plain,
        ["--gain", "-1", "--excitation", "{in}/log.signal.json"],
        ["is not physical: the drive gain k=-1 is negative"],
    ),
}


@pytest.mark.parametrize("case", sorted(IMPOSSIBLE))
def test_an_impossible_estimate_is_written_and_fails_the_check_naming_the_cause(
    case, inputs_copy, assert_hostile_failure
):
    transform, extra, fragments = IMPOSSIBLE[case]
    log = _log(inputs_copy, "odd.csv", transform)
    out = inputs_copy / "odd_model.json"
    extra = [a.format(**{"in": inputs_copy}) for a in extra]
    result = CliRunner().invoke(main, ["identify", str(log), *COLS, *extra, "-o", str(out)])
    assert isinstance(result.exception, SystemExit) and result.exit_code == 3, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1 and "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in errors[0], errors[0]
    model = json.loads(out.read_text())
    assert json.loads(result.stdout) == model and model["axes"][0]["J"] <= 0
    # design must never accept it
    design = CliRunner().invoke(main, ["design", str(out), "-o", str(inputs_copy / "g.json")])
    assert_hostile_failure(design, "J=-", "must be > 0 (not physical", "opposite signs", code=1)
    assert not (inputs_copy / "g.json").exists()


def test_the_quality_check_does_not_take_abs_of_J(axis_model):
    from smcid.identify._quality import quality_failures

    axis = axis_model("axis1", -0.5, 10.0, J_stderr=0.001, B_stderr=0.01)
    failures = quality_failures(axis)
    assert len(failures) == 1 and "J=-0.5 <= 0 is not physical" in failures[0]


@pytest.mark.parametrize(
    ("fc", "stderr", "fails"), [(-0.1, 0.01, True), (-0.01, 0.01, False), (-1e-9, None, True)]
)
def test_negative_coulomb_friction_fails_only_beyond_three_standard_errors(fc, stderr, fails):
    from smcid.identify._model import AxisModel
    from smcid.identify._parameters import ParameterEstimate
    from smcid.identify._quality import physical_failures

    parameters = ParameterEstimate(J=0.02, B=0.2, Fc=fc, Fc_stderr=stderr)
    axis = AxisModel(
        name="a", method="idim", k=1.0, parameters=parameters, delay_s=0.0, fit_percent=99.0,
        fs_hz=1000.0, n_samples=2000,
    )  # fmt: skip
    failures = physical_failures(axis)
    assert bool(failures) == fails
    if fails:
        assert f"Fc={fc:.6g} < 0 beyond 3 standard errors" in failures[0]


def test_a_sign_reversed_compression_log_names_the_axis_and_the_cause(
    inputs_copy, assert_hostile_failure
):
    log = _log(inputs_copy, "rev.csv", _reversed_output)
    shutil.copyfile(inputs_copy / "log.signal.json", inputs_copy / "rev.signal.json")
    out = inputs_copy / "m.json"
    args = ["identify", str(log), *COLS, "--axis", "x", "--excitation"]
    result = CliRunner().invoke(main, [*args, str(inputs_copy / "rev.signal.json"), "-o", str(out)])
    assert_hostile_failure(
        result,
        "axis 'x': no decaying first-order response found",
        "low-frequency gain is negative: the input and the output have opposite signs",
        code=1,
    )
    assert not out.exists()


@pytest.mark.parametrize(("factor", "shown"), [(1000.0, "0.001 times"), (1e-3, "1000 times")])
def test_a_log_in_the_wrong_time_unit_gets_the_time_unit_hint(
    factor, shown, inputs_copy, assert_hostile_failure
):
    lines = (inputs_copy / "log.csv").read_text().splitlines()
    rows = [line.split(",", 1) for line in lines[1:]]
    body = "".join(f"{float(t) * factor:.9g},{rest}\n" for t, rest in rows)
    log = inputs_copy / "scaled.csv"
    log.write_text("time_s,u,q\n" + body)
    args = ["identify", str(log), *COLS, "--excitation", str(inputs_copy / "log.signal.json")]
    result = CliRunner().invoke(main, [*args, "-o", str(inputs_copy / "m.json")])
    assert_hostile_failure(
        result, shown, "the time column is in another unit than --time-unit says", code=1
    )


def test_validate_exits_3_when_its_own_checks_fail(inputs_copy):
    out = inputs_copy / "val"
    args = ["validate", str(inputs_copy / "gains.json"), "--controllers", "smc", "--payload", "1e6"]
    args += ["--trajectory", str(inputs_copy / "short.csv"), "-o", str(out)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 3, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1
    assert "Validation check(s) failed: smc end-effector max error (mm) <= 1" in errors[0]
    summary = json.loads(result.stdout)
    passed = {c["check"]: c["passed"] for c in summary["checks"]}
    assert passed["smc end-effector max error (mm) <= 1"] is False
    for check in (c for c, ok in passed.items() if not ok):
        assert check in errors[0]
    assert (out / "validation.json").is_file()


def test_two_trajectory_files_of_one_name_keep_their_own_figures(inputs_copy):
    for sub in ("a", "b"):
        (inputs_copy / sub).mkdir()
        shutil.copyfile(inputs_copy / "short.csv", inputs_copy / sub / "move.csv")
    out = inputs_copy / "val"
    args = ["validate", str(inputs_copy / "gains.json"), "--controllers", "pd", "--payload", "0"]
    for sub in ("a", "b"):
        args += ["--trajectory", str(inputs_copy / sub / "move.csv")]
    result = CliRunner().invoke(main, [*args, "-o", str(out)])
    assert result.exit_code == 0, result.stderr
    files = json.loads(result.stdout)["files"]
    assert len(files) == len(set(files)) == 7
    assert "tracking_errors_move_0kg.png" in files and "tracking_errors_move_0kg_2.png" in files
    assert sorted(p.name for p in out.iterdir()) == sorted(files)


@pytest.mark.parametrize(
    ("exc", "fragment"),
    [
        (KeyError("boom"), "unexpected KeyError: 'boom' (a bug in smcid: please report it"),
        (ZeroDivisionError("float division by zero"), "unexpected ZeroDivisionError"),
        (MemoryError(), "out of memory: the input or an option is too large"),
    ],
)
def test_an_unexpected_exception_is_one_line_not_a_traceback(
    exc, fragment, inputs_copy, monkeypatch, snapshot, assert_hostile_failure
):
    """The last resort: every known cause has its own check, this catches the rest."""
    import smcid.smc_design.design._scara_design

    def broken(*args, **kwargs):
        raise exc

    monkeypatch.setattr(smcid.smc_design.design._scara_design, "design_for_scara", broken)
    before = snapshot(inputs_copy)
    args = ["design", str(inputs_copy / "model.json"), "-o", str(inputs_copy / "g.json")]
    assert_hostile_failure(CliRunner().invoke(main, args), fragment, code=1)
    assert snapshot(inputs_copy) == before
