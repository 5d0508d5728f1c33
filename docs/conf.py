"""Sphinx configuration of smcid's documentation site (``make docs``)."""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import smcid

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

project = "smcid"
author = "the smcid developers"
copyright = "2026, the smcid developers"
release = version = smcid.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_click",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md", "screenshots/README.md", "auto_examples/*.ipynb"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
# The method notes are plain GitHub markdown (read on the repository's pages too): the links
# between them name the .md files, which the site turns into its pages.
suppress_warnings = ["myst.xref_missing"]

autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "pydata_sphinx_theme"
html_title = "smcid"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_static_path: list[str] = []

# The gallery runs every example when the site is built (a failing example fails the build).
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
}
os.environ.setdefault("MPLBACKEND", "Agg")

#: The public namespaces; each gets an API page listing its ``__all__``.
NAMESPACES = (
    ("smcid", "The verdict of a result and the errors"),
    ("smcid.sigcomp", "Test signals and signal compression"),
    ("smcid.identify", "Identification from logs"),
    ("smcid.identify.fleet", "Fleets of robots"),
    ("smcid.smc_design.plant", "Plants and simulators"),
    ("smcid.smc_design.design", "Gain design (Eq. 15)"),
    ("smcid.smc_design.control", "Control laws and the C export"),
    ("smcid.smc_design.evaluation", "Validation"),
    ("smcid.smc_design.reporting", "Reports and figures"),
    ("smcid.smc_design.workflows", "Experiments and the demo"),
)


def _write_api_pages() -> None:
    """docs/api/<namespace>.rst: an autosummary of every name the namespace exports, so that
    the reference cannot miss one (the pages are generated, not committed)."""
    folder = HERE / "api"
    folder.mkdir(exist_ok=True)
    index = [
        "API reference",
        "=============",
        "",
        "Each namespace loads its names on first use; the names below are the whole public API.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
    ]
    for name, title in NAMESPACES:
        module = importlib.import_module(name)
        index.append(f"   {name}")
        heading = f"``{name}``: {title}"
        lines = [heading, "=" * len(heading), "", f".. automodule:: {name}", "   :no-members:", ""]
        lines += [
            f".. currentmodule:: {name}",
            "",
            ".. autosummary::",
            "   :toctree: generated",
            "",
        ]
        lines += [
            f"   {export}" for export in sorted(module.__all__) if not _is_namespace(module, export)
        ]
        _write_if_changed(folder / f"{name}.rst", "\n".join(lines) + "\n")
    _write_if_changed(folder / "index.rst", "\n".join(index) + "\n")


def _is_namespace(module: object, name: str) -> bool:
    return type(getattr(module, name)).__name__ == "module"


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


# Written when the configuration is read, before Sphinx looks for its source files.
_write_api_pages()
