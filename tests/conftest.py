"""Shared pytest configuration and the built-in SCARA's reference model, design and files.

Every test gets a non-interactive matplotlib backend. The fixtures below are what many tests
start from: the built-in robot's true Eq. 6 axis values at the start pose of the paper-sim move,
as an identified model with 1 % standard errors on J and B (what a good identification returns),
the gain design on it (what ``smcid design`` runs), and both written once as model.json and
gains.json beside a short position log. They are session-scoped and shared: a test must never
modify them; one that needs a changed model or file changes a copy. ``axis_model`` builds a
frictionless identified axis from J and B alone, for tests on made-up axes;
``assert_clean_failure`` checks that a CLI run failed with one clean error line. For the
described-plant paths: ``two_axis`` (a rotary arm and a linear slide, described and designed)
and ``arm_work_log`` (a simulated closed-loop log of an arm at work, with its true F range).

The ``scale`` and ``docs`` tests run only when a ``-m`` expression names them (``make
test-scale``, ``make docs``), whatever other ``-m`` is given. The test files run longest first
(``pytest_collection_modifyitems`` below): ``make test``
hands whole files to its two workers in the order collected, so a long file collected last
would run alone at the end while the other worker idles.
"""

import json
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from smcid.identify._model import AxisModel
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design._scara_design import design_for_scara
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._trajectory import paper_trajectory
from smcid.smc_design.workflows._experiments import true_model

matplotlib.use("Agg")


def _file_order(items):
    """The sort key of each test file: files with slow tests first, then by number of tests.

    Within the slow files, the one that runs the shared demo (most of its tests use
    ``demo_run``) goes first and the other files that read the demo go last, so that they
    find it done instead of waiting for its lock; the rest by their number of slow test
    functions (parametrized cases of one function mostly share one fixture's work). The fast
    files follow, most tests first (what pytest-xdist's own reordering does, which the
    Makefile turns off so that this order holds).
    """
    files = {}
    for item in items:
        entry = files.setdefault(item.nodeid.split("::")[0], {"tests": 0, "slow": set(), "demo": 0})
        entry["tests"] += 1
        entry["demo"] += "demo_run" in getattr(item, "fixturenames", ())
        if item.get_closest_marker("slow") is not None:
            entry["slow"].add(getattr(item, "originalname", item.name))
    key = {}
    for name, entry in files.items():
        if not entry["slow"]:
            key[name] = (3, -entry["tests"])
        elif entry["demo"] and 2 * entry["demo"] >= entry["tests"]:
            key[name] = (0, 0)
        elif entry["demo"]:
            key[name] = (2, -len(entry["slow"]))
        else:
            key[name] = (1, -len(entry["slow"]))
    return key


#: Markers whose tests run only when a -m expression names them (make test-scale, make docs):
#: kept out here rather than by an addopts -m, which any -m on the command line would replace.
OPT_IN_MARKERS = ("scale", "docs")


def _opted_out(config, items):
    """The items of an opt-in marker that the -m expression does not name."""
    expression = config.getoption("markexpr") or ""
    left_out = [m for m in OPT_IN_MARKERS if m not in expression]
    return [i for i in items if any(i.get_closest_marker(m) is not None for m in left_out)]


def pytest_collection_modifyitems(config, items):
    """Leave out the opt-in markers' tests unless asked for; run the test files longest
    first, each file's tests in their own order."""
    dropped = _opted_out(config, items)
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        kept = set(map(id, dropped))
        items[:] = [i for i in items if id(i) not in kept]
    key = _file_order(items)
    items.sort(key=lambda item: key[item.nodeid.split("::")[0]])


#: Relative standard error of J and B in the reference model.
REL_STDERR = 0.01
#: Length of the short position log, samples at 1 kHz (0.3 s of paper-sim).
SHORT_LOG_SAMPLES = 300


@dataclass(frozen=True)
class ScaraFiles:
    """The shared input files, in one folder; tests read them and never write them."""

    folder: Path
    model: Path  # model.json of ``scara_truth_model``
    gains: Path  # gains.json of ``scara_design.design``
    short_log: Path  # short.csv: time_s,q1..q4 of the first 0.3 s of paper-sim


def _joint_log_csv(trajectory, n_samples, *, fs_hz=1000.0):
    """A ``time_s,q1,q2,q3,q4`` CSV text of the trajectory's first ``n_samples`` (rad / m)."""
    t = np.arange(n_samples) / fs_hz
    q = trajectory.sample(t).q
    rows = [f"{ti:.3f}," + ",".join(f"{v:.17g}" for v in q[:, i]) for i, ti in enumerate(t)]
    return "time_s,q1,q2,q3,q4\n" + "\n".join(rows) + "\n"


def _axis_model(name, J, B, k=1.0, J_stderr=0.0, B_stderr=0.0):
    """An identified axis with only J, B (per unit input when k = 1) and their stderrs."""
    parameters = ParameterEstimate(
        J=J, B=B, J_stderr=J_stderr, B_stderr=B_stderr, Fc_stderr=0.0, offset_stderr=0.0
    )
    return AxisModel(
        name=name, method="sigcomp", k=k, parameters=parameters, delay_s=0.0, fit_percent=99.0,
        fs_hz=1000.0, n_samples=4096,
    )  # fmt: skip


@pytest.fixture(scope="session")
def axis_model():
    """``axis_model(name, J, B, k=1.0, J_stderr=0.0, B_stderr=0.0)``: a frictionless axis."""
    return _axis_model


def _assert_clean_failure(result, *fragments, code=1):
    """A CliRunner result that failed cleanly, with one ``Error: ...`` line holding each fragment.

    Exit ``code``, no escaped exception (a traceback), nothing on stdout. For our own errors
    (code 1) that line is all of stderr; click's usage errors (code 2) print the usage above it.
    """
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert result.exit_code == code, result.stderr
    assert result.stdout == ""
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1, result.stderr
    if code == 1:
        assert result.stderr.splitlines() == errors
    for fragment in fragments:
        assert fragment in errors[0], errors[0]


@pytest.fixture(scope="session")
def assert_clean_failure():
    """``assert_clean_failure(result, *fragments, code=1)``: see ``_assert_clean_failure``."""
    return _assert_clean_failure


@pytest.fixture(scope="session")
def scara_params():
    """The project's SCARA parameter file."""
    return load_scara_params()


@pytest.fixture(scope="session")
def scara_truth_model(scara_params):
    """True Eq. 6 values at the paper-sim start pose, method "reference", 1 % J and B stderrs."""
    start = paper_trajectory("paper-sim", scara_params).start
    return true_model(ScaraModel(scara_params), start, rel_stderr=REL_STDERR)


@pytest.fixture(scope="session")
def scara_design(scara_params, scara_truth_model):
    """``design_for_scara`` on the reference model: ``.design`` (gains) and ``.envelope``."""
    return design_for_scara(scara_truth_model, params=scara_params)


@pytest.fixture(scope="session")
def scara_files(tmp_path_factory, scara_params, scara_truth_model, scara_design):
    """model.json, gains.json and short.csv of the reference model, written once per session."""
    folder = tmp_path_factory.mktemp("scara_files")
    files = ScaraFiles(folder, folder / "model.json", folder / "gains.json", folder / "short.csv")
    files.model.write_text(json.dumps(scara_truth_model.to_dict(), indent=2), encoding="utf-8")
    files.gains.write_text(json.dumps(scara_design.design.to_dict(), indent=2), encoding="utf-8")
    move = paper_trajectory("paper-sim", scara_params)
    files.short_log.write_text(_joint_log_csv(move, SHORT_LOG_SAMPLES), encoding="utf-8")
    written = {path: path.read_bytes() for path in (files.model, files.gains, files.short_log)}
    yield files
    # A test that wrote to a shared file would have changed what the tests after it read.
    changed = [path.name for path, data in written.items() if path.read_bytes() != data]
    assert not changed, f"a test modified the shared file(s) {changed}: change a copy instead"


#: The keys of one run in validation.json, in order (the validation.json contract).
VALIDATION_RUN_KEYS = (
    "controller",
    "trajectory",
    "payload_kg",
    "ee_max_error_mm",
    "ee_rms_error_mm",
    "max_error",
    "rms_error",
    "tv_rate",
    "sign_changes_per_s",
    "hf_energy_ratio",
    "existence_violation_fraction",
    "reaching_time_s",
)


@pytest.fixture(scope="session")
def run_keys():
    """The validation.json run keys, in contract order (the first three describe the run)."""
    return list(VALIDATION_RUN_KEYS)


def _figure_problems(figure, *, max_legend_cover=0.03):
    """What makes a drawn figure hard to read, from matplotlib's own bounding boxes.

    Lays the figure out and draws it once (Agg), then lists: every pair of overlapping text
    boxes among the tick labels, axis labels, titles and legends of all panels, and every
    legend that covers more than ``max_legend_cover`` of a panel's data points (the vertices
    of its lines and filled bands inside the panel). An empty list: readable.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    renderer = canvas.get_renderer()
    figure.draw(renderer)
    boxes = []
    for ax in figure.axes:
        for axis in (ax.xaxis, ax.yaxis):
            boxes += [
                (f"tick {t.get_text()!r}", t.get_window_extent(renderer))
                for t in _drawn_tick_labels(axis)
            ]
            if axis.label.get_text():
                boxes.append(
                    (f"label {axis.label.get_text()!r}", axis.label.get_window_extent(renderer))
                )
        if ax.title.get_text():
            boxes.append((f"title {ax.title.get_text()!r}", ax.title.get_window_extent(renderer)))
    legends = [ax.get_legend() for ax in figure.axes if ax.get_legend()] + list(figure.legends)
    boxes += [
        (f"legend {i}", legend.get_window_extent(renderer)) for i, legend in enumerate(legends)
    ]
    if figure._suptitle is not None and figure._suptitle.get_text():
        boxes.append(("suptitle", figure._suptitle.get_window_extent(renderer)))
    problems = [
        f"{a} overlaps {b}"
        for i, (a, box_a) in enumerate(boxes)
        for b, box_b in boxes[i + 1 :]
        if box_a.overlaps(box_b)
    ]
    for ax in figure.axes:
        frame = ax.get_window_extent(renderer)
        points = [line.get_transform().transform(line.get_xydata()) for line in ax.lines]
        points += [
            c.get_transform().transform(path.vertices)
            for c in ax.collections
            for path in c.get_paths()
        ]
        xy = np.concatenate([p for p in points if len(p)]) if points else np.empty((0, 2))
        inside = xy[_in_box(frame, xy)]
        for i, legend in enumerate(legends):
            box = legend.get_window_extent(renderer)
            share = float(np.mean(_in_box(box, inside))) if len(inside) else 0.0
            if share > max_legend_cover:
                problems.append(f"legend {i} covers {100 * share:.1f} % of a panel's data points")
    return problems


def _drawn_tick_labels(axis):
    """The major tick labels matplotlib draws: visible, with text, inside the view interval."""
    low, high = sorted(axis.get_view_interval())
    slack = 1e-9 * (high - low)
    ticks = axis.get_major_ticks(len(axis.get_majorticklocs()))
    return [
        t.label1
        for t in ticks
        if low - slack <= t.get_loc() <= high + slack
        and t.label1.get_visible()
        and t.label1.get_text()
    ]


def _in_box(box, xy):
    """Mask of the display points ``xy`` (n, 2) inside ``box``."""
    return (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)


@pytest.fixture(scope="session")
def figure_problems():
    """``figure_problems(figure, max_legend_cover=0.03)``: see ``_figure_problems``."""
    return _figure_problems


# --- a closed-loop log of one axis at work (the measured-disturbance tests) ------------------

#: The logged axis: a rotary arm, its model (k, J, B) and the log's settings.
ARM_J, ARM_B, ARM_K = 0.05, 0.5, 0.5
WORK_TS_S, WORK_ENCODER, WORK_DURATION_S = 1e-3, 1e-5, 9.0


def _work_reference(t):
    """Back-and-forth moves of 0.8 rad in 0.6 s with dwells, every 1.8 s (rad, rad/s, rad/s²)."""
    from smcid.smc_design.plant._trajectory import TrajectorySample, quintic_profile

    tau = np.mod(t, 1.8)
    s1, v1, a1 = quintic_profile(tau - 0.3, 0.6)
    s2, v2, a2 = quintic_profile(tau - 1.2, 0.6)
    return TrajectorySample(*(0.8 * (x - y)[None] for x, y in ((s1, s2), (v1, v2), (a1, a2))))


class _Servo:
    """The machine's own position loop: model feed-forward and a 15 Hz PD."""

    def reset(self, n_batch=None):
        pass

    def __call__(self, t_s, q, dq, qd, dqd, ddqd):
        w = 2 * np.pi * 15
        J, B = ARM_J, ARM_B
        return (J * ddqd + B * dqd - J * w * w * (q - qd) - 1.4 * w * J * (dq - dqd)) / ARM_K


def simulate_work_log(plant):
    """(log, true F range): the arm ``plant`` at work under a slowly varying process load.

    The log holds u and the encoder reading. The true F per sample comes from the exact
    state, ``k u - J (v[n+1] - v[n])/Ts - B (q[n+1] - q[n])/Ts`` (friction, offset and load
    averaged over the held sample).
    """
    from smcid.identify._logs import AxisLog
    from smcid.smc_design.evaluation._plant_scenarios import SequenceDisturbance
    from smcid.smc_design.plant._axes_loop import simulate_axes
    from smcid.smc_design.plant._trajectory import Trajectory

    ts = WORK_TS_S
    t = np.arange(round(WORK_DURATION_S / ts) + 1) * ts
    load = (0.4 * np.sin(2 * np.pi * 0.23 * t) + 0.2)[None, None]
    run = simulate_axes(
        [[plant]], _Servo(), Trajectory("work", WORK_DURATION_S, "", _work_reference),
        names=("arm",), disturbance=SequenceDisturbance(load, ts, "load"),
        t_end_s=WORK_DURATION_S, quantization=[WORK_ENCODER],
    )  # fmt: skip
    q, v, u = run.q[0, 0], run.dq[0, 0], run.u[0, 0]
    true_F = ARM_K * u[:-1] - ARM_J * np.diff(v) / ts - ARM_B * np.diff(q) / ts
    log = AxisLog(
        name="arm", u=u, y=np.round(q / WORK_ENCODER) * WORK_ENCODER, output_kind="position",
        linear=False, input_unit="V", fs_hz=1 / ts, t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip
    return log, (float(true_F.min()), float(true_F.max()))


def arm_model(J_stderr=5e-4, B_stderr=5e-3):
    """The arm's identified model (its true k, J, B with the given standard errors)."""
    from smcid.identify._model import parameter_units

    parameters = ParameterEstimate(J=ARM_J, B=ARM_B, J_stderr=J_stderr, B_stderr=B_stderr)
    return AxisModel(
        name="arm", method="idim", k=ARM_K, parameters=parameters, delay_s=0.0,
        fit_percent=99.0, fs_hz=1 / WORK_TS_S, n_samples=9001,
        units=parameter_units(linear=False, input_unit="V", physical=True),
    )  # fmt: skip


@dataclass(frozen=True)
class WorkLog:
    """The arm's log at work: the log, the true F range, and model.json / LOG.csv files."""

    log: object
    true_range: tuple[float, float]
    model_file: Path
    csv_file: Path


@pytest.fixture(scope="session")
def work_log_of():
    """``work_log_of(plant) -> (log, true F range)``: see :func:`simulate_work_log`."""
    return simulate_work_log


@pytest.fixture(scope="session")
def arm_model_of():
    """``arm_model_of(J_stderr, B_stderr)``: the logged arm's identified model."""
    return arm_model


@pytest.fixture(scope="session")
def arm_work_log(tmp_path_factory):
    """The arm with Coulomb friction and an offset at work, written as model.json and LOG.csv."""
    from smcid.identify._model import IdentifiedModel
    from smcid.smc_design.plant._axis import AxisPlant

    log, true_range = simulate_work_log(AxisPlant(J=ARM_J, B=ARM_B, k=ARM_K, Fc=0.3, offset=0.1))
    folder = tmp_path_factory.mktemp("work_log")
    model_file, csv_file = folder / "arm_model.json", folder / "work.csv"
    model_file.write_text(json.dumps(IdentifiedModel((arm_model(),)).to_dict()))
    rows = [
        f"{i * WORK_TS_S:.3f},{u:.17g},{q:.17g}"
        for i, (u, q) in enumerate(zip(log.u, log.y, strict=True))
    ]
    csv_file.write_text("time_s,u,q\n" + "\n".join(rows) + "\n")
    return WorkLog(log, true_range, model_file, csv_file)


# --- a two-axis machine of one rotary and one linear axis, described and designed ---------


@pytest.fixture(scope="session")
def two_axis(axis_model):
    """(model, plant, gains): a rotary arm and a linear slide, each with a load range."""
    from smcid.identify._model import IdentifiedModel
    from smcid.smc_design.design._plant_design import design_for_plant
    from smcid.smc_design.plant._description import PlantAxis, PlantDescription

    model = IdentifiedModel(
        (
            axis_model("arm", 0.05, 0.5, k=0.5, J_stderr=5e-4, B_stderr=5e-3),
            axis_model("slide", 4.0, 40.0, k=20.0, J_stderr=0.04, B_stderr=0.4),
        )
    )
    plant = PlantDescription(
        (
            PlantAxis("arm", False, -0.4, 0.6, 2.0, 20.0, u_max=10.0, range=(-1.5, 1.5),
                      J_range=(0.05, 0.07)),
            PlantAxis("slide", True, -8.0, 12.0, 0.4, 4.0, u_max=10.0, range=(0.0, 0.5),
                      J_range=(4.0, 6.0)),
        )
    )  # fmt: skip
    return model, plant, design_for_plant(model, plant).design


def _chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail(
        "chromium not found on PATH: the pages must be rendered by a real browser; "
        "install Debian's chromium (apt-get install chromium), as .ci/run does"
    )


def _headless_chromium(tmp_path, *args):
    """Run headless chromium with a private profile and no network side traffic."""
    command = [
        _chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        *args,
    ]
    done = subprocess.run(command, capture_output=True, timeout=180)
    assert done.returncode == 0, done.stderr.decode(errors="replace")[-2000:]
    return done.stdout.decode("utf-8", errors="replace")


@pytest.fixture(scope="session")
def headless_chromium():
    """``run(tmp_path, *args) -> stdout`` of Debian's headless chromium (a private profile in
    ``tmp_path``, no network side traffic). A missing chromium is a failure, not a skip."""
    return _headless_chromium


@dataclass(frozen=True)
class DemoRun:
    """One ``smcid demo`` run of the checkout: its folder (read-only) and what it printed."""

    folder: Path
    exit_code: int
    stdout: str
    stderr: str


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory):
    """``smcid demo -o FOLDER`` run once for the whole test run, shared by every xdist worker
    (the first to ask runs it under a lock, the others read its result). Tests read the
    folder and never write it; one that needs to change it copies it."""
    import fcntl
    import os

    from click.testing import CliRunner

    from smcid.cli import main

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # shared by the workers of one run
    folder, record = root / "shared_demo", root / "shared_demo.json"
    with open(root / "shared_demo.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not record.exists():
            result = CliRunner().invoke(main, ["demo", "-o", str(folder)])
            printed = {"exit_code": result.exit_code, "stdout": result.stdout,
                       "stderr": result.stderr}  # fmt: skip
            record.write_text(json.dumps(printed))
    return DemoRun(folder=folder, **json.loads(record.read_text()))
