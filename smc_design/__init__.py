"""smc_design: sliding-mode gain design, validation and reporting for robot axes.

One namespace over its layers (each also importable on its own, with its own curated API):
:mod:`smcid.smc_design.plant` (the built-in SCARA and its simulator),
:mod:`smcid.smc_design.design` (the Eq. 15 gain design), :mod:`smcid.smc_design.control` (the
laws and the C export), :mod:`smcid.smc_design.evaluation` (validation),
:mod:`smcid.smc_design.reporting` (figures and the report) and :mod:`smcid.smc_design.workflows`
(experiments and the demo). Names load on first use.
"""

from importlib import import_module

from smcid._common.lazy import lazy_namespace

LAYERS = ("plant", "design", "control", "evaluation", "reporting", "workflows")

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        name: f"{layer}.{module}"
        for layer in LAYERS
        for name, module in import_module(f"{__name__}.{layer}")._EXPORTS.items()
    },
    submodules=LAYERS,
)
