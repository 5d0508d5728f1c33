"""Lazily imported public namespaces (as scipy's): a package lists its API, modules load on use.

A package's ``__init__`` declares which name comes from which of its modules and calls
:func:`lazy_namespace`; ``import identify`` then costs nothing, ``identify.read_log`` imports
``smcid.identify._logs`` on first access, and ``dir(identify)`` shows the API. So ``smcid --help``
stays fast however large the API grows.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_namespace(
    package: str, exports: Mapping[str, str], submodules: tuple[str, ...] = ()
) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for a package's curated API.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping
        Public name -> the module (relative to ``package``, e.g. ``"logs"`` or
        ``"plant.scara"``) that defines it.
    submodules : tuple of str
        Subpackages or modules offered as attributes themselves (``smcid.smc_design.plant``).

    Examples
    --------
    In ``identify/__init__.py``::

        __all__, __getattr__, __dir__ = lazy_namespace(__name__, {"read_log": "logs"})
    """
    names = sorted({*exports, *submodules})

    def __getattr__(name: str) -> Any:
        if name in submodules:
            return importlib.import_module(f"{package}.{name}")
        module_name = exports.get(name)
        if module_name is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module_name}"), name)

    def __dir__() -> list[str]:
        return list(names)

    return names, __getattr__, __dir__
