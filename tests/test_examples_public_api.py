"""The gallery's examples (examples/plot_*.py) use smcid through its public names only: every
``from smcid... import`` names a public namespace and an exported name, and every attribute
taken from an imported smcid namespace is in its ``__all__``. (They run when the site builds:
``make docs``.)"""

import ast
import importlib
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("plot_*.py"))


def _submodule(name: str):
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def _private_uses(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    namespaces: dict[str, object] = {}  # local name -> imported smcid module
    problems = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("smcid"):
            if any(part.startswith("_") for part in node.module.split(".")):
                problems.append(f"line {node.lineno}: from {node.module}")
                continue
            module = importlib.import_module(node.module)
            for alias in node.names:
                sub = _submodule(f"{node.module}.{alias.name}")
                if sub is not None and not alias.name.startswith("_"):
                    namespaces[alias.asname or alias.name] = sub  # a public sub-namespace
                elif alias.name not in getattr(module, "__all__", ()):
                    problems.append(f"line {node.lineno}: {node.module}.{alias.name}")
        elif isinstance(node, ast.Import):
            problems += [f"line {node.lineno}: import {a.name}" for a in node.names
                         if a.name.startswith("smcid") and "_" in a.name]  # fmt: skip
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            module = namespaces.get(node.value.id)
            if module is not None and node.attr not in module.__all__:
                problems.append(f"line {node.lineno}: {node.value.id}.{node.attr}")
    return problems


def test_there_are_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_uses_public_names_only(path):
    assert _private_uses(path) == []


def test_the_check_sees_a_private_name(tmp_path):
    example = tmp_path / "plot_x.py"
    example.write_text(
        "from smcid import identify\n"
        "from smcid.identify._model import parameter_units\n"
        "identify.read_log\nidentify.parameter_units\n",
        encoding="utf-8",
    )
    assert _private_uses(example) == [
        "line 2: from smcid.identify._model",
        "line 4: identify.parameter_units",
    ]
