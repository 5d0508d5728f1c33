"""The designed switching gains of every axis, the content of gains.json.

Per axis a design holds a signed value for every branch of Eq. 13-14, the term in s, the
dead zone of Eq. 16, the recommended law's boundary layer and load estimate
(docs/method.md §9.9-§9.11; older designs carry the continuous dead zone of Fig. 18 instead),
the hierarchy threshold, the rates its sampled-data band was computed for, the disturbance
envelope and J/B box it holds over, and the achieved margin of every sufficient inequality of
Eq. 15 (:meth:`AxisGains.inequalities`). :mod:`smcid.smc_design.design._synthesis` makes a design,
:mod:`smcid.smc_design.design._gains_json` reads gains.json back; ``to_dict()`` writes it.

Sign convention
---------------
Everything here uses ``e = q - q_d`` and ``s = c*e + de/dt`` with the axis model of Eq. 6,
``J q'' + B q' + F = k u``, and the control law of Eq. 13 with the term in s,
``u = phi_alpha*e + phi_f + phi_beta*dq_d + phi_gamma*ddq_d - K*s``. Substituting gives
Eq. 15::

    s*ds/dt = s²(c - B/J - k·K/J) + s·e·(B·c/J - c² + k·phi_alpha/J) + s·(k·phi_f - F)/J
              + s·dq_d·(k·phi_beta - B)/J + s·ddq_d·(k·phi_gamma/J - 1)

and each term is made negative on its own, for every J, B in the design range and every F in
the disturbance envelope [F_min, F_max]:

* ``c < (B + k·K)/J`` (``c < B/J`` for K = 0);
* ``phi_alpha < c(J·c - B)/k`` when ``s·e > 0``, ``> c(J·c - B)/k`` when ``s·e < 0``;
* ``phi_beta < B/k`` when ``s·dq_d > 0``, ``> B/k`` when ``s·dq_d < 0``;
* ``phi_gamma < J/k`` when ``s·ddq_d > 0``, ``> J/k`` when ``s·ddq_d < 0``;
* ``phi_f < F_min/k`` when ``s > 0``, ``> F_max/k`` when ``s < 0``.

Under this convention a positive ``s`` needs a *negative-going* input, so the switching values
for ``s > 0`` are the smaller (usually negative) ones. The paper's Tables 2, 4–7 mix this with
the opposite convention (``e = q_d - q``), so their signs are not comparable; what carries over
is the pattern of magnitudes: ``|M1L| > |M1S|``, and different ``s > 0`` / ``s < 0`` values when
the disturbance bound is asymmetric (gravity on axis 3, a constant load, Table 4); see
docs/method.md §1.4 and §8.9.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._friction import FrictionCurve
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design._existence import relative_margin, term_bounds
from smcid.smc_design.design._observer import VelocityObserver
from smcid.smc_design.design._resonance import ResonanceMargin
from smcid.smc_design.plant._instruments import Actuator, Measurement

SCHEMA = "smcid.gains/1"
CONVENTION = "e = q - q_d, s = c*e + de/dt"
#: ``"smc_law"`` of gains.json: what the ``smc`` controller runs (docs/method.md §9.9).
LAW_BOUNDARY_LAYER = "boundary-layer"
#: The law of files written before the boundary layer: the continuous dead zone (Fig. 18).
LAW_CONTINUOUS_DEAD_ZONE = "continuous-dead-zone"
LAWS = (LAW_BOUNDARY_LAYER, LAW_CONTINUOUS_DEAD_ZONE)
#: Inside the layer the velocity error's one-count dead zone acts while |e| is within this many
#: encoder counts of the reference (docs/method.md §9.13).
REST_COUNTS = 5.0
#: gains.json's branch names of every two-branch gain: (pos branch, neg branch).
PAIR_KEYS = {
    "alpha": ("se_pos", "se_neg"),
    "beta": ("s_dqd_pos", "s_dqd_neg"),
    "gamma": ("s_ddqd_pos", "s_ddqd_neg"),
    "M1L": ("s_pos", "s_neg"),
    "M1S": ("s_pos", "s_neg"),
    "M2": ("s_pos", "s_neg"),
    "M1d": ("s_pos", "s_neg"),
}
#: The parameters of the ``"identified"`` object of a gains.json axis (with their stderrs).
IDENTIFIED_NAMES = ("J", "B")


@dataclass(frozen=True)
class Branches:
    """A gain with one signed value per branch of its switching function.

    ``pos`` is used when the switching product (``s·e``, ``s·dq_d``, ``s·ddq_d`` or ``s``) is
    positive, ``neg`` when it is negative. Units are those of the gain (V per unit of the
    signal it multiplies).

    Attributes
    ----------
    pos, neg : float
        The gain where the switching product is positive and where it is negative.
    """

    pos: float
    neg: float

    def to_dict(self, keys: tuple[str, str]) -> dict[str, float]:
        """``{keys[0]: pos, keys[1]: neg}`` with the branch names of gains.json."""
        return {keys[0]: float(self.pos), keys[1]: float(self.neg)}


@dataclass(frozen=True)
class ContinuousDeadZone:
    """Fig. 18 / Table 7: the switching magnitude grows from ML to MH as D goes from DL to DH.

    ``phi_f = center - sign(s)·M(D) + M2·|e|`` with ``M(D) = ML`` for ``D <= DL``, ``MH`` for
    ``D >= DH`` and linear in between (continuous, monotone). ``center`` (V) is the middle of the
    envelope's at-rest part divided by k; MH, ML in V; DH, DL in the units of Eq. 16's D.

    Attributes
    ----------
    MH, ML : float
        Largest and smallest switching magnitude, V.
    DH, DL : float
        Distances D of Eq. 16 above which M is MH and below which it is ML.
    center : float
        Middle of the envelope's at-rest part divided by k, V.
    """

    MH: float
    ML: float
    DH: float
    DL: float
    center: float

    def magnitude(self, distance: np.ndarray) -> np.ndarray:
        """M(D) for an array of distances D (Eq. 16 units)."""
        weight = np.clip((np.asarray(distance) - self.DL) / (self.DH - self.DL), 0.0, 1.0)
        return self.ML + (self.MH - self.ML) * weight

    def to_dict(self) -> dict[str, float]:
        """``{"MH", "ML", "DH", "DL", "center"}``."""
        return {
            "MH": float(self.MH),
            "ML": float(self.ML),
            "DH": float(self.DH),
            "DL": float(self.DL),
            "center": float(self.center),
        }


@dataclass(frozen=True)
class BoundaryLayer:
    """The boundary layer ``|s| < phi`` of the recommended law (docs/method.md §9.9, §9.10).

    Attributes
    ----------
    phi : float
        Half-width in s, rad/s (m/s). Outside it the law is Eq. 13-14 exactly.
    slope : float
        ``G_f``: slope of the disturbance term about the load estimate, V per rad/s (m/s).
    rho : float
        Fraction of the dead-beat gain the layer's slopes (with K) may use, in (0, 1).
    """

    phi: float
    slope: float
    rho: float

    def to_dict(self) -> dict[str, float]:
        """``{"phi", "slope", "rho"}``."""
        return {"phi": float(self.phi), "slope": float(self.slope), "rho": float(self.rho)}


@dataclass(frozen=True)
class LoadEstimate:
    """The clamped load estimate w of the recommended law (docs/method.md §9.11).

    ``w <- clip(w - ki·Ts·s, w_min, w_max)`` while the axis slides inside the layer (and is
    not at rest within one encoder count); ``w = w0`` at the start.

    Attributes
    ----------
    ki : float
        Integrator gain, V per (rad/s) per s (V per m/s per s).
    w_min, w_max : float
        Clamp, V: the disturbance envelope divided by k.
    w0 : float
        Start value, V.
    resolution : float
        The position measurement's step (an encoder count), rad (m); 0 for an ideal
        measurement. Inside the layer, while ``|e| <= REST_COUNTS·resolution``, the law ignores
        velocity errors up to one count per sample (what differencing a quantized position
        reads when the axis sits on a count boundary), and the estimate is frozen while
        ``|e| <= resolution`` and ``|de/dt| <= resolution/Ts`` (docs/method.md §9.13).
    """

    ki: float
    w_min: float
    w_max: float
    w0: float
    resolution: float = 0.0

    def to_dict(self) -> dict[str, float]:
        """``{"ki", "w_min", "w_max", "w0", "resolution"}``."""
        return {
            "ki": float(self.ki),
            "w_min": float(self.w_min),
            "w_max": float(self.w_max),
            "w0": float(self.w0),
            "resolution": float(self.resolution),
        }


@dataclass(frozen=True)
class BandRates:
    """The rates the sampled-data band and the layer were computed for (docs/method.md §9.12).

    Attributes
    ----------
    dqd_max : float
        Largest ``|dq_d|``, rad/s (m/s).
    ddqd_max : float
        Largest ``|ddq_d|``, rad/s² (m/s²).
    e_max : float
        Largest ``|e|`` the layer's slopes were sized for, rad (m).
    trajectories : tuple of str
        The design moves these rates come from (rate limits may raise them above the moves').
    """

    dqd_max: float
    ddqd_max: float
    e_max: float
    trajectories: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """``{"dqd_max", "ddqd_max", "e_max", "trajectories"}``."""
        return {
            "dqd_max": float(self.dqd_max),
            "ddqd_max": float(self.ddqd_max),
            "e_max": float(self.e_max),
            "trajectories": list(self.trajectories),
        }


@dataclass(frozen=True)
class InequalityRow:
    """One sufficient inequality of Eq. 15, its worst-case bound, the chosen value and margin.

    Attributes
    ----------
    axis : str
        Axis name.
    term : str
        The gain: ``"c"``, ``"alpha"``, ``"beta"``, ``"gamma"``, ``"M1L"``, ``"M1S"`` or ``"MH"``.
    branch : str
        The branch of the switching function (``"se_pos"``, ``"s_neg"``, ..., ``"all"`` for c).
    inequality : str
        The inequality as text (``"phi_beta < B/k"``).
    bound : float
        Its worst-case bound over the J/B box, in the gain's unit.
    value : float
        The designed value.
    margin : float or None
        Slack over ``|bound|`` (negative when violated); None where the bound is 0.
    """

    axis: str
    term: str
    branch: str
    inequality: str
    bound: float
    value: float
    margin: float | None

    @classmethod
    def of(
        cls, axis: str, term: str, branch: str, text: str, bound: float, value: float, sign: str
    ) -> InequalityRow:
        """The row of ``value < bound`` (``sign`` "<") or ``value > bound`` (">")."""
        margin = relative_margin(bound, value, sign)
        return cls(axis, term, branch, text, float(bound), float(value), margin)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe row (keys as the attributes)."""
        return {
            "axis": self.axis,
            "term": self.term,
            "branch": self.branch,
            "inequality": self.inequality,
            "bound": float(self.bound),
            "value": float(self.value),
            "margin": None if self.margin is None else float(self.margin),
        }


@dataclass(frozen=True)
class AxisGains:
    """Designed switching gains of one axis (Eq. 13, 14, 16, Fig. 18), convention ``e = q - q_d``.

    Attributes
    ----------
    name : str
        Axis name.
    c : float
        Switching-line slope, 1/s.
    k : float
        Identified input gain (force per V, or 1 for per-unit parameters).
    alpha, beta, gamma : Branches
        Signed gains of e (V/rad), dq_d (V·s/rad) and ddq_d (V·s²/rad); m instead of rad on
        a linear axis.
    M1L, M1S, M2, M1d : Branches
        Disturbance-input constants (V) by the sign of s; M2 in V/rad (V/m).
    dead_zone_D : float
        Dead-zone width in Eq. 16's distance D (same units as s/sqrt(c²+1)).
    continuous_dead_zone : ContinuousDeadZone
        MH, ML (V), DH, DL and the centre: Fig. 18's zone in a design without a boundary layer;
        with one, the layer written as such a zone (ML = DL = 0, DH = phi/sqrt(c²+1),
        MH = slope·phi, center = w0), for programs that implement Fig. 18 only.
    eps : float
        Hierarchy threshold on ``|s|`` (rad/s or m/s).
    kp_before_sliding : float
        Proportional gain used before the axis enters sliding mode, V/rad (V/m).
    F_min, F_max : float
        The disturbance envelope used (units of k·u).
    F_rest_min, F_rest_max : float
        Its at-rest part (units of k·u), which the dead zones are centred on and M1d holds.
    J_range, B_range : tuple of float
        The identification box (min, max) of J and B: identified value ± sigma·stderr.
    J_design_range : tuple of float
        The range of J the inequalities hold over: the hull of ``J_range`` and the plant's
        inertia along the trajectory over the payloads (the envelope's ``J_true_range``), ±σ.
    sampled_band : float
        Estimated sampled-data band of the relay laws' ``|s|``, ``k·Δu·Ts/J_eff`` at the recorded
        rates (rad/s or m/s); the boundary-layer law claims ``existence_band``.
    ts_s : float
        Controller sampling period assumed, s.
    margins : dict
        Achieved margin of every inequality (``"<term>_<branch>"``) and the required one;
        ``"M1d_s_pos"``/``"M1d_s_neg"`` are M1d's margins against the at-rest part (None
        where that bound is 0).
    identified : ParameterEstimate or None
        The identified J, B and their standard errors the design started from.
    warnings : tuple of str
        Design warnings of this axis (also collected in ``GainDesign.warnings``).
    s_gain : float
        K of the term ``u_s = -K·s`` added to every variant, V per rad/s (m/s); 0 for none.
        It enters Eq. 15's s² term only: ``c < (B + k·K)/J`` (docs/method.md §8.10).
    boundary_layer : BoundaryLayer or None
        The recommended law's layer; None in a design written before it (the ``smc``
        controller then runs the continuous dead zone).
    load_estimate : LoadEstimate or None
        The recommended law's load estimate (with ``boundary_layer``).
    band_rates : BandRates or None
        The rates ``sampled_band`` and the layer were computed for.
    input_unit : str
        Unit of the controller output u, the drive input of the model the gains come from
        (one of :data:`smcid.identify._logs.INPUT_UNITS`). "V" above stands for it: an axis driven
        in A has gains in A/rad, A·s/rad, ..., and k in force per A.
    position_unit : str or None
        ``"m"`` or ``"rad"`` when the design knows the axis' kind (a described plant); None in
        files that do not say (the built-in robot: rad, m on axis3).
    friction : FrictionCurve or None
        The identified friction curve the envelope covers and the validation simulates.
    measurement, actuator : Measurement or None, Actuator or None
        The sensor and the drive the layer was sized for (a described plant's).
    velocity_observer : VelocityObserver or None
        The layer law's velocity estimate on a quantized measurement (docs/method.md §9.15);
        None: the law differences the readings.
    resonance : ResonanceMargin or None
        The loop's bandwidth against the resonance of a flexible axis' model (docs/quiet_law.md
        "A flexible axis"); None for a rigid one.
    """

    name: str
    c: float
    k: float
    alpha: Branches
    beta: Branches
    gamma: Branches
    M1L: Branches
    M1S: Branches
    M2: Branches
    M1d: Branches
    dead_zone_D: float
    continuous_dead_zone: ContinuousDeadZone
    eps: float
    kp_before_sliding: float
    F_min: float
    F_max: float
    F_rest_min: float
    F_rest_max: float
    J_range: tuple[float, float]
    B_range: tuple[float, float]
    J_design_range: tuple[float, float]
    sampled_band: float
    ts_s: float
    margins: dict[str, float | None] = field(default_factory=dict, hash=False, compare=False)
    identified: ParameterEstimate | None = None
    warnings: tuple[str, ...] = field(default=(), compare=False)
    s_gain: float = 0.0
    boundary_layer: BoundaryLayer | None = None
    load_estimate: LoadEstimate | None = None
    band_rates: BandRates | None = None
    input_unit: str = "V"
    position_unit: str | None = None
    friction: FrictionCurve | None = None
    measurement: Measurement | None = None
    actuator: Actuator | None = None
    velocity_observer: VelocityObserver | None = None
    resonance: ResonanceMargin | None = None

    @property
    def layered(self) -> bool:
        """True when the axis carries the boundary layer and the load estimate."""
        return self.boundary_layer is not None and self.load_estimate is not None

    @property
    def existence_band(self) -> float:
        """The band of ``|s|`` the recommended law claims the discrete condition outside of.

        ``max(phi, sampled_band)`` with a boundary layer (inside it the law is continuous and
        claims nothing), plus the bound of its velocity observer's error in s when it has one
        (docs/method.md §9.15); ``sampled_band`` otherwise. rad/s (m/s).
        """
        if self.boundary_layer is None:
            return float(self.sampled_band)
        band = max(self.boundary_layer.phi, self.sampled_band)
        if self.velocity_observer is not None:
            band += self.velocity_observer.s_error
        return float(band)

    def inequalities(self) -> tuple[InequalityRow, ...]:
        """Every sufficient inequality of Eq. 15 with its worst-case bound over (J, B)."""
        bound = term_bounds(self.c, self.k, self.J_design_range, self.B_range, s_gain=self.s_gain)
        f_min, f_max = self.F_min / self.k, self.F_max / self.k
        cdz = self.continuous_dead_zone
        c_text = "c < B/J" if self.s_gain == 0 else "c < (B + k K)/J"
        rows = (
            ("c", "all", c_text, bound.c, self.c, "<"),
            ("alpha", "se_pos", "phi_alpha < c(J c - B)/k", bound.alpha[0], self.alpha.pos, "<"),
            ("alpha", "se_neg", "phi_alpha > c(J c - B)/k", bound.alpha[1], self.alpha.neg, ">"),
            ("beta", "s_dqd_pos", "phi_beta < B/k", bound.beta[0], self.beta.pos, "<"),
            ("beta", "s_dqd_neg", "phi_beta > B/k", bound.beta[1], self.beta.neg, ">"),
            ("gamma", "s_ddqd_pos", "phi_gamma < J/k", bound.gamma[0], self.gamma.pos, "<"),
            ("gamma", "s_ddqd_neg", "phi_gamma > J/k", bound.gamma[1], self.gamma.neg, ">"),
            ("M1L", "s_pos", "phi_f < F_min/k", f_min, self.M1L.pos, "<"),
            ("M1L", "s_neg", "phi_f > F_max/k", f_max, self.M1L.neg, ">"),
            ("M1S", "s_pos", "phi_f < F_min/k", f_min, self.M1S.pos, "<"),
            ("M1S", "s_neg", "phi_f > F_max/k", f_max, self.M1S.neg, ">"),
            ("MH", "s_pos", "center - MH < F_min/k", f_min, cdz.center - cdz.MH, "<"),
            ("MH", "s_neg", "center + MH > F_max/k", f_max, cdz.center + cdz.MH, ">"),
        )
        return tuple(InequalityRow.of(self.name, *row) for row in rows)

    def rest_margins(self) -> dict[str, float | None]:
        """M1d's margins against the at-rest part, ``{"M1d_s_pos", "M1d_s_neg"}``."""
        return {
            "M1d_s_pos": relative_margin(self.F_rest_min / self.k, self.M1d.pos, "<"),
            "M1d_s_neg": relative_margin(self.F_rest_max / self.k, self.M1d.neg, ">"),
        }

    def to_dict(self) -> dict[str, Any]:
        """The gains.json axis entry (the README's keys, then the design box and band)."""
        out: dict[str, Any] = {"name": self.name, "c": float(self.c), "k": float(self.k)}
        out["input_unit"] = str(self.input_unit)
        for key, keys in PAIR_KEYS.items():
            out[key] = getattr(self, key).to_dict(keys)
        out["dead_zone_D"] = float(self.dead_zone_D)
        out["continuous_dead_zone"] = self.continuous_dead_zone.to_dict()
        out["eps"] = float(self.eps)
        out["kp_before_sliding"] = float(self.kp_before_sliding)
        out["disturbance_bound"] = {"F_min": float(self.F_min), "F_max": float(self.F_max)}
        out["rest_bound"] = {"F_min": float(self.F_rest_min), "F_max": float(self.F_rest_max)}
        out["margins"] = {key: _float_or_none(v) for key, v in self.margins.items()}
        out["uncertainty_box"] = {
            "J_min": float(self.J_range[0]),
            "J_max": float(self.J_range[1]),
            "B_min": float(self.B_range[0]),
            "B_max": float(self.B_range[1]),
        }
        out["design_box"] = {
            "J_min": float(self.J_design_range[0]),
            "J_max": float(self.J_design_range[1]),
        }
        out["sampled_band"] = float(self.sampled_band)
        out["ts_s"] = float(self.ts_s)
        if self.identified is not None:
            out["identified"] = identified_dict(self.identified)
        out["s_gain"] = float(self.s_gain)
        if self.boundary_layer is not None:
            out["boundary_layer"] = self.boundary_layer.to_dict()
        if self.load_estimate is not None:
            out["load_estimate"] = self.load_estimate.to_dict()
        if self.band_rates is not None:
            out["band_rates"] = self.band_rates.to_dict()
        out["existence_band"] = self.existence_band
        if self.position_unit is not None:
            out["position_unit"] = self.position_unit
        for key in ("friction", "measurement", "actuator", "velocity_observer", "resonance"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value.to_dict()
        return out


def identified_dict(estimate: ParameterEstimate) -> dict[str, float | None]:
    """gains.json's ``"identified"`` object: ``{"J", "J_stderr", "B", "B_stderr"}``."""
    keys = {key for name in IDENTIFIED_NAMES for key in (name, f"{name}_stderr")}
    return {key: value for key, value in estimate.to_dict().items() if key in keys}


@dataclass(frozen=True)
class GainDesign:
    """The switching gains of every axis, in hierarchy order (first axis highest).

    ``to_dict()`` is gains.json (schema ``smcid.gains/1``).

    Attributes
    ----------
    axes : tuple of AxisGains
        The gains of each axis, in hierarchy order.
    margin : float
        The relative margin every inequality of Eq. 15 was designed with.
    warnings : tuple of str
        What a user must read before running the gains (e.g. a slope within the margin of
        its bound; for gains replayed against Eq. 15, every violated inequality).
    """

    axes: tuple[AxisGains, ...]
    margin: float
    warnings: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        layered = {a.name: a.layered for a in self.axes}
        if len(set(layered.values())) > 1:
            without = [name for name, ok in layered.items() if not ok]
            raise DataError(
                f"axes {', '.join(without)} carry no boundary layer while the others do; "
                "a design runs one smc law on every axis"
            )

    @property
    def law(self) -> str:
        """What the ``smc`` controller runs: :data:`LAW_BOUNDARY_LAYER` when every axis carries
        the layer and the load estimate, else :data:`LAW_CONTINUOUS_DEAD_ZONE`."""
        if self.axes and all(a.layered for a in self.axes):
            return LAW_BOUNDARY_LAYER
        return LAW_CONTINUOUS_DEAD_ZONE

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names in hierarchy order."""
        return tuple(a.name for a in self.axes)

    def axis(self, name: str) -> AxisGains:
        """The gains of axis ``name``; DataError listing the known names otherwise."""
        for ax in self.axes:
            if ax.name == name:
                return ax
        raise DataError(f"axis={name!r} not in the design; known axes: {', '.join(self.names)}")

    def inequalities(self) -> tuple[InequalityRow, ...]:
        """Rows (axis, term, branch, inequality, bound, value, margin) of every axis."""
        return tuple(row for ax in self.axes for row in ax.inequalities())

    def to_dict(self) -> dict[str, Any]:
        """gains.json: ``{"schema", "convention", "smc_law", "margin", "axes", "warnings"}``.

        ``"smc_law"`` is written for the boundary-layer law only; a file without it is an
        older design whose ``smc`` is the continuous dead zone.
        """
        out: dict[str, Any] = {"schema": SCHEMA, "convention": CONVENTION}
        if self.law == LAW_BOUNDARY_LAYER:
            out["smc_law"] = self.law
        out["margin"] = float(self.margin)
        out["axes"] = [a.to_dict() for a in self.axes]
        out["warnings"] = list(self.warnings)
        return out

    @property
    def law_notice(self) -> str | None:
        """What ``smc`` runs when it is not the boundary-layer law (for a warning), else None."""
        if self.law == LAW_BOUNDARY_LAYER:
            return None
        return (
            "these gains carry no boundary layer (a design made before it): the smc controller "
            "runs the continuous dead zone of Fig. 18, which switches about every sample at "
            "mid-range payloads; design again for the boundary-layer law"
        )


def _float_or_none(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
