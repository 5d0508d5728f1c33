"""Parameter file: Table 1 unit conversions, validation errors, and the Eq. 6 design targets."""

import json
import math

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.plant._params import DEFAULT_PARAMS_PATH, load_scara_params, table1_to_si
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._trajectory import paper_trajectory

PAPER_SLOPES = np.array([15.0, 15.0, 12.0, 20.0])  # Table 2


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


def _doc():
    return json.loads(DEFAULT_PARAMS_PATH.read_text(encoding="utf-8"))


def test_table1_conversions_match_hand_computed_values():
    si = table1_to_si(_doc()["table1"])
    # 0.79 gf·cm/rpm = 0.79e-3 kgf · 9.80665 N/kgf · 0.01 m / (2π/60 rad/s)
    assert si["link_viscosity_gf_cm_per_rpm"][0] == pytest.approx(7.3981e-4, rel=1e-4)
    # 0.51 g·cm·s² = 0.51e-3 kgf·s² · 0.01 m = 5.1e-6 kgf·m·s² = 5.0014e-5 kg·m²
    assert si["motor_inertia_g_cm_s2"][0] == pytest.approx(5.00139e-5, rel=1e-5)
    # 0.2 kgf·cm/krpm = 0.0196133 N·m / 104.7198 rad/s
    assert si["motor_damping_kgf_cm_per_krpm"][0] == pytest.approx(1.87293e-4, rel=1e-5)
    # 22.5 V/krpm = 22.5 V / 104.7198 rad/s
    assert si["emf_constant_v_per_krpm"][0] == pytest.approx(0.214859, rel=1e-5)
    # 2.19 kgf·cm/A = 2.19 · 0.0980665 N·m/A
    assert si["torque_constant_kgf_cm_per_a"][0] == pytest.approx(0.2147656, rel=1e-6)
    assert si["link_mass_kg"].tolist() == [15.07, 8.99, 1.50, 1.00]


def test_torque_and_emf_constants_agree_in_si(params):
    # a consistent DC motor has K_t [N·m/A] = K_e [V·s/rad]; Table 1 agrees to < 0.3 %
    np.testing.assert_allclose(params.torque_constant, params.emf_constant, rtol=3e-3)


def test_every_assumed_parameter_has_a_reason():
    for key, entry in _doc()["assumed"].items():
        assert len(entry["reason"].split()) >= 4, key


def test_eq6_damping_ratio_exceeds_paper_slopes_by_margin(params):
    start = paper_trajectory("paper-sim", params).start
    for payload in (0.0, 8.0):
        axes = ScaraModel(params, payload_kg=payload).axis_models(start)
        ratio = np.array([a.B / a.J for a in axes])
        assert np.all(ratio >= 1.3 * PAPER_SLOPES), (payload, ratio)


def test_axis_time_constants_suit_a_4096_sample_tsp_at_1khz(params):
    for payload in (0.0, 8.0):
        for axis in ScaraModel(params, payload_kg=payload).axis_models(np.zeros(4)):
            assert 2e-3 < axis.time_constant_s < 0.1, axis


def test_8kg_paper_sim_move_needs_under_half_the_voltage_limit(params):
    traj = paper_trajectory("paper-sim", params)
    ref = traj.sample(np.linspace(0.0, traj.duration_s, 501))
    u = ScaraModel(params, payload_kg=8.0).input_for(ref.q, ref.dq, ref.ddq)
    assert np.all(np.max(np.abs(u), axis=1) < 0.5 * params.voltage_limit_v)


def test_params_are_read_only(params):
    with pytest.raises(ValueError):
        params.gear_ratio[0] = 1.0


def test_to_dict_is_json_safe(params):
    d = params.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["gravity_m_s2"] == 9.8
    assert math.isclose(d["gear_ratio"][2], 2 * math.pi / 0.04)


def _write(tmp_path, doc):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def test_wrong_schema_is_named(tmp_path):
    doc = _doc()
    doc["schema"] = "other/1"
    with pytest.raises(DataError, match=r"schema='other/1' must be 'smcid.scara_params/1'"):
        load_scara_params(_write(tmp_path, doc))


def test_invalid_json_names_the_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{not json", encoding="utf-8")
    with pytest.raises(DataError, match=r"bad.json: not valid JSON"):
        load_scara_params(path)


def test_missing_table1_key_is_named(tmp_path):
    doc = _doc()
    del doc["table1"]["torque_constant_kgf_cm_per_a"]
    with pytest.raises(
        DataError, match=r"p.json: table1 is missing key\(s\) torque_constant_kgf_cm_per_a"
    ):
        load_scara_params(_write(tmp_path, doc))


def test_wrong_length_value_is_echoed(tmp_path):
    doc = _doc()
    doc["table1"]["link_mass_kg"] = [1.0, 2.0]
    with pytest.raises(
        DataError, match=r"p.json: table1: link_mass_kg=\[1.0, 2.0\] must be a list of 4 finite"
    ):
        load_scara_params(_write(tmp_path, doc))


def test_non_positive_value_is_rejected(tmp_path):
    doc = _doc()
    doc["assumed"]["gear_ratio"]["value"] = [100.0, 0.0, 157.0, 12.0]
    with pytest.raises(
        DataError, match=r"assumed: gear_ratio: value=\[100.0, 0.0, 157.0, 12.0\] must be > 0"
    ):
        load_scara_params(_write(tmp_path, doc))


def test_assumed_parameter_without_reason_is_rejected(tmp_path):
    doc = _doc()
    doc["assumed"]["z_top_m"]["reason"] = " "
    with pytest.raises(DataError, match=r"assumed: z_top_m: reason=' ' must be a one-line reason"):
        load_scara_params(_write(tmp_path, doc))


def test_missing_block_is_named(tmp_path):
    doc = _doc()
    del doc["assumed"]
    with pytest.raises(DataError, match=r"p.json is missing key\(s\) assumed"):
        load_scara_params(_write(tmp_path, doc))


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (lambda d: d["assumed"].pop("gear_ratio"), r"assumed is missing key\(s\) gear_ratio"),
        (lambda d: d.update(table1=[1, 2]), r"p.json: table1=\[1, 2\] must be an object"),
        (
            lambda d: d["assumed"]["gear_ratio"].pop("value"),
            r"assumed: gear_ratio is missing key\(s\) value",
        ),
        (
            lambda d: d["table1"].update(link_mass_kg=[1.0, 2.0, "x", 4.0]),
            r"link_mass_kg=\[1.0, 2.0, 'x', 4.0\] must be a list of 4 finite numbers",
        ),
        (
            lambda d: d["assumed"]["z_top_m"].update(value=-1.0),
            r"assumed: z_top_m: value=-1.0 must be > 0",
        ),
        (
            lambda d: d["assumed"]["link_inertia_kgm2"].update(value=[0.1, 0.1, 0.0, -0.1]),
            r"link_inertia_kgm2: value=\[0.1, 0.1, 0.0, -0.1\] must be >= 0",
        ),
    ],
)
def test_malformed_blocks_are_named(tmp_path, edit, pattern):
    doc = _doc()
    edit(doc)
    with pytest.raises(DataError, match=pattern):
        load_scara_params(_write(tmp_path, doc))


def test_top_level_must_be_an_object(tmp_path):
    with pytest.raises(DataError, match=r"p.json: top level must be an object, got list"):
        load_scara_params(_write(tmp_path, [1]))


def test_zero_link_inertia_is_allowed(tmp_path):
    """A point-mass link (I = 0 about its centre) is physical; only negative inertia is not."""
    doc = _doc()
    doc["assumed"]["link_inertia_kgm2"]["value"] = [0.0, 0.0, 0.0, 0.0]
    assert load_scara_params(_write(tmp_path, doc)).link_inertia_kgm2.tolist() == [0.0] * 4


def test_smoothed_coulomb_friction_is_not_stiff_at_the_default_step(params):
    # h·Fc/(J·v_eps): the friction's local stiffness times the RK4 step (0.25 ms)
    axes = ScaraModel(params).axis_models(np.zeros(4))
    h = 1e-3 / 4
    for axis, v_eps in zip(axes, params.coulomb_smoothing_velocity, strict=True):
        assert h * axis.Fc / (axis.J * v_eps) < 0.5, axis
