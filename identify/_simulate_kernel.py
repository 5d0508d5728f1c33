"""The compiled sample loop of :func:`smcid.identify._compare.simulate` for a model with friction.

A separate module so that numba (and its compilation) is loaded only when a model with
friction is simulated.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def friction_steps(force, a, tau, b, fc, offset, ts, v0):  # pragma: no cover (compiled)
    """Position (from 0) and velocity at the samples of ``J v' + B v + Fc sign(v) + offset =
    force``, the force held over each sample; exact for that piecewise-constant force.

    ``a = exp(-B ts / J)``, ``tau = J / B``. An axis at rest stays there while
    ``|force - offset| <= Fc``. When the velocity reaches zero within a sample, the rest of
    the sample starts from rest: the axis sticks, or moves the other way if the drive
    overcomes Fc.
    """
    n = force.size
    q = np.empty(n)
    v = np.empty(n)
    position, velocity = 0.0, v0
    for i in range(n):
        q[i], v[i] = position, velocity
        drive = force[i] - offset
        left = ts
        if velocity != 0.0:
            direction = 1.0 if velocity > 0.0 else -1.0
            steady = (drive - direction * fc) / b
            new = steady + (velocity - steady) * a
            if new * direction >= 0.0:
                position += steady * ts + (velocity - steady) * tau * (1.0 - a)
                velocity = new
                continue
            # The velocity reaches zero at t0 < ts: move to that instant.
            t0 = -tau * np.log(steady / (steady - velocity))
            position += steady * t0 + (velocity - steady) * tau * (1.0 - np.exp(-t0 / tau))
            velocity = 0.0
            left = ts - t0
        if abs(drive) <= fc:
            continue
        direction = 1.0 if drive > 0.0 else -1.0
        steady = (drive - direction * fc) / b
        decay = np.exp(-left / tau) if left != ts else a
        position += steady * left - steady * tau * (1.0 - decay)
        velocity = steady * (1.0 - decay)
    return q, v
