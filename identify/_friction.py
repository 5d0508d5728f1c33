"""The friction curve of one axis: the force its model adds to ``J q''`` at velocity ``q'``.

One general form covers every friction family smcid fits (docs/method.md §1):

    F(v) = offset + Fv± v + sign(v) (Fc± + (Fs± - Fc±) exp(-``|v / vs|``^delta)),   v != 0

with the ``+`` parameters for v > 0 and the ``-`` ones for v < 0 (the Coulomb levels Fc± and
the breakaway levels Fs± are magnitudes, >= 0). At rest the axis sticks while the applied force
stays inside ``[offset - Fs-, offset + Fs+]`` (stiction); without a Stribeck term Fs± = Fc±.
The symmetric Coulomb model ``B q' + Fc sign(q') + offset`` is the case Fv+ = Fv- = B,
Fc+ = Fc- = Fc. A direction-dependent Coulomb level and a constant offset are not separable
from data: only ``Fc+ + offset`` and ``Fc- - offset`` are, so an asymmetric curve may carry its
offset inside its levels (offset = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The keys of :meth:`FrictionCurve.to_dict`, in file order.
CURVE_KEYS = ("Fc_pos", "Fc_neg", "Fv_pos", "Fv_neg", "offset", "Fs_pos", "Fs_neg", "vs", "delta")


@dataclass(frozen=True)
class FrictionCurve:
    """Friction (and constant) force of one axis as a function of its velocity.

    Attributes
    ----------
    Fc_pos, Fc_neg : float
        Coulomb levels for v > 0 and v < 0, N·m (N on a linear axis); magnitudes, >= 0.
    Fv_pos, Fv_neg : float
        Viscous slopes for v > 0 and v < 0, N·m·s/rad (N·s/m); >= 0.
    offset : float
        Constant force (gravity, a cable, the drive's offset), N·m (N); any sign.
    Fs_pos, Fs_neg : float or None
        Breakaway (static) levels, the same unit, >= the Coulomb level of their direction; None
        means no Stribeck rise (the level is Fc of that direction).
    vs : float or None
        Stribeck velocity, rad/s (m/s), > 0; None without a Stribeck term.
    delta : float
        Stribeck exponent (1 exponential, 2 Gaussian), > 0.
    """

    Fc_pos: float
    Fc_neg: float
    Fv_pos: float
    Fv_neg: float
    offset: float = 0.0
    Fs_pos: float | None = None
    Fs_neg: float | None = None
    vs: float | None = None
    delta: float = 2.0

    def __post_init__(self) -> None:
        for name in ("Fc_pos", "Fc_neg", "Fv_pos", "Fv_neg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value} must be finite and >= 0")
        if not math.isfinite(self.offset):
            raise ValueError(f"offset={self.offset} must be finite")
        for name, level in (("Fs_pos", self.Fc_pos), ("Fs_neg", self.Fc_neg)):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= level):
                raise ValueError(f"{name}={value} must be finite and >= its Coulomb level {level}")
        if self.vs is not None and not (math.isfinite(self.vs) and self.vs > 0):
            raise ValueError(f"vs={self.vs} must be finite and > 0")
        if not (math.isfinite(self.delta) and self.delta > 0):
            raise ValueError(f"delta={self.delta} must be finite and > 0")

    @classmethod
    def coulomb(cls, B: float, Fc: float, offset: float = 0.0) -> FrictionCurve:
        """The symmetric model ``B v + Fc sign(v) + offset`` (Fc >= 0, B >= 0)."""
        return cls(Fc_pos=Fc, Fc_neg=Fc, Fv_pos=B, Fv_neg=B, offset=offset)

    @property
    def static_pos(self) -> float:
        """Breakaway level for motion in the + direction (Fs+, else Fc+), >= 0."""
        return self.Fc_pos if self.Fs_pos is None else self.Fs_pos

    @property
    def static_neg(self) -> float:
        """Breakaway level for motion in the - direction (Fs-, else Fc-), >= 0."""
        return self.Fc_neg if self.Fs_neg is None else self.Fs_neg

    def force(self, velocity: Any) -> np.ndarray:
        """Friction force at ``velocity`` (rad/s or m/s), the unit of the levels.

        At exactly zero velocity the result is ``offset`` (what holds a stuck axis up to the
        breakaway levels is :meth:`holding_range`).
        """
        v = np.asarray(velocity, dtype=float)
        pos, neg = v > 0, v < 0
        out = np.full(v.shape, float(self.offset))
        out = out + np.where(pos, self.Fv_pos * v + self._level(v, +1), 0.0)
        out = out + np.where(neg, self.Fv_neg * v - self._level(v, -1), 0.0)
        return out

    def _level(self, v: np.ndarray, direction: int) -> np.ndarray:
        """``Fc + (Fs - Fc) exp(-|v/vs|^delta)`` of one direction (a magnitude)."""
        fc = self.Fc_pos if direction > 0 else self.Fc_neg
        rise = (self.static_pos if direction > 0 else self.static_neg) - fc
        if self.vs is None or rise == 0.0:
            return np.full(v.shape, fc)
        return fc + rise * np.exp(-(np.abs(v / self.vs) ** self.delta))

    def holding_range(self) -> tuple[float, float]:
        """``(offset - Fs-, offset + Fs+)``: the applied forces a stuck axis holds."""
        return self.offset - self.static_neg, self.offset + self.static_pos

    def bounds(self, v_min: float, v_max: float) -> tuple[float, float]:
        """Smallest and largest friction force over velocities in ``[v_min, v_max]``.

        Where the interval holds zero (or touches it), rest is included, with the whole
        holding range (stiction).
        """
        if not v_min <= v_max:
            raise ValueError(f"v_min={v_min} must be <= v_max={v_max}")
        samples = [np.linspace(v_min, v_max, 401)]
        if self.vs is not None:  # resolve the Stribeck dip near zero however wide the range
            for side in (-1.0, 1.0):
                fine = side * self.vs * np.geomspace(1e-3, 10.0, 201)
                samples.append(fine[(fine >= v_min) & (fine <= v_max)])
        v = np.concatenate(samples)
        v = v[v != 0.0]
        values = [self.force(v)] if v.size else []
        if v_min <= 0.0 <= v_max:
            values.append(np.asarray(self.holding_range()))
        allf = np.concatenate(values)
        return float(allf.min()), float(allf.max())

    def to_dict(self) -> dict[str, float | None]:
        """``{"Fc_pos", "Fc_neg", "Fv_pos", "Fv_neg", "offset", "Fs_pos", "Fs_neg", "vs",
        "delta"}`` (None where a term is absent)."""
        return {key: _plain(getattr(self, key)) for key in CURVE_KEYS}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FrictionCurve:
        """The inverse of :meth:`to_dict` (ValueError naming a bad value)."""
        unknown = sorted(set(data) - set(CURVE_KEYS))
        if unknown:
            raise ValueError(f"unknown friction curve key(s): {', '.join(unknown)}")
        missing = [key for key in CURVE_KEYS[:4] if key not in data]
        if missing:
            raise ValueError(f"friction curve is missing key(s): {', '.join(missing)}")
        return cls(**{key: data[key] for key in CURVE_KEYS if data.get(key) is not None})


def _plain(value: float | None) -> float | None:
    return None if value is None else float(value)
