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

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "SlidingModeController": "smc",
    "claimed_band": "smc",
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
    "ModelPD": "axis_baselines",
    "ModelComputedTorque": "axis_baselines",
    "make_axis_controller": "axis_baselines",
    "HeldAxesController": "held",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
