"""Writing a validation to a folder: ``validation.json`` and its standard figures as PNG.

Shared by ``smcid validate`` and ``smcid demo`` so both leave the same files. Every figure is
rendered to memory first and every file is written atomically, so an error part-way leaves
no half-written file behind.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from smcid._common.atomic import write_bytes_atomic, write_text_atomic
from smcid._common.figures import figure_bytes
from smcid._common.jsonio import dumps_json

VALIDATION_FILE = "validation.json"


def write_validation_dir(
    report: Any,
    gains: Any,
    params: Any,
    out_dir: str | Path,
    *,
    progress: Callable[[int, int], None] | None = None,
    figures: bool = True,
) -> list[str]:
    """Write ``validation.json`` and the validation figures (PNG) into ``out_dir``.

    Parameters
    ----------
    report : ValidationReport
        The runs (with their simulations) of
        :func:`smcid.smc_design.evaluation._validation.validate`.
    gains : GainDesign
        The design validated (slopes, ε and dead zones for the phase-plane figures).
    params : ScaraParams
        Robot geometry (end-effector error figures).
    out_dir : path
        Folder, created if missing; existing files of the same names are replaced.
    progress : callable, optional
        ``progress(done, total)`` after each figure is rendered.
    figures : bool
        False writes ``validation.json`` alone (matplotlib is then not even imported).

    Returns
    -------
    list of str
        The names of the files written, ``validation.json`` first.
    """
    out = Path(out_dir)
    text = dumps_json(report.to_dict())
    images = {}
    makers = {}
    if figures:
        from smcid.smc_design.reporting._plots import validation_figure_makers

        makers = validation_figure_makers(report, gains, params)
    for stem, make in makers.items():  # one figure in memory at a time
        images[f"{stem}.png"] = figure_bytes(make().figure)
        if progress is not None:
            progress(len(images), len(makers))
    for name, data in images.items():
        write_bytes_atomic(out / name, data)
    write_text_atomic(out / VALIDATION_FILE, text)
    return [VALIDATION_FILE, *images]


def write_plant_validation_dir(
    report: Any, gains: Any, out_dir: str | Path, *, figures: bool = True
) -> list[str]:
    """Write ``validation.json`` and the figures of a validation on a described plant.

    Parameters
    ----------
    report : PlantValidationReport
        From :func:`smcid.smc_design.evaluation._axis_validation.validate_plant`.
    gains : GainDesign
        The design validated.
    out_dir : path
        Folder, created if missing; files of the same names are replaced.
    figures : bool
        False writes ``validation.json`` alone.

    Returns
    -------
    list of str
        The names of the files written, ``validation.json`` first.
    """
    out = Path(out_dir)
    text = dumps_json(report.to_dict())
    images = {}
    if figures:
        from smcid.smc_design.reporting._plant_plots import plant_validation_figures

        images = {
            f"{stem}.png": figure_bytes(handle.figure)
            for stem, handle in plant_validation_figures(report, gains).items()
        }
    for name, data in images.items():
        write_bytes_atomic(out / name, data)
    write_text_atomic(out / VALIDATION_FILE, text)
    return [VALIDATION_FILE, *images]
