"""model.json round trip and validation (smcid.identify._model)."""

import dataclasses
import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._model import (
    AxisModel,
    IdentifiedModel,
    load_model,
    model_from_dict,
    parameter_units,
    save_model,
)
from smcid.identify._parameters import ParameterEstimate

PARAMETERS = ParameterEstimate(
    J=0.05, B=0.4, Fc=0.3, offset=-0.05, J_stderr=1e-4, B_stderr=2e-3, Fc_stderr=0.01,
    offset_stderr=0.005,
)  # fmt: skip


def _axis(name="axis1", parameters=PARAMETERS, **overrides):
    values = dict(
        name=name,
        method="idim",
        k=2.0,
        parameters=parameters,
        delay_s=0.0,
        fit_percent=97.5,
        fs_hz=1000.0,
        n_samples=4000,
        units=parameter_units(linear=False, input_unit="V", physical=True),
        warnings=("closed loop",),
        method_reason="no excitation given",
        diagnostics={"condition_number": 12.5, "edges": np.int64(3)},
    )
    values.update(overrides)
    return AxisModel(**values)


#: The model.json axis keys other programs read, in file order (the file contract).
CONTRACT_KEYS = [
    "name", "method", "k", "J", "J_stderr", "B", "B_stderr", "Fc", "Fc_stderr", "offset",
    "offset_stderr", "delay_s", "fit_percent", "fs_hz", "n_samples", "units", "warnings",
]  # fmt: skip


def test_to_dict_has_the_contract_keys_in_order():
    d = IdentifiedModel(axes=(_axis(),)).to_dict()
    assert d["schema"] == "smcid.model/1"
    assert list(d["axes"][0]) == [
        *CONTRACT_KEYS,
        "input_timing",
        "input_unit",
        "method_reason",
        "diagnostics",
    ]
    assert d["axes"][0]["J"] == 0.05 and d["axes"][0]["offset_stderr"] == 0.005
    assert d["axes"][0]["diagnostics"] == {"condition_number": 12.5, "edges": 3}
    assert list(_axis(method_reason=None, diagnostics=None).to_dict()) == [
        *CONTRACT_KEYS,
        "input_timing",
        "input_unit",
    ]
    assert d["axes"][0]["units"] == {"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"}
    json.dumps(d, allow_nan=False)


def test_round_trip_through_file(tmp_path):
    unknown = dataclasses.replace(PARAMETERS, J_stderr=None)
    model = IdentifiedModel(axes=(_axis(), _axis("axis3", parameters=unknown)))
    path = tmp_path / "model.json"
    path.write_text(json.dumps(model.to_dict()))
    loaded = load_model(path)
    assert loaded.to_dict() == model.to_dict()
    assert loaded.axis("axis3").J_stderr is None
    save_model(loaded, tmp_path / "saved.json")  # the canonical text: 2-space JSON, final newline
    saved = (tmp_path / "saved.json").read_text(encoding="utf-8")
    assert saved == json.dumps(model.to_dict(), indent=2) + "\n"
    assert load_model(tmp_path / "saved.json") == loaded


def test_transfer_function_is_velocity_response():
    ax = _axis()
    tf = ax.transfer_function()
    assert np.isclose(complex(tf(0)).real, ax.k / ax.B)
    w = 2 * np.pi * 3.0
    assert np.isclose(complex(tf(1j * w)), ax.frequency_response(3.0))
    assert np.isclose(ax.tau_s, ax.J / ax.B)


def test_unknown_axis_lists_known_names():
    with pytest.raises(DataError, match="known axes: axis1"):
        IdentifiedModel(axes=(_axis(),)).axis("axis9")


def test_per_unit_input_units():
    units = parameter_units(linear=True, input_unit="V", physical=False)
    assert units == {"J": "V*s^2/m", "B": "V*s/m", "Fc": "V", "offset": "V"}


def _good_dict():
    return IdentifiedModel(axes=(_axis(),)).to_dict()


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(schema="smcid.model/0"), "schema='smcid.model/0'"),
        (lambda d: d.update(axes=[]), "non-empty list"),
        (lambda d: d["axes"][0].pop("B_stderr"), "missing key.*B_stderr"),
        (lambda d: d["axes"][0].update(J=-1.0), "J=-1.0 must be > 0"),
        (lambda d: d["axes"][0].update(B=0), "B=0 must be > 0"),
        (lambda d: d["axes"][0].update(J="big"), "J='big' must be a finite number"),
        (lambda d: d["axes"][0].update(k=0.0), "k=0.0 must be nonzero"),
        (lambda d: d["axes"][0].update(method="magic"), "method='magic' must be one of"),
        (lambda d: d["axes"][0].update(B_stderr=-1.0), "B_stderr=-1.0 must be >= 0"),
        (lambda d: d["axes"].append(dict(d["axes"][0])), "duplicate axis name"),
        (lambda d: d["axes"][0].update(units={"J": 1}), "units={'J': 1} must be an object of s"),
        (lambda d: d["axes"][0].update(method_reason=3), "method_reason=3 must be a string or n"),
        (lambda d: d["axes"][0].update(diagnostics=[1]), r"diagnostics=\[1\] must be an object"),
        (lambda d: d["axes"][0].update(n_samples=-1), "n_samples=-1 must be >= 0"),
    ],
)
def test_invalid_model_dict_names_the_key(mutate, message):
    d = _good_dict()
    mutate(d)
    with pytest.raises(DataError, match=message):
        model_from_dict(d, source="m.json")


def test_non_finite_number_in_file_is_rejected(tmp_path):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(_good_dict()).replace('"J": 0.05', '"J": NaN'))
    with pytest.raises(DataError, match=r"axis 'axis1': J=nan must be a finite number"):
        load_model(path)


def test_broken_json_names_the_file(tmp_path):
    path = tmp_path / "model.json"
    path.write_text("{not json")
    with pytest.raises(DataError, match=r"model\.json: not valid JSON"):
        load_model(path)


def test_null_fit_and_absent_extras_are_read_back():
    d = _good_dict()
    d["axes"][0].update(fit_percent=None, offset_stderr=None)
    del d["axes"][0]["method_reason"], d["axes"][0]["diagnostics"]
    axis = model_from_dict(d).axes[0]
    assert axis.fit_percent is None and axis.offset_stderr is None
    assert axis.method_reason is None and axis.diagnostics is None
    assert axis.parameters == ParameterEstimate(
        J=0.05, B=0.4, Fc=0.3, offset=-0.05, J_stderr=1e-4, B_stderr=2e-3, Fc_stderr=0.01
    )


def test_total_stderr_adds_the_model_error_and_a_bad_one_is_refused():
    axis = AxisModel(
        name="axis1", method="idim", k=1.0,
        parameters=ParameterEstimate(J=0.02, B=0.2, J_stderr=3e-4, B_stderr=1e-3),
        delay_s=0.0, fit_percent=90.0, fs_hz=1000.0, n_samples=100,
        units={"J": "V*s^2/rad", "B": "V*s/rad", "Fc": "V", "offset": "V"},
        diagnostics={"sensitivity": {"model_error": {"J": 4e-4, "B": 0.0}}},
    )  # fmt: skip
    assert axis.total_stderr("J") == pytest.approx(5e-4)
    assert axis.total_stderr("B") == pytest.approx(1e-3)
    assert axis.total_stderr("Fc") is None and axis.model_error("Fc") == 0.0
    data = {"schema": "smcid.model/1", "axes": [axis.to_dict()]}
    assert model_from_dict(data).axes[0].total_stderr("J") == pytest.approx(5e-4)
    data["axes"][0]["diagnostics"]["sensitivity"]["model_error"]["J"] = -1.0
    with pytest.raises(DataError, match=r"diagnostics\.sensitivity\.model_error\.J.*-1"):
        model_from_dict(data)


@pytest.mark.parametrize(
    ("k", "input_unit", "physical", "expected"),
    [
        (1.0, "A", False, "A"),  # per unit input: units["Fc"] names the input
        (1.0, "N", False, "N"),
        (1.0, "V", False, "V"),
        (2.0, "A", True, "V"),  # physical parameters without the key: every old model meant V
    ],
)
def test_a_model_without_input_unit_reads_it_from_its_units(k, input_unit, physical, expected):
    units = parameter_units(linear=False, input_unit=input_unit, physical=physical)
    d = IdentifiedModel(axes=(_axis(k=k, units=units),)).to_dict()
    del d["axes"][0]["input_unit"]
    assert model_from_dict(d, source="m.json").axes[0].input_unit == expected


def test_input_unit_round_trips_and_a_bad_one_is_one_line():
    d = IdentifiedModel(axes=(_axis(input_unit="A"),)).to_dict()
    assert d["axes"][0]["input_unit"] == "A"
    assert model_from_dict(d).axes[0].input_unit == "A"
    d["axes"][0]["input_unit"] = "mA"
    with pytest.raises(DataError) as info:
        model_from_dict(d, source="m.json")
    message = str(info.value)
    assert message == "m.json: axis 'axis1': input_unit='mA' must be one of V, A, N*m, N"
