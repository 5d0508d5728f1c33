"""One model from repeated runs of the same test (``identify --pool``, ``merge --pool``).

Each run's interval says how well *that* run pins its parameters down; repeated runs of one axis
scatter more than that (the axis warms up, the payload sits differently, the friction moves from
day to day). A fixed-effect mean would shrink the interval with every run while the next run
keeps landing outside it. The pool here is the random-effects model of meta-analysis: run i
estimates ``theta_i = mu + b_i`` with its own standard error ``s_i`` and a between-run scatter
``b_i ~ N(0, tau²)``; ``tau²`` is the DerSimonian-Laird moment estimate (DerSimonian & Laird
1986), ``mu`` the mean weighted by ``1 / (s_i² + tau²)``.

The pooled axis carries ``mu`` and, as its standard error, the **predictive** one: how far a
further run's estimate falls from ``mu``, ``sqrt(tau² + s̄² + se(mu)²)`` (``s̄²`` the runs' mean
``s_i²``, ``tau²`` here the moment estimate before its truncation at 0), scaled by
``t_{k-1, 0.975} / 1.96`` so that the usual ``±1.96 stderr`` is the 95 % prediction interval of
a further run (the t quantile carries the uncertainty of ``tau²`` from ``k`` runs; with equal
``s_i`` it is the textbook prediction interval of a normal sample). The confidence interval of
``mu`` itself, ``tau``, and every run's value stay in ``diagnostics.pool``.

References
----------
R. DerSimonian, N. Laird, "Meta-analysis in clinical trials", Controlled Clinical Trials 7
(1986) 177-188. J. P. T. Higgins, S. G. Thompson, D. J. Spiegelhalter, "A re-evaluation of
random-effects meta-analysis", J. R. Statist. Soc. A 172 (2009) 137-159.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from smcid._common.errors import DataError

from ._merge import force_basis
from ._model import AxisModel, IdentifiedModel
from ._parameters import PARAMETER_NAMES, ParameterEstimate

#: Two-sided 95 % point of the standard normal (the project's intervals are ±1.96 stderr).
Z95 = 1.959963984540054
#: A pooled parameter's between-run scatter is reported when it exceeds the runs' own
#: standard error by this factor (the runs disagree beyond their intervals).
SCATTER_WARNING = 2.0
#: The asymmetric terms IDIM's asymmetric refit records (``diagnostics.asymmetric_friction``):
#: the slopes and the two identifiable constants ``C_pos = Fc+ + offset``, ``C_neg = offset - Fc-``.
ASYMMETRIC_TERMS = ("Fv_pos", "Fv_neg", "C_pos", "C_neg")


@dataclass(frozen=True)
class PooledParameter:
    """One parameter pooled over runs.

    Attributes
    ----------
    name : str
    mean : float
        The random-effects mean ``mu``, the parameter's unit.
    mean_stderr : float
        Standard error of ``mu``.
    tau : float
        Between-run scatter (standard deviation of the runs' true values), DerSimonian-Laird.
    prediction_stderr : float
        The predictive standard error (see the module notes): ``±1.96`` of it is the 95 %
        prediction interval of a further run's estimate.
    runs : tuple of (str, float, float)
        Each run's source, value and standard error.
    """

    name: str
    mean: float
    mean_stderr: float
    tau: float
    prediction_stderr: float
    runs: tuple[tuple[str, float, float], ...]

    @property
    def prediction_interval(self) -> tuple[float, float]:
        """The 95 % interval of a further run's estimate."""
        half = Z95 * self.prediction_stderr
        return self.mean - half, self.mean + half

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        low, high = self.prediction_interval
        return {
            "mean": self.mean,
            "mean_stderr": self.mean_stderr,
            "tau": self.tau,
            "prediction_stderr": self.prediction_stderr,
            "prediction_interval_95": [low, high],
            "runs": [{"source": s, "value": v, "stderr": e} for s, v, e in self.runs],
        }


def pool_parameter(name: str, runs: Sequence[tuple[str, float, float]]) -> PooledParameter:
    """Random-effects pool of one parameter (see the module notes).

    Parameters
    ----------
    name : str
    runs : sequence of (source, value, stderr)
        At least two runs; every stderr finite and > 0.

    Raises
    ------
    DataError
        Fewer than two runs, or a standard error that is missing, zero or not finite.
    """
    from scipy import stats

    if len(runs) < 2:
        raise DataError(f"pooling {name} needs at least two runs, got {len(runs)}")
    for source, _, error in runs:
        if error is None or not (math.isfinite(error) and error > 0):
            raise DataError(
                f"{source}: {name}_stderr={error!r} must be a finite number > 0 to pool it"
            )
    y = np.array([v for _, v, _ in runs], dtype=float)
    s2 = np.array([e for _, _, e in runs], dtype=float) ** 2
    k = y.size
    w = 1.0 / s2
    fixed = float(w @ y / w.sum())
    q = float(w @ (y - fixed) ** 2)
    denominator = float(w.sum() - (w @ w) / w.sum())
    raw = (q - (k - 1)) / denominator if denominator > 0 else 0.0
    tau2 = max(0.0, raw)
    w_star = 1.0 / (s2 + tau2)
    mean = float(w_star @ y / w_star.sum())
    mean_var = 1.0 / float(w_star.sum())
    t = float(stats.t.ppf(0.975, k - 1))
    # A further run's spread about mu: the untruncated moment estimate tau² + s̄² (with equal
    # s_i exactly the runs' sample variance, which the t quantile expects; truncating tau² at
    # 0 first would overstate it whenever the runs agree better than their s_i say).
    spread = max(raw + float(s2.mean()), float(s2.min()) / k)
    predictive = math.sqrt(spread + mean_var) * t / Z95
    return PooledParameter(
        name=name,
        mean=mean,
        mean_stderr=math.sqrt(mean_var),
        tau=math.sqrt(tau2),
        prediction_stderr=predictive,
        runs=tuple((s, float(v), float(e)) for s, v, e in runs),
    )


def pool_models(models: Sequence[tuple[str, IdentifiedModel]]) -> IdentifiedModel:
    """One model per axis name from repeated runs of it (see the module notes).

    Parameters
    ----------
    models : sequence of (source, IdentifiedModel)
        Each run's model with its name (file); every axis name must be in at least two runs.

    Returns
    -------
    IdentifiedModel
        The axes in the order they first appear; each carries the pooled values, the
        predictive standard errors and ``diagnostics.pool``.

    Raises
    ------
    DataError
        Fewer than two runs of an axis, or runs that cannot be pooled (different drive gain,
        force units, input unit, input timing or sampling rate), or a missing standard error.
    """
    if len(models) < 2:
        raise DataError(f"pooling needs at least two runs, got {len(models)}")
    by_name: dict[str, list[tuple[str, AxisModel]]] = {}
    for source, model in models:
        for axis in model.axes:
            by_name.setdefault(axis.name, []).append((source, axis))
    return IdentifiedModel(axes=tuple(_pool_axis(name, runs) for name, runs in by_name.items()))


def _pool_axis(name: str, runs: list[tuple[str, AxisModel]]) -> AxisModel:
    if len(runs) < 2:
        raise DataError(f"axis {name!r} is in one run only ({runs[0][0]}); pooling needs two")
    first_source, first = runs[0]
    for source, axis in runs[1:]:
        for label, mine, theirs in (
            ("k", axis.k, first.k),
            ("force units", force_basis(axis.units), force_basis(first.units)),
            ("input_unit", axis.input_unit, first.input_unit),
            ("input_timing", axis.input_timing, first.input_timing),
            ("fs_hz", axis.fs_hz, first.fs_hz),
        ):
            if mine != theirs:
                raise DataError(
                    f"axis {name!r}: {source} has {label} {mine!r} but {first_source} has "
                    f"{theirs!r}; runs to pool must be identified alike"
                )
    pooled = {}
    for parameter in PARAMETER_NAMES:
        values = [(s, getattr(a, parameter), a.total_stderr(parameter)) for s, a in runs]
        if all(v == 0.0 and (e is None or e == 0.0) for _, v, e in values):
            continue  # not fitted in any run (--no-friction)
        pooled[parameter] = pool_parameter(parameter, values)
    estimate = ParameterEstimate(
        **{p: pooled[p].mean for p in pooled},
        **{f"{p}_stderr": pooled[p].prediction_stderr for p in pooled},
    )
    warnings = list(dict.fromkeys(w for _, a in runs for w in a.warnings))
    for parameter, result in pooled.items():
        typical = math.sqrt(float(np.mean([e**2 for _, _, e in result.runs])))
        if result.tau > SCATTER_WARNING * typical:
            warnings.append(
                f"{parameter} scatters between runs by {result.tau:.3g} (1 sigma), "
                f"{result.tau / typical:.1f}x the runs' own standard error: one run's interval "
                f"does not predict the next; the pooled interval does"
            )
    pool_block: dict[str, Any] = {
        "method": "random-effects (DerSimonian-Laird)",
        "runs": [s for s, _ in runs],
        "parameters": {p: r.to_dict() for p, r in pooled.items()},
    }
    asymmetric = _pool_asymmetric(runs)
    if asymmetric is not None:
        pool_block["asymmetric_friction"] = asymmetric
    flexible = [s for s, a in runs if a.flexible is not None]
    if flexible:
        warnings.append(
            f"run(s) {', '.join(flexible)} fitted a two-mass model: the pool carries the rigid "
            f"J and B of every run, not the flexible block (identify one run for it)"
        )
    methods = {a.method for _, a in runs}
    return replace(
        first,
        flexible=None,
        method=first.method if len(methods) == 1 else "reference",
        parameters=estimate,
        delay_s=float(np.mean([a.delay_s for _, a in runs])),
        fit_percent=_mean_or_none([a.fit_percent for _, a in runs]),
        n_samples=int(sum(a.n_samples for _, a in runs)),
        warnings=tuple(warnings),
        method_reason=(
            f"pooled from {len(runs)} runs (random effects, DerSimonian-Laird): "
            + ", ".join(s for s, _ in runs)
        ),
        diagnostics={"pool": pool_block},
    )


def _pool_asymmetric(runs: list[tuple[str, AxisModel]]) -> dict[str, Any] | None:
    """The asymmetric terms pooled alike, when every run carries IDIM's asymmetric refit."""
    fits = [((a.diagnostics or {}).get("asymmetric_friction") or {}) for _, a in runs]
    usable = all(
        all(isinstance(f.get(t), int | float) and f.get(f"{t}_stderr") for t in ASYMMETRIC_TERMS)
        for f in fits
    )
    if not usable:
        return None
    return {
        term: pool_parameter(
            term,
            [
                (s, float(f[term]), float(f[f"{term}_stderr"]))
                for (s, _), f in zip(runs, fits, strict=True)
            ],
        ).to_dict()
        for term in ASYMMETRIC_TERMS
    }


def _mean_or_none(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(known)) if known else None
