"""smcid's JSON files: one validated reader and one canonical writer for every schema.

Reading is in two steps. :func:`read_json` turns a file into Python objects, so that any
unreadable content (not UTF-8, invalid JSON, nested too deeply, an integer too long to parse)
is a one-line :class:`~smcid._common.errors.DataError` naming the file. :class:`Fields` then
reads one JSON object key by key, checking type and range as it goes, and every message names
where the value sits (file, axis, key) and echoes it. :func:`read_document` and
:func:`read_axes` are the skeleton every smcid file shares: a top-level object with a
``schema``, and a non-empty ``axes`` list of objects with unique non-empty names.

Writing goes through :func:`dumps_json`: two-space indent, keys in insertion order, no NaN or
infinity (they are not JSON), a final newline. Same object, same bytes. :func:`save_json`
writes that text to a file atomically, the ``save_*`` function of every schema.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from smcid._common.atomic import write_text_atomic
from smcid._common.errors import DataError
from smcid._common.inputs import read_input_bytes

T = TypeVar("T")

#: Largest JSON file smcid reads, bytes: its own files are kilobytes; this refuses a device or
#: a huge file before it is read into memory.
MAX_JSON_BYTES = 64 * 1024 * 1024


def dumps_json(obj: Any) -> str:
    """The canonical text of a JSON document: 2-space indent, finite numbers, final newline.

    Raises
    ------
    ValueError
        ``obj`` holds NaN or an infinity (a bug: results are made JSON-safe before this).
    """
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


def save_json(obj: Any, path: str | os.PathLike[str]) -> None:
    """Write ``obj``'s canonical text (:func:`dumps_json`) to ``path`` atomically.

    Parameters
    ----------
    obj : object
        A JSON-safe document (a result's ``to_dict()``).
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. Inside an output transaction (the
        command line's) the file is staged with the command's other outputs.
    """
    write_text_atomic(path, dumps_json(obj))


def read_json(path: str | Path, *, max_bytes: int = MAX_JSON_BYTES) -> Any:
    """Parse a JSON file, turning every way its content can be unreadable into a DataError.

    Parameters
    ----------
    path : str or path
        The file.
    max_bytes : int
        Largest accepted size, bytes; a larger file (or a stream that does not end) is refused
        before it is read whole.

    Raises
    ------
    DataError
        Too large (see :func:`smcid._common.inputs.open_input`), bytes that are not UTF-8,
        invalid JSON, an integer too long to parse, or nesting too deep for the parser; the
        message names the file.
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    raw = read_input_bytes(path, max_bytes=max_bytes, what="smcid JSON file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise DataError(f"{path}: not valid JSON (nested too deeply)") from None
    except ValueError as exc:
        # e.g. an integer literal longer than Python's int-conversion limit
        raise DataError(f"{path}: not valid JSON ({' '.join(str(exc).split())})") from None


def finite_float(value: Any) -> float | None:
    """``value`` as a float if it is a JSON number (not a bool) with a finite value, else None.

    Integers too large for a float (``1e400`` written out in digits) count as not finite.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        out = float(value)
    except OverflowError:
        return None
    return out if math.isfinite(out) else None


def short_repr(value: Any, width: int = 40) -> str:
    """``repr(value)`` cut to ``width`` characters, for error messages (huge ints, long text)."""
    text = repr(value)
    return text if len(text) <= width else f"{text[: width - 3]}..."


@dataclass(frozen=True)
class Bound:
    """A range rule for :meth:`Fields.number`: ``test(value)`` must hold; ``rule`` says it."""

    test: Callable[[float], bool]
    rule: str


POSITIVE = Bound(lambda v: v > 0, "> 0")
NONNEGATIVE = Bound(lambda v: v >= 0, ">= 0")
NONZERO = Bound(lambda v: v != 0, "nonzero")

_REQUIRED: Any = object()


class Fields:
    """One JSON object, read key by key with checks; errors name ``where`` and the key.

    Parameters
    ----------
    data : object
        The parsed JSON value that must be an object.
    where : str
        Its location for messages, e.g. ``"gains.json: axis 'axis1'"``.

    Raises
    ------
    DataError
        ``data`` is not an object.
    """

    def __init__(self, data: Any, where: str):
        if not isinstance(data, dict):
            raise DataError(f"{where} must be an object, got {type(data).__name__}")
        self.data: dict[str, Any] = data
        self.where = where

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def fail(self, key: str, value: Any, rule: str) -> DataError:
        """The error for ``key=value`` breaking ``rule`` (to raise)."""
        return DataError(f"{self.where}: {key}={short_repr(value)} must be {rule}")

    def require(self, ok: bool, key: str, value: Any, rule: str) -> None:
        """Raise :meth:`fail` unless ``ok``."""
        if not ok:
            raise self.fail(key, value, rule)

    def missing(self, *keys: str) -> None:
        """DataError naming every one of ``keys`` that is absent."""
        absent = [key for key in keys if key not in self.data]
        if absent:
            raise DataError(f"{self.where} is missing key(s) {', '.join(absent)}")

    def _get(self, key: str, default: Any) -> Any:
        if key in self.data:
            return self.data[key]
        if default is _REQUIRED:
            self.missing(key)
        return default

    def number(
        self,
        key: str,
        bound: Bound | None = None,
        *,
        default: Any = _REQUIRED,
        nullable: bool = False,
    ) -> Any:
        """A finite number (float) within ``bound``; ``default`` when absent, None if null."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if value is None and nullable:
            return None
        number = finite_float(value)
        if number is None:
            raise self.fail(key, value, "a finite number" + (" or null" if nullable else ""))
        if bound is not None and not bound.test(number):
            raise self.fail(key, value, bound.rule)
        return number

    def integer(self, key: str, bound: Bound | None = None, *, default: Any = _REQUIRED) -> Any:
        """An integer (not a bool) within ``bound``; ``default`` when absent."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, value, "an integer")
        if bound is not None and not bound.test(value):
            raise self.fail(key, value, bound.rule)
        return value

    def string(
        self,
        key: str,
        *,
        choices: tuple[str, ...] | None = None,
        default: Any = _REQUIRED,
        nullable: bool = False,
    ) -> Any:
        """A non-empty string (one of ``choices`` when given); ``default`` when absent."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if value is None and nullable:
            return None
        if choices is not None:
            if value not in choices:
                raise self.fail(key, value, f"one of {', '.join(choices)}")
        elif not isinstance(value, str) or not value:
            raise self.fail(key, value, "a non-empty string" + (" or null" if nullable else ""))
        return value

    def strings(self, key: str, *, default: Any = _REQUIRED) -> Any:
        """A list of strings, as a tuple; ``default`` when absent."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(key, value, "a list of strings")
        return tuple(value)

    def obj(self, key: str, *, default: Any = _REQUIRED) -> Any:
        """A nested object as :class:`Fields` (``where`` extended by the key)."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, dict):
            raise self.fail(key, value, "an object")
        return Fields(value, f"{self.where}: {key}")

    def items(self, key: str) -> list[Any]:
        """A non-empty list."""
        value = self._get(key, _REQUIRED)
        if not isinstance(value, list) or not value:
            raise self.fail(key, value, "a non-empty list")
        return value


def read_document(data: Any, *, schema: str, source: str) -> Fields:
    """The top level of an smcid file: an object whose ``schema`` is ``schema``.

    Parameters
    ----------
    data : object
        Parsed JSON (from :func:`read_json`).
    schema : str
        The expected ``"schema"`` value, e.g. ``"smcid.model/1"``.
    source : str
        The file's name for messages.
    """
    if not isinstance(data, dict):
        raise DataError(f"{source}: top level must be an object, got {type(data).__name__}")
    doc = Fields(data, source)
    found = data.get("schema")
    if found != schema:
        raise DataError(f"{source}: schema={short_repr(found)} must be {schema!r}")
    return doc


def read_axes(doc: Fields, parse_axis: Callable[[Fields], T]) -> tuple[T, ...]:
    """Parse ``doc["axes"]``: a non-empty list of objects with unique non-empty ``name``.

    ``parse_axis`` receives each entry as :class:`Fields` whose ``where`` names the axis
    (``"<source>: axis 'axis1'"``) and returns the parsed axis.
    """
    entries = doc.items("axes")
    parsed: list[T] = []
    names: list[str] = []
    for index, entry in enumerate(entries):
        fields = Fields(entry, f"{doc.where}: axes[{index}]")
        name = fields.data.get("name")
        if not isinstance(name, str) or not name:
            raise fields.fail("name", name, "a non-empty string")
        fields.where = f"{doc.where}: axis {name!r}"
        names.append(name)
        parsed.append(parse_axis(fields))
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise DataError(f"{doc.where}: duplicate axis name(s) {', '.join(duplicates)}")
    return tuple(parsed)
