"""plant.json (schema smcid.plant/1): round trip, every rule with its one-line error, units."""

import json

import pytest

from smcid._common.errors import DataError
from smcid.smc_design.plant._description import (
    PlantAxis,
    PlantDescription,
    check_plant_axis_units,
    load_plant,
    plant_from_dict,
    save_plant,
)


def _axis(**changes):
    entry = {
        "name": "x",
        "linear": True,
        "F_min": -12.0,
        "F_max": 30.0,
        "qd_max": 0.5,
        "qdd_max": 4.0,
    }
    return {**entry, **changes}


def _doc(*axes):
    return {"schema": "smcid.plant/1", "axes": list(axes) or [_axis()]}


def test_contract_keys_round_trip_in_order(tmp_path):
    full = _axis(u_max=10.0, range=[0.0, 0.8], F_rest=[5.0, 9.0], J_range=[2.0, 3.5])
    full |= {"force_unit": "N", "dF_dq_max": 1.5}
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(_doc(full, _axis(name="phi", linear=False))))
    plant = load_plant(path)
    assert plant.names == ("x", "phi")
    x = plant.axis("x")
    assert (x.F_min, x.F_max, x.qd_max, x.qdd_max, x.u_max) == (-12.0, 30.0, 0.5, 4.0, 10.0)
    assert (x.range, x.F_rest, x.J_range, x.dF_dq_max) == ((0.0, 0.8), (5.0, 9.0), (2.0, 3.5), 1.5)
    assert x.length_unit == "m" and plant.axis("phi").length_unit == "rad"
    data = plant.to_dict()
    assert data == _doc(full, _axis(name="phi", linear=False))
    assert list(data["axes"][0])[:6] == ["name", "linear", "F_min", "F_max", "qd_max", "qdd_max"]
    # the optional keys appear only when given
    assert list(data["axes"][1]) == ["name", "linear", "F_min", "F_max", "qd_max", "qdd_max"]
    with pytest.raises(DataError, match=r"axis='y' not in the plant; known axes: x, phi"):
        plant.axis("y")
    save_plant(plant, tmp_path / "saved.json")
    assert load_plant(tmp_path / "saved.json") == plant
    assert json.loads((tmp_path / "saved.json").read_text(encoding="utf-8")) == data


def test_a_constant_load_has_equal_bounds():
    axis = plant_from_dict(_doc(_axis(F_min=3.0, F_max=3.0))).axes[0]
    assert axis.F_min == axis.F_max == 3.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"F_min": 31.0}, "p.json: axis 'x': F_max=30.0 must be >= F_min=31.0"),
        ({"qd_max": 0}, "p.json: axis 'x': qd_max=0 must be > 0"),
        ({"qdd_max": 0.0}, "p.json: axis 'x': qdd_max=0.0 must be > 0"),
        ({"qd_max": -1.0}, "p.json: axis 'x': qd_max=-1.0 must be > 0"),
        ({"linear": "yes"}, "p.json: axis 'x': linear='yes' must be true or false"),
        ({"F_max": None}, "p.json: axis 'x': F_max=None must be a finite number"),
        ({"u_max": 0.0}, "p.json: axis 'x': u_max=0.0 must be > 0"),
        ({"range": [1.0, 1.0]}, "p.json: axis 'x': range=[1.0, 1.0] must be [lo, hi] with lo < hi"),
        ({"range": [0.0]}, "p.json: axis 'x': range=[0.0] must be [lo, hi]: two finite numbers"),
        ({"range": "0..1"}, "p.json: axis 'x': range='0..1' must be [lo, hi]: two finite numbers"),
        (
            {"F_rest": [-20.0, 0.0]},
            "p.json: axis 'x': F_rest=[-20.0, 0.0] must be inside [F_min, F_max] = [-12.0, 30.0]",
        ),
        ({"J_range": [0.0, 1.0]}, "p.json: axis 'x': J_range=[0.0, 1.0] must be > 0 at both ends"),
        ({"dF_dq_max": -1}, "p.json: axis 'x': dF_dq_max=-1 must be >= 0"),
        ({"force_unit": ""}, "p.json: axis 'x': force_unit='' must be a non-empty string"),
    ],
)
def test_bad_values_are_one_line_errors_naming_file_axis_and_key(changes, message):
    with pytest.raises(DataError) as info:
        plant_from_dict(_doc(_axis(**changes)), source="p.json")
    assert str(info.value) == message


def test_missing_keys_schema_and_axes():
    entry = _axis()
    del entry["qdd_max"], entry["F_min"]
    with pytest.raises(DataError, match=r"^p.json: axis 'x' is missing key\(s\) F_min, qdd_max$"):
        plant_from_dict(_doc(entry), source="p.json")
    with pytest.raises(DataError, match=r"p.json: schema='smcid.model/1' must be 'smcid.plant/1'"):
        plant_from_dict({"schema": "smcid.model/1", "axes": []}, source="p.json")
    with pytest.raises(DataError, match=r"p.json: axes=\[\] must be a non-empty list"):
        plant_from_dict({"schema": "smcid.plant/1", "axes": []}, source="p.json")
    with pytest.raises(DataError, match=r"p.json: duplicate axis name\(s\) x"):
        plant_from_dict(_doc(_axis(), _axis()), source="p.json")


def test_unreadable_file_names_it(tmp_path):
    path = tmp_path / "plant.json"
    path.write_text("{")
    with pytest.raises(DataError, match=r"plant.json: not valid JSON"):
        load_plant(path)


def test_descriptions_built_in_python_obey_the_same_rules():
    with pytest.raises(DataError, match=r"^plant axis 'x': qd_max=0.0 must be > 0$"):
        PlantAxis("x", True, -1.0, 1.0, 0.0, 1.0)
    axis = PlantAxis("x", False, -1.0, 1.0, 2.0, 3.0, u_max=5.0)
    assert PlantDescription((axis,)).to_dict()["axes"][0]["u_max"] == 5.0


def test_units_must_match_the_model():
    linear = plant_from_dict(_doc(_axis(force_unit="N"))).axes[0]
    rotary = plant_from_dict(_doc(_axis(linear=False))).axes[0]
    metre = {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"}
    radian = {"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"}
    check_plant_axis_units(linear, metre, where="p.json: axis 'x'")
    check_plant_axis_units(rotary, radian, where="p.json: axis 'x'")
    check_plant_axis_units(linear, {}, where="p.json: axis 'x'")  # a model without units
    with pytest.raises(DataError) as info:
        check_plant_axis_units(linear, radian, where="p.json: axis 'x'")
    assert str(info.value) == (
        "p.json: axis 'x': linear=True (linear, per m) does not match the model's B unit "
        "'N*m*s/rad' (per rad)"
    )
    with pytest.raises(DataError, match=r"linear=False \(rotary, per rad\) does not match"):
        check_plant_axis_units(rotary, metre, where="p.json: axis 'x'")
    per_unit = {"J": "V*s^2/m", "B": "V*s/m", "Fc": "V", "offset": "V"}
    with pytest.raises(DataError) as info:
        check_plant_axis_units(linear, per_unit, where="p.json: axis 'x'")
    assert str(info.value) == (
        "p.json: axis 'x': force_unit='N' does not match the model's force unit 'V'; "
        "give F_min/F_max in the model's units"
    )
