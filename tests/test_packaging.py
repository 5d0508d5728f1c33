"""The project installs as a normal (non-editable) wheel and works from any folder."""

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_every_package_folder_is_listed_in_pyproject():
    listed = set(_pyproject()["tool"]["setuptools"]["packages"])
    folders = {
        ".".join(("smcid", *init.parent.relative_to(ROOT).parts))
        for top in ("_common", "_cli", "data", "sigcomp", "identify", "smc_design")
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert listed == folders | {"smcid"}
    assert _pyproject()["tool"]["setuptools"]["package-dir"] == {"smcid": "."}
    assert _pyproject()["project"]["scripts"] == {"smcid": "smcid.cli:main"}


def test_the_wheel_installs_smcid_and_no_other_top_level_name(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("smcid-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    tops = {name.split("/")[0] for name in names if not name.split("/")[0].endswith(".dist-info")}
    assert tops == {"smcid"}
    expected = {"smcid/__init__.py", "smcid/cli.py", "smcid/_cli/_identify.py"}
    assert expected | {"smcid/data/scara_params.json"} <= set(names)
    assert not [name for name in names if name.startswith(("smcid/tests/", "smcid/bench/"))]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A wheel of the project installed in a fresh venv; its dependencies from this one.

    The venv sees the test environment's site-packages through a .pth file that names the
    folder only, so the editable install there (its own .pth files) is not loaded: the
    project's modules come from the wheel.
    """
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp.glob("smcid-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    Path(site, "test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps", wheel],
        check=True,
        capture_output=True,
    )
    return venv


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    return env


@pytest.mark.slow
def test_the_wheel_holds_the_data_and_not_the_repository(installed, tmp_path):
    probe = (
        "import smcid.data, smcid.identify as identify, smcid.smc_design.plant._params as p; "
        "print(identify.__file__); print(p.DEFAULT_PARAMS_PATH, p.DEFAULT_PARAMS_PATH.is_file())"
    )
    out = subprocess.run(
        [installed / "bin" / "python", "-c", probe],
        cwd=tmp_path,
        env=_clean_env(),
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split("\n")
    assert str(installed) in out[0] and str(ROOT) not in out[0]
    assert out[1].endswith("scara_params.json True") and str(installed) in out[1]


@pytest.fixture(scope="module")
def demo_elsewhere(installed, tmp_path_factory):
    """``smcid demo -o demo_out`` run by the installed wheel in a folder outside the checkout."""
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    run = subprocess.run(
        [installed / "bin" / "smcid", "demo", "-o", "demo_out"],
        cwd=elsewhere,
        env=_clean_env(),
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    return elsewhere, run.stdout


@pytest.mark.slow
def test_the_demo_runs_from_another_folder_and_matches_the_checkout(demo_elsewhere, demo_run):
    elsewhere, stdout = demo_elsewhere
    assert demo_run.exit_code == 0, demo_run.stderr
    table = [line for line in stdout.splitlines() if not line.startswith("Files in")]
    local = [line for line in demo_run.stdout.splitlines() if not line.startswith("Files in")]
    assert table == local
    summary = json.loads((elsewhere / "demo_out" / "summary.json").read_text())
    reference = json.loads((demo_run.folder / "summary.json").read_text())
    assert summary["identification"] == reference["identification"]
    assert summary["validation"] == reference["validation"]


def _readme_api_block() -> str:
    """The code block of the README's "Python API" section."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_has_a_python_api_example():
    block = _readme_api_block()
    compile(block, "README.md", "exec")
    assert "identify.identify_axis(" in block and "smc_design.validate(" in block


@pytest.mark.slow
def test_the_readme_python_api_runs_on_the_installed_wheel(installed, demo_elsewhere):
    """The README's example, as written, from the demo's folder; then its results are checked
    against the demo's truth (the check is appended, the example is not changed)."""
    elsewhere, _ = demo_elsewhere
    check = """
import json
truths = json.load(open("demo_out/logs/axis2.truth.json"))["truth"]
truth = next(a["J"] for a in truths if a["name"] == "axis2")
assert isinstance(axis, identify.AxisModel) and isinstance(plant, control.TransferFunction)
assert isinstance(model_frd, control.FrequencyResponseData)
assert isinstance(measured, control.FrequencyResponseData)
assert abs(axis.parameters.J - truth) < 4 * axis.parameters.J_stderr, (axis.parameters.J, truth)
errors = {(r.controller, r.payload_kg): r.metrics.ee_max_error_mm for r in report.runs}
assert set(errors) == {("smc", 0.0), ("smc", 8.0), ("pd", 0.0), ("pd", 8.0)}
assert max(errors["smc", 0.0], errors["smc", 8.0]) < 1.0 < errors["pd", 0.0], errors
print("checked")
"""
    run = subprocess.run(
        [installed / "bin" / "python", "-c", _readme_api_block() + check],
        cwd=elsewhere,
        env=_clean_env(),
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[-1] == "checked"
    assert lines[0].startswith("sigcomp ") and lines[0].endswith(" kg*m^2")
