"""compare.json (schema ``smcid.compare/1``): what a report reads of ``smcid compare``'s result.

:func:`compare_models` (:mod:`smcid.identify._compare`) writes the file through
:func:`save_compare`; :func:`load_compare` reads back its residual test per axis, the force
and simulation fits and whether the residual is white, as a :class:`CompareResult`
(:func:`compare_from_dict` from a parsed document).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import Fields, read_axes, read_document, read_json, save_json

SCHEMA = "smcid.compare/1"


@dataclass(frozen=True)
class AxisCompare:
    """One axis of ``smcid compare``'s result (fits in %, correlation shares as fractions)."""

    name: str
    force_fit_percent: float
    simulation_fit_percent: float | None
    simulation_note: str
    autocorrelation_outside_99: float
    input_crosscorrelation_outside_99: float
    white: bool


@dataclass(frozen=True)
class CompareResult:
    """The residual test of ``smcid compare`` (compare.json).

    Attributes
    ----------
    axes : tuple of AxisCompare
        Per axis, the force and simulation fits (%) and the residual test.
    """

    axes: tuple[AxisCompare, ...]

    def axis(self, name: str) -> AxisCompare | None:
        """The entry of axis ``name``, None if the comparison did not cover it."""
        return next((a for a in self.axes if a.name == name), None)


def compare_from_dict(data: Any, *, source: str = "compare.json") -> CompareResult:
    """Validate a parsed compare.json (schema ``smcid.compare/1``) into a CompareResult.

    Parameters
    ----------
    data : dict
        Parsed compare.json.
    source : str
        Name used in error messages (the file path).

    Returns
    -------
    CompareResult
        Per axis, the force and simulation fits (%) and the residual test (the share of lags
        outside the 99 % bands, and whether the residual is white).

    Raises
    ------
    DataError
        Wrong schema, a missing key or a value of the wrong type; the message names the file,
        the axis and the key.

    Examples
    --------
    >>> from smcid.identify import compare_from_dict
    >>> result = compare_from_dict({"schema": "smcid.compare/1", "axes": [
    ...     {"name": "axis1", "force_fit_percent": 97.2, "simulation_fit_percent": None,
    ...      "residual": {"white": True, "autocorrelation_outside_99": 0.0,
    ...                   "input_crosscorrelation_outside_99": 0.05}}]})
    >>> [(a.name, a.force_fit_percent, a.white) for a in result.axes]
    [('axis1', 97.2, True)]
    """
    doc = read_document(data, schema=SCHEMA, source=source)

    def parse(axis: Fields) -> AxisCompare:
        residual = axis.obj("residual")
        white = residual.data.get("white")
        residual.require(isinstance(white, bool), "white", white, "true or false")
        return AxisCompare(
            name=axis.data["name"],
            force_fit_percent=axis.number("force_fit_percent"),
            simulation_fit_percent=axis.number("simulation_fit_percent", nullable=True),
            simulation_note=str(axis.data.get("simulation_note") or ""),
            autocorrelation_outside_99=residual.number("autocorrelation_outside_99"),
            input_crosscorrelation_outside_99=residual.number("input_crosscorrelation_outside_99"),
            white=white,
        )

    return CompareResult(read_axes(doc, parse))


def load_compare(path: str | os.PathLike[str], *, model: Any = None) -> CompareResult:
    """Read and validate a compare.json file (:func:`compare_from_dict`).

    Parameters
    ----------
    path : str or os.PathLike
        The compare.json file ``smcid compare -o`` wrote.
    model : IdentifiedModel, optional
        The model the comparison is shown with: every compared axis must be one of its axes.

    Returns
    -------
    CompareResult
        Per axis, the force and simulation fits (%) and the residual test.

    Raises
    ------
    DataError
        Unreadable JSON, wrong schema, a missing key or a value of the wrong type, or an axis
        ``model`` does not have; the message names the file (and the axis and key).
    OSError
        The file cannot be opened.
    """
    source = os.fspath(path)
    result = compare_from_dict(read_json(Path(source)), source=source)
    if model is not None:
        unknown = [a.name for a in result.axes if a.name not in model.names]
        if unknown:
            raise DataError(
                f"{source}: axis {unknown[0]!r} is not in the model (axes {', '.join(model.names)})"
            )
    return result


def save_compare(comparison: Any, path: str | os.PathLike[str]) -> None:
    """Write a comparison (:func:`compare_models`, :func:`compare_logs`) as compare.json.

    Parameters
    ----------
    comparison : ModelComparison or Comparison
        The result; its ``to_dict()`` is the document (schema ``smcid.compare/1``).
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. :func:`load_compare` reads it back.
    """
    save_json(comparison.to_dict(), path)
