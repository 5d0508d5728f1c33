"""The verdict of a finished command: its results stand, or a quality check failed (exit 3).

Every command that can finish with results that should not be trusted as they are returns a
:class:`Verdict` from the package that computed them (the identification, a comparison, a
validation, a fleet run); the command line turns a failed one into exit code 3 after writing
its outputs, with the verdict's message. One type, so that exit 3 means the same everywhere:
"the outputs are written; look at these reasons before you use them".
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Verdict:
    """The failed checks of a result, or none.

    Attributes
    ----------
    failures : tuple of str
        One sentence per failed check, each with its measured figure and its threshold.
    heading : str
        What was checked (``"Quality check"``, ``"Validation check(s)"``), for the message.

    Examples
    --------
    >>> Verdict().ok
    True
    >>> v = Verdict(("fit 41 % below --min-fit 90 %",))
    >>> v.exit_code, v.message
    (3, 'Quality check failed: fit 41 % below --min-fit 90 %')
    """

    failures: tuple[str, ...] = ()
    heading: str = "Quality check"

    def __post_init__(self) -> None:
        object.__setattr__(self, "failures", tuple(str(f) for f in self.failures))

    @property
    def ok(self) -> bool:
        """True when no check failed."""
        return not self.failures

    @property
    def exit_code(self) -> int:
        """0 when every check passed, 3 when one failed (the outputs are written)."""
        return 0 if self.ok else 3

    @property
    def message(self) -> str:
        """``"<heading> failed: a; b"`` (empty when every check passed)."""
        return f"{self.heading} failed: {'; '.join(self.failures)}" if self.failures else ""

    def __add__(self, other: Verdict) -> Verdict:
        """Both verdicts' failures, under this one's heading."""
        return Verdict((*self.failures, *other.failures), self.heading)

    def to_dict(self) -> dict[str, object]:
        """``{"passed": bool, "failures": [...]}`` for a JSON result."""
        return {"passed": self.ok, "failures": list(self.failures)}
