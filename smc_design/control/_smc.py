"""The sliding-mode controller (Eq. 13-14, 16, Fig. 18, the boundary layer) with the hierarchy.

Convention ``e = q - q_d``, ``s = c*e + de/dt`` (see :mod:`smcid.smc_design.design._gains`). Per
axis::

    u = phi_alpha*e + phi_f + phi_beta*dq_d + phi_gamma*ddq_d - K*s,   phi_f = M1 + M2*|e|

with each phi picked by the sign of its switching product and M1 by Eq. 14 (M1L when s·e > 0,
M1S otherwise); ``K`` is the designed term in s (0 unless the design has one). Variants:

* ``"smc-plain"``: Eq. 13-14 as designed, no dead zone;
* ``"smc-deadzone"``: M1 -> M1d while ``D = |s|/sqrt(c²+1) < dead_zone_D`` (Eq. 16, Fig. 2);
* ``"smc"``: the recommended law. With a boundary layer in the gains (docs/method.md §9.9)::

      r     = clip(s/phi, -1, 1)
      phi_f = clip(w - G_f*s, P, N) + (M2_mid - M2_half*r)*|e|
      x-term = x_mid*x - x_half*r*|x|          for x = e, dq_d, ddq_d (alpha, beta, gamma)
      w    <- clip(w - ki*Ts*s, w_min, w_max)  while sliding and |s| < phi

  (P, N: the Eq. 14 pos/neg values by the sign of s·e; ``x_mid``, ``x_half`` the midpoint and
  half-jump of a branch pair). For ``|s| >= phi`` every term equals its Eq. 13-14 branch, so
  the law is ``smc-plain`` there; inside it is continuous, centred on the load estimate w.
  With a quantized position (gains' ``resolution`` > 0), inside the layer and within
  ``REST_COUNTS`` counts of the reference, a velocity error of up to one count per sample is
  taken as 0 (its reading there is the count flicker of an axis on a count boundary), and w is
  frozen within one count at rest (docs/method.md §9.13).
  Without a layer (gains designed before it) ``"smc"`` is the continuous dead zone of Fig. 18,
  ``M1 = center - sign(s)*M(D)`` with M(D) rising linearly from ML at DL to MH at DH.

The alpha, beta, gamma branches and M2·``|e|`` of the relay variants are the same in all of them.

Hierarchy: axis 1 is highest. Axis i uses proportional control ``u = -kp_before_sliding*e``
until every higher axis j < i is sliding and has ``|s_j| < eps_j``; from then on it stays in
sliding mode (entry *latches*), so a brief excursion of a higher axis (a disturbance kick)
does not throw the lower axes back to P control and make them switch structure repeatedly.
``reset()`` clears the latch and sets the load estimate to w0; the estimate is updated after
the input of the sample is formed (the input uses the estimate of the previous sample). Branch
ties (a switching product exactly 0) take the ``neg`` branch; they only occur where the term
they scale is zero or on a set of measure zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import LAW_BOUNDARY_LAYER, REST_COUNTS, AxisGains, GainDesign
from smcid.smc_design.design._layer import half, middle

VARIANTS = ("smc", "smc-deadzone", "smc-plain")


@dataclass(frozen=True, eq=False)
class _LayerColumns:
    """The boundary-layer law's constants, one entry per axis (units as in gains.json).

    ``x_mid``/``x_half`` are the midpoint and half-jump of a branch pair; ``ki_ts = ki·Ts``;
    ``count_rate = resolution/Ts`` (one count per sample), ``rest_band = REST_COUNTS·resolution``.
    The C export forms the same values the same way (:mod:`smcid.smc_design.control._export_c`).
    """

    phi: np.ndarray
    slope: np.ndarray
    alpha_mid: np.ndarray
    alpha_half: np.ndarray
    beta_mid: np.ndarray
    beta_half: np.ndarray
    gamma_mid: np.ndarray
    gamma_half: np.ndarray
    m2_mid: np.ndarray
    m2_half: np.ndarray
    ki_ts: np.ndarray
    w_min: np.ndarray
    w_max: np.ndarray
    w0: np.ndarray
    resolution: np.ndarray
    count_rate: np.ndarray
    rest_band: np.ndarray
    obs_tp: np.ndarray
    obs_ei: np.ndarray
    obs_a: np.ndarray
    obs_g: np.ndarray
    obs_lq: np.ndarray
    obs_lv: np.ndarray
    obs_ld: np.ndarray
    observed: np.ndarray
    obs_limited: np.ndarray
    obs_u_limit: np.ndarray

    @classmethod
    def of(cls, gains: GainDesign) -> _LayerColumns:
        rows = [layer_constants(a) for a in gains.axes]
        return cls(**{key: np.array([row[key] for row in rows]) for key in rows[0]})


def layer_constants(axis: AxisGains) -> dict[str, float]:
    """The boundary-layer constants of one axis (``_LayerColumns`` keys), in double.

    Raises
    ------
    DataError
        The axis carries no boundary layer.
    """
    layer, estimate = axis.boundary_layer, axis.load_estimate
    if layer is None or estimate is None:
        raise DataError(f"axis {axis.name!r} carries no boundary layer")

    return {
        "phi": layer.phi,
        "slope": layer.slope,
        "alpha_mid": middle(axis.alpha),
        "alpha_half": half(axis.alpha),
        "beta_mid": middle(axis.beta),
        "beta_half": half(axis.beta),
        "gamma_mid": middle(axis.gamma),
        "gamma_half": half(axis.gamma),
        "m2_mid": middle(axis.M2),
        "m2_half": half(axis.M2),
        "ki_ts": estimate.ki * axis.ts_s,
        "w_min": estimate.w_min,
        "w_max": estimate.w_max,
        "w0": estimate.w0,
        "resolution": estimate.resolution,
        "count_rate": estimate.resolution / axis.ts_s,
        "rest_band": REST_COUNTS * estimate.resolution,
        **observer_constants(axis),
    }


def observer_constants(axis: AxisGains) -> dict[str, float]:
    """The velocity observer's constants of one axis (zeros and ``observed = 0`` without one);
    the C export's ``obs_*`` fields."""
    obs = axis.velocity_observer
    keys = ("tp", "ei", "a", "g", "lq", "lv", "ld")
    out = {f"obs_{key}": 0.0 if obs is None else float(getattr(obs, key)) for key in keys}
    limited = obs is not None and obs.u_limit is not None
    out["observed"] = 0.0 if obs is None else 1.0
    out["obs_limited"] = 1.0 if limited else 0.0
    out["obs_u_limit"] = float(obs.u_limit) if limited else 0.0
    return out


def claimed_band(gains: GainDesign, variant: str, *, measured: bool = False) -> tuple[float, ...]:
    """Per axis, the band of ``|s|`` outside which ``variant`` claims the discrete condition.

    The boundary-layer ``smc`` claims ``existence_band`` (inside its layer it is continuous
    and claims nothing; with a velocity observer the band holds the bound of its error);
    every other variant, and ``smc`` of gains without a layer, the sampled band of the relay
    (docs/method.md §9.2, §9.9, §9.15). ``measured``: the law reads a described axis'
    quantized encoder, and a variant that differences it claims its band widened by what
    the reading can be off in s, ``(1/Ts + c/2)·δ``. rad/s (m/s).
    """
    if variant == "smc" and gains.law == LAW_BOUNDARY_LAYER:
        return tuple(a.existence_band for a in gains.axes)
    bands = []
    for axis in gains.axes:
        band = float(axis.sampled_band)
        step = axis.measurement.encoder_step if axis.measurement is not None else 0.0
        if measured:
            band += (1.0 / axis.ts_s + 0.5 * axis.c) * step
        bands.append(band)
    return tuple(bands)


class SlidingModeController:
    """Eq. 13-14 sliding-mode control with the hierarchy, dead zone or continuous dead zone.

    Parameters
    ----------
    gains : GainDesign
        Designed gains, one entry per plant axis in plant order (first axis highest).
    variant : str
        ``"smc"`` (the boundary layer, or the continuous dead zone for gains without one),
        ``"smc-deadzone"`` or ``"smc-plain"``.
    hierarchy : bool
        False puts every axis in sliding mode from the start (for tests and comparisons).

    Notes
    -----
    Implements the controller protocol: ``reset(n_batch=None)`` then
    ``u = controller(t_s, q, dq, qd, dqd, ddqd)`` with arrays of shape (n_axes,) or
    (n_batch, n_axes); angles in rad (m for a linear axis), u in V.
    """

    def __init__(self, gains: GainDesign, *, variant: str = "smc", hierarchy: bool = True) -> None:
        if variant not in VARIANTS:
            raise DataError(f"variant={variant!r} must be one of {', '.join(VARIANTS)}")
        self.gains = gains
        self.variant = variant
        self.hierarchy = bool(hierarchy)
        axes = gains.axes

        def col(getter: Any) -> np.ndarray:
            return np.array([getter(a) for a in axes], dtype=float)

        self._c = col(lambda a: a.c)
        self._norm = np.sqrt(self._c**2 + 1.0)
        self._alpha = (col(lambda a: a.alpha.pos), col(lambda a: a.alpha.neg))
        self._beta = (col(lambda a: a.beta.pos), col(lambda a: a.beta.neg))
        self._gamma = (col(lambda a: a.gamma.pos), col(lambda a: a.gamma.neg))
        self._m1l = (col(lambda a: a.M1L.pos), col(lambda a: a.M1L.neg))
        self._m1s = (col(lambda a: a.M1S.pos), col(lambda a: a.M1S.neg))
        self._m2 = (col(lambda a: a.M2.pos), col(lambda a: a.M2.neg))
        self._m1d = (col(lambda a: a.M1d.pos), col(lambda a: a.M1d.neg))
        self._dead_zone = col(lambda a: a.dead_zone_D)
        self._mh = col(lambda a: a.continuous_dead_zone.MH)
        self._ml = col(lambda a: a.continuous_dead_zone.ML)
        self._dh = col(lambda a: a.continuous_dead_zone.DH)
        self._dl = col(lambda a: a.continuous_dead_zone.DL)
        self._center = col(lambda a: a.continuous_dead_zone.center)
        self._eps = col(lambda a: a.eps)
        self._kp = col(lambda a: a.kp_before_sliding)
        self._s_gain = col(lambda a: a.s_gain)
        self.layered = variant == "smc" and gains.law == LAW_BOUNDARY_LAYER
        self._observer: dict[str, np.ndarray] | None = None
        if self.layered:
            self._layer = _LayerColumns.of(gains)
            if any(a.velocity_observer is not None for a in axes):
                lay = self._layer
                self._observer = {
                    **{key: getattr(lay, f"obs_{key}") for key in ("tp", "ei", "a", "g")},
                    **{key: getattr(lay, f"obs_{key}") for key in ("lq", "lv", "ld")},
                    "u_limit": np.where(lay.obs_limited > 0, lay.obs_u_limit, np.inf),
                    "has": lay.observed > 0,
                }
        self._sliding: np.ndarray | None = None
        self._w: np.ndarray | None = None
        self._estimate: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._u_prev: np.ndarray | None = None

    @property
    def n_axes(self) -> int:
        """Number of controlled axes."""
        return len(self._c)

    @property
    def sliding(self) -> np.ndarray | None:
        """Copy of the latched "in sliding mode" flags, shape (n_axes,) or (n_batch, n_axes)."""
        return None if self._sliding is None else self._sliding.copy()

    @property
    def load_estimate(self) -> np.ndarray | None:
        """Copy of the load estimate w (V), shaped like ``sliding``; None without a layer."""
        return None if self._w is None else self._w.copy()

    def reset(self, n_batch: int | None = None) -> None:
        """Clear the hierarchy state (and start the load estimate at w0) before a run of one
        robot (None) or ``n_batch`` robots."""
        shape = (self.n_axes,) if n_batch is None else (int(n_batch), self.n_axes)
        self._sliding = np.zeros(shape, dtype=bool)
        if self.layered:
            self._w = np.broadcast_to(self._layer.w0, shape).copy()
        self._estimate = None
        self._u_prev = None

    def sliding_variable(self, q: Any, dq: Any, qd: Any, dqd: Any) -> np.ndarray:
        """``s = c*(q - q_d) + (dq - dq_d)`` (rad/s or m/s), same shape as q."""
        q, dq, qd, dqd = (np.asarray(x, dtype=float) for x in (q, dq, qd, dqd))
        return self._c * (q - qd) + (dq - dqd)

    def __call__(self, t_s: float, q: Any, dq: Any, qd: Any, dqd: Any, ddqd: Any) -> np.ndarray:
        """Control voltages u (V) for the state (q, dq) and the reference (qd, dqd, ddqd).

        ``t_s`` (s) is accepted for the protocol; the law is time-invariant.
        """
        q, dq, qd, dqd, ddqd = (np.asarray(x, dtype=float) for x in (q, dq, qd, dqd, ddqd))
        if q.shape[-1] != self.n_axes:
            raise DataError(
                f"q has {q.shape[-1]} axes on its last dimension; gains have {self.n_axes}"
            )
        if self._sliding is None or self._sliding.shape != q.shape:
            self.reset(None if q.ndim == 1 else q.shape[0])
        if self._observer is not None:
            q, dq = self._observe(q, dq)
        e = q - qd
        de = dq - dqd
        s = self._c * e + de
        if self.layered:
            s_law = self._c * e + self._rest_velocity(e, de, s)
            u_smc = self._layer_input(e, s_law, dqd, ddqd) - self._s_gain * s_law
        else:
            u_smc = self._switching_input(e, s, dqd, ddqd) - self._s_gain * s
        if self.hierarchy:
            self._update_hierarchy(s)
        if self.layered:
            self._update_estimate(e, de, s, s_law)
        u = u_smc if not self.hierarchy else np.where(self._sliding, u_smc, -self._kp * e)
        if self._observer is not None:
            limit = self._observer["u_limit"]
            self._u_prev = np.clip(u, -limit, limit)
        return u

    def _observe(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The observer's position and velocity from the reading q and the last input
        (docs/method.md §9.15); axes without an observer keep their readings (q, dq)."""
        obs = self._observer
        if self._estimate is None:
            d0 = np.broadcast_to(self._layer.w0, q.shape)
            self._estimate = (np.array(q), np.array(dq), np.array(d0))
        else:
            qh, vh, dh = self._estimate
            drive = self._u_prev - dh
            q_pred = qh + obs["tp"] * vh + obs["ei"] * drive
            v_pred = obs["a"] * vh + obs["g"] * drive
            innovation = q - q_pred
            self._estimate = (
                q_pred + obs["lq"] * innovation,
                v_pred + obs["lv"] * innovation,
                dh + obs["ld"] * innovation,
            )
        qh, vh, _ = self._estimate
        has = obs["has"]
        return np.where(has, qh, q), np.where(has, vh, dq)

    def _layer_input(
        self, e: np.ndarray, s: np.ndarray, dqd: np.ndarray, ddqd: np.ndarray
    ) -> np.ndarray:
        """The boundary-layer law (module notes) with the estimate of the previous sample."""
        lay = self._layer
        r = np.clip(s / lay.phi, -1.0, 1.0)
        converging = s * e > 0
        low = np.where(converging, self._m1l[0], self._m1s[0])
        high = np.where(converging, self._m1l[1], self._m1s[1])
        abs_e = np.abs(e)
        phi_f = np.clip(self._w - lay.slope * s, low, high)
        phi_f = phi_f + (lay.m2_mid * abs_e - lay.m2_half * r * abs_e)
        alpha = lay.alpha_mid * e - lay.alpha_half * r * abs_e
        beta = lay.beta_mid * dqd - lay.beta_half * r * np.abs(dqd)
        gamma = lay.gamma_mid * ddqd - lay.gamma_half * r * np.abs(ddqd)
        return alpha + phi_f + beta + gamma

    def _rest_velocity(self, e: np.ndarray, de: np.ndarray, s: np.ndarray) -> np.ndarray:
        """de/dt as the layer law uses it: near rest, velocity errors within one encoder count
        per sample are not measured (docs/method.md §9.13); de itself everywhere else."""
        lay = self._layer
        near = (np.abs(s) < lay.phi) & (np.abs(e) <= lay.rest_band)
        if self._observer is not None:  # an observed velocity is no count flicker
            near = near & ~self._observer["has"]
        return np.where(near, de - np.clip(de, -lay.count_rate, lay.count_rate), de)

    def _update_estimate(
        self, e: np.ndarray, de: np.ndarray, s: np.ndarray, s_law: np.ndarray
    ) -> None:
        """Integrate s into w where the axis slides inside the layer and is not at rest
        within one encoder count."""
        lay = self._layer
        active = self._sliding if self.hierarchy else np.ones(s.shape, dtype=bool)
        frozen = (np.abs(e) <= lay.resolution) & (np.abs(de) <= lay.count_rate)
        update = active & (np.abs(s) < lay.phi) & ~frozen
        stepped = np.clip(self._w - lay.ki_ts * s_law, lay.w_min, lay.w_max)
        self._w = np.where(update, stepped, self._w)

    def _switching_input(
        self, e: np.ndarray, s: np.ndarray, dqd: np.ndarray, ddqd: np.ndarray
    ) -> np.ndarray:
        pos = s > 0
        converging = s * e > 0

        def pick(pair: tuple[np.ndarray, np.ndarray], mask: np.ndarray) -> np.ndarray:
            return np.where(mask, pair[0], pair[1])

        phi_alpha = pick(self._alpha, converging)
        phi_beta = pick(self._beta, s * dqd > 0)
        phi_gamma = pick(self._gamma, s * ddqd > 0)
        m1 = np.where(converging, pick(self._m1l, pos), pick(self._m1s, pos))
        distance = np.abs(s) / self._norm
        if self.variant == "smc-deadzone":
            m1 = np.where(distance < self._dead_zone, pick(self._m1d, pos), m1)
        elif self.variant == "smc":
            weight = np.clip((distance - self._dl) / (self._dh - self._dl), 0.0, 1.0)
            magnitude = self._ml + (self._mh - self._ml) * weight
            m1 = self._center - np.where(pos, magnitude, -magnitude)
        phi_f = m1 + pick(self._m2, pos) * np.abs(e)
        return phi_alpha * e + phi_f + phi_beta * dqd + phi_gamma * ddqd

    def _update_hierarchy(self, s: np.ndarray) -> None:
        inside = np.abs(s) < self._eps
        # Walk down the hierarchy so an axis can enter in the same sample as the one above it.
        allowed = np.ones(s.shape[:-1], dtype=bool)
        for i in range(self.n_axes):
            self._sliding[..., i] |= allowed
            allowed = allowed & self._sliding[..., i] & inside[..., i]
