"""The ``smcid`` command line: a thin click layer over sigcomp, identify and smc_design.

Results go to stdout as JSON (or to ``-o FILE``), progress and warnings to stderr.
Exit codes: 0 ok, 1 data/identification/design error, 2 usage error, 3 quality check failed.
Files are written atomically, so an error never leaves partial output.

This module holds the ``smcid`` group and registers the commands; each command's options and
body live in the private package ``smcid._cli``, one module per command family.
"""

from __future__ import annotations

import click

from smcid._cli._design import design
from smcid._cli._excite import excite
from smcid._cli._fleet import fleet
from smcid._cli._identify import bode, compare, identify, merge
from smcid._cli._plant import demo, plant
from smcid._cli._validate import export_c_command, sweep, validate
from smcid._clikit import SmcidGroup
from smcid._common.memory import prefer_small_pages


@click.group(cls=SmcidGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="smcid")
def main() -> None:
    """smcid: identify robot axes and design sliding-mode switching gains."""
    # Before any command imports numpy (smcid._common.memory says why).
    prefer_small_pages()


for _command in (
    bode,
    compare,
    demo,
    design,
    excite,
    export_c_command,
    fleet,
    identify,
    merge,
    plant,
    sweep,
    validate,
):
    main.add_command(_command)


if __name__ == "__main__":
    main()
