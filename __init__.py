"""smcid: system identification and sliding-mode gain design for robot axes.

The subpackages are the API: :mod:`smcid.sigcomp` (test signals and Aoshima's signal
compression), :mod:`smcid.identify` (logs to a per-axis model with error bars),
:mod:`smcid.smc_design` (plants, the existence-condition gain design, validation and reports);
:mod:`smcid.cli` is the ``smcid`` command. Each loads on first use. Every result that can fail
a quality check gives a :class:`Verdict` (``result.verdict()``,
:func:`smcid.identify.quality_verdict`): its failures, each with its figure and threshold, and
the exit code the command line ends with. Every error smcid raises on purpose is a
:class:`SmcidError`; bad data or options a :class:`DataError` naming the file, key or value.
"""

from importlib.metadata import PackageNotFoundError, version

from smcid._common.lazy import lazy_namespace

try:
    __version__ = version("smcid")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "Verdict": "_common.verdict",
        "SmcidError": "_common.errors",
        "DataError": "_common.errors",
        "InsufficientExcitationError": "_common.errors",
        "DesignInfeasibleError": "_common.errors",
        "SimulationError": "_common.errors",
    },
    submodules=("sigcomp", "identify", "smc_design", "cli"),
)
