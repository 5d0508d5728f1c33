"""The error hierarchy shared by every smcid package.

Every error a user can provoke with bad data or bad options derives from
:class:`SmcidError`; the CLI turns it into one line on stderr and exit code 1.
Messages name the parameter, column or row and echo the offending value.
"""


class SmcidError(Exception):
    """Base class of all errors smcid raises on purpose."""


class DataError(SmcidError, ValueError):
    """Bad input data or parameters (a column, a row, a value, a file)."""


class InsufficientExcitationError(DataError):
    """The data do not excite the model enough to identify its parameters."""


class DesignInfeasibleError(SmcidError):
    """A sliding-mode design inequality cannot be satisfied; names the inequality and numbers."""


class SimulationError(SmcidError):
    """A simulation diverged or produced non-finite values; names the time."""


class OutputPathError(SmcidError, ValueError):
    """An output path smcid must not write: an input, another output, a folder, a symlink loop.

    A usage error: the CLI reports it with exit code 2, before (or instead of) writing anything.
    """


def one_line(exc: BaseException) -> str:
    """``exc``'s message with its line breaks and runs of blanks folded into single spaces, for
    an error of ours that quotes a library's (the CLI prints one line)."""
    return " ".join(str(exc).split())
