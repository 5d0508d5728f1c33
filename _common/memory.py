"""The process's memory policy: no transparent-huge-page hints where the kernel stalls on them.

numpy asks the kernel (``madvise(MADV_HUGEPAGE)``) to back every large array with 2 MB pages.
Where the kernel's huge-page defragmentation policy is ``madvise`` or ``defer+madvise`` (the
default of many distributions), a fault in such a region compacts memory synchronously when
no huge page is free, and on a long-running or virtual machine that stall can cost more than
the pages save: a first difference of millions of samples, and so an identification of a long
log, then spends most of its time in the kernel (docs/benchmarks.md has the figures measured
with and without the hint; numpy's issue tracker, issue 31590, describes the mechanism). numpy
reads its switch,
``NUMPY_MADVISE_HUGEPAGE``, once, when it is imported; the ``smcid`` command sets it to ``0``
before that, on such kernels, unless the user has set it (``NUMPY_MADVISE_HUGEPAGE=1`` keeps
the hint). Library users decide for their own process.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import MutableMapping
from pathlib import Path

#: The kernel's transparent-huge-page settings.
THP = Path("/sys/kernel/mm/transparent_hugepage")
#: Defragmentation policies under which a fault in a madvised region compacts synchronously.
STALLING_DEFRAG = ("madvise", "defer+madvise")
#: numpy's switch for its huge-page hint.
NUMPY_SWITCH = "NUMPY_MADVISE_HUGEPAGE"


def _selected(path: Path) -> str | None:
    """The bracketed (selected) value of a sysfs setting such as ``always [madvise] never``."""
    try:
        text = path.read_text()
    except OSError:
        return None
    match = re.search(r"\[([^\]]+)\]", text)
    return None if match is None else match.group(1)


def hugepage_hints_stall(thp: Path | None = None) -> bool:
    """True when the kernel backs madvised memory with huge pages and defragments
    synchronously to find them (``enabled`` not ``never``, ``defrag`` one of
    :data:`STALLING_DEFRAG`); False where it cannot tell (not Linux, no sysfs)."""
    folder = THP if thp is None else thp
    enabled = _selected(folder / "enabled")
    return enabled not in (None, "never") and _selected(folder / "defrag") in STALLING_DEFRAG


def prefer_small_pages(
    environ: MutableMapping[str, str] | None = None, thp: Path | None = None
) -> bool:
    """Turn numpy's huge-page hint off where it stalls; call before numpy is imported.

    Parameters
    ----------
    environ : mapping, optional
        The environment to set (default ``os.environ``, which child processes inherit).
    thp : Path, optional
        The sysfs folder of the huge-page settings (default :data:`THP`).

    Returns
    -------
    bool
        Whether it set ``NUMPY_MADVISE_HUGEPAGE=0``: not when the user set it, numpy is
        already imported (the switch would have no effect), or the kernel does not stall.
    """
    environ = os.environ if environ is None else environ
    if NUMPY_SWITCH in environ or "numpy" in sys.modules or not hugepage_hints_stall(thp):
        return False
    environ[NUMPY_SWITCH] = "0"
    return True
