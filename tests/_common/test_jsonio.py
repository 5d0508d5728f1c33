"""The shared JSON reader (Fields, read_document, read_axes) and the canonical writer."""

import json

import pytest

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    POSITIVE,
    Fields,
    dumps_json,
    read_axes,
    read_document,
    read_json,
)


def test_dumps_json_is_canonical_and_refuses_nan():
    assert dumps_json({"b": 1, "a": [1.5]}) == '{\n  "b": 1,\n  "a": [\n    1.5\n  ]\n}\n'
    with pytest.raises(ValueError):
        dumps_json({"x": float("nan")})


def test_read_json_refuses_a_file_above_the_size_limit(tmp_path):
    path = tmp_path / "big.json"
    path.write_text(json.dumps({"x": "y" * 100}), encoding="utf-8")
    with pytest.raises(DataError, match=r"big.json: 1\d\d bytes, more than the 50 bytes"):
        read_json(path, max_bytes=50)
    assert read_json(path)["x"] == "y" * 100


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("1", "k='1' must be a finite number"),
        (True, "k=True must be a finite number"),
        (10**400, "must be a finite number"),
        (-1.0, "k=-1.0 must be > 0"),
    ],
)
def test_number_names_where_key_and_value(value, message):
    fields = Fields({"k": value}, "m.json: axis 'a'")
    with pytest.raises(DataError, match=r"^m.json: axis 'a': k=.* " + message.split(" ", 1)[1]):
        fields.number("k", POSITIVE)


def test_number_defaults_and_nulls():
    fields = Fields({"x": None, "y": 0.0}, "f")
    assert fields.number("absent", default=2.5) == 2.5
    assert fields.number("x", nullable=True) is None
    assert fields.number("y", NONNEGATIVE) == 0.0
    with pytest.raises(DataError, match=r"f: x=None must be a finite number$"):
        fields.number("x")
    with pytest.raises(DataError, match=r"f is missing key\(s\) absent"):
        fields.number("absent")


def test_string_integer_strings_and_obj():
    fields = Fields({"s": "a", "n": 3, "flag": True, "w": ["x"], "o": {"v": 1}}, "f")
    assert fields.string("s", choices=("a", "b")) == "a"
    with pytest.raises(DataError, match=r"s='a' must be one of b, c"):
        fields.string("s", choices=("b", "c"))
    assert fields.integer("n") == 3
    with pytest.raises(DataError, match=r"flag=True must be an integer"):
        fields.integer("flag")
    assert fields.strings("w") == ("x",)
    with pytest.raises(DataError, match=r"n=3 must be a list of strings"):
        fields.strings("n")
    assert fields.obj("o").number("v") == 1.0
    with pytest.raises(DataError, match=r"f: o is missing key\(s\) absent"):
        fields.obj("o").missing("absent")


def test_read_document_checks_the_top_level_and_schema():
    with pytest.raises(DataError, match=r"x.json: top level must be an object, got list"):
        read_document([], schema="s/1", source="x.json")
    with pytest.raises(DataError, match=r"x.json: schema='s/2' must be 's/1'"):
        read_document({"schema": "s/2"}, schema="s/1", source="x.json")


def test_read_axes_names_each_axis_and_refuses_duplicates():
    doc = read_document(
        {"schema": "s/1", "axes": [{"name": "a", "v": 1}, {"name": "b", "v": "x"}]},
        schema="s/1",
        source="x.json",
    )
    with pytest.raises(DataError, match=r"x.json: axis 'b': v='x' must be a finite number"):
        read_axes(doc, lambda axis: axis.number("v"))
    twice = read_document(
        {"schema": "s/1", "axes": [{"name": "a"}, {"name": "a"}]}, schema="s/1", source="x.json"
    )
    with pytest.raises(DataError, match=r"duplicate axis name\(s\) a"):
        read_axes(twice, lambda axis: axis)
    nameless = read_document({"schema": "s/1", "axes": [{"v": 1}]}, schema="s/1", source="x")
    with pytest.raises(DataError, match=r"x: axes\[0\]: name=None must be a non-empty string"):
        read_axes(nameless, lambda axis: axis)
    empty = read_document({"schema": "s/1", "axes": []}, schema="s/1", source="x")
    with pytest.raises(DataError, match=r"axes=\[\] must be a non-empty list"):
        read_axes(empty, lambda axis: axis)
