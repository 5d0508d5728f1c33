"""The settings of the gain design (:class:`DesignOptions`), checked once where they are made."""

from __future__ import annotations

import math
from dataclasses import dataclass

from smcid._common.errors import DataError


@dataclass(frozen=True)
class DesignOptions:
    """The settings of the design rules of one axis (or of every axis).

    Attributes
    ----------
    margin : float
        Required relative margin of every inequality (> 0; ≥ 0.1 is the project's rule).
    convergence_margin : float or None
        Margin of M1L, the convergence-direction constant (>= margin); None: ``3 * margin``.
    inner_margin : float or None
        Slack of the continuous dead zone's ML over the at-rest half-range, relative to the
        largest at-rest ``|F|`` (in [0, margin]); None: ``margin / 2``.
    sigma : float
        Half-width of the J/B uncertainty box in standard errors (>= 0).
    ts_s : float
        Controller sampling period, s.
    layer_gain : float
        Slope of the continuous dead zone's ramp as a fraction of the largest sampled-data
        stable gain, in (0, 1]; sets DH - DL.
    allowable_error : float or None
        Acceptable steady error, rad (m); a warning when the dead zone allows more
        (``D·sqrt(c²+1)/c``).
    u_limit_v : float or None
        Actuator limit, V; the input needed along the trajectory must stay below it.
    s_gain : float or "auto"
        K of the term ``-K·s``, V per rad/s (m/s), >= 0; "auto" designs the smallest K the
        slope needs (docs/method.md §8.10). 0 (the default) keeps ``c < B/J``.
    layer_rho : float
        Share of the dead-beat gain the boundary layer's slopes may use, in (0, 1).
    estimate_damping : float
        Smallest damping ratio of the load estimate's poles, in (0, 1].
    measurement_step : float
        The position measurement's step (an encoder count), rad (m), >= 0; 0 for an ideal
        measurement. The law uses it near rest (docs/method.md §9.13).
    velocity_observer : bool
        With a quantized measurement, the layer law reads its velocity from an observer
        (docs/method.md §9.15) instead of the differenced position (§9.13).
    holding_friction : float
        The axis' smallest Coulomb friction level, force units, >= 0: the observer's count
        rule (0: none).
    observer_max_hz : float or None
        The velocity observer's bandwidth at most this, Hz (a flexible axis: the share of its
        anti-resonance the loop stays below, docs/quiet_law.md "A flexible axis"); None: no cap.
    qd_max, qdd_max : float or None
        Rate limits the sampled band and the layer must also cover, rad/s and rad/s² (m/s,
        m/s²); None: the design moves' own rates.

    Raises
    ------
    DataError
        A setting out of its range (names it and echoes the value).
    """

    margin: float = 0.1
    convergence_margin: float | None = None
    inner_margin: float | None = None
    sigma: float = 3.0
    ts_s: float = 1e-3
    layer_gain: float = 0.7
    allowable_error: float | None = None
    u_limit_v: float | None = None
    s_gain: float | str = 0.0
    layer_rho: float = 0.8
    estimate_damping: float = 0.5
    measurement_step: float = 0.0
    velocity_observer: bool = False
    holding_friction: float = 0.0
    observer_max_hz: float | None = None
    qd_max: float | None = None
    qdd_max: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.s_gain, str) and self.s_gain != "auto":
            raise DataError(f"s_gain={self.s_gain!r} must be 'auto' or a number >= 0")
        finite = ["margin", "sigma", "ts_s", "layer_gain", "layer_rho", "estimate_damping"]
        finite += ["measurement_step", "holding_friction"]
        finite += [k for k in ("qd_max", "qdd_max", "observer_max_hz")
                   if getattr(self, k) is not None]  # fmt: skip
        finite += [] if isinstance(self.s_gain, str) else ["s_gain"]
        for key in finite:
            if not math.isfinite(getattr(self, key)):
                raise DataError(f"{key}={getattr(self, key)} must be finite")
        checks = (
            ("margin", self.margin > 0, "> 0"),
            ("sigma", self.sigma >= 0, ">= 0"),
            ("ts_s", self.ts_s > 0, "> 0"),
            ("layer_gain", 0 < self.layer_gain <= 1, "in (0, 1]"),
            ("inner_margin", 0.0 <= self.ml_margin <= self.margin, f"in [0, margin={self.margin}]"),
            ("convergence_margin", self.m1l_margin >= self.margin, f">= margin={self.margin}"),
            ("s_gain", isinstance(self.s_gain, str) or self.s_gain >= 0, ">= 0 or 'auto'"),
            ("layer_rho", 0 < self.layer_rho < 1, "in (0, 1)"),
            ("estimate_damping", 0 < self.estimate_damping <= 1, "in (0, 1]"),
            ("measurement_step", self.measurement_step >= 0, ">= 0"),
            ("holding_friction", self.holding_friction >= 0, ">= 0"),
            ("observer_max_hz", self.observer_max_hz is None or self.observer_max_hz > 0, "> 0"),
            ("qd_max", self.qd_max is None or self.qd_max >= 0, ">= 0"),
            ("qdd_max", self.qdd_max is None or self.qdd_max >= 0, ">= 0"),
        )
        for key, ok, rule in checks:
            if not ok:
                value = getattr(self, key)
                raise DataError(f"{key}={value} must be {rule}")

    @property
    def m1l_margin(self) -> float:
        """The margin of M1L: ``convergence_margin``, by default 3 × ``margin``."""
        return 3.0 * self.margin if self.convergence_margin is None else self.convergence_margin

    @property
    def ml_margin(self) -> float:
        """The inner slack of ML: ``inner_margin``, by default ``margin / 2``."""
        return 0.5 * self.margin if self.inner_margin is None else self.inner_margin
