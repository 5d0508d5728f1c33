"""Imports flow one way: _common <- sigcomp <- identify <- smc_design <- cli (all under smcid;
cli is cli.py, _clikit.py and the _cli/ package of the commands),
and inside smc_design: plant <- design <- control <- evaluation <- reporting <- workflows."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("_common", "sigcomp", "identify", "smc_design", "cli")
SMC_DESIGN_LAYERS = ("plant", "design", "control", "evaluation", "reporting", "workflows")


def _absolute_imports(path: Path) -> set[str]:
    """Module names ``path`` imports, as written (relative imports resolved, under smcid)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = ".".join(("smcid", *path.relative_to(ROOT).with_suffix("").parts[:-1]))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def _imports(path: Path) -> set[str]:
    """The smcid modules ``path`` imports, named from the repository root (``identify._idim``)."""
    return {n.removeprefix("smcid.") for n in _absolute_imports(path) if n.startswith("smcid.")}


def _sources(folder: str) -> list[Path]:
    # The command line is cli.py (the group), _clikit.py and the commands' package _cli/.
    if folder == "cli":
        return [ROOT / "cli.py", ROOT / "_clikit.py", *sorted((ROOT / "_cli").rglob("*.py"))]
    return sorted((ROOT / folder).rglob("*.py"))


@pytest.mark.parametrize("package", PACKAGES[:-1])
def test_packages_import_only_lower_layers(package):
    higher = set(PACKAGES[PACKAGES.index(package) + 1 :])
    offenders = {
        str(path.relative_to(ROOT)): sorted(n for n in _imports(path) if n.split(".")[0] in higher)
        for path in _sources(package)
    }
    assert {k: v for k, v in offenders.items() if v} == {}


@pytest.mark.parametrize("layer", SMC_DESIGN_LAYERS[:-1])
def test_smc_design_layers_import_only_lower_layers(layer):
    higher = set(SMC_DESIGN_LAYERS[SMC_DESIGN_LAYERS.index(layer) + 1 :])

    def is_higher(name: str) -> bool:
        parts = name.split(".")
        return len(parts) > 1 and parts[0] == "smc_design" and parts[1] in higher

    offenders = {
        str(path.relative_to(ROOT)): sorted(filter(is_higher, _imports(path)))
        for path in _sources(f"smc_design/{layer}")
    }
    assert {k: v for k, v in offenders.items() if v} == {}


def test_every_smc_design_module_lives_in_a_layer():
    loose = [p.name for p in (ROOT / "smc_design").glob("*.py") if p.name != "__init__.py"]
    folders = sorted(p.parent.name for p in (ROOT / "smc_design").glob("*/__init__.py"))
    assert loose == []
    assert folders == sorted(SMC_DESIGN_LAYERS)


def test_relative_and_absolute_imports_are_both_resolved():
    # The checks above must see an upward import written either way.
    probe = ROOT / "smc_design" / "plant" / "_simulate.py"
    names = _imports(probe)
    assert "smc_design.plant._scara" in names
    source = ROOT / "identify" / "_idim.py"
    assert "identify._filterbank" in _imports(source)  # written as "from ._filterbank import"


@pytest.mark.parametrize("package", PACKAGES)
def test_the_project_imports_itself_only_through_the_smcid_namespace(package):
    # A bare "import identify" would load a second copy of a module (or another distribution's).
    bare = {
        str(path.relative_to(ROOT)): sorted(
            n for n in _absolute_imports(path) if n.split(".")[0] in PACKAGES
        )
        for path in _sources(package)
    }
    assert {k: v for k, v in bare.items() if v} == {}
