"""Which method identifies an axis: signal compression where the log holds the known
excitation, the inverse model (IDIM) otherwise, and a time column in the wrong unit refused
before either (docs/identification.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from smcid._common.errors import DataError

from ._logs import AxisLog

if TYPE_CHECKING:
    from smcid.sigcomp._signals import ExcitationSignal

    from ._tsp import SignalMatch


def choose_method(
    method: str, log: AxisLog, excitation: ExcitationSignal | None
) -> tuple[str, str, SignalMatch | None]:
    """The method to run (``"sigcomp"`` or ``"idim"``), why, and where the excitation sits
    in the log (None for IDIM)."""
    if method == "idim":
        return "idim", "requested with method='idim'", None
    if excitation is None:
        if method == "sigcomp":
            raise DataError("method='sigcomp' needs the excitation signal (signal.json)")
        return "idim", "no excitation signal (signal.json) given: the inverse model (IDIM)", None
    # The compression path imports python-control (about 1 s); IDIM-only runs skip it.
    from ._tsp import INPUT_TOLERANCE, MATCH_CORRELATION, match_signal

    check_time_unit(log, excitation)
    match = match_signal(log.u, excitation)
    problem = None
    if abs(log.fs_hz - excitation.fs_hz) > 1e-6 * excitation.fs_hz:
        problem = f"log at {log.fs_hz:g} Hz, excitation at {excitation.fs_hz:g} Hz"
    elif not match.fits:
        problem = (
            f"log holds {log.n_samples - match.start} samples from the signal start, "
            f"the excitation needs {excitation.total_samples}"
        )
    elif match.correlation < MATCH_CORRELATION:
        problem = f"recorded input correlates {match.correlation:.3f} with the excitation"
    if problem is None:
        mode = "ideal inverse filter" if match.input_error <= INPUT_TOLERANCE else "measured input"
        why = "requested with method='sigcomp'" if method == "sigcomp" else "excitation known"
        return "sigcomp", f"{why}: {excitation.kind} found at sample {match.start} ({mode})", match
    if method == "sigcomp":
        raise DataError(f"axis {log.name!r}: method='sigcomp' impossible: {problem}")
    return "idim", f"excitation given but unusable ({problem}): the inverse model (IDIM)", None


#: Ratios of the log's rate to the excitation's that a time column in the wrong unit gives.
TIME_UNIT_RATIOS = (1e-6, 1e-3, 1e3, 1e6)


def check_time_unit(log: AxisLog, excitation: Any) -> None:
    """A log sampled 1000 or 10^6 times faster or slower than its excitation (a test signal
    or a reciprocating protocol: anything with ``fs_hz``) was played has its time column in
    another unit: refuse it rather than fit wrong parameters."""
    ratio = log.fs_hz / excitation.fs_hz
    if any(abs(ratio / r - 1.0) < 1e-3 for r in TIME_UNIT_RATIOS):
        raise DataError(
            f"axis {log.name!r}: the log's sampling rate {log.fs_hz:g} Hz is {ratio:g} times "
            f"the excitation's {excitation.fs_hz:g} Hz: the time column is in another unit "
            f"than --time-unit says (s, ms or us)"
        )
