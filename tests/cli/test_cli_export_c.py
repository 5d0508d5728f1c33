"""``smcid export-c`` through click's CliRunner: files, stdout, stderr and exit codes."""

import hashlib
import json
import re
import shutil
import subprocess

import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.smc_design.control._export_c import CFLAGS, HEADER_NAME, SOURCE_NAME, generate_c
from smcid.smc_design.control._smc import VARIANTS
from smcid.smc_design.design._gains_json import load_gains

FILES = (HEADER_NAME, SOURCE_NAME)


@pytest.fixture(scope="module")
def gains_dict(scara_design):
    """gains.json of a design on the built-in SCARA's true axis values (1 % standard errors)."""
    return scara_design.design.to_dict()


@pytest.fixture
def gains_file(scara_files):
    """That design as a file, shared: tests read it and never write it."""
    return scara_files.gains


def run(*args):
    return CliRunner().invoke(main, ["export-c", *[str(a) for a in args]])


def test_export_writes_header_and_source_and_reports_them(gains_file, tmp_path):
    out = tmp_path / "dsp"
    result = run(gains_file, "-o", out, "--variant", "smc-deadzone", "--real", "float")
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    summary = json.loads(result.stdout)
    digest = hashlib.sha256(gains_file.read_bytes()).hexdigest()
    assert summary == {
        "directory": str(out),
        "files": list(FILES),
        "variant": "smc-deadzone",
        "real": "float",
        "axes": ["axis1", "axis2", "axis3", "axis4"],
        "gains_file": "gains.json",
        "gains_sha256": digest,
        "law": "smc-deadzone",
    }
    expected = generate_c(
        load_gains(gains_file),
        variant="smc-deadzone",
        real="float",
        gains_file="gains.json",
        gains_sha256=digest,
    )
    assert {name: (out / name).read_text() for name in FILES} == expected.files
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES), "no temporary files left"


def test_written_files_compile_as_strict_c99(gains_file, tmp_path):
    out = tmp_path / "dsp"
    assert run(gains_file, "-o", out).exit_code == 0
    cc = shutil.which("cc")
    assert cc is not None, "cc is required to check the exported C"
    done = subprocess.run(
        [cc, *CFLAGS, "-c", str(out / SOURCE_NAME), "-o", str(tmp_path / "c.o")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr


def test_defaults_are_smc_and_double(gains_file, tmp_path):
    result = run(gains_file, "-o", tmp_path / "d")
    assert result.exit_code == 0, result.output
    header = (tmp_path / "d" / HEADER_NAME).read_text()
    assert " * Variant:     smc\n" in header and "#define SMCID_REAL double" in header


def test_same_input_gives_byte_identical_files(gains_file, tmp_path):
    copy_dir = tmp_path / "elsewhere"
    copy_dir.mkdir()
    copy = copy_dir / "gains.json"
    copy.write_bytes(gains_file.read_bytes())
    assert run(gains_file, "-o", tmp_path / "a").exit_code == 0
    assert run(copy, "-o", tmp_path / "b").exit_code == 0
    for name in FILES:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_existing_files_are_replaced(gains_file, tmp_path):
    out = tmp_path / "dsp"
    out.mkdir()
    (out / HEADER_NAME).write_text("old")
    assert run(gains_file, "-o", out, "--variant", "smc-plain").exit_code == 0
    assert "Variant:     smc-plain" in (out / HEADER_NAME).read_text()


def test_variant_choices_match_the_python_controller():
    command = main.commands["export-c"]
    variant = next(p for p in command.params if p.name == "variant")
    assert tuple(variant.type.choices) == VARIANTS


def _nan_gain(d):
    d["axes"][0]["alpha"]["se_pos"] = float("nan")


def _drop_key(d):
    del d["axes"][2]["M1L"]


def _wrong_schema(d):
    d["schema"] = "smcid.model/1"


def _wrong_convention(d):
    d["convention"] = "e = q_d - q"


def _no_axes(d):
    d["axes"] = []


@pytest.mark.parametrize(
    ("mutate", "pattern"),
    [
        (_nan_gain, r"axis 'axis1': alpha: se_pos=nan must be a finite number"),
        (_drop_key, r"axis 'axis3' is missing key\(s\) M1L"),
        (_wrong_schema, r"schema='smcid.model/1' must be 'smcid.gains/1'"),
        (_wrong_convention, r"convention='e = q_d - q' must be"),
        (_no_axes, r"axes=\[\] must be a non-empty list"),
    ],
)
def test_bad_gains_fail_with_one_line_and_write_nothing(gains_dict, tmp_path, mutate, pattern):
    data = json.loads(json.dumps(gains_dict))
    mutate(data)
    path = tmp_path / "gains.json"
    path.write_text(json.dumps(data))  # json writes NaN for nan, as a careless program would
    before = path.read_bytes()
    out = tmp_path / "dsp"
    result = run(path, "-o", out)
    assert result.exit_code == 1
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.stderr
    assert "Traceback" not in result.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists()
    assert path.read_bytes() == before


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("{not json", r"not valid JSON"),
        ("[1, 2]", r"top level must be an object, got list"),
    ],
)
def test_malformed_file_fails_with_one_line(tmp_path, text, pattern):
    path = tmp_path / "gains.json"
    path.write_text(text)
    out = tmp_path / "dsp"
    out.mkdir()
    (out / SOURCE_NAME).write_text("keep me")
    result = run(path, "-o", out)
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ")
    assert re.search(pattern, lines[0]), lines[0]
    assert sorted(p.name for p in out.iterdir()) == [SOURCE_NAME]
    assert (out / SOURCE_NAME).read_text() == "keep me", "an older export is left untouched"


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (["--variant", "pd"], r"Invalid value for '--variant'"),
        (["--real", "half"], r"Invalid value for '--real'"),
    ],
)
def test_bad_options_are_usage_errors(gains_file, tmp_path, args, pattern):
    out = tmp_path / "dsp"
    result = run(gains_file, "-o", out, *args)
    assert result.exit_code == 2
    assert re.search(pattern, result.stderr), result.stderr
    assert not out.exists()


def test_missing_output_and_missing_file_are_usage_errors(gains_file, tmp_path):
    result = run(gains_file)
    assert result.exit_code == 2 and "Missing option '-o'" in result.stderr
    result = run(tmp_path / "nope.json", "-o", tmp_path / "dsp")
    assert result.exit_code == 2 and "does not exist" in result.stderr
    assert not (tmp_path / "dsp").exists()


def test_output_that_is_a_file_is_a_usage_error(gains_file, tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("x")
    result = run(gains_file, "-o", target)
    assert result.exit_code == 2 and "is a file" in result.stderr
    assert target.read_text() == "x"


def test_export_warns_when_a_move_exceeds_the_recorded_rates(gains_file, tmp_path):
    ok = run(gains_file, "-o", tmp_path / "a", "--trajectory", "paper-sim")
    assert ok.exit_code == 0 and ok.stderr == "", ok.output
    header = (tmp_path / "a" / HEADER_NAME).read_text()
    assert " * Law:         Eq. 13-14 outside the boundary layer" in header
    assert "axis2: |dq_d| <= " in header and "#define SMCID_LOAD_ESTIMATE 1" in header
    # paper-exp moves axis 2 faster than paper-sim, which the gains were designed on
    result = run(gains_file, "-o", tmp_path / "b", "--trajectory", "paper-exp")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "b" / HEADER_NAME).is_file()
    warnings = result.stderr.splitlines()
    assert warnings and all(w.startswith("Warning: ") for w in warnings)
    assert any(
        w.startswith("Warning: axis2: |dq_d| reaches") and "paper-exp" in w for w in warnings
    )
