"""The reciprocating protocol through the CLI: excite writes it, identify and bode read it."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._protocol import ReciprocatingProtocol, load_excitation, reciprocating
from smcid.sigcomp._signals import oatsp, signal_to_json
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis

PLANT = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.4, offset=0.05)
LOOP = PositionLoop.for_bandwidth(PLANT, 5.0, derivative_cutoff_hz=200.0)
RECIPROCATING = ["--protocol", "reciprocating", "--stroke", "1.0", "--speed", "0.25382"]


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _write_log(path, u, q):
    t = np.arange(u.size) / 1000.0
    table = np.column_stack([t, u, q])
    np.savetxt(path, table, fmt="%.12g", delimiter=",", header="time_s,u,q", comments="")


@pytest.fixture(scope="module")
def protocol_files(tmp_path_factory):
    """signal.csv/json from the CLI and a log of the stick-slip axis playing them."""
    folder = tmp_path_factory.mktemp("protocol")
    result = invoke("excite", "-o", folder / "signal.csv", *RECIPROCATING, "--amplitude", 1.5,
                    "--periods", 24)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    protocol = load_excitation(folder / "signal.json")
    q_ref, dq_ref = protocol.reference()
    run = simulate_axis(
        PLANT, protocol.waveform(), loop=LOOP, q_ref=q_ref, dq_ref=dq_ref, q0=0.2,
        encoder_step=1e-5, noise_std=3e-6, seed=2,
    )  # fmt: skip
    _write_log(folder / "log.csv", run.u, run.q_meas)
    return folder, json.loads(result.stdout), protocol


def test_excite_reciprocating_writes_q_ref_and_the_protocol(protocol_files):
    folder, summary, protocol = protocol_files
    assert summary["protocol"] == "reciprocating"
    assert (summary["strokes"], summary["periods_per_stroke"], summary["periods"]) == (8, 3, 24)
    assert summary["q_ref_max"] == 1.0 and summary["n_samples"] == 1024
    lines = (folder / "signal.csv").read_text().splitlines()
    assert lines[0] == "time_s,u,q_ref"
    table = np.loadtxt(lines[1:], delimiter=",")
    q_ref, _ = protocol.reference()
    np.testing.assert_array_equal(table[:, 2], q_ref)
    np.testing.assert_array_equal(table[:, 1], protocol.waveform())
    document = json.loads((folder / "signal.json").read_text())
    assert document["schema"] == "smcid.protocol/1" and len(document["windows"]) == 8
    assert protocol == reciprocating(1.0, 0.25382, amplitude=1.5, periods=24)


def test_identify_reads_the_protocol_sidecar_and_is_within_half_a_percent(protocol_files):
    folder, _, _ = protocol_files
    out = folder / "model.json"
    result = invoke("identify", folder / "log.csv", "--input-col", "u", "--output-col", "q",
                    "--gain", 1, "-o", out, "--bode", folder / "bode.png")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert f"using the excitation sidecar {folder / 'signal.json'}" in result.stderr
    assert "reciprocating protocol found at sample 0" in result.stderr
    axis = json.loads(out.read_text())["axes"][0]
    assert axis["J"] == pytest.approx(PLANT.J, rel=0.005)
    assert axis["B"] == pytest.approx(PLANT.B, rel=0.005)
    assert axis["Fc"] == pytest.approx(PLANT.Fc, rel=0.03)
    assert axis["offset"] == pytest.approx(PLANT.offset, abs=0.01)
    assert axis["diagnostics"]["periods_used"] == 24
    assert (folder / "bode.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(("factor", "unit", "shown"), [(1000.0, "s", "0.001 times"),
                                                       (1.0, "ms", "1000 times")])  # fmt: skip
def test_a_protocol_log_in_the_wrong_time_unit_gets_the_time_unit_hint(
    protocol_files, tmp_path, factor, unit, shown
):
    # A drive log with its time in ms read as s, and one in s read as ms.
    folder, _, _ = protocol_files
    table = np.loadtxt(folder / "log.csv", delimiter=",", skiprows=1)
    table[:, 0] *= factor
    log = tmp_path / "log.csv"
    np.savetxt(log, table, fmt="%.12g", delimiter=",", header="time_s,u,q", comments="")
    out = tmp_path / "model.json"
    result = invoke("identify", log, "--input-col", "u", "--output-col", "q", "--time-unit",
                    unit, "--excitation", folder / "signal.json", "-o", out)  # fmt: skip
    assert result.exit_code == 1
    assert shown in result.stderr
    assert "the time column is in another unit than --time-unit says" in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_bode_draws_the_indirect_response_of_a_protocol_log(protocol_files, tmp_path):
    folder, _, _ = protocol_files
    model = tmp_path / "model.json"
    identified = invoke("identify", folder / "log.csv", "--input-col", "u", "--output-col", "q",
                        "-o", model)  # fmt: skip
    assert identified.exit_code == 0, identified.stderr
    plot = tmp_path / "bode.svg"
    result = invoke("bode", model, folder / "log.csv", "--input-col", "u", "--output-col", "q",
                    "--excitation", folder / "signal.json", "-o", plot)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "closed-loop compression" in plot.read_text()


def test_identify_exits_3_on_a_sticking_hold_and_names_the_remedy(tmp_path):
    signal = oatsp(4096, amplitude=1.0, periods=4, warmup=1)
    run = simulate_axis(PLANT, signal.waveform(), loop=LOOP, encoder_step=1e-5, noise_std=1e-5)
    _write_log(tmp_path / "hold.csv", run.u, run.q_meas)
    (tmp_path / "hold.signal.json").write_text(signal_to_json(signal), encoding="utf-8")
    result = invoke("identify", tmp_path / "hold.csv", "--input-col", "u", "--output-col", "q",
                    "-o", tmp_path / "model.json")  # fmt: skip
    assert result.exit_code == 3, result.stderr
    assert (tmp_path / "model.json").is_file()  # written, but flagged
    assert "the axis sticks" in result.stderr
    assert "smcid excite --protocol reciprocating" in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--protocol", "reciprocating", "--speed", "0.2"], "--stroke is required"),
        ([*RECIPROCATING, "--warmup", "1"], "--warmup applies to --protocol tsp"),
        ([*RECIPROCATING, "--bias", "0.5"], "--bias applies to --protocol tsp"),
        ([*RECIPROCATING, "--kind", "log"], "plays an OATSP: drop --kind log"),
        ([*RECIPROCATING, "--f-start", "1"], "--f-start applies to --kind log only"),
        (["--stroke", "1.0"], "--stroke applies to --protocol reciprocating only"),
        (["--settle", "0.2"], "--settle applies to --protocol reciprocating only"),
    ],
)
def test_misplaced_options_are_usage_errors(tmp_path, args, message, assert_clean_failure):
    result = invoke("excite", "-o", tmp_path / "s.csv", *args)
    assert_clean_failure(result, message, code=2)
    assert not (tmp_path / "s.csv").exists()


def test_a_stroke_too_short_is_a_data_error_with_the_sizes(tmp_path, assert_clean_failure):
    result = invoke("excite", "-o", tmp_path / "s.csv", "--protocol", "reciprocating",
                    "--stroke", "0.2", "--speed", "0.25")  # fmt: skip
    assert_clean_failure(result, "cannot hold settle_s = 0.5 s", "lengthen the stroke to >=")
    assert not (tmp_path / "s.csv").exists()


def test_excite_start_moves_the_strokes_inside_the_range(tmp_path):
    """--start puts the strokes at [start, start + stroke] (a slide's travel), not at 0."""
    out = tmp_path / "signal.csv"
    result = CliRunner().invoke(main, [
        "excite", "-o", str(out), "--protocol", "reciprocating", "--stroke", "0.2",
        "--speed", "0.1", "--position-unit", "m", "--n-samples", "256", "--start", "0.15",
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["start"] == 0.15
    assert (summary["q_ref_min"], summary["q_ref_max"]) == pytest.approx((0.15, 0.35))
    q_ref = np.loadtxt(out, delimiter=",", skiprows=1)[:, 2]
    assert q_ref.min() == pytest.approx(0.15, abs=1e-12) and q_ref.max() <= 0.35 + 1e-12
    sidecar = json.loads(out.with_suffix(".json").read_text())
    assert sidecar["start"] == 0.15 and sidecar["q_ref_range"] == pytest.approx([0.15, 0.35])
    # an old sidecar without the key reads as starting at 0
    del sidecar["start"]
    assert ReciprocatingProtocol.from_dict(sidecar).start == 0.0
    bad = CliRunner().invoke(main, ["excite", "-o", str(out), "--start", "0.1"])
    assert bad.exit_code == 2 and "--start applies to --protocol reciprocating only" in bad.output
