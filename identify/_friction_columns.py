"""The friction families' nonlinear columns on IDIM's decimation grid, computed once each.

A column of the friction force is a nonlinear function of the full-rate filtered velocity
(``|q'|``, the Stribeck shapes), parallel-filtered and decimated as the force is (step 3 of
:mod:`smcid.identify._idim`): the function at the full rate first, then the filter, so that the
linear model stays exact. Each costs one pass of the filter bank over the log; the Stribeck
columns depend on vs, so the separable search (:mod:`smcid.identify._stribeck_fit`) asks for
a few values of it, and each is kept for the cross-validation and the refits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._filterbank import FilterBank
from ._friction_families import STRIBECK_DELTA, stribeck_columns, stribeck_slope_column


@dataclass(eq=False)
class FrictionColumns:
    """Nonlinear friction columns of one log at every row of the decimation grid.

    Attributes
    ----------
    velocity : numpy.ndarray
        The full-rate filtered velocity, rad/s (m/s).
    bank : FilterBank
        The fit's filter bank.
    parallel : numpy.ndarray
        The parallel FIR's response on the bank's grid.
    kept : slice
        The samples away from the filter edges (where the velocity's range is measured).
    delta : float
        Stribeck exponent.
    """

    velocity: np.ndarray
    bank: FilterBank
    parallel: np.ndarray
    kept: slice
    delta: float = STRIBECK_DELTA
    _cache: dict = field(default_factory=dict, repr=False)

    def _filtered(self, column: np.ndarray) -> np.ndarray:
        return self.bank.filter(column, [(self.parallel, self.bank.nd)])[0]

    def abs_velocity(self) -> np.ndarray:
        """``|q'|`` parallel-filtered, at every grid row (rad/s, m/s)."""
        if "abs" not in self._cache:
            self._cache["abs"] = self._filtered(np.abs(self.velocity))
        return self._cache["abs"]

    def stribeck(self, vs: float) -> tuple[np.ndarray, np.ndarray]:
        """The Stribeck columns ``e+``, ``e-`` at vs (rad/s, m/s), at every grid row."""
        key = ("stribeck", float(vs))
        if key not in self._cache:
            if self.delta == 2.0:
                # exp(-v^2 / vs^2) from the squared velocity kept once, and the directions
                # by their masks: a few passes over the log per vs instead of a dozen.
                if "square" not in self._cache:
                    self._cache["square"] = np.square(self.velocity)
                    self._cache["forward"] = self.velocity > 0
                    self._cache["backward"] = self.velocity < 0
                shape = np.multiply(self._cache["square"], -1.0 / vs**2)
                np.exp(shape, out=shape)
                pos = np.where(self._cache["forward"], shape, 0.0)
                np.negative(shape, out=shape)
                shape[~self._cache["backward"]] = 0.0
                neg = shape
            else:
                pos, neg = stribeck_columns(self.velocity, vs, self.delta)
            self._cache[key] = (self._filtered(pos), self._filtered(neg))
        return self._cache[key]

    def stribeck_slope(self, vs: float, s_pos: float, s_neg: float) -> np.ndarray:
        """The Jacobian column of vs (force per rad/s, per m/s) at every grid row."""
        return self._filtered(stribeck_slope_column(self.velocity, vs, s_pos, s_neg, self.delta))

    def speed_range(self) -> tuple[float, float]:
        """The 5th and 90th percentiles of ``|q'|`` over the kept samples (rad/s, m/s): the
        speeds the log holds enough of to resolve a Stribeck velocity between them."""
        if "range" not in self._cache:
            speeds = np.abs(self.velocity[self.kept][:: max(1, self.bank.nd // 2)])
            low, high = np.percentile(speeds, [5.0, 90.0]) if speeds.size else (0.0, 0.0)
            self._cache["range"] = (float(low), float(high))
        return self._cache["range"]
