"""Hypothesis fuzz of every command's options: whatever the values, never a traceback.

Each example is one command with a random selection of its options, each given a hostile
value (numbers at and beyond every range, NaN, infinities, empty strings, garbage) or an
ordinary one, and an output that is an ordinary path, ``''``, ``-``, a folder, a path
through a file, a symlink loop or a FIFO. Whatever happens: no escaped exception, an exit code
of 0, 1, 2 or 3, an ``Error:`` line (one) whenever it is not 0, no input or node changed, and
no temporary file left anywhere.
"""

import os
import shutil
import warnings

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from smcid.cli import main

NUMBERS = st.one_of(
    st.sampled_from(
        ["0", "-0", "1", "-1", "2", "0.5", "1e-300", "-1e-300", "1e300", "1e309", "nan", "inf",
         "-inf", "", " ", "abc", "0x10", "1_000", "4096", "100000000", "5e-324", "1e17"]
    ),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**15), 10**15).map(str),
)  # fmt: skip
TEXT = st.one_of(
    st.sampled_from(["", "-", "..", "../x", "a,b", "smc,smc", "paper-sim", "nowhere", "\x00"]),
    st.text(max_size=12),
)
PLANT_FILES = st.sampled_from(["{in}/plant.json", "{in}/gains.json", "{in}/log.csv", ""])
AXES = st.one_of(st.sampled_from(["axis1,axis2", "axis3", "axis9", "axis1,axis1", ","]), TEXT)
#: A second output of the command: ordinary, an input, '-', '', a folder.
SIDE_OUTPUTS = st.sampled_from(
    ["{in}/../outs/side.json", "{in}/plant.json", "-", "", "{in}", "{in}/../loop"]
)
#: The log columns of identify, for design's --disturbance-log.
LOG_COLUMNS = ("--input-col", "u", "--output-col", "q", "--axis", "axis1")
#: An ordinary output most of the time, so that the options reach the work.
OUTPUTS = st.sampled_from(["file"] * 6 + ["", "-", "folder", "through-file", "loop", "fifo"])

#: Per command: the fixed arguments (``{in}`` is the inputs folder), and each option with
#: the strategy of its value.
COMMANDS = {
    "excite": (
        [],
        {
            "--n-samples": st.sampled_from(["3", "64", "255", "256", "-8", "1e3", "x", "65536"]),
            "--stretch": NUMBERS,
            "--fs": NUMBERS,
            "--amplitude": NUMBERS,
            "--bias": NUMBERS,
            "--periods": st.sampled_from(["0", "1", "2", "-1", "1e9", "x"]),
            "--warmup": st.sampled_from(["0", "1", "-1", "x"]),
            "--kind": st.sampled_from(["oatsp", "log", "chirp", ""]),
            "--f-start": NUMBERS,
            "--f-stop": NUMBERS,
            "--seed": NUMBERS,
            "--protocol": st.sampled_from(["tsp", "reciprocating", "reciprocating", "x"]),
            "--stroke": NUMBERS,
            "--speed": NUMBERS,
            "--ramp": NUMBERS,
            "--settle": NUMBERS,
            "--encoder-step": NUMBERS,
        },
    ),
    "identify": (
        ["{in}/short_log.csv", "--input-col", "u", "--output-col", "q"],
        {
            "--gain": NUMBERS,
            "--cutoff-hz": NUMBERS,
            "--zero-velocity": NUMBERS,
            "--jitter-tol": NUMBERS,
            "--min-fit": NUMBERS,
            "--max-delay-samples": NUMBERS,
            "--counts-per-unit": NUMBERS,
            "--output-unit": st.sampled_from(["rad", "counts", "m/s", "furlong"]),
            "--time-unit": st.sampled_from(["s", "ms", "us", "h"]),
            "--method": st.sampled_from(["auto", "idim", "sigcomp", "magic"]),
            "--axis": TEXT,
            "--output-kind": st.sampled_from(["position", "velocity", "torque"]),
        },
    ),
    "design": (
        ["{in}/model.json", "--trajectory", "{in}/short.csv", *LOG_COLUMNS],
        {
            "--slope": NUMBERS,
            "--payload-max": NUMBERS,
            "--margin": NUMBERS,
            "--trajectory": TEXT,
            "--s-gain": st.one_of(st.sampled_from(["auto", "0", "0.5", "auto "]), NUMBERS),
            "--rate-headroom": NUMBERS,
            "--encoder-counts": st.one_of(st.sampled_from(["8192", "1", "0", "2e3"]), NUMBERS),
            "--plant": PLANT_FILES,
            "--axes": AXES,
            "--disturbance-log": st.sampled_from(["{in}/short_log.csv", "{in}/short.csv", ""]),
            "--disturbance-margin": NUMBERS,
            "--cutoff-hz": NUMBERS,
            "--write-plant": SIDE_OUTPUTS,
        },
    ),
    "plant": (
        ["scara"],
        {
            "--model": st.sampled_from(["{in}/model.json", "{in}/gains.json", "{in}/plant.json"]),
            "--trajectory": TEXT,
            "--payload-max": NUMBERS,
        },
    ),
    "sweep": (
        ["{in}/gains.json", "--trajectory", "{in}/short.csv", "--payload", "0", "--param", "D"],
        {
            "--param": st.sampled_from(["M1d", "D", "M2", ""]),
            "--values": st.one_of(NUMBERS, TEXT, st.sampled_from(["0.5,1", "1,nan", "-1,2"])),
            "--axes": AXES,
            "--plant": PLANT_FILES,
            "--payload": NUMBERS,
        },
    ),
    "validate": (
        ["{in}/gains.json", "--trajectory", "{in}/short.csv", "--controllers", "pd"],
        {
            "--payload": NUMBERS,
            "--monte-carlo": st.sampled_from(["-1", "0", "1", "1e3", "100000000", "x"]),
            "--seed": NUMBERS,
            "--controllers": TEXT,
            "--trajectory": TEXT,
            "--plant": PLANT_FILES,
        },
    ),
    "export-c": (
        ["{in}/gains.json"],
        {
            "--variant": st.sampled_from(["smc", "smc-plain", "pid", ""]),
            "--real": st.sampled_from(["double", "float", "int"]),
            "--trajectory": TEXT,
        },
    ),
    "bode": (
        ["{in}/model.json", "{in}/short_log.csv", "--input-col", "u", "--output-col", "q"],
        {"--time-unit": st.sampled_from(["s", "ms", "x"]), "--axis": TEXT, "--jitter-tol": NUMBERS},
    ),
}
#: Which commands write a folder (-o DIR) and the suffix a file output should have.
FOLDER_OUTPUTS = {"validate", "export-c", "sweep"}
SUFFIX = {"excite": ".csv", "identify": ".json", "design": ".json", "bode": ".png"}
SUFFIX |= {"plant": ".json"}


@st.composite
def invocations(draw):
    command = draw(st.sampled_from(sorted(COMMANDS)))
    fixed, options = COMMANDS[command]
    chosen = draw(st.lists(st.sampled_from(sorted(options)), max_size=3, unique=True))
    args = [command, *fixed]
    for option in chosen:
        args += [option, draw(options[option])]
    return command, args, draw(OUTPUTS)


@pytest.fixture(scope="module")
def fuzz_root(tmp_path_factory, hostile_inputs):
    root = tmp_path_factory.mktemp("fuzz")
    inputs = root / "in"
    shutil.copytree(hostile_inputs, inputs)
    # A short log keeps identify quick: 1200 rows of the TSP log, no sidecar beside it.
    lines = (inputs / "log.csv").read_text().splitlines(keepends=True)
    (inputs / "short_log.csv").write_text("".join(lines[:1201]))
    (root / "plain.txt").write_text("not a folder")
    os.symlink(root / "loop.b", root / "loop")
    os.symlink(root / "loop", root / "loop.b")
    os.mkfifo(root / "fifo")
    return root


def _output(root, command, kind, n):
    if kind in ("", "-"):
        return kind
    if kind == "folder":
        if command in FOLDER_OUTPUTS:  # an existing folder is what these write into
            (root / "outs" / "dir").mkdir(parents=True, exist_ok=True)
            return str(root / "outs" / "dir")
        return str(root)
    if kind == "through-file":
        return str(root / "plain.txt" / "x")
    if kind in ("loop", "fifo"):
        return str(root / kind)
    name = f"out{n}" if command in FOLDER_OUTPUTS else f"out{n}{SUFFIX.get(command, '')}"
    return str(root / "outs" / name)


def _state(root):
    """Everything below ``root`` but the outputs folder: kinds, link targets, contents."""
    out = {}
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d != "outs"]
        for name in [*dirs, *files]:
            path = os.path.join(folder, name)
            if os.path.islink(path):
                out[path] = ("link", os.readlink(path))
            elif os.path.isfile(path):
                with open(path, "rb") as handle:
                    out[path] = ("file", handle.read())
            else:
                out[path] = ("node", os.lstat(path).st_mode)
    return out


def _hidden(root):
    return [str(p) for p in root.rglob(".*")]


@pytest.mark.slow
@settings(
    max_examples=1000,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(invocation=invocations())
def test_no_option_value_ends_in_a_traceback(fuzz_root, invocation):
    command, args, output_kind = invocation
    before = _state(fuzz_root)
    outs = fuzz_root / "outs"
    args = [a.replace("{in}", str(fuzz_root / "in")) for a in args]
    args += ["-o", _output(fuzz_root, command, output_kind, len(before))]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = CliRunner().invoke(main, args)
    event(f"{command} exit {result.exit_code}")
    # A user would see these above the result or the error line.
    numeric = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert numeric == [], (args, numeric)
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        args,
        repr(result.exception),
    )
    assert result.exit_code in (0, 1, 2, 3), (args, result.exit_code, result.stderr)
    assert "Traceback" not in result.stderr
    if result.exit_code != 0:
        errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
        assert len(errors) == 1, (args, result.stderr)
    if result.exit_code in (1, 2):
        written = [p for p in outs.rglob("*") if p.is_file()] if outs.exists() else []
        assert written == [], (args, written)
    assert _state(fuzz_root) == before, args
    assert _hidden(fuzz_root) == [], args
    shutil.rmtree(outs, ignore_errors=True)
