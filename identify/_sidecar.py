"""Where a log's test signal is described: given, or a sidecar ``signal.json`` beside the log.

``smcid excite`` writes the signal's description next to the signal it generates; a log of it
is identified by signal compression when that description is found (docs/commands.md,
"identify"). The rule for finding it is one place, here, for every command that reads logs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smcid._common.errors import DataError

#: Sidecar names tried beside ``LOG.csv``, in order: ``LOG.signal.json``, then ``signal.json``.
SIDECAR_NAMES = ("{stem}.signal.json", "signal.json")


def find_sidecar(log_path: str | Path) -> Path | None:
    """The signal description beside a log, if one exists.

    Parameters
    ----------
    log_path : str or Path
        The log file.

    Returns
    -------
    Path or None
        ``LOG.signal.json`` or else ``signal.json`` in the log's folder, whichever exists
        first; None when neither does.
    """
    log = Path(log_path)
    for name in SIDECAR_NAMES:
        candidate = log.with_name(name.format(stem=log.stem))
        if candidate.is_file():
            return candidate
    return None


def excitation_for_log(
    log_path: str | Path, *, excitation: str | Path | None = None, method: str = "auto"
) -> tuple[Any, tuple[str, ...]]:
    """The test signal of a log: the one given, else a readable sidecar (unless IDIM).

    Parameters
    ----------
    log_path : str or Path
        The log file.
    excitation : str or Path, optional
        A ``signal.json`` given by the user: read, and an error if it cannot be.
    method : str
        The identification method asked for; ``"idim"`` needs no signal, so no sidecar is
        looked for.

    Returns
    -------
    excitation : ExcitationSignal, ReciprocatingProtocol or None
        The signal (:func:`smcid.sigcomp.load_excitation`), or None without one.
    notes : tuple of str
        What to tell the user once the command has succeeded: the sidecar used, or why a
        sidecar found by name was ignored (it is a guess, so an unreadable one does not stop
        the run; a file given does).

    Raises
    ------
    DataError
        The ``excitation`` file given cannot be read.
    """
    sidecar = None if excitation is not None or method == "idim" else find_sidecar(log_path)
    if excitation is None and sidecar is None:
        return None, ()
    from smcid.sigcomp import load_excitation

    if excitation is not None:
        return load_excitation(excitation), ()
    try:
        signal = load_excitation(sidecar)
    except DataError as exc:
        return None, (f"Warning: ignoring the sidecar {sidecar}: {exc}",)
    return signal, (f"using the excitation sidecar {sidecar}",)
