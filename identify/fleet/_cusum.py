"""The change detector of ``fleet drift``: a two-sided CUSUM on standardized estimates.

Each new estimate x of a parameter becomes ``z = (x - mu0) / sqrt(sigma^2 + var(mu0))``, where
mu0 is the series' baseline, sigma combines the estimate's standard error with the fleet's
own scatter, and var(mu0) is the baseline's uncertainty (see :mod:`smcid.identify.fleet._drift`).
Without a change, z is about N(0, 1). Page's CUSUM accumulates what exceeds the reference
value k in either direction::

    S+[n] = max(0, S+[n-1] + z[n] - k),   S-[n] = max(0, S-[n-1] - z[n] - k)

and alarms when either exceeds the decision interval h. The change is taken to start just
after the statistic last stood at zero (the maximum-likelihood onset of a step). z is clipped
to +-``z_clip`` first, so that one wild estimate (a log the model does not describe) adds at
most ``z_clip - k``: with ``z_clip - k < h`` no single log can raise an alarm.

The limits are derived, not tuned: :func:`alarm_probability` computes the probability that the
CUSUM crosses h within n estimates for any sequence of mean shifts, by the Markov-chain method
of Brook and Evans (1972) with the clipped normal increments, averaged over the baseline's
estimation error by Gauss-Hermite quadrature (the error is shared by all estimates of a series,
which makes false alarms more likely than for independent z). With no shift this is the
false-alarm probability per series; with the injected drift's shifts, the detection delay.
The reference ``k = 1.5`` is half of a 3-sigma shift (smaller shifts are left to the day-to-day
scatter), which also keeps the shared baseline error from carrying the sums; h is the smallest
quarter-step value that keeps the false-alarm probability of a two-sided CUSUM below
:data:`FALSE_ALARM_TARGET` over :data:`MONITORED_LOGS` estimates (docs/fleet.md §3).

References
----------
E. S. Page, "Continuous inspection schemes", Biometrika 41 (1954).
D. Brook and D. A. Evans, "An approach to the probability distribution of CUSUM run length",
Biometrika 59 (1972).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import special

#: Reference value k, in standard deviations of z.
K = 1.5
#: Decision interval h, in standard deviations of z (derived, see the module docstring).
H = 5.0
#: z is clipped to +-Z_CLIP before it enters the sums.
Z_CLIP = 5.0
#: Logs whose median and scatter form a series' baseline.
BASELINE_LOGS = 20
#: Largest acceptable probability of a false alarm per series (both directions) ...
FALSE_ALARM_TARGET = 1e-4
#: ... over this many monitored estimates (60 daily logs less the baseline's).
MONITORED_LOGS = 40


@dataclass(frozen=True)
class CusumResult:
    """The two CUSUM statistics of a series and its first alarm.

    Attributes
    ----------
    upper, lower : numpy.ndarray
        S+ and S- after each estimate.
    alarm : int or None
        Index of the first estimate at which either statistic exceeded h.
    direction : int
        +1 (an increase), -1 (a decrease) or 0 (no alarm).
    onset : int or None
        Index of the first estimate of the change (the one after the statistic was last 0).
    """

    upper: np.ndarray
    lower: np.ndarray
    alarm: int | None
    direction: int
    onset: int | None


def cusum(z: Sequence[float], *, k: float = K, h: float = H, z_clip: float = Z_CLIP) -> CusumResult:
    """Run the two-sided CUSUM over standardized estimates ``z`` (oldest first)."""
    z = np.clip(np.asarray(z, dtype=float), -z_clip, z_clip)
    upper = np.empty(z.size)
    lower = np.empty(z.size)
    up = down = 0.0
    last_zero_up = last_zero_down = -1
    alarm = onset = None
    direction = 0
    for i, value in enumerate(z):
        up = max(0.0, up + value - k)
        down = max(0.0, down - value - k)
        upper[i], lower[i] = up, down
        if alarm is None:
            if up > h or down > h:
                alarm = i
                direction = 1 if up > h else -1
                onset = (last_zero_up if direction > 0 else last_zero_down) + 1
        last_zero_up = i if up == 0.0 else last_zero_up
        last_zero_down = i if down == 0.0 else last_zero_down
    return CusumResult(upper=upper, lower=lower, alarm=alarm, direction=direction, onset=onset)


def _clipped_cdf(x: np.ndarray, mean: float, std: float, z_clip: float) -> np.ndarray:
    """CDF of clip(N(mean, std^2), -z_clip, z_clip) at ``x``."""
    cdf = special.ndtr((x - mean) / std)
    return np.where(x >= z_clip, 1.0, np.where(x < -z_clip, 0.0, cdf))


def _one_sided(
    shifts: np.ndarray, *, k: float, h: float, z_clip: float, bias: float, scale: float, m: int
) -> np.ndarray:
    """P(S+ > h by estimate n), n = 1..len(shifts), for z = scale * (e + shift) - bias."""
    # Brook-Evans: state 0 is S = 0 (exactly, as a CUSUM rests there), state i >= 1 the
    # interval ((i - 1/2) w, (i + 1/2) w]; S > h = (m - 1/2) w is absorbing.
    w = h / (m - 0.5)
    centres = np.arange(m) * w
    edges = (np.arange(m) + 0.5) * w
    alive = np.zeros(m)
    alive[0] = 1.0
    crossed = np.empty(shifts.size)
    for n, shift in enumerate(shifts):
        mean = scale * shift - bias
        # Next S = max(0, s + z - k) falls below edge e when z < e - s + k.
        below = _clipped_cdf(edges[None, :] - centres[:, None] + k, mean, scale, z_clip)
        step = np.diff(np.concatenate([np.zeros((m, 1)), below], axis=1), axis=1)
        alive = alive @ step
        crossed[n] = 1.0 - alive.sum()
    return crossed


def alarm_probability(
    shifts: Sequence[float],
    *,
    k: float = K,
    h: float = H,
    z_clip: float = Z_CLIP,
    baseline_variance: float = 0.0,
    two_sided: bool = True,
    states: int = 120,
    nodes: int = 12,
) -> np.ndarray:
    """Probability that the CUSUM has alarmed by each estimate, for mean shifts ``shifts``.

    Parameters
    ----------
    shifts : sequence of float
        True mean of each estimate's error, in standard deviations of that estimate (zeros for
        the false-alarm probability).
    k, h, z_clip : float
        The detector's reference value, decision interval and clip, in standard deviations.
    baseline_variance : float
        Variance of the baseline's error relative to one estimate's (``pi / (2 n)`` for the
        median of n logs); z is scaled by ``1 / sqrt(1 + baseline_variance)`` as the detector
        does, and the shared error is integrated out.
    two_sided : bool
        Count alarms in both directions (their union, bounded by the sum).
    states : int
        States of the Markov chain.
    nodes : int
        Gauss-Hermite nodes over the baseline error.

    Returns
    -------
    numpy.ndarray
        ``P(alarm by estimate n)``, n = 1..len(shifts).
    """
    shifts = np.asarray(shifts, dtype=float)
    scale = 1.0 / math.sqrt(1.0 + baseline_variance)
    if baseline_variance > 0:
        x, weights = np.polynomial.hermite_e.hermegauss(nodes)
        biases = x * math.sqrt(baseline_variance) * scale
        weights = weights / weights.sum()
    else:
        biases, weights = np.zeros(1), np.ones(1)
    total = np.zeros(shifts.size)
    for bias, weight in zip(biases, weights, strict=True):
        options = dict(k=k, h=h, z_clip=z_clip, scale=scale, m=states)
        p = _one_sided(shifts, bias=bias, **options)
        if two_sided:
            p = np.minimum(p + _one_sided(-shifts, bias=-bias, **options), 1.0)
        total += weight * p
    return total


def false_alarm_probability(
    n: int = MONITORED_LOGS, *, baseline_logs: int = BASELINE_LOGS, **options: float
) -> float:
    """Probability of at least one false alarm in ``n`` estimates of an unchanged series.

    ``baseline_logs`` sets the baseline's variance (median of that many logs).

    Parameters
    ----------
    n : int
        Monitored estimates of the series (after its baseline).
    baseline_logs : int
        Logs whose median is the baseline (it sets the baseline's error variance).
    **options : float
        The detector's ``k``, ``h`` and ``z_clip`` (in standard deviations), as
        :func:`alarm_probability`; default the detector's own.

    Returns
    -------
    float
        The probability (0..1) that the two-sided CUSUM alarms at least once by the ``n``-th
        estimate when the true value never moves.

    Examples
    --------
    The detector's own settings (h = 5) meet the target of docs/fleet.md, at most 1e-4 per series
    over the 40 logs monitored after a 20-log baseline; h = 4 would not:

    >>> from smcid.identify.fleet import false_alarm_probability
    >>> 5e-5 < false_alarm_probability(40) < 1e-4
    True
    >>> false_alarm_probability(40, h=4.0) > 1e-4
    True
    """
    variance = baseline_variance(baseline_logs)
    return float(alarm_probability(np.zeros(n), baseline_variance=variance, **options)[-1])


def baseline_variance(n: int) -> float:
    """Variance of the median of ``n`` normal estimates, relative to one estimate's."""
    return math.pi / (2.0 * n)


def detection_delay(
    shifts: Sequence[float],
    *,
    baseline_logs: int = BASELINE_LOGS,
    probability: float = 0.5,
    **options: float,
) -> int | None:
    """Estimates after the change until the alarm has ``probability`` (the median delay).

    ``shifts[0]`` is the first changed estimate; 0 means the alarm comes with it. None when
    the probability is not reached within ``len(shifts)`` estimates.
    """
    p = alarm_probability(shifts, baseline_variance=baseline_variance(baseline_logs), **options)
    reached = np.flatnonzero(p >= probability)
    return int(reached[0]) if reached.size else None
