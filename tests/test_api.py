"""The public Python API: every package's curated names resolve, lazily."""

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGES = (
    "smcid",
    "smcid.sigcomp",
    "smcid.identify",
    "smcid.identify.fleet",
    "smcid.smc_design",
    "smcid.smc_design.plant",
    "smcid.smc_design.design",
    "smcid.smc_design.control",
    "smcid.smc_design.evaluation",
    "smcid.smc_design.reporting",
    "smcid.smc_design.workflows",
)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_resolves_and_dir_lists_them(package):
    module = importlib.import_module(package)
    assert module.__all__, package
    assert sorted(dir(module)) == sorted(module.__all__)
    for name in module.__all__:
        assert getattr(module, name) is not None, f"{package}.{name}"
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


@pytest.mark.parametrize("package", PACKAGES)
def test_importing_a_package_loads_none_of_its_modules(package):
    # Only package __init__ files (namespaces) may load; no module with code behind the API.
    code = (
        f"import sys, {package}; "
        f"print(sorted(m for m, mod in sys.modules.items() if m.startswith('{package}.') "
        f"and not m.startswith('smcid._common.') "
        f"and not getattr(mod, '__file__', '').endswith('__init__.py')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("package", PACKAGES)
def test_every_exported_name_is_the_same_object_on_every_access(package):
    # A name equal to a submodule's would be the function first and the module once loaded.
    code = (
        f"import importlib; m = importlib.import_module({package!r}); "
        "bad = [n for n in m.__all__ if getattr(m, n) is not getattr(m, n)]; "
        "print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("package", PACKAGES)
def test_no_module_of_a_package_is_public_beside_its_curated_names(package):
    folder = Path(importlib.import_module(package).__file__).parent
    public = sorted(
        p.stem for p in folder.glob("*.py") if not p.stem.startswith("_") and p.stem != "cli"
    )
    assert public == []
