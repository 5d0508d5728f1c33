"""The files of a test signal: ``signal.csv``, its ``signal.json`` sidecar and their summary.

``smcid excite`` writes what :func:`excitation_files` returns (docs/protocol.md for the
reciprocating protocol, docs/formats.md for ``signal.json``); the summary is the JSON it prints.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from smcid._common.errors import DataError

from ._protocol import ReciprocatingProtocol, protocol_to_csv, protocol_to_json
from ._resolution import ResolutionChoice
from ._signals import ExcitationSignal, signal_to_csv, signal_to_json


@dataclasses.dataclass(frozen=True)
class ExcitationFiles:
    """The text of a test signal's two files and what they hold.

    Attributes
    ----------
    csv_text : str
        ``signal.csv``: ``time_s,u`` (a reciprocating protocol adds ``q_ref``).
    json_text : str
        ``signal.json``, the sidecar ``smcid identify`` finds the periods with.
    summary : dict
        The signal's figures (:func:`signal_summary` or :func:`protocol_summary`).
    """

    csv_text: str
    json_text: str
    summary: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The summary, a copy (the texts are the files themselves)."""
        return dict(self.summary)


def signal_summary(
    signal: ExcitationSignal, resolution: ResolutionChoice | None = None
) -> dict[str, Any]:
    """The figures of a plain test signal, as ``smcid excite`` prints them.

    Parameters
    ----------
    signal : ExcitationSignal
        An OATSP or log sweep (:func:`oatsp`, :func:`log_sweep`).
    resolution : ResolutionChoice, optional
        The period choice that sized it (:func:`resolving_length`), recorded as ``resolution``.

    Returns
    -------
    dict
        ``kind``, ``n_samples``, ``stretch``, ``periods``, ``warmup``, ``total_samples``,
        ``duration_s`` (s), ``u_min`` and ``u_max`` (input units: the period's extremes, bias
        included), ``energy_per_period`` and, when given, ``resolution``.

    Examples
    --------
    >>> from smcid import sigcomp
    >>> summary = sigcomp.signal_summary(sigcomp.oatsp(1024, periods=2))
    >>> summary["total_samples"], summary["duration_s"]
    (3072, 3.072)
    """
    summary = {
        "kind": signal.kind,
        "n_samples": signal.n_samples,
        "stretch": signal.stretch,
        "periods": signal.periods,
        "warmup": signal.warmup,
        "total_samples": signal.total_samples,
        "duration_s": signal.total_samples / signal.fs_hz,
        "u_min": float(signal.period.min()),
        "u_max": float(signal.period.max()),
        "energy_per_period": signal.energy_per_period,
    }
    return _with_resolution(summary, resolution)


def protocol_summary(
    protocol: ReciprocatingProtocol, resolution: ResolutionChoice | None = None
) -> dict[str, Any]:
    """The figures of a reciprocating protocol, as ``smcid excite --protocol reciprocating``
    prints them.

    Parameters
    ----------
    protocol : ReciprocatingProtocol
        The protocol (:func:`reciprocating`).
    resolution : ResolutionChoice, optional
        The period choice that sized its signal, recorded as ``resolution``.

    Returns
    -------
    dict
        ``protocol`` (``"reciprocating"``), the signal's ``kind``, ``n_samples`` and
        ``stretch``, the protocol's ``periods``, ``periods_per_stroke``, ``strokes``,
        ``stroke`` and ``speed`` (rad, rad/s or m, m/s: ``position_unit``), ``encoder_step``,
        ``ramp_s`` and ``settle_s`` (s), ``peak_acceleration``, ``total_samples``,
        ``duration_s`` (s), ``u_min`` and ``u_max`` (input units), ``start`` and the range
        ``q_ref_min`` to ``q_ref_max`` the reference stays in (the strokes' offsets included)
        and, when given, ``resolution``.

    Examples
    --------
    >>> from smcid import sigcomp
    >>> protocol = sigcomp.reciprocating(0.5, 0.25, n_samples=512, periods=16, start=0.1)
    >>> summary = sigcomp.protocol_summary(protocol)
    >>> summary["strokes"], summary["periods_per_stroke"], summary["q_ref_min"]
    (8, 2, 0.1)
    """
    signal = protocol.signal
    summary = {
        "protocol": "reciprocating",
        "kind": signal.kind,
        "n_samples": signal.n_samples,
        "stretch": signal.stretch,
        "periods": protocol.periods,
        "periods_per_stroke": protocol.periods_per_stroke,
        "strokes": protocol.strokes,
        "stroke": protocol.stroke,
        "speed": protocol.speed,
        "position_unit": protocol.position_unit,
        "encoder_step": protocol.encoder_step,
        "ramp_s": protocol.ramp_s,
        "settle_s": protocol.settle_s,
        "peak_acceleration": protocol.peak_acceleration,
        "total_samples": protocol.total_samples,
        "duration_s": protocol.duration_s,
        "u_min": float(signal.period.min()),
        "u_max": float(signal.period.max()),
        "start": protocol.start,
        "q_ref_min": protocol.start,
        "q_ref_max": protocol.start + protocol.stroke + float(protocol.stroke_offsets.max()),
    }
    return _with_resolution(summary, resolution)


def excitation_files(
    excitation: ExcitationSignal | ReciprocatingProtocol,
    resolution: ResolutionChoice | None = None,
) -> ExcitationFiles:
    """``signal.csv``, ``signal.json`` and the summary of a test signal or protocol.

    Parameters
    ----------
    excitation : ExcitationSignal or ReciprocatingProtocol
        A plain test signal (columns ``time_s,u``) or a reciprocating protocol (``time_s,u,
        q_ref``).
    resolution : ResolutionChoice, optional
        The period choice that sized it, recorded in the summary.

    Returns
    -------
    ExcitationFiles
        The two files' text and the summary.

    Raises
    ------
    DataError
        ``excitation`` is neither kind.

    Examples
    --------
    >>> from smcid import sigcomp
    >>> files = sigcomp.excitation_files(sigcomp.oatsp(256, periods=1, warmup=0))
    >>> files.csv_text.splitlines()[0], files.summary["total_samples"]
    ('time_s,u', 256)
    """
    if isinstance(excitation, ReciprocatingProtocol):
        return ExcitationFiles(
            protocol_to_csv(excitation),
            protocol_to_json(excitation),
            protocol_summary(excitation, resolution),
        )
    if isinstance(excitation, ExcitationSignal):
        return ExcitationFiles(
            signal_to_csv(excitation),
            signal_to_json(excitation),
            signal_summary(excitation, resolution),
        )
    raise DataError(
        f"excitation_files takes an ExcitationSignal or a ReciprocatingProtocol, not "
        f"{type(excitation).__name__}"
    )


def _with_resolution(
    summary: dict[str, Any], resolution: ResolutionChoice | None
) -> dict[str, Any]:
    if resolution is not None:
        summary["resolution"] = resolution.to_dict()
    return summary
