"""compare.json (smcid.identify.load_compare, save_compare): the round trip and its refusals."""

import json
from types import SimpleNamespace

import pytest

from smcid._common.errors import DataError
from smcid.identify import CompareResult, compare_from_dict, load_compare, save_compare


def _document(*names, white=True):
    def axis(name):
        return {
            "name": name,
            "force_fit_percent": 97.2,
            "simulation_fit_percent": None,
            "residual": {
                "white": white,
                "autocorrelation_outside_99": 0.0,
                "input_crosscorrelation_outside_99": 0.05,
            },
        }

    return {"schema": "smcid.compare/1", "axes": [axis(n) for n in names or ("axis1",)]}


class _Comparison:
    """What save_compare needs of a comparison: its compare.json document."""

    def __init__(self, document):
        self.document = document

    def to_dict(self):
        return self.document


def test_a_saved_comparison_loads_back_with_its_residual_test(tmp_path):
    path = tmp_path / "compare.json"
    save_compare(_Comparison(_document("axis1", "axis2", white=False)), path)
    assert json.loads(path.read_text(encoding="utf-8")) == _document("axis1", "axis2", white=False)
    result = load_compare(path)
    assert isinstance(result, CompareResult)
    assert [(a.name, a.force_fit_percent, a.white) for a in result.axes] == [
        ("axis1", 97.2, False),
        ("axis2", 97.2, False),
    ]
    assert result == compare_from_dict(_document("axis1", "axis2", white=False))


def test_an_axis_the_model_lacks_is_refused_naming_the_file_and_the_axes(tmp_path):
    path = tmp_path / "compare.json"
    save_compare(_Comparison(_document("axis1", "axis9")), path)
    model = SimpleNamespace(names=("axis1", "axis2"))
    assert load_compare(path, model=SimpleNamespace(names=("axis9", "axis1"))).axes
    with pytest.raises(DataError) as info:
        load_compare(path, model=model)
    assert str(info.value) == f"{path}: axis 'axis9' is not in the model (axes axis1, axis2)"


def test_another_schema_names_the_file(tmp_path):
    path = tmp_path / "compare.json"
    path.write_text(json.dumps({"schema": "smcid.compare/2", "axes": []}), encoding="utf-8")
    with pytest.raises(DataError, match=r"compare\.json.*schema='smcid\.compare/2'"):
        load_compare(path)
