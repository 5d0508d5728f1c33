"""Optional dependencies: a feature that needs one says which extra installs it.

The core (identify a CSV log, design, validate, report) needs numpy, scipy, python-control,
matplotlib, click, pandas and numba. Parquet and MATLAB v7.3 logs need ``smcid[formats]``
(pyarrow, h5py); a fleet run on Dask workers needs ``smcid[fleet]`` (dask.distributed).
"""

from __future__ import annotations

import importlib
from types import ModuleType

from smcid._common.errors import SmcidError

#: Extra -> the modules it installs.
EXTRAS = {"formats": ("pyarrow", "h5py"), "fleet": ("dask", "distributed")}


class MissingExtraError(SmcidError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def require(module: str, *, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming ``extra``.

    Parameters
    ----------
    module : str
        The module to import (``"pyarrow.parquet"``).
    extra : str
        The extra of the smcid distribution that installs it (a key of :data:`EXTRAS`).
    purpose : str
        What needs it, for the message (``"reading a Parquet log"``).

    Examples
    --------
    >>> require("json", extra="formats", purpose="a test").__name__
    'json'
    """
    if extra not in EXTRAS:
        raise ValueError(f"extra={extra!r} is not one of {', '.join(EXTRAS)}")
    try:
        return importlib.import_module(module)
    except ImportError:
        top = module.split(".")[0]
        raise MissingExtraError(
            f"{purpose} needs {top}, which is not installed: pip install 'smcid[{extra}]'"
        ) from None
