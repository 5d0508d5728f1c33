"""How far an estimate may move before the move matters: the materiality of IDIM's checks.

A refit's move is significant when it exceeds a few of its standard errors; on a long, clean
log that can be a move of 0.1 %, which no use of the model would notice. A move fails the
sensitivity check only when it is both significant and *material*: larger than a tolerance
(docs/identification.md, "The sensitivity check"). The tolerances are relative:

- J and B: a share of their own value (default 1 %);
- Fc and offset: a share of the RMS drive force of the log (default 1 %): a constant force
  matters for control against the force the drive applies, not against its own size (an
  offset near zero would otherwise fail on any move).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from smcid._common.errors import DataError

#: Default tolerance of every parameter.
DEFAULT_TOLERANCE = 0.01
#: The relative resolution of J and B on a clean log: the discrete derivatives and the held
#: mean shift them by about ``(2 pi f Ts)^2 / 12`` at a frequency f of the band (0.1 % at
#: fs/40, docs/method.md §6.10); an interval narrower than this claims more than the method
#: resolves.
RESOLUTION = 2e-3
#: Parameters whose tolerance is relative to the RMS force rather than to their own value.
FORCE_RELATIVE = ("Fc", "offset")


@dataclass(frozen=True)
class Tolerance:
    """Relative tolerances of J, B (their own values), Fc and offset (the RMS force).

    Attributes
    ----------
    J, B, Fc, offset : float
        Shares, > 0 (0.01 is 1 %).
    """

    J: float = DEFAULT_TOLERANCE
    B: float = DEFAULT_TOLERANCE
    Fc: float = DEFAULT_TOLERANCE
    offset: float = DEFAULT_TOLERANCE

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and 0 < value < 1):
                raise DataError(f"tolerance {item.name}={value} must be in (0, 1), a share")

    def limit(self, name: str, value: float, force_rms: float) -> float:
        """The largest immaterial move of parameter ``name`` (its unit): the tolerance times
        ``abs(value)`` (J, B) or times the RMS force (Fc, offset); inf for another parameter."""
        if name not in self.__dataclass_fields__:
            return math.inf
        share = getattr(self, name)
        return share * (force_rms if name in FORCE_RELATIVE else abs(value))

    def to_dict(self) -> dict[str, float]:
        """``{"J", "B", "Fc", "offset"}``: the shares."""
        return {item.name: float(getattr(self, item.name)) for item in fields(self)}

    @classmethod
    def parse(cls, text: str) -> Tolerance:
        """``"0.02"`` (every parameter) or ``"J=0.01,B=0.02,Fc=0.05"`` (the others default).

        Raises
        ------
        DataError
            A malformed entry, an unknown parameter, or a share outside (0, 1).
        """
        text = text.strip()
        try:
            share = float(text)
        except ValueError:
            share = None
        if share is not None:
            return cls(share, share, share, share)
        known = [item.name for item in fields(cls)]
        values: dict[str, float] = {}
        for entry in text.split(","):
            name, equals, value = entry.partition("=")
            name = name.strip()
            if not equals or name not in known:
                raise DataError(
                    f"tolerance entry {entry.strip()!r} must be NAME=SHARE with NAME one of "
                    f"{', '.join(known)} (or one share for all, e.g. 0.02)"
                )
            try:
                values[name] = float(value)
            except ValueError:
                raise DataError(f"tolerance {name}={value.strip()!r} is not a number") from None
        return cls(**values)
