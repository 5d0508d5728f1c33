"""The disturbance envelope [F_min, F_max] of Eq. 6 along a trajectory (docs/method.md §8.5).

Eq. 6 models each axis as ``J q'' + B q' + F = k u``; F is everything it leaves out (coupling,
Coriolis and centrifugal forces, gravity, friction, the payload's weight). The axis' *own*
inertia changes with the pose and the payload; the plant model's value along the trajectory,
``J_i(t, m)`` (from ``axis_models``, in the identified model's units), is kept in J (the design
takes the hull of it and the identified J's box) rather than in F, because in closed loop it
multiplies the *actual*, switching acceleration, which no envelope along the reference can
bound. Along the desired motion the "true" input is
``u_true = ScaraModel(params, payload_kg=m).input_for(q_d, dq_d, ddq_d)``, so::

    F_i(t) = k_i·u_true,i(t) - J_i(t, m)·ddq_d,i(t) - B_i·dq_d,i(t)

with the identified B_i, k_i, on a grid of payloads m that includes both ends of the range
(a plant without ``axis_models`` uses the identified J_i throughout). Several moves are one
reference: their samples are taken together, so the envelope covers every one of them.
Three widenings follow, each reported separately:

1. **J/B uncertainty**: F is linear in (J, B), so its worst case over the ±σ box is
   ``F - σ_J·|ddq_d| - σ_B·|dq_d|`` (low end) and ``F + ...`` (high end), taken per sample.
2. **Tracking-error allowance**: in closed loop the state and the accelerations of the other
   axes deviate from the reference (inside the sampled-data band), which moves the coupling
   and friction terms. A fraction ``error_allowance`` of the envelope's span is added on
   both sides for this; the default 10 % is a judgement, not a bound.
3. The growth of F with the axis' own position error, ``max |dF_i/dq_i|``, is returned as
   ``dF_de_max`` and covered by the gain M2 (``phi_f = M1 + M2·|e|``), not by the envelope.

A fourth, :func:`with_friction_reversal`, needs the design's band and is applied by the caller:
where the reference velocity is smaller than what the closed loop may add to it, the actual
velocity can take either sign, and Coulomb friction with it (docs/method.md §8.5).

**At-rest part.** The dead zones act where the axis holds still, so the envelope also reports
``[F_rest_min, F_rest_max]``: F with ``dq = ddq = 0`` at every pose of the trajectory over the
payloads, i.e. gravity and the payload's weight (0 on the SCARA's horizontal axes, the whole
0-8 kg weight range on the vertical axis 3). Neither widening applies there (J and B multiply
zero). Coulomb friction is left out on purpose: at rest it is a reaction of at most Fc that
opposes the motion the dead zone's own relay makes, so it dissipates and never pushes the
state out of the zone; it belongs to the motion part, which the full envelope (and M1) covers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.plant._scara import ScaraModel

#: Position step for the central difference dF/dq (rad or m): small against the motion,
#: large against rounding of the inverse dynamics.
_DQ_STEP = 1e-5


@dataclass(frozen=True, eq=False)
class AxisEnvelope:
    """Disturbance envelope of one axis (units of k·u: N·m or N, or V per unit input).

    Attributes
    ----------
    name : str
        Axis name.
    F_min, F_max : float
        The widened envelope the design uses.
    F_min_nominal, F_max_nominal : float
        Range of F(t) at the identified J, B over all payloads (no widening).
    F_rest_min, F_rest_max : float
        The at-rest part: range of F with zero velocity and acceleration at the trajectory's
        poses over the payloads (gravity and payload weight; no friction, see the module notes).
    uncertainty_widening : tuple of float
        How far the J/B box moved (F_min, F_max) down and up (>= 0 each).
    allowance : float
        Tracking-error allowance added on both sides.
    dF_de_max : float
        Largest ``|dF/dq|`` of this axis along the trajectory (units of F per rad or m).
    J_true_range : tuple of float or None
        Range (min, max) of the plant's own-axis inertia along the trajectory and over the
        payloads (units of the identified J). The design covers it together with the
        identified J's box: Eq. 15 must hold for the inertia the axis really has. None when
        the plant's inertia is not known (the identified box alone).
    input_response_max : float or None
        Largest ``d q''_i / d u_i`` of the true coupled plant along the trajectory, over the
        payloads (rad/s² or m/s² per V): the inertia one sample of switching really moves,
        smaller than J_i when the other axes are coupled through M(q). None when the plant
        has no ``forward_dynamics``.
    input_coupling : tuple of float or None
        Largest ``|d q''_i / d u_j|`` for every axis j (the row of the coupled input response;
        entry i is ``input_response_max``), rad/s² (m/s²) per V.
    F_series : ndarray
        F(t) at the identified J, B, shape (n_payloads, n_t), for plots.
    dqd, ddqd : ndarray
        Desired velocity and acceleration of this axis on the time grid, shape (n_t,).
    start_states : tuple of (float, float)
        At the start pose of every move and every payload of the grid: the at-rest load F
        (units of k·u) and the plant's own-axis inertia (units of J); what the load estimate
        starts from. Empty when unknown.
    reversal_speed : float or None
        The ``|dq_d|`` below which Coulomb friction was taken with either sign
        (:func:`with_friction_reversal`), rad/s (m/s); None when not widened.
    """

    name: str
    F_min: float
    F_max: float
    F_min_nominal: float
    F_max_nominal: float
    F_rest_min: float
    F_rest_max: float
    uncertainty_widening: tuple[float, float]
    allowance: float
    dF_de_max: float
    J_true_range: tuple[float, float] | None
    input_response_max: float | None
    input_coupling: tuple[float, ...] | None
    F_series: np.ndarray = field(repr=False)
    dqd: np.ndarray = field(repr=False)
    ddqd: np.ndarray = field(repr=False)
    start_states: tuple[tuple[float, float], ...] = ()
    reversal_speed: float | None = None

    @classmethod
    def from_bounds(
        cls,
        name: str,
        F_min: float,
        F_max: float,
        *,
        dqd: Any,
        ddqd: Any,
        F_rest: tuple[float, float] | None = None,
        dF_de_max: float = 0.0,
        J_true_range: tuple[float, float] | None = None,
        input_response_max: float | None = None,
        input_coupling: tuple[float, ...] | None = None,
    ) -> AxisEnvelope:
        """An envelope known by its bounds alone (limits from a data sheet, a test).

        No F series and no widening are recorded. ``F_rest`` None means nothing is known about
        where the axis rests: the at-rest part is the whole envelope. Units as the attributes.
        """
        F_min, F_max = float(F_min), float(F_max)
        rest_min, rest_max = (F_min, F_max) if F_rest is None else (float(v) for v in F_rest)
        dqd, ddqd = _frozen(dqd), _frozen(ddqd)
        return cls(
            name=name,
            F_min=F_min,
            F_max=F_max,
            F_min_nominal=F_min,
            F_max_nominal=F_max,
            F_rest_min=rest_min,
            F_rest_max=rest_max,
            uncertainty_widening=(0.0, 0.0),
            allowance=0.0,
            dF_de_max=float(dF_de_max),
            J_true_range=J_true_range,
            input_response_max=input_response_max,
            input_coupling=input_coupling,
            F_series=_frozen(np.empty((0, dqd.size))),
            dqd=dqd,
            ddqd=ddqd,
        )

    def to_dict(self) -> dict[str, Any]:
        """Summary figures (no time series), JSON-safe."""
        return {
            "name": self.name,
            "F_min": float(self.F_min),
            "F_max": float(self.F_max),
            "F_min_nominal": float(self.F_min_nominal),
            "F_max_nominal": float(self.F_max_nominal),
            "F_rest_min": float(self.F_rest_min),
            "F_rest_max": float(self.F_rest_max),
            "uncertainty_widening": [float(v) for v in self.uncertainty_widening],
            "allowance": float(self.allowance),
            "dF_de_max": float(self.dF_de_max),
            "J_true_range": None
            if self.J_true_range is None
            else [float(v) for v in self.J_true_range],
            "input_response_max": None
            if self.input_response_max is None
            else float(self.input_response_max),
            "input_coupling": None
            if self.input_coupling is None
            else [float(v) for v in self.input_coupling],
            "reversal_speed": None if self.reversal_speed is None else float(self.reversal_speed),
        }


@dataclass(frozen=True, eq=False)
class DisturbanceEnvelope:
    """The envelope of every axis, with the grid it was computed on.

    ``t_s`` runs through the moves one after the other (each next move starts one step after
    the previous one ends); ``trajectory_name`` joins their names with "+", ``moves`` lists them.

    Attributes
    ----------
    axes : tuple of AxisEnvelope
        The envelope of each axis (units of k·u).
    t_s : numpy.ndarray
        The time grid of the F series, s.
    payloads_kg : tuple of float
        The payload grid, kg.
    trajectory_name : str
        The moves' names joined with "+".
    sigma : float
        Half-width of the J/B box in standard errors.
    error_allowance : float
        Tracking-error allowance as a share of each envelope's span.
    moves : tuple of str
        The moves covered.
    """

    axes: tuple[AxisEnvelope, ...]
    t_s: np.ndarray = field(repr=False)
    payloads_kg: tuple[float, ...]
    trajectory_name: str
    sigma: float
    error_allowance: float
    moves: tuple[str, ...] = ()

    @property
    def move_names(self) -> tuple[str, ...]:
        """The names of the moves the envelope covers."""
        return self.moves or (self.trajectory_name,)

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names in plant order."""
        return tuple(a.name for a in self.axes)

    def axis(self, name: str) -> AxisEnvelope:
        """Envelope of axis ``name``; DataError listing the known names otherwise."""
        for ax in self.axes:
            if ax.name == name:
                return ax
        raise DataError(f"axis={name!r} not in the envelope; known axes: {', '.join(self.names)}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary: grid description and per-axis figures."""
        return {
            "trajectory": self.trajectory_name,
            "payloads_kg": [float(m) for m in self.payloads_kg],
            "sigma": float(self.sigma),
            "error_allowance": float(self.error_allowance),
            "n_samples": int(self.t_s.size),
            "axes": [a.to_dict() for a in self.axes],
        }


def disturbance_envelope(
    plant: Any,
    axis_models: Any,
    trajectory: Any,
    *,
    payload_range_kg: tuple[float, float] = (0.0, 8.0),
    n_payloads: int = 5,
    ts_s: float = 1e-3,
    sigma: float = 3.0,
    error_allowance: float = 0.1,
) -> DisturbanceEnvelope:
    """Compute the Eq. 6 disturbance envelope of every axis along ``trajectory``.

    Parameters
    ----------
    plant : ScaraParams or callable
        The robot: SCARA parameters (a ``ScaraModel`` is built per payload), or a callable
        ``payload_kg -> model`` with an ``input_for(q, dq, ddq)`` method returning voltages
        (and optionally ``forward_dynamics(q, dq, u)`` for the coupled input response).
    axis_models : IdentifiedModel or sequence of AxisModel
        Identified J, B, k (and their standard errors), one per plant axis in plant order.
    trajectory : Trajectory or sequence of Trajectory
        Desired motion; ``sample(t_s)`` gives q, dq, ddq of shape (n_axes, n_t). Several moves
        are covered together (their union).
    payload_range_kg : (float, float)
        Payload range, kg; the grid includes both ends.
    n_payloads : int
        Number of payloads on the grid (>= 2).
    ts_s : float
        Time step of the grid, s.
    sigma : float
        Half-width of the J/B box in standard errors.
    error_allowance : float
        Tracking-error allowance as a fraction of the envelope's span (>= 0).

    Returns
    -------
    DisturbanceEnvelope

    Raises
    ------
    DataError
        Bad options, or a model whose axis count does not match the plant's.
    """
    payloads = _payloads(payload_range_kg, n_payloads)
    if not ts_s > 0:
        raise DataError(f"ts_s={ts_s} must be > 0")
    if not error_allowance >= 0:
        raise DataError(f"error_allowance={error_allowance} must be >= 0")
    axes = tuple(getattr(axis_models, "axes", axis_models))
    moves = tuple(trajectory) if isinstance(trajectory, Sequence) else (trajectory,)
    if not moves:
        raise DataError("trajectory is an empty sequence; give at least one move")
    t, reference = _Reference.of_moves(moves, ts_s, len(axes))
    identified = _Identified.of(axes, sigma)
    sweep = _sweep_payloads(_model_factory(plant), payloads, reference, identified)
    names = tuple(str(getattr(move, "name", "trajectory")) for move in moves)
    return DisturbanceEnvelope(
        axes=_axis_envelopes(axes, sweep, reference, identified, error_allowance),
        t_s=_frozen(t),
        payloads_kg=payloads,
        trajectory_name="+".join(names),
        sigma=float(sigma),
        error_allowance=float(error_allowance),
        moves=names,
    )


def _payloads(payload_range_kg: tuple[float, float], n_payloads: int) -> tuple[float, ...]:
    """The validated payload grid (kg)."""
    low, high = (float(v) for v in payload_range_kg)
    if not (0.0 <= low <= high and np.isfinite(high)):
        raise DataError(f"payload_range_kg={payload_range_kg} must satisfy 0 <= min <= max")
    if n_payloads < 2:
        raise DataError(f"n_payloads={n_payloads} must be >= 2 (both ends of the range)")
    return payload_grid((low, high), n_payloads)


@dataclass(frozen=True, eq=False)
class _Reference:
    """The desired motion on the grid, (n_axes, n_t) each: rad (m), rad/s (m/s), rad/s².

    ``starts`` are the sample indices where each move begins.
    """

    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray
    starts: tuple[int, ...] = (0,)

    @classmethod
    def sample(cls, trajectory: Any, t: np.ndarray, n_axes: int) -> _Reference:
        sample = trajectory.sample(t)
        qd, dqd, ddqd = (np.asarray(x, dtype=float) for x in (sample.q, sample.dq, sample.ddq))
        if qd.shape[0] != n_axes:
            raise DataError(
                f"the model has {n_axes} axes but the trajectory has {qd.shape[0]}; "
                "give one identified axis per plant axis, in plant order"
            )
        return cls(qd, dqd, ddqd)

    @classmethod
    def of_moves(
        cls, moves: Sequence[Any], ts_s: float, n_axes: int
    ) -> tuple[np.ndarray, _Reference]:
        """Every move sampled every ``ts_s`` over its duration, one after the other."""
        times, parts, starts = [], [], []
        offset = 0.0
        for move in moves:
            t = np.arange(0.0, float(move.duration_s) + 0.5 * ts_s, ts_s)
            starts.append(sum(p.qd.shape[1] for p in parts))
            parts.append(cls.sample(move, t, n_axes))
            times.append(t + offset)
            offset += t[-1] + ts_s
        columns = (
            np.concatenate([getattr(p, key) for p in parts], axis=1)
            for key in ("qd", "dqd", "ddqd")
        )
        joined = cls(*columns, starts=tuple(starts))
        return np.concatenate(times), joined


@dataclass(frozen=True, eq=False)
class _Identified:
    """Identified k, J, B per axis and sigma times their stderrs, as (n_axes, 1) columns."""

    k: np.ndarray
    J: np.ndarray
    B: np.ndarray
    dJ: np.ndarray
    dB: np.ndarray

    @classmethod
    def of(cls, axes: Sequence[Any], sigma: float) -> _Identified:
        def column(values: Any) -> np.ndarray:
            return np.array(list(values), dtype=float)[:, None]

        return cls(
            k=column(a.k for a in axes),
            J=column(a.J for a in axes),
            B=column(a.B for a in axes),
            dJ=sigma * column(a.J_stderr or 0.0 for a in axes),
            dB=sigma * column(a.B_stderr or 0.0 for a in axes),
        )


@dataclass(frozen=True, eq=False)
class _PayloadSweep:
    """What the plant shows along the reference on every payload of the grid.

    F, F_rest and the own-axis inertia have shape (n_axes, n_payloads, n_t); ``slopes`` is the
    largest ``|dF_i/dq_i|`` per axis; ``response`` the largest ``|d q''_i / d u_j|`` (None when the
    plant has no forward dynamics).
    """

    F: np.ndarray
    F_rest: np.ndarray
    inertia: np.ndarray
    slopes: np.ndarray
    response: np.ndarray | None


def _sweep_payloads(
    factory: Callable[[float], Any],
    payloads: Sequence[float],
    ref: _Reference,
    identified: _Identified,
) -> _PayloadSweep:
    k, B = identified.k, identified.B
    n_axes = ref.qd.shape[0]
    series, rest, inertias = [], [], []
    at_rest = np.zeros_like(ref.dqd)
    slopes = np.zeros(n_axes)
    response: np.ndarray | None = np.zeros((n_axes, n_axes))
    for payload in payloads:
        model = factory(payload)
        u = np.asarray(model.input_for(ref.qd, ref.dqd, ref.ddqd), dtype=float)
        inertia = _own_inertia(model, ref.qd, k, identified.J)  # (n_axes, n_t)
        inertias.append(inertia)
        series.append(k * u - inertia * ref.ddqd - B * ref.dqd)
        rest.append(k * np.asarray(model.input_for(ref.qd, at_rest, at_rest), dtype=float))
        slopes = np.maximum(slopes, _own_position_slope(model, ref.qd, ref.dqd, ref.ddqd, k))
        if response is not None and hasattr(model, "forward_dynamics"):
            response = np.maximum(response, _input_response(model, ref.qd, ref.dqd, u))
        else:
            response = None
    return _PayloadSweep(
        F=np.stack(series, axis=1),
        F_rest=np.stack(rest, axis=1),
        inertia=np.stack(inertias, axis=1),
        slopes=slopes,
        response=response,
    )


def _axis_envelopes(
    axes: Sequence[Any],
    sweep: _PayloadSweep,
    ref: _Reference,
    identified: _Identified,
    error_allowance: float,
) -> tuple[AxisEnvelope, ...]:
    """The widened envelope of every axis (module notes: J/B box, then the allowance)."""
    F, response = sweep.F, sweep.response
    spread = identified.dJ * np.abs(ref.ddqd) + identified.dB * np.abs(ref.dqd)  # (n_axes, n_t)
    nominal_lo, nominal_hi = F.min(axis=(1, 2)), F.max(axis=(1, 2))
    box_lo = (F - spread[:, None, :]).min(axis=(1, 2))
    box_hi = (F + spread[:, None, :]).max(axis=(1, 2))
    allowance = error_allowance * (box_hi - box_lo)
    return tuple(
        AxisEnvelope(
            name=ax.name,
            F_min=float(box_lo[i] - allowance[i]),
            F_max=float(box_hi[i] + allowance[i]),
            F_min_nominal=float(nominal_lo[i]),
            F_max_nominal=float(nominal_hi[i]),
            F_rest_min=float(sweep.F_rest[i].min()),
            F_rest_max=float(sweep.F_rest[i].max()),
            uncertainty_widening=(
                float(nominal_lo[i] - box_lo[i]),
                float(box_hi[i] - nominal_hi[i]),
            ),
            allowance=float(allowance[i]),
            dF_de_max=float(sweep.slopes[i]),
            J_true_range=(float(sweep.inertia[i].min()), float(sweep.inertia[i].max())),
            input_response_max=None if response is None else float(response[i, i]),
            input_coupling=None if response is None else tuple(float(v) for v in response[i]),
            F_series=_frozen(F[i]),
            dqd=_frozen(ref.dqd[i]),
            ddqd=_frozen(ref.ddqd[i]),
            start_states=tuple(
                (float(sweep.F_rest[i, m, n]), float(sweep.inertia[i, m, n]))
                for n in ref.starts
                for m in range(F.shape[1])
            ),
        )
        for i, ax in enumerate(axes)
    )


def _model_factory(plant: Any) -> Callable[[float], Any]:
    if callable(plant) and not hasattr(plant, "input_for"):
        return plant
    return lambda payload: ScaraModel(plant, payload_kg=payload)


def _own_position_slope(
    model: Any, qd: np.ndarray, dqd: np.ndarray, ddqd: np.ndarray, k: np.ndarray
) -> np.ndarray:
    """max_t ``|d(k_i u_i)/dq_i|`` by central differences along the trajectory, per axis."""
    out = np.zeros(qd.shape[0])
    for i in range(qd.shape[0]):
        step = np.zeros_like(qd)
        step[i] = _DQ_STEP
        up = np.asarray(model.input_for(qd + step, dqd, ddqd), dtype=float)[i]
        down = np.asarray(model.input_for(qd - step, dqd, ddqd), dtype=float)[i]
        out[i] = float(np.max(np.abs(k[i, 0] * (up - down) / (2.0 * _DQ_STEP))))
    return out


def _own_inertia(model: Any, q: np.ndarray, k: np.ndarray, identified: np.ndarray) -> np.ndarray:
    """The plant's own-axis inertia J_i(q) in the identified model's units, shape (n_axes, n_t).

    Uses ``axis_models(q)`` (true per-axis J and k at a pose) and rescales by k_identified /
    k_true, so per-unit-input models (k = 1) get per-unit inertias. The identified J (shape
    (n_axes, 1)) throughout when the plant has no ``axis_models``.
    """
    if not hasattr(model, "axis_models"):
        return np.broadcast_to(identified, q.shape).copy()
    out = np.empty(q.shape)
    for n in range(q.shape[1]):
        truth = model.axis_models(q[:, n])
        out[:, n] = [a.J / a.k for a in truth]
    return out * k


def _input_response(model: Any, qd: np.ndarray, dqd: np.ndarray, u: np.ndarray) -> np.ndarray:
    """max_t ``|d q''_i / d u_j|`` of the coupled plant, (n_axes, n_axes); exact (linear in u)."""
    base = np.asarray(model.forward_dynamics(qd, dqd, u), dtype=float)
    out = np.zeros((qd.shape[0], qd.shape[0]))
    for j in range(qd.shape[0]):
        kicked = u.copy()
        kicked[j] += 1.0
        ddq = np.asarray(model.forward_dynamics(qd, dqd, kicked), dtype=float)
        out[:, j] = np.max(np.abs(ddq - base), axis=-1)
    return out


def _frozen(x: np.ndarray) -> np.ndarray:
    arr = np.array(x, dtype=float)
    arr.setflags(write=False)
    return arr


def payload_grid(payload_range_kg: Sequence[float], n_payloads: int) -> tuple[float, ...]:
    """The payload grid (kg) used by :func:`disturbance_envelope`, both ends included."""
    low, high = (float(v) for v in payload_range_kg)
    return tuple(float(m) for m in np.unique(np.linspace(low, high, n_payloads)))


def with_friction_reversal(
    envelope: DisturbanceEnvelope,
    *,
    coulomb: Sequence[float],
    smoothing_velocity: Sequence[float],
    reversal_speed: Sequence[float],
) -> DisturbanceEnvelope:
    """The envelope with Coulomb friction of either sign where the velocity may reverse.

    Along the reference the envelope holds the friction at the desired velocity,
    ``Fc·tanh(dq_d/v_eps)``. In closed loop the velocity differs from ``dq_d`` by what the
    sliding band lets ``de/dt`` be; wherever ``|dq_d|`` is below that (``reversal_speed``) the
    actual velocity can have either sign, so there the friction is taken anywhere in
    ``[-Fc, Fc]`` (docs/method.md §8.5). The nominal range widens accordingly and the existing
    widenings (J/B box, allowance) are carried over unchanged; the at-rest part is untouched.

    Parameters
    ----------
    envelope : DisturbanceEnvelope
        From :func:`disturbance_envelope` (an axis without an F series is left as it is).
    coulomb : sequence of float
        Coulomb friction level Fc per axis, in the envelope's units (those of k·u).
    smoothing_velocity : sequence of float
        The plant's ``v_eps`` per axis (rad/s or m/s, > 0), as in ``tanh(dq/v_eps)``.
    reversal_speed : sequence of float
        Per axis, the ``|dq_d|`` below which the velocity may reverse, rad/s (m/s), >= 0.

    Returns
    -------
    DisturbanceEnvelope
        The envelope with each axis' F range widened where the velocity may reverse.

    Raises
    ------
    DataError
        A count that does not match the axes, or a negative or non-finite value.
    """
    n = len(envelope.axes)
    values = {"coulomb": coulomb, "smoothing_velocity": smoothing_velocity}
    values["reversal_speed"] = reversal_speed
    for key, value in values.items():
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
            shown = [float(v) for v in np.atleast_1d(arr)]
            raise DataError(f"{key}={shown} must be {n} finite values >= 0")
    if np.any(np.asarray(smoothing_velocity, dtype=float) <= 0):
        raise DataError(f"smoothing_velocity={list(smoothing_velocity)} must be > 0")
    axes = tuple(
        _reversal_widened(ax, float(fc), float(veps), float(speed))
        for ax, fc, veps, speed in zip(
            envelope.axes, coulomb, smoothing_velocity, reversal_speed, strict=True
        )
    )
    return replace(envelope, axes=axes)


def _reversal_widened(ax: AxisEnvelope, fc: float, veps: float, speed: float) -> AxisEnvelope:
    """One axis of :func:`with_friction_reversal`."""
    if ax.F_series.size == 0:
        return ax
    dqd = np.asarray(ax.dqd)
    near = np.abs(dqd) < speed
    without = ax.F_series - fc * np.tanh(dqd / veps)
    low = float(np.min(np.where(near, without - fc, ax.F_series)))
    high = float(np.max(np.where(near, without + fc, ax.F_series)))
    pad_low, pad_high = ax.F_min_nominal - ax.F_min, ax.F_max - ax.F_max_nominal
    nominal_low, nominal_high = min(ax.F_min_nominal, low), max(ax.F_max_nominal, high)
    return replace(
        ax,
        F_min=nominal_low - pad_low,
        F_max=nominal_high + pad_high,
        F_min_nominal=nominal_low,
        F_max_nominal=nominal_high,
        reversal_speed=speed,
    )
