"""The whole smcid chain on the built-in SCARA robot (``smcid demo``).

1. **Experiment**: the reciprocating protocol on each axis of the virtual robot in turn: the
   axis strokes back and forth inside its joint range under its PD position loop with the test
   signal added to its drive input, the others held by theirs
   (:mod:`smcid.smc_design.workflows._reciprocating`), logged like a real drive: quantized encoder
   position plus noise. Each log is a CSV with its ``signal.json`` (the protocol) and a
   sidecar holding the robot's true per-axis parameters and every joint's travel.
2. **Identify** each axis from its CSV exactly as ``smcid identify`` would (method ``auto``,
   which picks the closed-loop compression for these logs), with the drive gain k known, so J,
   B, Fc and offset are physical and can be scored against the truth.
3. **Bode**: the indirect closed-loop response against the fitted and the true model.
4. **Design** the switching gains from the existence condition on the identified model.
5. **Validate** SMC (three variants) against PD and computed torque, payloads 0, 2, 4, 6 and 8 kg,
   on the paper's simulation move, and write the gain-design report.

Every file is written atomically and replaced on a re-run, so running into the same folder
twice is safe; inside a command's output transaction all of them are replaced together.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smcid._common.atomic import staged_path, write_bytes_atomic, write_text_atomic
from smcid._common.figures import figure_bytes
from smcid._common.jsonio import dumps_json
from smcid.identify._bode import bode_plots
from smcid.identify._compare import Comparison, compare_logs, plot_compare
from smcid.identify._compare_json import compare_from_dict
from smcid.identify._estimate import identify_axis
from smcid.identify._logs import AxisColumns, AxisLog, OutputScale, read_log
from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.identify._parameters import ParameterEstimate, ParameterView
from smcid.smc_design.design._scara_design import PAPER_SLOPES, design_for_scara
from smcid.smc_design.evaluation._validation import ValidationReport, validate
from smcid.smc_design.plant._params import AXIS_NAMES, load_scara_params
from smcid.smc_design.plant._ranges import AxisTravel
from smcid.smc_design.plant._scara import AxisTruth, ScaraModel
from smcid.smc_design.reporting._identification import AxisEvidence, TruthValue
from smcid.smc_design.reporting._outputs import write_validation_dir
from smcid.smc_design.reporting._report import write_report
from smcid.smc_design.workflows._experiments import AxisExperiment, true_model, write_experiment
from smcid.smc_design.workflows._reciprocating import (
    PLANS,
    protocol_for_axis,
    run_protocol_experiment,
)

SUMMARY_SCHEMA = "smcid.demo/1"
DEMO_TRAJECTORY = "paper-sim"
#: The payload grid: the mid payloads are where a law tuned at the ends can chatter.
DEMO_PAYLOADS_KG = (0.0, 2.0, 4.0, 6.0, 8.0)

Progress = Callable[[str], None]


@dataclass(frozen=True)
class AxisScore(ParameterView):
    """Identified parameters of one axis against the virtual robot's truth (SI units).

    The protocol strokes both ways, so Coulomb friction and the offset (gravity on axis 3)
    are told apart and scored on their own. ``parameters`` is the identified estimate (read
    as ``score.J``, ...); ``travel`` is the excited joint's travel against its range,
    ``inside`` whether every joint stayed inside its range.
    """

    name: str
    method: str
    parameters: ParameterEstimate
    J_true: float
    B_true: float
    Fc_true: float
    offset_true: float
    travel: AxisTravel
    inside: bool

    @property
    def J_error_percent(self) -> float:
        """Relative error of J, %."""
        return 100.0 * (self.J - self.J_true) / self.J_true

    @property
    def B_error_percent(self) -> float:
        """Relative error of B, %."""
        return 100.0 * (self.B - self.B_true) / self.B_true

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form, with the relative errors."""
        return {
            "name": self.name,
            "method": self.method,
            "J": self.J,
            "J_stderr": self.J_stderr,
            "J_true": self.J_true,
            "J_error_percent": self.J_error_percent,
            "B": self.B,
            "B_stderr": self.B_stderr,
            "B_true": self.B_true,
            "B_error_percent": self.B_error_percent,
            "Fc": self.Fc,
            "Fc_stderr": self.Fc_stderr,
            "Fc_true": self.Fc_true,
            "offset": self.offset,
            "offset_stderr": self.offset_stderr,
            "offset_true": self.offset_true,
            "travel": self.travel.to_dict(),
            "inside_joint_ranges": self.inside,
        }


@dataclass(frozen=True)
class DemoResult:
    """What the demo did and measured; ``files`` are relative to ``out_dir``.

    Attributes
    ----------
    out_dir : pathlib.Path
        Where the demo wrote its files.
    scores : tuple of AxisScore
        Each identified axis against the virtual robot's truth.
    validation : dict
        The demo's trajectory, payloads (kg) and the end-effector max error (mm) per
        controller and payload.
    comparison : Comparison
        The identified model against fresh logs of its axes (not those it was fitted to).
    files : tuple of str
        The files written, relative to ``out_dir``.
    """

    out_dir: Path
    scores: tuple[AxisScore, ...]
    validation: dict[str, Any]
    comparison: Comparison
    files: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary (``summary.json``)."""
        return {
            "schema": SUMMARY_SCHEMA,
            "identification": [s.to_dict() for s in self.scores],
            "comparison": self.comparison.to_dict()["axes"],
            "validation": self.validation,
            "files": list(self.files),
        }

    def table(self) -> str:
        """A plain-text summary table for the terminal."""
        lines = [
            "Identification (reciprocating protocol in closed loop, quantized + noisy position)"
            " vs the truth:",
            f"{'axis':<6} {'method':<8} {'J':>22} {'J err':>8} {'B':>22} {'B err':>8} "
            f"{'Fc (true)':>16} {'offset (true)':>18}",
        ]
        for s in self.scores:
            lines.append(
                f"{s.name:<6} {s.method:<8} {_pm(s.J, s.J_stderr):>22} "
                f"{s.J_error_percent:>+7.2f}% {_pm(s.B, s.B_stderr):>22} "
                f"{s.B_error_percent:>+7.2f}% {f'{s.Fc:.4g} ({s.Fc_true:.4g})':>16} "
                f"{f'{s.offset:.3g} ({s.offset_true:.3g})':>18}"
            )
        lines += ["", "Travel of each excited axis against its joint range:"]
        for s in self.scores:
            t = s.travel
            share = 100.0 * t.travel / t.range_span
            verdict = "all joints inside" if s.inside else "LEFT A JOINT RANGE"
            lines.append(
                f"{s.name:<6} [{t.low:+.4f}, {t.high:+.4f}] of [{t.range_low:+.4f}, "
                f"{t.range_high:+.4f}] ({share:.0f} % of the range; {verdict})"
            )
        lines += ["", "The model on a fresh run of each protocol (smcid compare, lags 1-25):"]
        for a in self.comparison.axes:
            lines.append(
                f"{a.name:<6} force fit {a.force_fit_percent:.1f} %, residual "
                f"{'white' if a.white else 'NOT WHITE'} (autocorrelation "
                f"{100 * a.autocorrelation_outside_99:.0f} %, input cross-correlation "
                f"{100 * a.input_crosscorrelation_outside_99:.0f} % of lags outside the 99 % band)"
            )
        lines += [
            "",
            f"Validation on {DEMO_TRAJECTORY} (end-effector max error, mm):",
            f"{'controller':<14}" + "".join(f"{p:>8g} kg" for p in self.validation["payloads_kg"]),
        ]
        for name, errors in self.validation["ee_max_error_mm"].items():
            lines.append(f"{name:<14}" + "".join(f"{e:>11.3f}" for e in errors))
        lines += ["", f"Files in {self.out_dir}: {', '.join(self.files)}"]
        return "\n".join(lines)


def _pm(value: float, stderr: float) -> str:
    """``value ± 1.96·stderr`` (a 95 % interval)."""
    return f"{value:.5g} ± {1.96 * stderr:.2g}"


def run_demo(out_dir: str | Path, *, seed: int = 0, progress: Progress | None = None) -> DemoResult:
    """Run experiment → identify → Bode → design → validate → report on the built-in SCARA.

    Parameters
    ----------
    out_dir : path
        Output folder (created if missing; files of the same names are replaced).
    seed : int
        Seed of the measurement noise (axis i uses ``seed + i``).
    progress : callable, optional
        Called with a one-line message before each step.

    Returns
    -------
    DemoResult
    """
    say = progress or (lambda message: None)
    out = Path(out_dir)
    params = load_scara_params()
    robot = ScaraModel(params)
    files: list[str] = []

    fitted: list[AxisModel] = []
    scores: list[AxisScore] = []
    truths: list[AxisTruth] = []
    references: list[AxisModel] = []
    logs = []
    signals = []
    for index, axis in enumerate(AXIS_NAMES):
        say(f"[{index + 1}/4] {axis}: reciprocating protocol in closed loop and identification")
        protocol, q0 = protocol_for_axis(robot, axis)
        experiment, log, written = _run_and_log(
            robot, protocol, axis, q0, seed + index, out, f"logs/{axis}"
        )
        files += written
        truth = experiment.excited_truth
        fitted.append(identify_axis(log, method="auto", gain=truth.k, excitation=protocol))
        truths.append(truth)
        references.append(
            true_model(robot, experiment.q0, fs_hz=log.fs_hz, n_samples=log.n_samples).axis(axis)
        )
        scores.append(_score(fitted[-1], experiment))
        logs.append(log)
        signals.append(protocol)

    model = IdentifiedModel(tuple(fitted))
    reference = IdentifiedModel(tuple(references))
    write_text_atomic(out / "model.json", dumps_json(model.to_dict()))
    write_text_atomic(out / "truth_model.json", dumps_json(reference.to_dict()))
    files += ["model.json", "truth_model.json"]

    say("Bode plots: indirect closed-loop response vs fitted and true model")
    evidence = {}
    for log, signal, score in zip(logs, signals, scores, strict=True):
        (plot,) = bode_plots((log,), model, excitation=signal, reference=reference)
        write_bytes_atomic(out / f"bode_{log.name}.png", figure_bytes(plot.figure, dpi=100))
        files.append(f"bode_{log.name}.png")
        evidence[log.name] = _evidence(score, plot, model.axis(log.name).units)

    say("Compare: the model against a fresh, shorter run of each axis' protocol")
    comparison, written = _fresh_check(robot, model, out, seed=seed + len(AXIS_NAMES))
    files += written

    say("Design: switching gains from the existence condition (Eq. 15)")
    designed = design_for_scara(
        model,
        trajectory=DEMO_TRAJECTORY,
        slopes=PAPER_SLOPES,
        payload_max_kg=max(DEMO_PAYLOADS_KG),
        params=params,
    )
    write_text_atomic(out / "gains.json", dumps_json(designed.design.to_dict()))
    files.append("gains.json")

    say("Validate: SMC vs PD vs computed torque over 0, 2, 4, 6 and 8 kg")
    report = validate(
        designed.design,
        payloads_kg=DEMO_PAYLOADS_KG,
        trajectories=(DEMO_TRAJECTORY,),
        params=params,
        model=model,
    )
    written = write_validation_dir(report, designed.design, params, out / "validation")
    files += [f"validation/{name}" for name in written]

    say("Report: report.html and report.md")
    report_files = write_report(
        designed.design,
        designed.envelope,
        report,
        out / "report.html",
        model=model,
        params=params,
        evidence=evidence,
        compare=compare_from_dict(comparison.to_dict()),
    )
    files += [report_files.html_path.name, report_files.markdown_path.name]
    files += [path.name for path in report_files.image_paths]

    result = DemoResult(
        out_dir=out,
        scores=tuple(scores),
        validation=_validation_digest(report),
        comparison=comparison,
        files=(*files, "summary.json"),
    )
    write_text_atomic(out / "summary.json", dumps_json(result.to_dict()))
    return result


def _run_and_log(
    robot: ScaraModel,
    protocol: Any,
    axis: str,
    q0: Any,
    seed: int,
    out: Path,
    stem: str,
) -> tuple[AxisExperiment, AxisLog, list[str]]:
    """Run ``protocol`` on ``axis``, write ``<stem>.csv`` with its truth and signal sidecars,
    and read the log back; returns the experiment, the log and the files written."""
    experiment = run_protocol_experiment(robot, protocol, axis, q0=q0, seed=seed)
    names = [f"{stem}.csv", f"{stem}.truth.json", f"{stem}.signal.json"]
    write_experiment(
        experiment, out / names[0], json_path=out / names[1], signal_path=out / names[2]
    )
    return experiment, _read_back(out / names[0], axis), names


def _read_back(path: Path, axis: str) -> AxisLog:
    """The excited axis' columns of a log the demo wrote, read as a user would read them.

    Inside a command's transaction the file is still staged: it is read there.
    """
    index = AXIS_NAMES.index(axis)
    (log,) = read_log(
        staged_path(path),
        [AxisColumns(axis, f"u{index + 1}", f"q{index + 1}")],
        time_col="time_s",
        output=OutputScale("m" if index == 2 else "rad"),
        output_kind="position",
    )
    return log


def _fresh_check(
    robot: ScaraModel, model: IdentifiedModel, out: Path, *, seed: int
) -> tuple[Comparison, list[str]]:
    """Each axis' protocol run again, a quarter as long and with other noise, and the model
    checked on it (``smcid compare``: fits and residual whiteness), as one would check a model
    on a log it was not fitted to. Writes ``logs/<axis>.check.csv`` (with its sidecars),
    ``compare.json`` and ``compare_<axis>.png``; returns the comparison and the files."""
    files, logs = [], []
    for index, axis in enumerate(AXIS_NAMES):
        periods = max(4, PLANS[index].periods // 4)
        protocol, q0 = protocol_for_axis(robot, axis, periods=periods)
        _, log, written = _run_and_log(
            robot, protocol, axis, q0, seed + index, out, f"logs/{axis}.check"
        )
        files += written
        logs.append(log)
    comparison = compare_logs(model, logs)
    write_text_atomic(out / "compare.json", dumps_json(comparison.to_dict()))
    files.append("compare.json")
    for axis in comparison.axes:
        plot = plot_compare(axis)
        write_bytes_atomic(out / f"compare_{axis.name}.png", figure_bytes(plot.figure, dpi=100))
        files.append(f"compare_{axis.name}.png")
    return comparison, files


def _score(fit: AxisModel, experiment: AxisExperiment) -> AxisScore:
    truth = experiment.excited_truth
    travel = experiment.travel
    return AxisScore(
        name=fit.name,
        method=fit.method,
        parameters=fit.parameters,
        J_true=truth.J,
        B_true=truth.B,
        Fc_true=truth.Fc,
        offset_true=float(experiment.offset[experiment.axis_index]),
        travel=travel.axis(fit.name),
        inside=travel.inside,
    )


def _evidence(score: AxisScore, plot: Any, units: dict[str, str]) -> AxisEvidence:
    """The report's evidence for one axis: its Bode figure and the scores against the truth."""
    # A relative error of a zero offset is undefined: only gravity's (axis 3) is scored.
    offset = ()
    if score.offset_true:
        offset = (
            TruthValue(
                "offset", score.offset, score.offset_stderr, score.offset_true,
                units.get("offset", ""),
            ),
        )  # fmt: skip
    return AxisEvidence(
        name=score.name,
        bode=plot,
        bode_note=(
            "The indirect closed-loop response of the reciprocating-protocol log (dots, with "
            "its ±2σ band from the scatter between strokes) against the fitted model and the "
            "virtual robot's true J and B at the experiment's pose."
        ),
        truth=(
            TruthValue("J", score.J, score.J_stderr, score.J_true, units.get("J", "")),
            TruthValue("B", score.B, score.B_stderr, score.B_true, units.get("B", "")),
            TruthValue("Fc", score.Fc, score.Fc_stderr, score.Fc_true, units.get("Fc", "")),
            *offset,
        ),
    )


def _validation_digest(report: ValidationReport) -> dict[str, Any]:
    """End-effector max error per controller and payload (mm), in run order."""
    payloads = sorted({float(r.payload_kg) for r in report.runs})
    errors: dict[str, list[float]] = {}
    for run in report.runs:
        row = errors.setdefault(run.controller, [math.nan] * len(payloads))
        row[payloads.index(float(run.payload_kg))] = run.metrics.ee_max_error_mm
    return {"trajectory": DEMO_TRAJECTORY, "payloads_kg": payloads, "ee_max_error_mm": errors}
