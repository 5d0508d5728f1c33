"""control: the control laws, and the designed law as C for a DSP.

The sliding-mode law (:class:`SlidingModeController`, variants ``smc`` (the boundary layer
with its load estimate; the continuous dead zone for older gains), ``smc-deadzone``,
``smc-plain``; :func:`claimed_band`, the band each claims the discrete condition outside
of), the baselines (:class:`PDController`, :class:`ComputedTorqueController`),
:func:`make_controller` by name, and the C99 export
(:func:`export_c`, :func:`generate_c`, :func:`compile_controller` for testing it). For a
described plant, baselines tuned from the model (:class:`ModelPD`, :class:`ModelComputedTorque`);
for a design of some robot axes, :class:`HeldAxesController` holds the others.
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "SlidingModeController": "_smc",
    "claimed_band": "_smc",
    "PDGains": "_baselines",
    "PDController": "_baselines",
    "paper_pd_gains": "_baselines",
    "ComputedTorqueController": "_baselines",
    "make_controller": "_factory",
    "CONTROLLER_NAMES": "_factory",
    "CExport": "_export_c",
    "export_c": "_export_c",
    "generate_c": "_export_c",
    "compile_controller": "_export_c",
    "CompiledController": "_export_c",
    "ModelPD": "_axis_baselines",
    "ModelComputedTorque": "_axis_baselines",
    "make_axis_controller": "_axis_baselines",
    "HeldAxesController": "_held",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
