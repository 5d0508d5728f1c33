"""The friction families IDIM fits, their regressor columns and what their fits mean.

Every family extends the Coulomb model ``J q'' + B q' + Fc sign(q') + offset = k u`` by columns
of the velocity (docs/identification.md, "Friction families"):

- ``coulomb``: ``B q' + Fc sign(q') + offset`` (the columns J, B, Fc, offset);
- ``asymmetric``: one viscous slope per direction, ``Fv± = B ± dB``, the column ``|q'|`` for
  ``dB``. A Coulomb level per direction and a constant offset are not separable: only the two
  levels ``C+ = Fc + offset`` (moving forward) and ``C- = Fc - offset`` (moving backward) are,
  so the curve carries them as its Coulomb levels with no separate offset (where both are
  >= 0), exactly what a published asymmetric IDIM model reports as Fc+ and Fc-;
- ``stribeck``: the asymmetric model plus a Stribeck rise per direction,
  ``S± exp(-|q'/vs|^delta)`` (the columns ``e+ = exp(..) [q' > 0]`` and ``e- = -exp(..)
  [q' < 0]``), so that the breakaway levels are ``Fs± = C± + S±``; ``vs`` is fitted by a
  separable nonlinear search (:mod:`smcid.identify._stribeck_fit`), ``delta`` is fixed
  (:data:`STRIBECK_DELTA`);
- ``none``: ``B q'`` alone.

The families are nested (none < coulomb < asymmetric < stribeck at a given vs), so their fits
on the same rows can be compared (:mod:`smcid.identify._friction_selection`). Physical limits
(Fv± >= 0, Fc >= 0, S± >= 0, vs > 0) are checked on the fit: a Stribeck rise that comes out
negative is held at its bound (Fs = Fc in that direction) and the fit says so; a fit that
breaks another limit is reported, not clipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._friction import FrictionCurve
from ._leastsq import LeastSquaresFit
from ._parameters import ParameterEstimate

#: The values of ``--friction``: the families, and ``auto`` (chosen from the data).
FRICTION_CHOICES = ("auto", "coulomb", "asymmetric", "stribeck", "none")
#: The fitted families with friction, from the simplest to the richest.
FAMILIES = ("coulomb", "asymmetric", "stribeck")
#: The columns each family adds to J and B (the Coulomb ones first, as the base fit has them).
EXTRA_COLUMNS = {
    "none": (),
    "coulomb": (),
    "asymmetric": ("dB",),
    "stribeck": ("dB", "S_pos", "S_neg"),
}
#: Exponent of the Stribeck term: 2, a Gaussian decay (Armstrong-Hélouvry 1991); fixed, so
#: that the family keeps at most 8 parameters (J, Fv±, Fc±, Fs±, vs).
STRIBECK_DELTA = 2.0


def friction_family(friction: bool | str) -> str:
    """The family asked for: a string of :data:`FRICTION_CHOICES`, or a bool (True: the
    Coulomb model, as before the families existed; False: none)."""
    if isinstance(friction, bool | np.bool_):
        return "coulomb" if friction else "none"
    if friction not in FRICTION_CHOICES:
        raise ValueError(f"friction={friction!r} must be one of {', '.join(FRICTION_CHOICES)}")
    return str(friction)


def stribeck_shape(velocity: np.ndarray, vs: float, delta: float = STRIBECK_DELTA) -> np.ndarray:
    """``exp(-|v / vs|^delta)``, 1 at rest and falling to 0 beyond a few vs (dimensionless)."""
    return np.exp(-(np.abs(velocity / vs) ** delta))


def stribeck_columns(
    velocity: np.ndarray, vs: float, delta: float = STRIBECK_DELTA
) -> tuple[np.ndarray, np.ndarray]:
    """The full-rate Stribeck columns ``e+ = e [v > 0]`` and ``e- = -e [v < 0]``, e the shape."""
    shape = stribeck_shape(velocity, vs, delta)
    return np.where(velocity > 0, shape, 0.0), np.where(velocity < 0, -shape, 0.0)


def stribeck_slope_column(
    velocity: np.ndarray, vs: float, s_pos: float, s_neg: float, delta: float = STRIBECK_DELTA
) -> np.ndarray:
    """``d/dvs`` of ``S+ e+ + S- e-`` at the full rate (force per m/s, or per rad/s): the
    Jacobian column of vs in the linearised fit."""
    ratio = np.abs(velocity / vs) ** delta
    slope = np.exp(-ratio) * delta * ratio / vs
    return np.where(velocity > 0, s_pos * slope, np.where(velocity < 0, -s_neg * slope, 0.0))


@dataclass(frozen=True, eq=False)
class FamilyFit:
    """One friction family fitted on IDIM's rows.

    Attributes
    ----------
    family : str
        One of :data:`FAMILIES` (or ``"none"``).
    fit : LeastSquaresFit
        The least squares on the family's columns (names J, B, Fc, offset and
        :data:`EXTRA_COLUMNS`; a Stribeck term held at its bound has no column).
    vs : float or None
        Stribeck velocity, rad/s (m/s); None without a Stribeck term.
    vs_stderr : float or None
        Its one-sigma standard error from the linearised fit (the Jacobian); None when the
        term is absent or at its bound.
    delta : float
        Stribeck exponent.
    at_bound : tuple of str
        Physical limits the fit reached: ``"Fs_pos"`` / ``"Fs_neg"`` (no Stribeck rise in that
        direction: Fs = Fc), ``"vs"`` (vs at the edge of the range searched).
    violations : tuple of str
        Limits the fit breaks (``"Fv_pos < 0"``, ``"Fc < 0"``, ...): not a friction curve.
    covariance : numpy.ndarray or None
        Covariance of the fit's parameters with vs appended last (Stribeck), else the fit's.
    """

    family: str
    fit: LeastSquaresFit
    vs: float | None = None
    vs_stderr: float | None = None
    delta: float = STRIBECK_DELTA
    at_bound: tuple[str, ...] = ()
    violations: tuple[str, ...] = ()
    covariance: np.ndarray | None = field(default=None, repr=False)

    @property
    def names(self) -> tuple[str, ...]:
        """The fitted parameters' names, in column order."""
        return self.fit.names

    @property
    def n_parameters(self) -> int:
        """Parameters fitted, vs included."""
        return len(self.fit.names) + (1 if self.vs is not None else 0)

    def value(self, name: str) -> float:
        """A fitted parameter; 0 for a family column the fit does not have."""
        return self.fit.value(name) if name in self.fit.names else 0.0

    def _combination(self, weights: dict[str, float]) -> tuple[float, float | None]:
        """Value and standard error of ``sum(w * parameter)``."""
        names = self.fit.names
        vector = np.array([weights.get(n, 0.0) for n in names])
        value = float(vector @ self.fit.theta)
        cov = self.fit.covariance
        if cov is None:
            return value, None
        return value, math.sqrt(max(float(vector @ cov @ vector), 0.0))

    def parameters(self) -> dict[str, tuple[float, float | None]]:
        """The family's own parameters, ``name -> (value, stderr)`` in the curve's terms.

        Coulomb: B, Fc, offset. Asymmetric: Fv_pos, Fv_neg and the levels Fc_pos = Fc + offset,
        Fc_neg = Fc - offset (no separate offset). Stribeck: those and Fs_pos, Fs_neg, vs.
        """
        if self.family == "none":
            return {"B": (self.value("B"), self.fit.error("B"))}
        if self.family == "coulomb":
            names = ("B", "Fc", "offset")
            return {name: (self.value(name), self.fit.error(name)) for name in names}
        out = {
            "Fv_pos": self._combination({"B": 1.0, "dB": 1.0}),
            "Fv_neg": self._combination({"B": 1.0, "dB": -1.0}),
            "Fc_pos": self._combination({"Fc": 1.0, "offset": 1.0}),
            "Fc_neg": self._combination({"Fc": 1.0, "offset": -1.0}),
        }
        if self.family == "stribeck":
            for side, sign in (("pos", 1.0), ("neg", -1.0)):
                weights = {"Fc": 1.0, "offset": sign}
                if f"S_{side}" in self.fit.names:
                    weights[f"S_{side}"] = 1.0
                out[f"Fs_{side}"] = self._combination(weights)
            out["vs"] = (float(self.vs), self.vs_stderr)
        return out

    def estimate(self) -> ParameterEstimate:
        """J, B, Fc and offset in the Coulomb model's terms: B the mean viscous slope, Fc the
        mean Coulomb level, offset the constant force plus half the levels' difference."""
        values: dict[str, Any] = {}
        for name in ("J", "B", "Fc", "offset"):
            if name in self.fit.names:
                values[name] = self.value(name)
                values[f"{name}_stderr"] = self.fit.error(name)
        return ParameterEstimate(**values)

    def curve(self) -> FrictionCurve:
        """The fitted friction force as a :class:`~smcid.identify.FrictionCurve`.

        ValueError when the fit breaks a physical limit (see :attr:`violations`).
        """
        if self.violations:
            raise ValueError(f"the {self.family} fit is not a friction curve: "
                             f"{', '.join(self.violations)}")  # fmt: skip
        if self.family == "none":
            return FrictionCurve(0.0, 0.0, max(self.value("B"), 0.0), max(self.value("B"), 0.0))
        if self.family == "coulomb":
            return FrictionCurve.coulomb(
                B=self.value("B"), Fc=self.value("Fc"), offset=self.value("offset")
            )
        p = {name: value for name, (value, _) in self.parameters().items()}
        level_pos, level_neg = p["Fc_pos"], p["Fc_neg"]
        # The levels carry the offset while both stay >= 0; otherwise the smallest offset
        # that keeps them so (their sum, 2 Fc >= 0, is the same either way).
        offset = min(level_pos, 0.0) - min(level_neg, 0.0)
        curve: dict[str, Any] = {
            "Fc_pos": level_pos - offset,
            "Fc_neg": level_neg + offset,
            "Fv_pos": p["Fv_pos"],
            "Fv_neg": p["Fv_neg"],
            "offset": offset,
        }
        if self.family == "stribeck":
            curve.update(
                Fs_pos=p["Fs_pos"] - offset,
                Fs_neg=p["Fs_neg"] + offset,
                vs=self.vs,
                delta=self.delta,
            )
        return FrictionCurve(**curve)

    def to_dict(self) -> dict[str, Any]:
        """``{"family", "parameters": {name: value, name_stderr: ...}, "at_bound",
        "violations"}`` (and ``"delta"`` for the Stribeck family)."""
        parameters: dict[str, float | None] = {}
        for name, (value, error) in self.parameters().items():
            parameters[name] = float(value)
            parameters[f"{name}_stderr"] = None if error is None else float(error)
        out: dict[str, Any] = {
            "family": self.family,
            "parameters": parameters,
            "at_bound": list(self.at_bound),
            "violations": list(self.violations),
        }
        if self.family == "stribeck":
            out["delta"] = self.delta
        return out


def physical_violations(family: str, fit: LeastSquaresFit) -> tuple[str, ...]:
    """The physical limits a family's fit breaks (Fv± >= 0, Fc >= 0; the Stribeck rises are
    held at their bound by the fit itself)."""
    out = []
    value = dict(zip(fit.names, map(float, fit.theta), strict=True))
    b, db = value.get("B", 0.0), value.get("dB", 0.0)
    if family in ("none", "coulomb") and b < 0:
        out.append("B < 0")
    if family in ("asymmetric", "stribeck"):
        if b + db < 0:
            out.append("Fv_pos < 0")
        if b - db < 0:
            out.append("Fv_neg < 0")
    if family != "none" and value.get("Fc", 0.0) < 0:
        out.append("Fc < 0")
    return tuple(out)
