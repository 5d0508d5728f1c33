"""sigcomp: test signals and Aoshima's signal compression (FFT -> inverse phase filter -> IFFT).

Signals: :func:`oatsp` (optimized Aoshima time-stretched pulse), :func:`log_sweep`
(synchronized log sweep), :class:`ExcitationSignal` with its ``signal.json`` sidecar
(:func:`signal_to_json`, :func:`load_signal`, :func:`signal_to_csv`). Protocols:
:func:`reciprocating` builds a :class:`ReciprocatingProtocol` (a position reference stroking
back and forth with the signal in its constant-velocity parts); :func:`load_excitation` reads
either kind of ``signal.json``; :func:`excitation_files` gives either kind's ``signal.csv``,
``signal.json`` and summary (:class:`ExcitationFiles`, what ``smcid excite`` writes). Measurement:
:func:`synchronous_average` of the steady periods, :func:`compress` to the circular impulse
and frequency response (:class:`CompressionResult`), :func:`compress_sweep` for log sweeps.
The method is in ``docs/method.md`` §2-§3. Names load on first use.
"""

from smcid._common.lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "ExcitationSignal": "_signals",
        "oatsp": "_signals",
        "log_sweep": "_signals",
        "load_signal": "_signals",
        "signal_to_json": "_signals",
        "signal_to_csv": "_signals",
        "ReciprocatingProtocol": "_protocol",
        "reciprocating": "_protocol",
        "load_excitation": "_protocol",
        "protocol_to_json": "_protocol",
        "protocol_to_csv": "_protocol",
        "DEFAULT_RAMP_S": "_protocol",
        "DEFAULT_SETTLE_S": "_protocol",
        "DEFAULT_PROTOCOL_PERIODS": "_protocol",
        "ExcitationFiles": "_files",
        "excitation_files": "_files",
        "signal_summary": "_files",
        "protocol_summary": "_files",
        "ResolutionChoice": "_resolution",
        "resolving_length": "_resolution",
        "RESOLUTION_DAMPING": "_resolution",
        "PeriodAverage": "_averaging",
        "synchronous_average": "_averaging",
        "CompressionResult": "_compress",
        "compress": "_compress",
        "SweepCompressionResult": "_sweep",
        "compress_sweep": "_sweep",
    },
)
