"""Every ``Examples`` section of the package's docstrings runs, as doctests."""

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("_common", "sigcomp", "identify", "smc_design")


def _modules_with_examples() -> list[str]:
    names = []
    for top in PACKAGES:
        for path in sorted((ROOT / top).rglob("*.py")):
            if ">>> " in path.read_text(encoding="utf-8"):
                parts = path.relative_to(ROOT).with_suffix("").parts
                names.append(".".join(("smcid", *[p for p in parts if p != "__init__"])))
    return names


def test_some_docstrings_carry_examples():
    assert len(_modules_with_examples()) >= 2


@pytest.mark.parametrize("name", _modules_with_examples())
def test_the_examples_of_a_module_run(name):
    module = importlib.import_module(name)
    failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS, verbose=False)
    assert attempted > 0 and failed == 0, f"{failed} of {attempted} examples failed in {name}"
