"""docs/formats.md documents every key smcid writes: each file is written by the real commands
on a tiny simulated case, and every top-level and per-axis key it holds (and the keys of the
blocks the reference lists one by one) must appear as code in that file's section of
docs/formats.md. A new key without its documentation fails here, naming the file and the key.
"""

import json
import re
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify.fleet import SyntheticFleet, _config
from smcid.identify.fleet._synthetic import SCARA_AXES, fleet_config, manifest_text, write_robot_day
from smcid.smc_design import plant
from smcid.smc_design.plant import _description, _instruments

FORMATS = Path(__file__).resolve().parents[1] / "docs" / "formats.md"
FS_HZ = 1000.0


def _sections() -> dict[str, str]:
    """``## heading`` -> its text (up to the next ``## ``)."""
    text = FORMATS.read_text(encoding="utf-8")
    parts = re.split(r"^## (.+)$", text, flags=re.M)
    return {parts[i].strip(): parts[i + 1] for i in range(1, len(parts), 2)}


def _documented(section: str) -> set[str]:
    """Every name a section shows as code: inline code spans (split at separators, so that
    ``J_stderr`` and ``{phi, slope, rho}`` both count) and the keys of its JSON examples."""
    text = _sections()[section]
    names = set(re.findall(r'"([A-Za-z_][\w]*)"\s*:', text))
    prose = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    for span in re.findall(r"`([^`]+)`", prose):
        names.update(re.findall(r"[A-Za-z_]\w*", span))
    return names


def _missing(section: str, keys) -> list[str]:
    return sorted(set(keys) - _documented(section))


def _run(*args) -> None:
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code in (0, 3), (args[0], result.exit_code, result.output)


def _closed_loop_log(path: Path) -> None:
    """8 s of a rotary axis with Coulomb friction and an offset in a PD loop (k = 1, N·m)."""
    t = np.arange(8000) / FS_HZ
    q_ref = 0.4 * np.sin(2 * np.pi * 0.35 * t) + 0.15 * np.sin(2 * np.pi * 1.1 * t)
    axis = plant.AxisPlant(J=0.05, B=0.2, k=1.0, Fc=0.3, offset=0.05, joint_range=(-1.5, 1.5))
    run = plant.simulate_axis(
        axis, 0.2 * np.random.default_rng(1).standard_normal(t.size), fs_hz=FS_HZ,
        loop=plant.PositionLoop(kp=40.0, kd=2.0), q_ref=q_ref, dq_ref=np.gradient(q_ref, t),
        encoder_step=2 * np.pi / 2**16, seed=1,
    )  # fmt: skip
    _write_csv(path, run)


def _write_csv(path: Path, run) -> None:
    table = np.column_stack([run.t_s, run.u, run.q_meas])
    np.savetxt(path, table, delimiter=",", header="time_s,u,q", comments="", fmt="%.12g")


PLANT = {
    "schema": "smcid.plant/1",
    "axes": [
        {"name": "x", "linear": False, "F_min": -0.5, "F_max": 0.5, "qd_max": 1.0,
         "qdd_max": 5.0, "u_max": 10.0, "range": [-1.5, 1.5], "force_unit": "N*m",
         "F_rest": [-0.4, 0.4], "J_range": [0.049, 0.051], "dF_dq_max": 0.0,
         "measurement": {"encoder_step": 1e-5, "delay_samples": 0},
         "actuator": {"resolution": 0.001, "bandwidth_hz": 800.0, "delay_samples": 0}}
    ],
}  # fmt: skip


@pytest.fixture(scope="module")
def written(tmp_path_factory, scara_files):
    """Every JSON file smcid writes, parsed, by name; and the fleet database's path."""
    root = tmp_path_factory.mktemp("formats")
    out = {}
    _run("excite", "-o", root / "tsp.csv", "--n-samples", 512, "--periods", 4, "--bias", 0.5)
    _run("excite", "-o", root / "rec.csv", "--protocol", "reciprocating", "--stroke", 0.25,
         "--speed", 0.2, "--n-samples", 256, "--amplitude", 0.1, "--periods", 2)  # fmt: skip
    out["signal.json"] = json.loads((root / "tsp.json").read_text())
    out["protocol signal.json"] = json.loads((root / "rec.json").read_text())

    # Open loop on the TSP (signal compression) and closed loop (IDIM).
    signal = json.loads((root / "tsp.json").read_text())
    u = np.loadtxt(root / "tsp.csv", delimiter=",", skiprows=1)[:, 1]
    axis = plant.AxisPlant(J=0.02, B=0.2, k=1.0, Fc=0.05)
    _write_csv(root / "tsp_log.csv", plant.simulate_axis(axis, u, fs_hz=signal["fs_hz"], seed=2))
    _run("identify", root / "tsp_log.csv", "--input-col", "u", "--output-col", "q", "--axis",
         "x", "--excitation", root / "tsp.json", "-o", root / "sigcomp.json")  # fmt: skip
    out["sigcomp model.json"] = json.loads((root / "sigcomp.json").read_text())
    _closed_loop_log(root / "log.csv")
    _run("identify", root / "log.csv", "--input-col", "u", "--output-col", "q", "--axis", "x",
         "--gain", 1.0, "--input-unit", "N*m", "-o", root / "model.json")  # fmt: skip
    out["model.json"] = json.loads((root / "model.json").read_text())
    _run("compare", root / "model.json", root / "log.csv", "--input-col", "u", "--output-col",
         "q", "--axis", "x", "-o", root / "compare.json")  # fmt: skip
    out["compare.json"] = json.loads((root / "compare.json").read_text())

    (root / "plant.json").write_text(json.dumps(PLANT))
    _run("design", root / "model.json", "--plant", root / "plant.json", "-o", root / "gains.json")
    out["gains.json"] = json.loads((root / "gains.json").read_text())
    out["scara gains.json"] = json.loads(scara_files.gains.read_text())
    _run("plant", "scara", "--model", scara_files.model, "-o", root / "scara_plant.json")
    out["scara plant.json"] = json.loads((root / "scara_plant.json").read_text())
    _run("validate", root / "gains.json", "--plant", root / "plant.json", "--controllers",
         "smc", "--monte-carlo", 2, "-o", root / "val")  # fmt: skip
    out["validation.json"] = json.loads((root / "val" / "validation.json").read_text())

    fleet = SyntheticFleet(n_robots=2, seed=3, axes=SCARA_AXES[:1])
    rows = [write_robot_day(root / "fleet", fleet, r, d, seconds=10.0) for r in
            fleet.robot_names() for d in range(8)]  # fmt: skip
    (root / "fleet" / "manifest.csv").write_text(manifest_text(rows))
    (root / "fleet.json").write_text(json.dumps(fleet_config(fleet).to_dict()))
    _run("fleet", "identify", root / "fleet" / "manifest.csv", "--config", root / "fleet.json",
         "--db", root / "fleet.sqlite", "--serial")  # fmt: skip
    _run("fleet", "drift", "--db", root / "fleet.sqlite", "--baseline-logs", 5, "-o",
         root / "drift.json")  # fmt: skip
    out["drift.json"] = json.loads((root / "drift.json").read_text())
    out["fleet.json"] = json.loads((root / "fleet.json").read_text())
    out["fleet.sqlite"] = root / "fleet.sqlite"
    return out


def _axes_keys(document, list_key="axes"):
    return {key for entry in document[list_key] for key in entry}


def test_signal_json_keys_are_documented(written):
    signal, protocol = written["signal.json"], written["protocol signal.json"]
    keys = {*signal, *protocol, *protocol["signal"], *_axes_keys(protocol, "windows")}
    assert _missing("signal.csv and signal.json", keys) == []


def test_model_json_keys_are_documented(written):
    for name in ("model.json", "sigcomp model.json"):
        model = written[name]
        assert _missing("model.json", {*model, *_axes_keys(model)}) == [], name
    axis = written["model.json"]["axes"][0]
    friction = axis["friction"]
    blocks = {*friction, *friction["curve"], *friction["selection"]}
    blocks |= {key for c in friction["selection"]["candidates"] for key in c}
    assert _missing("model.json", blocks) == []
    # The IDIM diagnostics the reference lists one by one (a method's own extras aside).
    diagnostics = axis["diagnostics"]
    checks = ("sensitivity", "cutoff_choice", "delay_check", "timing_check", "rest_check")
    listed = {*diagnostics, *(key for check in checks for key in diagnostics[check])}
    assert _missing("model.json", listed) == []


def test_compare_json_keys_are_documented(written):
    compare = written["compare.json"]
    axis = compare["axes"][0]
    keys = {*compare, *axis, *axis["residual"], *axis["residual"]["test"], *axis["prefilter"]}
    keys |= {key for term in axis["residual"]["test"]["terms"].values() for key in term}
    keys |= {*compare["models"][0], *_axes_keys(compare, "ranking")}
    keys |= {key for r in compare["ranking"] for entry in r["order"] for key in entry}
    assert _missing("compare.json", keys) == []


def test_plant_json_keys_are_documented(written):
    for document in (PLANT, written["scara plant.json"]):
        assert _missing("plant.json", {*document, *_axes_keys(document)}) == []
    # Every key the strict reader accepts, the sensor's and the drive's included.
    accepted = {*_description.AXIS_KEYS, *_instruments.MEASUREMENT_KEYS}
    assert _missing("plant.json", accepted | {*_instruments.ACTUATOR_KEYS}) == []


def test_gains_json_keys_are_documented(written):
    for name in ("gains.json", "scara gains.json"):
        gains = written[name]
        keys = {*gains, *_axes_keys(gains)}
        for axis in gains["axes"]:
            blocks = [v for k, v in axis.items() if isinstance(v, dict) and k != "margins"]
            keys |= {key for block in blocks for key in block}
        assert _missing("gains.json", keys) == [], name


def test_validation_json_keys_are_documented(written):
    validation = written["validation.json"]
    keys = {*validation, *_axes_keys(validation, "runs"), *validation["trajectory"]}
    keys |= _axes_keys(validation, "existence_grid") | _axes_keys(validation, "checks")
    keys |= {*validation["monte_carlo"]}
    assert _missing("validation.json", keys) == []


def test_fleet_json_keys_are_documented(written):
    config = written["fleet.json"]
    keys = {*config, *_config._TOP_KEYS, *_config._MODEL_KEYS, *_config._AXIS_KEYS}
    keys |= {*_config._AXIS_OUTPUT_KEYS}
    keys |= {key for model in config["models"].values() for key in model}
    assert _missing("fleet.json", keys) == []


def test_fleet_database_tables_and_columns_are_documented(written):
    with sqlite3.connect(written["fleet.sqlite"]) as db:
        names = [row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type IN "
                                              "('table', 'view')")]  # fmt: skip
        columns = {c[1] for name in names for c in db.execute(f"PRAGMA table_info({name})")}
        logs = db.execute("SELECT COUNT(*) FROM logs").fetchone()[0]
    assert logs == 16
    assert _missing("The fleet database", {*names, *columns}) == []


def test_drift_json_keys_are_documented(written):
    drift = written["drift.json"]
    keys = set(drift)
    for value in drift.values():
        entries = value if isinstance(value, list) else [value]
        keys |= {key for entry in entries if isinstance(entry, dict) for key in entry}
    assert drift["series"]["monitored"] > 0
    assert _missing("drift.json", keys) == []


def test_the_check_finds_an_undocumented_key_and_reads_one_section_only():
    assert _missing("model.json", ["J", "not_a_documented_key"]) == ["not_a_documented_key"]
    # plant.json's F_rest is documented there, not in model.json's section.
    assert _missing("plant.json", ["F_rest"]) == []
    assert _missing("model.json", ["F_rest"]) == ["F_rest"]
