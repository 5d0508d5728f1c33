"""Out-of-range and unknown option values on every command: one clean error naming option and value.

Data-level checks (done by the library) exit 1 with stderr exactly one ``Error: ...`` line; the
option types click validates itself (choices, ranges, ints) exit 2 with click's usage text and
one ``Error: ...`` line. Either way: nothing on stdout, no output file, inputs unchanged.
"""

import hashlib
import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._signals import oatsp, signal_to_json
from tests.cli.conftest import tsp_log_text


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, scara_files):
    """model.json and gains.json of the built-in SCARA, a short position log and bad logs."""
    root = tmp_path_factory.mktemp("inputs")
    # Copies: every input in one folder, which each case hashes before and after.
    for shared in (scara_files.model, scara_files.gains, scara_files.short_log):
        shutil.copyfile(shared, root / shared.name)
    rng = np.random.default_rng(1)
    u = rng.standard_normal(2000)
    q = np.cumsum(np.cumsum(u)) / 1e6
    rows = [f"{i / 1000:.6f},{a:.17g},{b:.17g}" for i, (a, b) in enumerate(zip(u, q, strict=True))]
    (root / "log.csv").write_text("time_s,u,q\n" + "\n".join(rows) + "\n", encoding="utf-8")
    (root / "empty.csv").write_text("")
    # A log of the known test signal, its sidecar beside it: identify picks the compression.
    signal = oatsp(2048, 512, periods=2, warmup=1, bias=0.5)
    (root / "tsp.csv").write_text(tsp_log_text(signal), encoding="utf-8")
    (root / "tsp.signal.json").write_text(signal_to_json(signal), encoding="utf-8")
    header, first, _, *rest = (root / "short.csv").read_text().splitlines(keepends=True)
    (root / "nan.csv").write_text("".join([header, first, "0.001,nan,0,0,0\n", *rest]))
    (root / "binary.csv").write_bytes(b"\xff\xfe\x00time_s")
    axis = {"linear": False, "F_min": -1.0, "F_max": 1.0, "qd_max": 1.0, "qdd_max": 1.0}
    plant = {"schema": "smcid.plant/1", "axes": [{"name": "axis1", **axis}]}
    (root / "plant.json").write_text(json.dumps(plant), encoding="utf-8")
    moves = (
        [(i * 1e-9, 0.1 * i, 0.1) for i in range(5)],
        [(i * 2.5e5, 0.1 * i, 0.1) for i in range(5)],
    )
    moves += (
        [(i * 0.25, 0.1, 1.25 * i) for i in range(5)],
        [(i * 0.25, 0.7 * i, 0.1) for i in range(5)],
    )
    for name, rows in zip(("tinystep", "long", "deep", "wide"), moves, strict=True):
        text = "".join(f"{t!r},{q1},0,{q3},0\n" for t, q1, q3 in rows)
        (root / f"{name}.csv").write_text("time_s,q1,q2,q3,q4\n" + text)
    return root


COLS = ("--input-col", "u", "--output-col", "q")
RECIPROCATING = ("--protocol", "reciprocating", "--n-samples", "1024", "--periods", "24")
#: One controller, one payload, 0.3 s of paper-sim: enough to reach the Monte Carlo quickly.
FAST_VALIDATE = ("--controllers", "pd", "--payload", "0", "--trajectory", "{short}")

#: (command and options, exit code, fragment of the error line). ``{model}``, ``{gains}`` and
#: ``{log}`` are the fixture's inputs; the output option is appended per command.
SIDE_NAN = "cutoff_hz=nan must be in (0, fs/2 = 500) Hz"
SIDE_NEG = "cutoff_hz=-5.0 must be in (0, fs/2 = 500) Hz"
ZV = "zero_velocity=nan must be a finite number >= 0"

CASES = [
    (["excite", "--n-samples", "3"], 1, "n_samples=3 must be an even integer >= 4"),
    (["excite", "--n-samples", "255"], 1, "n_samples=255 must be an even integer >= 4"),
    (["excite", "--n-samples", "-8"], 1, "n_samples=-8 must be an even integer >= 4"),
    (["excite", "--n-samples", "ten"], 2, "'--n-samples': 'ten' is not a valid integer"),
    (["excite", "--n-samples", "256", "--stretch", "128"], 1, "stretch=128 must be < n_samples/2"),
    (["excite", "--n-samples", "256", "--stretch", "500"], 1, "stretch=500 must be < n_samples/2"),
    (["excite", "--stretch", "0"], 1, "stretch=0 must be >= 1"),
    (["excite", "--fs", "0"], 1, "fs_hz=0.0 must be > 0"),
    (["excite", "--fs", "-1000"], 1, "fs_hz=-1000.0 must be > 0"),
    (["excite", "--fs", "nan"], 1, "fs_hz=nan must be a finite number"),
    (["excite", "--fs", "inf"], 1, "fs_hz=inf must be a finite number"),
    (["excite", "--periods", "0"], 1, "periods=0 must be >= 1"),
    (["excite", "--warmup", "-1"], 1, "warmup=-1 must be >= 0"),
    (["excite", "--amplitude", "0"], 1, "amplitude=0.0 must be > 0"),
    (["excite", "--amplitude", "nan"], 1, "amplitude=nan must be a finite number"),
    (["excite", "--bias", "-inf"], 1, "bias=-inf must be a finite number"),
    (["excite", "--kind", "foo"], 2, "'--kind': 'foo' is not one of 'oatsp', 'log'"),
    (["excite", "--kind", "log"], 2, "--f-start is required with --kind log"),
    (["excite", "--stretch", "8", "--kind", "log"], 2, "--stretch applies to --kind oatsp only"),
    (["excite", "--f-start", "1"], 2, "--f-start applies to --kind log only"),
    (
        ["excite", "--kind", "log", "--f-start", "10", "--f-stop", "600"],
        1,
        "f_stop_hz=600.0 must be in (0, fs/2)",
    ),
    (
        ["excite", "--kind", "log", "--f-start", "20", "--f-stop", "10"],
        1,
        "f_stop_hz=10.0 must be > f_start_hz=20.0",
    ),
    (["design", "{model}", "--slope", "-1"], 1, "c=-1.0 must be > 0"),
    (["design", "{model}", "--slope", "0"], 1, "c=0.0 must be > 0"),
    (["design", "{model}", "--slope", "nan"], 1, "c=nan must be finite"),
    (["design", "{model}", "--slope", "1", "--slope", "2"], 1, "slopes has 2 values; give 1 or"),
    (["design", "{model}", "--payload-max", "-1"], 1, "payload_max_kg=-1.0 must be a finite"),
    (["design", "{model}", "--payload-max", "inf"], 1, "payload_max_kg=inf must be a finite"),
    (["design", "{model}", "--margin", "0"], 1, "margin=0.0 must be > 0"),
    (["design", "{model}", "--margin", "nan"], 1, "margin=nan must be finite"),
    (["design", "{model}", "--trajectory", "nowhere"], 1, "trajectory='nowhere' is neither"),
    (["design", "{model}", "--trajectory", "{empty}"], 1, "empty.csv: empty file; expected header"),
    (["design", "{model}", "--s-gain", "-1"], 2, "'-1' is neither 'auto' nor a finite number"),
    (["design", "{model}", "--s-gain", "inf"], 2, "'inf' is neither 'auto' nor a finite number"),
    (["design", "{model}", "--s-gain", "1e300"], 1, "s_gain K=1e+300 exceeds its sampled-data"),
    (["design", "{model}", "--rate-headroom", "0.5"], 2, "0.5 is not in the range x>=1"),
    (["design", "{model}", "--rate-headroom", "nan"], 2, "'nan' is not a finite number"),
    (["design", "{model}", "--rate-headroom", "1e300"], 1, "rate_headroom=1e+300 must be in [1"),
    (["design", "{model}", "--encoder-counts", "0"], 2, "0 is not in the range x>=1"),
    (["design", "{model}", "--encoder-counts", "1e3"], 2, "'1e3' is not a valid integer"),
    (["design", "{model}", "--encoder-counts", "10" * 10], 1, "must be in [1, 4294967296]"),
    (
        ["design", "{model}", "--trajectory", "{short}", "--trajectory", "{short}"],
        1,
        "short.csv' is given twice",
    ),
    (["export-c", "{gains}", "--trajectory", "nowhere"], 1, "trajectory='nowhere' is neither"),
    (["validate", "{gains}", "--trajectory", "{nan}"], 1, "row 3 column q1 is not finite"),
    (["validate", "{gains}", "--payload", "nan"], 1, "payload_kg=nan must be a finite number"),
    (["validate", "{gains}", "--payload", "-1"], 1, "payload_kg=-1.0 must be a finite number"),
    (["validate", "{gains}", "--payload", "heavy"], 2, "'--payload': 'heavy' is not a valid"),
    (["validate", "{gains}", "--monte-carlo", "-1"], 1, "monte_carlo=-1 must be an integer >= 0"),
    (["validate", "{gains}", "--controllers", "lqr"], 1, "controller='lqr' must be one of smc,"),
    (["validate", "{gains}", "--controllers", "smc,smc"], 1, "lists a controller twice"),
    (["validate", "{gains}", "--trajectory", "nowhere"], 1, "trajectory='nowhere' is neither"),
    (["validate", "{gains}", "--model", "{gains}"], 1, "schema='smcid.gains/1' must be"),
    (["identify", "{log}", *COLS, "--output-unit", "furlong"], 2, "'--output-unit': 'furlong'"),
    (["identify", "{log}", *COLS, "--input-unit", "mV"], 2, "'--input-unit': 'mV' is not one of"),
    (["identify", "{log}", *COLS, "--method", "magic"], 2, "'--method': 'magic' is not one of"),
    (["identify", "{log}", *COLS, "--time-unit", "h"], 2, "'--time-unit': 'h' is not one of"),
    (["identify", "{log}", *COLS, "--gain", "0"], 1, "gain=0.0 must be a finite nonzero number"),
    (["identify", "{log}", *COLS, "--gain", "nan"], 1, "gain=nan must be a finite nonzero"),
    (["identify", "{log}", *COLS, "--gain", "1", "--gain", "2"], 2, "--gain given 2 times for 1"),
    (["identify", "{log}", *COLS, "--input-timing", "late"], 2, "'--input-timing': 'late' is not"),
    (["merge", "{model}", "{model}"], 1, "is in both"),
    (["compare", "{model}", "{log}", *COLS, "--plot", "b.jpg"], 2, "must end in .png or .svg"),
    (["compare", "{model}", "{log}", *COLS, "--min-fit", "nan"], 2, "'nan' is not a finite"),
    (["compare", "{model}", "{log}", "--input-col", "v", "--output-col", "q"], 1, "'v' not found"),
    (["merge", "{model}", "{gains}"], 1, "schema='smcid.gains/1' must be"),
    (["identify", "{log}", *COLS, "--cutoff-hz", "0"], 1, "cutoff_hz=0.0 must be in (0, fs/2"),
    (["identify", "{log}", *COLS, "--cutoff-hz", "600"], 1, "cutoff_hz=600.0 must be in (0, fs/2"),
    (["identify", "{log}", *COLS, "--jitter-tol", "-1"], 1, "jitter_tol=-1.0 must be in (0, 0.5)"),
    (["identify", "{log}", *COLS, "--zero-velocity", "-1"], 1, "zero_velocity=-1.0 must be"),
    # IDIM's options are bounded when the compression runs too (it may fall back to IDIM).
    (["identify", "{tsp}", *COLS, "--cutoff-hz", "nan"], 1, SIDE_NAN),
    (["identify", "{tsp}", *COLS, "--cutoff-hz", "-5"], 1, SIDE_NEG),
    (["identify", "{tsp}", *COLS, "--zero-velocity", "nan"], 1, ZV),
    (
        ["identify", "{log}", *COLS, "--output-unit", "counts", "--counts-per-unit", "0"],
        1,
        "counts_per_unit=0.0 must be a finite number > 0",
    ),
    (["identify", "{log}", *COLS, "--max-delay-samples", "101"], 2, "101 is not in the range"),
    (["identify", "{log}", "--input-col", "v", "--output-col", "q"], 1, "column(s) 'v' not found"),
    (["identify", "{log}", *COLS, "--bode", "b.jpg"], 2, "must end in .png or .svg"),
    (["bode", "{model}", "{log}", *COLS, "--time-unit", "h"], 2, "'--time-unit': 'h' is not one"),
    (["export-c", "{gains}", "--variant", "pid"], 2, "'--variant': 'pid' is not one of 'smc',"),
    (["export-c", "{gains}", "--real", "int"], 2, "'--real': 'int' is not one of 'double',"),
    (["design", "{model}", "--trajectory", "{binary}"], 1, "binary.csv: not UTF-8 text"),
    (
        ["validate", "{gains}", "--seed", "-1", "--monte-carlo", "1", *FAST_VALIDATE],
        2,
        "'--seed': -1 is not in the range x>=0",
    ),
    (["demo", "--seed", "-1"], 2, "'--seed': -1 is not in the range x>=0"),
    (["excite", "--seed", "-1"], 2, "'--seed': -1 is not in the range x>=0"),
    (["identify", "{log}", *COLS, "--min-fit", "nan"], 2, "'nan' is not a finite number"),
    (["identify", "{log}", *COLS, "--min-fit", "101"], 2, "'--min-fit': 101.0 is not in the range"),
    (["plant", "scara", "--payload-max", "-1"], 1, "payload_max_kg=-1.0 must be a finite"),
    (["plant", "scara", "--trajectory", "nowhere"], 1, "trajectory='nowhere' is neither"),
    (["plant", "scara", "--model", "{gains}"], 1, "schema='smcid.gains/1' must be"),
    (["design", "{model}", "--plant", "{gains}"], 1, "schema='smcid.gains/1' must be"),
    (
        ["design", "{model}", "--plant", "{plant}", "--encoder-counts", "8192"],
        2,
        "--encoder-counts applies to the built-in SCARA only, not --plant",
    ),
    (
        ["design", "{model}", "--plant", "{plant}", "--rate-headroom", "2"],
        2,
        "--rate-headroom applies to the built-in SCARA only",
    ),
    (
        ["design", "{model}", "--plant", "{plant}", "--trajectory", "paper-exp"],
        2,
        "--trajectory applies to the built-in SCARA only",
    ),
    (
        ["design", "{model}", "--plant", "{plant}", "--s-gain", "1e300"],
        1,
        "s_gain K=1e+300 exceeds its sampled-data limit",
    ),
    (["design", "{model}", "--plant", "{plant}", "--axes", "axis9"], 1, "axis 'axis9' is missing"),
    (
        ["design", "{model}", "--plant", "{plant}", "--disturbance-log", "{log}"],
        2,
        "give --plant or --disturbance-log, not both",
    ),
    (["design", "{model}", "--write-plant", "p.json"], 2, "--write-plant applies to"),
    (["design", "{model}", "--disturbance-margin", "nan"], 2, "'nan' is not a finite number"),
    (
        [
            "design",
            "{model}",
            "--disturbance-log",
            "{log}",
            *COLS,
            "--axis",
            "axis1",
            "--cutoff-hz",
            "0",
        ],
        1,
        "cutoff_hz=0.0 must be in (0, fs/2",
    ),
    (
        ["design", "{model}", "--disturbance-log", "{log}", *COLS, "--axis", "x"],
        1,
        "axis 'x' is not in the model",
    ),
    (["validate", "{gains}", "--plant", "{plant}", "--payload", "8"], 2, "--payload applies to"),
    (["validate", "{gains}", "--plant", "{plant}"], 1, "axis 'axis2' of the gains is missing"),
    (["sweep", "{gains}", "--param", "D", "--values", "nan"], 1, "value=nan of D must be"),
    (["sweep", "{gains}", "--param", "D", "--values", "1", "--axes", "z"], 1, "axes: 'z' is not"),
    # Bounds checked before any work: a constant or non-finite signal, huge allocations.
    (["excite", "--bias", "1e17"], 1, "bias=1e+17 must be at most 1e+09 in size"),
    (["excite", "--bias", "2e6"], 1, "bias=2000000.0 must be at most 1e+06 times amplitude=1.0"),
    (["excite", "--amplitude", "1e-300", "--bias", "1"], 1, "must be at most 1e+06 times"),
    (["excite", "--amplitude", "1e300"], 1, "amplitude=1e+300 must be at most 1e+09 in size"),
    (["excite", "--fs", "1e300"], 1, "fs_hz=1e+300 must be in [0.001, 1e+07] Hz"),
    (["excite", "--fs", "1e-9"], 1, "fs_hz=1e-09 must be in [0.001, 1e+07] Hz"),
    (["excite", "--n-samples", "1000000000"], 1, "more than the limit of 134217728"),
    (["excite", "--periods", "100000000"], 1, "more than the limit of 134217728"),
    (
        ["excite", *RECIPROCATING, "--stroke", "1e300", "--speed", "0.2"],
        1,
        "2 strokes of 1e+300 rad at 0.2 rad/s make 1e+304 samples at 1000 Hz, more than the limit",
    ),
    (["excite", *RECIPROCATING, "--stroke", "1", "--speed", "1e-300"], 1, "make 2e+303 samples"),
    (
        ["excite", *RECIPROCATING, "--stroke", "1", "--speed", "0.2", "--settle", "1e306"],
        1,
        "settle_s=1e+306 s makes a prefix of more than 134217728 samples",
    ),
    (
        ["excite", *RECIPROCATING, "--stroke", "1", "--speed", "0.2", "--ramp", "1e308"],
        1,
        "make inf samples",
    ),
    (
        ["excite", *RECIPROCATING, "--stroke", "1", "--speed", "0.2", "--encoder-step", "1e300"],
        1,
        "encoder_step=1e+300 must be smaller than the stroke=1.0",
    ),
    (["identify", "{log}", *COLS, "--cutoff-hz", "1e-9"], 1, "cutoff_hz=1e-09 is too low for"),
    (["identify", "{log}", *COLS, "--gain", "1e300"], 1, "gain=1e+300 must be between 1e-09"),
    (["identify", "{log}", *COLS, "--gain", "-1e-300"], 1, "gain=-1e-300 must be between"),
    (
        ["identify", "{log}", *COLS, "--output-unit", "counts", "--counts-per-unit", "1e300"],
        1,
        "counts_per_unit=1e+300 must be in [1e-06, 1e+12]",
    ),
    (["identify", "{log}", *COLS, "--axis", "../x"], 2, "axis name '../x' must be 1-64 letters"),
    (["identify", "{log}", *COLS, "--axis", ".hidden"], 2, "axis name '.hidden' must be"),
    (["identify", "{log}", *COLS, "--axis", "a" * 65], 2, "must be 1-64 letters"),
    (["identify", "{log}", "--axis", "x/y"], 2, "axis name 'x/y' must be"),
    (["bode", "{model}", "{log}", *COLS, "--axis", "../../etc"], 2, "axis name '../../etc'"),
    (["validate", "{gains}", "--monte-carlo", "100000000"], 1, "must be at most 10000 perturbed"),
    (["design", "{model}", "--trajectory", "{tinystep}"], 1, "time step 1e-09 s is below 1e-06"),
    (
        ["design", "{model}", "--trajectory", "{deep}"],
        1,
        "q3 reaches 1.25 m at t = 0.25 s, outside the joint's range [0, 0.4] m",
    ),
    (
        ["validate", "{gains}", "--trajectory", "{deep}"],
        1,
        "outside the joint's range [0, 0.4] m: no robot could follow this move",
    ),
    (
        ["validate", "{gains}", "--trajectory", "{wide}"],
        1,
        "q1 reaches 2.8 rad at t = 1 s, outside the joint's range [-2.5307, 2.5307] rad",
    ),
    (["validate", "{gains}", "--trajectory", "{long}"], 1, "the move lasts 1e+06 s, more than 600"),
    (
        ["validate", "{gains}", "--trajectory", "{short}", "--trajectory", "{short}"],
        1,
        "short.csv' is given twice",
    ),
    (
        ["fleet", "drift", "--db", "{model}", "--baseline-logs", "3"],
        2,
        "3 is not in the range x>=5",
    ),
    (["fleet", "drift", "--db", "{model}"], 1, "model.json: not a fleet database"),
]

FILES = {"model": "json", "gains": "json", "plant": "json", "log": "csv", "short": "csv"}
FILES.update({"empty": "csv", "nan": "csv", "binary": "csv", "tinystep": "csv", "long": "csv"})
FILES.update({"deep": "csv", "wide": "csv", "tsp": "csv"})
OUTPUT = {"excite": "signal.csv", "design": "gains.json", "identify": "model.json"}
OUTPUT.update({"merge": "model.json", "compare": "compare.json", "fleet": "drift.json"})
OUTPUT |= {"plant": "plant.json"}
OUTPUT_DIR = {"validate", "export-c", "demo", "sweep"}


def _invoke(inputs, tmp_path, args):
    names = {key: inputs / f"{key}.{ext}" for key, ext in FILES.items()}
    args = [a.format(**names) for a in args]
    args = [str(tmp_path / a) if a == "b.jpg" else a for a in args]
    command = args[0]
    if command in OUTPUT:
        args += ["-o", str(tmp_path / OUTPUT[command])]
    elif command in OUTPUT_DIR:
        args += ["-o", str(tmp_path / "out")]
    else:
        args += ["-o", str(tmp_path / "bode.png")]
    return CliRunner().invoke(main, args)


def _hashes(root):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in root.iterdir()}


@pytest.mark.parametrize(("args", "code", "fragment"), CASES)
def test_bad_option_fails_cleanly(inputs, tmp_path, args, code, fragment, assert_clean_failure):
    before = _hashes(inputs)
    assert_clean_failure(_invoke(inputs, tmp_path, args), fragment, code=code)
    assert list(tmp_path.iterdir()) == []
    assert _hashes(inputs) == before


def test_every_command_is_covered():
    """A new command (or one left out here) shows up as a failure, not as silent coverage loss."""
    covered = {case[0][0] for case in CASES}
    assert covered >= set(main.commands), sorted(set(main.commands) - covered)
