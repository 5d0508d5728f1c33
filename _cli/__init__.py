"""The commands of :mod:`smcid.cli`, one module per command family (private).

Each command parses its options, calls the public functions of sigcomp, identify and
smc_design, and renders their results; :mod:`smcid.cli` registers them on the ``smcid`` group.
"""
