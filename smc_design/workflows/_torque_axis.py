"""A torque-mode axis where c < B/J is the binding limit, and what the term in s buys there.

A drive in torque mode has almost no back-EMF damping: B/J is small, so without a term in s the
switching line's slope c must stay below it (docs/method.md §8.3) and the line is slow. The
axis here (docs/quiet_smc.md):

    J q'' + B q' + Fc·tanh(q'/v_eps) + L·cos q = k u

with J = 0.05 kg·m², B = 0.10 N·m·s/rad (B/J = 2 1/s), k = 1 N·m/V, Coulomb friction 0.05 N·m
and an unknown load L·cos q, L uniform over [0, 0.3] N·m; identified with 1 % standard errors.
The move is 1 rad in 1 s (quintic), held for 1 s. :func:`torque_axis_example` designs it at the
best slope without a term in s and at c = 15 1/s with the term in s, runs both laws on seeded
draws of J, B (±3σ) and L, and reports the tracking figures; :func:`simulate_axis` is the
single-axis closed loop (RK4 substeps, the controller held over each sample).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.control._smc import SlidingModeController
from smcid.smc_design.design._envelope import AxisEnvelope
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.design._options import DesignOptions
from smcid.smc_design.design._synthesis import design_axis_gains
from smcid.smc_design.evaluation._metrics import sign_changes_per_s, total_variation_rate
from smcid.smc_design.plant._trajectory import quintic_profile

#: The slope the example designs with the term in s, 1/s.
FAST_SLOPE = 15.0
#: |e| (rad) below which the recovery from an initial error counts as done.
RECOVERED_RAD = 1e-4
#: Length of the recovery runs, s.
RECOVERY_S = 4.0


@dataclass(frozen=True)
class TorqueAxis:
    """The example axis (module docstring); SI units, rad on the axis.

    Attributes
    ----------
    J, B, k : float
        Inertia (kg·m²), damping (N·m·s/rad) and drive gain (N·m/V).
    Fc, smoothing_velocity : float
        Coulomb friction (N·m) and its tanh velocity scale (rad/s).
    load_max : float
        The unknown load's amplitude bound, N·m.
    rel_stderr : float
        Relative standard error of the identified J and B.
    move_rad, move_s, hold_s : float
        The move's length (rad) and duration (s), and the hold after it (s).
    """

    J: float = 0.05
    B: float = 0.10
    k: float = 1.0
    Fc: float = 0.05
    smoothing_velocity: float = 0.002
    load_max: float = 0.30
    rel_stderr: float = 0.01
    move_rad: float = 1.0
    move_s: float = 1.0
    hold_s: float = 1.0

    def estimate(self) -> ParameterEstimate:
        """The identified J, B with their standard errors."""
        return ParameterEstimate(
            J=self.J, B=self.B, J_stderr=self.rel_stderr * self.J, B_stderr=self.rel_stderr * self.B
        )

    def reference(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, dq_d, ddq_d (rad, rad/s, rad/s²) at ``t_s`` (s)."""
        s, ds, dds = quintic_profile(np.asarray(t_s, dtype=float), self.move_s)
        return self.move_rad * s, self.move_rad * ds, self.move_rad * dds

    def envelope(self, ts_s: float = 1e-3) -> AxisEnvelope:
        """F = friction + load within ±(Fc + L_max); dF/dq up to L_max."""
        t = np.arange(0.0, self.move_s + 0.5 * ts_s, ts_s)
        _, dqd, ddqd = self.reference(t)
        bound = self.Fc + self.load_max
        return AxisEnvelope.from_bounds(
            "torque", -bound, bound, dqd=dqd, ddqd=ddqd, dF_de_max=self.load_max
        )

    def best_slow_slope(self, margin: float = 0.1, sigma: float = 3.0) -> float:
        """The largest slope a design without a term in s accepts with the margin, 1/s.

        ``(1 - margin)·B_min/J_max`` over the ±``sigma`` box: at it the c row of Eq. 15 has
        exactly the required margin, like every other gain.
        """
        spread = sigma * self.rel_stderr
        return (1.0 - margin) * self.B * (1.0 - spread) / (self.J * (1.0 + spread))


def design_torque_axis(axis: TorqueAxis, *, c: float, s_gain: float | str) -> GainDesign:
    """The axis' gains at slope ``c`` (1/s) with the term in s ``s_gain`` (0, "auto" or K)."""
    options = DesignOptions(s_gain=s_gain)
    gains = design_axis_gains(axis.estimate(), axis.k, axis.envelope(), c=c, options=options)
    return GainDesign(axes=(gains,), margin=options.margin)


@dataclass(frozen=True, eq=False)
class AxisRuns:
    """Closed-loop runs of a batch of drawn axes on one reference; series (n_draws, n_t).

    ``t_s`` (n_t,) in s; ``q``, ``dq``, ``u`` in rad, rad/s, V; ``qd`` (n_t,) in rad.
    """

    t_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    qd: np.ndarray = field(repr=False)

    @property
    def error(self) -> np.ndarray:
        """e = q - q_d, rad, (n_draws, n_t)."""
        return self.q - self.qd


def draw_axes(axis: TorqueAxis, n_draws: int, seed: int) -> dict[str, np.ndarray]:
    """Seeded draws: J, B scaled by N(1, rel_stderr) truncated at 3σ, L uniform on [0, L_max]."""
    rng = np.random.default_rng(seed)
    z = np.clip(rng.standard_normal((2, n_draws)), -3.0, 3.0)
    return {
        "J": axis.J * (1.0 + axis.rel_stderr * z[0]),
        "B": axis.B * (1.0 + axis.rel_stderr * z[1]),
        "L": rng.uniform(0.0, axis.load_max, n_draws),
    }


def simulate_axis(
    axis: TorqueAxis,
    controller: Any,
    draws: dict[str, np.ndarray],
    *,
    ts_s: float = 1e-3,
    substeps: int = 4,
    e0_rad: float = 0.0,
    t_end_s: float | None = None,
) -> AxisRuns:
    """Run ``controller`` on every drawn axis along the reference (move + hold).

    The controller sees the true state at each sample and its output is held over the sample,
    during which ``substeps`` RK4 steps integrate the plant. ``e0_rad`` offsets the start;
    ``t_end_s`` (s) defaults to the move plus the hold.
    """
    if substeps < 1 or not ts_s > 0:
        raise DataError(f"substeps={substeps} must be >= 1 and ts_s={ts_s} > 0")
    J, B, L = draws["J"], draws["B"], draws["L"]
    t_end_s = axis.move_s + axis.hold_s if t_end_s is None else t_end_s
    n = round(t_end_s / ts_s) + 1
    t = np.arange(n) * ts_s
    qd, dqd, ddqd = axis.reference(t)

    def accel(q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        friction = axis.Fc * np.tanh(v / axis.smoothing_velocity)
        return (axis.k * u - B * v - friction - L * np.cos(q)) / J

    q = np.full(J.size, qd[0] + e0_rad)
    v = np.full(J.size, dqd[0])
    out = {key: np.empty((J.size, n)) for key in ("q", "dq", "u")}
    controller.reset(J.size)
    h = ts_s / substeps
    for i in range(n):
        out["q"][:, i], out["dq"][:, i] = q, v
        column = np.full((J.size, 1), 1.0)
        u = controller(t[i], q[:, None], v[:, None], qd[i] * column, dqd[i] * column,
                       ddqd[i] * column)[:, 0]  # fmt: skip
        out["u"][:, i] = u
        q, v = _rk4(accel, q, v, u, h, substeps)
    return AxisRuns(t_s=t, q=out["q"], dq=out["dq"], u=out["u"], qd=qd)


def _rk4(
    accel: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    u: np.ndarray,
    h: float,
    steps: int,
) -> tuple[np.ndarray, np.ndarray]:
    """``steps`` classical RK4 steps of h s with u held."""
    for _ in range(steps):
        v1, a1 = v, accel(q, v, u)
        v2 = v + 0.5 * h * a1
        a2 = accel(q + 0.5 * h * v1, v2, u)
        v3 = v + 0.5 * h * a2
        a3 = accel(q + 0.5 * h * v2, v3, u)
        v4 = v + h * a3
        a4 = accel(q + h * v3, v4, u)
        q = q + h / 6.0 * (v1 + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q, v


@dataclass(frozen=True)
class TorqueAxisRow:
    """One design and law on the drawn axes (rad, s, V/s, 1/s).

    ``max_error_median`` and ``max_error_max`` are the largest ``|e|`` over the run (median and
    worst over the draws); ``end_error_max`` the worst ``|e|`` at the end of the hold;
    ``tv_rest_max`` and ``sign_changes_max`` the worst chattering over the hold;
    ``recovery_s_median`` the median time, from a start 10 mrad off the reference, until ``|e|``
    stays below :data:`RECOVERED_RAD`.
    """

    label: str
    law: str
    c: float
    s_gain: float
    max_error_median: float
    max_error_max: float
    end_error_max: float
    tv_rest_max: float
    sign_changes_max: float
    recovery_s_median: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {key: getattr(self, key) for key in self.__dataclass_fields__}


def evaluate(
    axis: TorqueAxis, gains: GainDesign, law: str, draws: dict[str, np.ndarray], label: str
) -> TorqueAxisRow:
    """The figures of one design under ``law`` ("smc" or "smc-plain") on the draws."""
    tracking = simulate_axis(axis, SlidingModeController(gains, variant=law), draws)
    recovery = simulate_axis(
        axis,
        SlidingModeController(gains, variant=law, hierarchy=False),
        draws,
        e0_rad=0.01,
        t_end_s=RECOVERY_S,
    )
    rest = tracking.t_s >= axis.move_s
    ts_s = float(tracking.t_s[1] - tracking.t_s[0])
    error = np.abs(tracking.error)
    settled = [_recovery_time(recovery.t_s, row) for row in np.abs(recovery.error)]
    g: AxisGains = gains.axes[0]
    return TorqueAxisRow(
        label=label,
        law=law,
        c=g.c,
        s_gain=g.s_gain,
        max_error_median=float(np.median(error.max(axis=1))),
        max_error_max=float(error.max()),
        end_error_max=float(error[:, -1].max()),
        tv_rest_max=float(total_variation_rate(tracking.u[:, rest], ts_s).max()),
        sign_changes_max=float(sign_changes_per_s(tracking.u[:, rest], ts_s).max()),
        recovery_s_median=float(np.median(settled)),
    )


def _recovery_time(t_s: np.ndarray, error: np.ndarray) -> float:
    """The first time from which ``|e|`` stays below RECOVERED_RAD; inf if it never does."""
    above = np.flatnonzero(error >= RECOVERED_RAD)
    if above.size == 0:
        return float(t_s[0])
    if above[-1] == error.size - 1:
        return math.inf
    return float(t_s[above[-1] + 1])


def torque_axis_example(
    axis: TorqueAxis = TorqueAxis(), *, n_draws: int = 20, seed: int = 16
) -> tuple[TorqueAxisRow, ...]:
    """Both designs (best slope without the term in s; c = 15 with it) under both laws.

    Parameters
    ----------
    axis : TorqueAxis
        The example axis (SI units, rad).
    n_draws : int
        Seeded draws of J, B and the load the designs are run on.
    seed : int
        Seed of the draws.

    Returns
    -------
    tuple of TorqueAxisRow
        Four rows: each design (the best slope without the term in s, and c = 15 with it)
        under ``"smc-plain"`` then ``"smc"``, with their errors (rad), chattering and recovery
        time (s) over the draws.
    """
    draws = draw_axes(axis, n_draws, seed)
    slow = design_torque_axis(axis, c=axis.best_slow_slope(), s_gain=0.0)
    fast = design_torque_axis(axis, c=FAST_SLOPE, s_gain="auto")
    rows = []
    for label, gains in (("best c < B/J, no term in s", slow), ("c = 15 with K", fast)):
        for law in ("smc-plain", "smc"):
            rows.append(evaluate(axis, gains, law, draws, label))
    return tuple(rows)
