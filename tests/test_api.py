"""The public Python API: every package's curated names resolve, lazily."""

import importlib
import subprocess
import sys

import pytest

PACKAGES = (
    "sigcomp",
    "identify",
    "identify.fleet",
    "smc_design",
    "smc_design.plant",
    "smc_design.design",
    "smc_design.control",
    "smc_design.evaluation",
    "smc_design.reporting",
    "smc_design.workflows",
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
        f"and not getattr(mod, '__file__', '').endswith('__init__.py')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
