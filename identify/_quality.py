"""Goodness-of-fit figures and the quality checks behind exit code 3."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from smcid._common.verdict import Verdict

if TYPE_CHECKING:
    from ._model import AxisModel, IdentifiedModel

#: Below this NRMSE fit (%) a model fails the quality check.
MIN_FIT_PERCENT = 50.0
#: Above this relative standard error a parameter fails the quality check.
MAX_RELATIVE_STDERR = 0.2
#: Below this sample rate (Hz) a log is taken for one whose time column is in another unit:
#: servo drives log at hundreds of Hz or more, and a time column in ms read as s turns a 1 kHz
#: log into 1 Hz, scaling J by 1e6 and B by 1e3 with an otherwise perfect fit.
MIN_FS_HZ = 50.0
#: Above this sample rate (Hz) likewise: a time column in s read as ms (or ms as us) turns a
#: 1 kHz log into 1 MHz, scaling J by 1e-6 and B by 1e-3; drives' current loops, the fastest
#: logged, run at tens of kHz.
MAX_FS_HZ = 200_000.0


def fit_percent(measured: np.ndarray, predicted: np.ndarray) -> float:
    """NRMSE fit, % (as MATLAB ``compare``): ``100 (1 - |y - ŷ| / |y - mean(y)|)``.

    Parameters
    ----------
    measured, predicted : numpy.ndarray
        Same shape, same unit; time on the last axis (flattened).

    Returns
    -------
    float
        100 for a perfect fit, 0 for the mean, negative for worse than the mean.
    """
    y = np.ravel(np.asarray(measured, dtype=float))
    y_hat = np.ravel(np.asarray(predicted, dtype=float))
    if y.shape != y_hat.shape:
        raise ValueError(f"measured has {y.size} samples, predicted {y_hat.size}")
    spread = float(np.linalg.norm(y - y.mean()))
    if spread == 0.0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / spread))


def quality_failures(
    axis: AxisModel,
    *,
    min_fit_percent: float = MIN_FIT_PERCENT,
    max_relative_stderr: float = MAX_RELATIVE_STDERR,
) -> list[str]:
    """Reasons an identified axis fails the quality check; an empty list when it passes.

    Checks: the estimates are physical (:func:`physical_failures`), ``fit_percent >=
    min_fit_percent`` (%; an unknown fit fails), ``J_stderr/J``, ``B_stderr/B`` at most
    ``max_relative_stderr`` (an unknown standard error passes), the IDIM sensitivity check
    (``diagnostics.sensitivity``, :mod:`smcid.identify._sensitivity`), the compression fit's
    adequacy (:func:`rigidity_failures`), and that the axis did not
    stick through the log (``diagnostics["rest_check"]``, :mod:`smcid.identify._rest`), and that the
    log's sample rate is one a servo log has (``MIN_FS_HZ`` to ``MAX_FS_HZ``).

    Parameters
    ----------
    axis : AxisModel
        The identified axis (with its ``diagnostics``).
    min_fit_percent : float
        Lowest ``fit_percent`` that passes, %.
    max_relative_stderr : float
        Largest ``J_stderr/J`` and ``B_stderr/B`` that pass (a share, not %).

    Returns
    -------
    list of str
        One message per failed check, naming the axis; empty when the axis passes.
    """
    failures = physical_failures(axis)
    if axis.fs_hz < MIN_FS_HZ:
        failures.append(
            f"axis {axis.name!r}: fs_hz={axis.fs_hz:.3g} Hz is below {MIN_FS_HZ:g} Hz, slow for "
            "a servo log: if the time column is in ms or us, give --time-unit ms or us (read "
            "as s, a time in ms makes J 1e6 and B 1e3 times too large)"
        )
    if axis.fs_hz > MAX_FS_HZ:
        failures.append(
            f"axis {axis.name!r}: fs_hz={axis.fs_hz:.3g} Hz is above {MAX_FS_HZ:g} Hz, fast for "
            "a servo log: if the time column is in s (or ms), give --time-unit s (or ms) (read "
            "as ms, a time in s makes J 1e6 and B 1e3 times too small)"
        )
    fit = axis.fit_percent
    if fit is None or not fit >= min_fit_percent:
        failures.append(f"axis {axis.name!r}: fit_percent={fit} below {min_fit_percent} %")
    sensitivity = (axis.diagnostics or {}).get("sensitivity") or {}
    if sensitivity.get("failed"):
        failures.append(f"axis {axis.name!r}: {_sensitivity_failure(sensitivity)}")
    # The Coulomb family's limits are physical_failures' (Fc within 3 total standard errors).
    violations = (axis.friction or {}).get("violations") or []
    if violations and axis.friction_family in ("asymmetric", "stribeck"):
        family = axis.friction_family
        failures.append(
            f"axis {axis.name!r}: the {family} friction fit is not physical "
            f"({', '.join(violations)}): choose another --friction family"
        )
    for key in ("J", "B"):
        value, err = getattr(axis, key), axis.parameters.stderr(key)
        if value > 0 and err is not None and err > max_relative_stderr * value:
            failures.append(
                f"axis {axis.name!r}: {key}_stderr={err:.3g} exceeds "
                f"{100 * max_relative_stderr:g} % of {key}={value:.6g}"
            )
    failures += rigidity_failures(axis)
    delay = (axis.diagnostics or {}).get("delay_check") or {}
    if delay.get("failed"):
        lag = delay["delay_samples"]
        what = "an input delay" if lag > 0 else "the output leading the input (acausal)"
        moved = ", ".join(f"{k} {100 * v:+.1f} %" for k, v in delay["moves"].items())
        failures.append(
            f"axis {axis.name!r}: the fit points to {what} of {abs(lag):.1f} samples, which "
            f"moves {moved} (give --max-delay-samples {max(round(abs(lag)), 1)})"
        )
    timing = (axis.diagnostics or {}).get("timing_check") or {}
    if timing.get("failed"):
        moved = ", ".join(
            f"{k} {100 * v:+.1f} % ({timing['move_sigmas'].get(k) or float('nan'):.1f} total "
            f"standard errors)"
            for k, v in timing["moves"].items()
        )
        failures.append(
            f"axis {axis.name!r}: the log supports --input-timing {timing['supported']}, not "
            f"{timing['used']} (z = {timing['z']:.1f}), which moves {moved} (give "
            f"--input-timing {timing['supported']})"
        )
    for doubt in (axis.diagnostics or {}).get("log_doubts") or ():
        failures.append(f"axis {axis.name!r}: {doubt}")
    rest = (axis.diagnostics or {}).get("rest_check") or {}
    if rest.get("failed"):
        failures.append(f"axis {axis.name!r}: {_rest_failure(rest)}")
    return failures


def rigidity_failures(axis: AxisModel) -> list[str]:
    """The compression fit's adequacy check (``diagnostics.rigidity``,
    :mod:`smcid.identify._rigidity`): a rigid model that misses a resonance pair, has an
    acausal delay or a misfit far above the noise, or a two-mass model the data do not
    support; each reason names the likely cause."""
    rigidity = (axis.diagnostics or {}).get("rigidity") or {}
    if not rigidity.get("failed"):
        return []
    return [str(reason) for reason in rigidity.get("failures") or ()]


def _sensitivity_failure(sensitivity: dict) -> str:
    """The sensitivity check's failure in words, with the moves that failed it."""
    causes = ", ".join(sensitivity.get("causes", []))
    moves = [
        f"{f['name']} moved by {f['move']:.3g} ({100 * f['move'] / (f['limit'] / share):.2g} % "
        f"of {f['relative_to']}, {f['sigmas']:.1f} standard errors; tolerance {100 * share:g} %)"
        for f in sensitivity.get("failures") or []
        if (share := (sensitivity.get("tolerance") or {}).get(f["name"])) and f["limit"] > 0
    ]
    remedy = f": {sensitivity['remedy']}" if sensitivity.get("remedy") else ""
    if moves:
        return f"sensitivity check failed ({causes}: {'; '.join(moves)}){remedy}"
    # A model.json written before the check's tolerance existed.
    worst = ", ".join(f"{k} {v:.1f}" for k, v in (sensitivity.get("moved_sigmas") or {}).items())
    return (
        f"sensitivity check failed ({causes}: estimates moved by up to {worst} standard "
        f"errors){remedy}"
    )


def _rest_failure(rest: dict) -> str:
    """The rest check's failure in words, with the figure that failed it."""
    share = 100 * float(rest.get("rest_share") or 0.0)
    excluded = rest.get("excluded_share")
    if excluded is not None:
        return (
            f"the axis sticks: at rest or reversing in {100 * excluded:.0f} % of the fit's rows "
            f"(beyond {100 * rest.get('excluded_share_limit', 0.8):.0f} %; at rest in "
            f"{share:.0f} % of the log): friction rather than inertia and damping shapes its "
            "motion, so J and B are unreliable; use the reciprocating protocol"
        )
    return (
        f"the axis sticks (at rest in {share:.0f} % of the log, beyond "
        f"{100 * rest.get('rest_share_limit', 0.2):.0f} %): J and B are unreliable; use the "
        "reciprocating protocol"
    )


#: Fc below minus this many standard errors cannot be friction (it would push along the motion).
FC_SIGMAS = 3.0


def physical_failures(axis: AxisModel) -> list[str]:
    """What no real axis can have: J <= 0, B < 0, or Fc < 0 beyond 3 standard errors (its
    total standard error, :meth:`~smcid.identify._model.AxisModel.total_stderr`).

    On a log whose velocity keeps one sign (``diagnostics.velocity_sign``) Fc is the lumped
    constant ``Fc + sign offset``, which an offset pushing along the motion makes negative: not
    a failure (the model's warnings say what it holds).

    Each failure names the likely cause: the input and the output with opposite signs (an
    encoder or drive wired in reverse, or a negative ``--gain``), or an output that is not
    what ``--output-kind`` says (a velocity read as a position).
    """
    p, name = axis.parameters, axis.name
    wrong = []
    if not p.J > 0:
        wrong.append(f"J={p.J:.6g} <= 0")
    if p.B < 0:
        wrong.append(f"B={p.B:.6g} < 0")
    # The total standard error: a Coulomb level that the estimator's own choices (band, rows
    # near zero velocity) move across zero is not shown negative.
    fc_bar = FC_SIGMAS * (axis.total_stderr("Fc") or 0.0)
    lumped = (axis.diagnostics or {}).get("velocity_sign") is not None
    # Friction the fit shows negligible (below 0.5 % of the drive force, with its errors)
    # pushes nothing along: its sign is noise, not wiring.
    negligible = ((axis.diagnostics or {}).get("sensitivity") or {}).get("friction_negligible")
    if p.Fc < -fc_bar and not negligible and not lumped:
        wrong.append(f"Fc={p.Fc:.6g} < 0 beyond {FC_SIGMAS:g} standard errors ({fc_bar:.3g})")
    if not wrong:
        return []
    if axis.k < 0:
        cause = f"the drive gain k={axis.k:g} is negative: check the sign of --gain"
    elif p.J <= 0 and p.B >= 0:
        cause = (
            "the output is probably not what --output-kind says (a velocity read as a "
            "position?), or the input and output have opposite signs"
        )
    else:
        cause = (
            "the input and the output have opposite signs (an encoder or drive wired in "
            "reverse), or --output-kind or the sign of --gain is wrong"
        )
    return [f"axis {name!r}: {', '.join(wrong)} is not physical: {cause}"]


def quality_verdict(model: IdentifiedModel, *, min_fit_percent: float = MIN_FIT_PERCENT) -> Verdict:
    """The verdict of an identification: every axis' :func:`quality_failures` together.

    Parameters
    ----------
    model : IdentifiedModel
        The identified axes.
    min_fit_percent : float
        Smallest accepted ``fit_percent``, %.

    Returns
    -------
    Verdict
        Failed when any axis fails a check (``smcid identify`` then exits 3 after writing).
    """
    return Verdict(
        tuple(
            f
            for axis in model.axes
            for f in quality_failures(axis, min_fit_percent=min_fit_percent)
        )
    )


def pooled_verdict(
    runs: Sequence[tuple[str, IdentifiedModel]],
    pooled: IdentifiedModel,
    *,
    min_fit_percent: float = MIN_FIT_PERCENT,
) -> Verdict:
    """The verdict of pooled runs: every run's own checks, named by its source, and the pool's.

    A run that fails its check fails the pool too (``smcid identify --pool`` exits 3): its
    values are in the pooled mean, so the pool cannot be trusted more than its worst run.

    Parameters
    ----------
    runs : sequence of (source, IdentifiedModel)
        Each run's model with its name (the log's path), as :func:`pool_models` takes them.
    pooled : IdentifiedModel
        What :func:`pool_models` made of them.
    min_fit_percent : float
        Smallest accepted ``fit_percent``, %, of each run and of the pool.

    Returns
    -------
    Verdict
        The runs' failures (``"<source>: <failure>"``, in the order of the runs) followed by
        the pooled model's.
    """
    failures = tuple(
        f"{source}: {failure}"
        for source, model in runs
        for failure in quality_verdict(model, min_fit_percent=min_fit_percent).failures
    )
    return Verdict(failures) + quality_verdict(pooled, min_fit_percent=min_fit_percent)
