"""A test signal's period long enough to resolve a resonance (docs/method.md §12.6).

A periodic signal of N samples at fs measures the response at the bins ``k fs / N``. A
resonance at ``f`` of damping ratio ``zeta`` has a half-power width of ``2 zeta f`` (Hz): the
band over which its peak stands within 3 dB. It is resolved, its frequency and damping read
from the bins rather than guessed between them, when the bin spacing is a fraction of that
width: :func:`resolving_length` picks the shortest power-of-two period whose spacing is at
most :data:`RESOLUTION_FRACTION` of it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from smcid._common.errors import DataError

#: The bin spacing as a share of the half-power width: four bins across the peak.
RESOLUTION_FRACTION = 0.25
#: The damping ratio assumed when none is given: the lightest in docs/identification.md's range.
DEFAULT_DAMPING = 0.02
#: The longest period chosen, samples (2^22: 70 min at 1 kHz).
MAX_SAMPLES = 2**22


@dataclass(frozen=True)
class ResolutionChoice:
    """The period chosen to resolve a resonance.

    Attributes
    ----------
    resolve_hz : float
        The resonance to resolve, Hz.
    damping : float
        Its assumed damping ratio.
    fs_hz : float
        Sampling rate, Hz.
    n_samples : int
        Samples per period.
    resolution_hz : float
        Bin spacing ``fs / n_samples``, Hz.
    half_power_width_hz : float
        ``2 damping resolve_hz``, Hz.
    fraction : float
        The largest spacing allowed, as a share of the half-power width.
    """

    resolve_hz: float
    damping: float
    fs_hz: float
    n_samples: int
    resolution_hz: float
    half_power_width_hz: float
    fraction: float

    @property
    def bins_across(self) -> float:
        """Bins across the half-power width."""
        return self.half_power_width_hz / self.resolution_hz

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (``excite``'s summary ``resolution``)."""
        return {**asdict(self), "bins_across": self.bins_across}

    def statement(self) -> str:
        """One line for the user: what the period resolves."""
        return (
            f"resolving {self.resolve_hz:g} Hz (damping {self.damping:g}, half-power width "
            f"{self.half_power_width_hz:.3g} Hz): period {self.n_samples} samples "
            f"({self.n_samples / self.fs_hz:.3g} s), bin spacing {self.resolution_hz:.3g} Hz, "
            f"{self.bins_across:.1f} bins across the width (at least {1 / self.fraction:g})"
        )


def resolving_length(
    resolve_hz: float,
    *,
    fs_hz: float,
    damping: float = DEFAULT_DAMPING,
    n_samples: int | None = None,
    fraction: float = RESOLUTION_FRACTION,
    band_hz: tuple[float, float] | None = None,
) -> ResolutionChoice:
    """The shortest power-of-two period whose bins resolve a resonance at ``resolve_hz``.

    Parameters
    ----------
    resolve_hz : float
        The resonance (or anti-resonance) to resolve, Hz; below fs/2.
    fs_hz : float
        Sampling rate, Hz.
    damping : float
        Its damping ratio, in (0, 1) (the lightest expected: the width scales with it).
    n_samples : int, optional
        A period the user chose: checked instead of chosen.
    fraction : float
        The largest bin spacing as a share of the half-power width.
    band_hz : (float, float), optional
        The band a log sweep covers, Hz: it must hold the resonance.

    Returns
    -------
    ResolutionChoice

    Raises
    ------
    DataError
        A frequency outside (0, fs/2), a damping outside (0, 1), a period too long to choose,
        or a given ``n_samples`` too short for the resonance (naming the one needed), or a
        sweep band that does not hold it.
    """
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise DataError(f"fs_hz={fs_hz!r} must be a finite number > 0")
    if not (math.isfinite(resolve_hz) and 0 < resolve_hz < 0.5 * fs_hz):
        raise DataError(f"resolve_hz={resolve_hz!r} must be in (0, fs/2 = {0.5 * fs_hz:g}) Hz")
    if not (math.isfinite(damping) and 0 < damping < 1):
        raise DataError(f"resolve damping={damping!r} must be in (0, 1)")
    if band_hz is not None and not band_hz[0] < resolve_hz < band_hz[1]:
        raise DataError(
            f"resolve_hz={resolve_hz:g} Hz lies outside the sweep's band {band_hz[0]:g} to "
            f"{band_hz[1]:g} Hz: the sweep would not excite it"
        )
    width = 2.0 * damping * resolve_hz
    needed = 2 ** max(math.ceil(math.log2(fs_hz / (fraction * width))), 4)
    if n_samples is None:
        if needed > MAX_SAMPLES:
            raise DataError(
                f"resolving {resolve_hz:g} Hz at damping {damping:g} needs a period of "
                f"{needed} samples ({needed / fs_hz:.3g} s), beyond {MAX_SAMPLES}: "
                f"give a larger damping or a lower sampling rate"
            )
        n_samples = needed
    elif fs_hz / n_samples > fraction * width:
        raise DataError(
            f"--n-samples {n_samples} spaces the bins {fs_hz / n_samples:.3g} Hz apart, more "
            f"than {fraction:g} of the half-power width {width:.3g} Hz of {resolve_hz:g} Hz "
            f"at damping {damping:g}: give --n-samples {needed} or more, or leave it out"
        )
    return ResolutionChoice(
        resolve_hz=float(resolve_hz), damping=float(damping), fs_hz=float(fs_hz),
        n_samples=int(n_samples), resolution_hz=fs_hz / n_samples, half_power_width_hz=width,
        fraction=float(fraction),
    )  # fmt: skip
