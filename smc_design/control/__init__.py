"""control: the control laws, and the designed law as C for a DSP.

The paper's sliding-mode law (:class:`SlidingModeController`, variants ``smc``,
``smc-deadzone``, ``smc-plain``), the baselines (:class:`PDController`,
:class:`ComputedTorqueController`), :func:`make_controller` by name, and the C99 export
(:func:`export_c`, :func:`generate_c`, :func:`compile_controller` for testing it).
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "SlidingModeController": "smc",
    "PDGains": "baselines",
    "PDController": "baselines",
    "paper_pd_gains": "baselines",
    "ComputedTorqueController": "baselines",
    "make_controller": "factory",
    "CONTROLLER_NAMES": "factory",
    "CExport": "export_c",
    "export_c": "export_c",
    "generate_c": "export_c",
    "compile_controller": "export_c",
    "CompiledController": "export_c",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
