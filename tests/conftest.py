"""Shared pytest configuration and the built-in SCARA's reference model, design and files.

Every test gets a non-interactive matplotlib backend. The fixtures below are what many tests
start from: the built-in robot's true Eq. 6 axis values at the start pose of the paper-sim move,
as an identified model with 1 % standard errors on J and B (what a good identification returns),
the gain design on it (what ``smcid design`` runs), and both written once as model.json and
gains.json beside a short position log. They are session-scoped and shared: a test must never
modify them; one that needs a changed model or file changes a copy. ``axis_model`` builds a
frictionless identified axis from J and B alone, for tests on made-up axes;
``assert_clean_failure`` checks that a CLI run failed with one clean error line.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from identify.model import AxisModel
from identify.parameters import ParameterEstimate
from smc_design.design.scara_design import design_for_scara
from smc_design.plant.params import load_scara_params
from smc_design.plant.scara import ScaraModel
from smc_design.plant.trajectory import paper_trajectory
from smc_design.workflows.experiments import true_model

matplotlib.use("Agg")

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
