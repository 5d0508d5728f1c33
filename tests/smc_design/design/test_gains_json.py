"""gains.json: the contract keys, the round trip and every rejection of a bad file."""

import json

import pytest

from smc_design.design.gains import GainDesign
from smc_design.design.gains_json import gains_from_dict, load_gains
from smcid_common.errors import DataError

DESIGN_KEYS = {
    "name", "c", "k", "alpha", "beta", "gamma", "M1L", "M1S", "M2", "M1d", "dead_zone_D",
    "continuous_dead_zone", "eps", "kp_before_sliding", "disturbance_bound", "margins",
}  # fmt: skip


def test_gains_json_has_the_contract_keys_and_round_trips(scara, tmp_path):
    _, _, design = scara
    data = design.to_dict()
    assert data["schema"] == "smcid.gains/1"
    assert data["convention"] == "e = q - q_d, s = c*e + de/dt"
    for entry in data["axes"]:
        assert DESIGN_KEYS <= set(entry)
        assert set(entry["alpha"]) == {"se_pos", "se_neg"}
        assert set(entry["beta"]) == {"s_dqd_pos", "s_dqd_neg"}
        assert set(entry["gamma"]) == {"s_ddqd_pos", "s_ddqd_neg"}
        for key in ("M1L", "M1S", "M2", "M1d"):
            assert set(entry[key]) == {"s_pos", "s_neg"}
        assert {"MH", "ML", "DH", "DL"} <= set(entry["continuous_dead_zone"])
        assert set(entry["disturbance_bound"]) == {"F_min", "F_max"}
        assert set(entry["rest_bound"]) == {"F_min", "F_max"}
        assert set(entry["identified"]) == {"J", "J_stderr", "B", "B_stderr"}
    text = json.dumps(data, allow_nan=False)
    path = tmp_path / "gains.json"
    path.write_text(text)
    loaded = load_gains(path)
    assert isinstance(loaded, GainDesign)
    assert json.dumps(loaded.to_dict(), allow_nan=False) == text


@pytest.mark.parametrize(
    ("mutate", "pattern"),
    [
        (lambda d: d.update(schema="smcid.gains/0"), r"schema='smcid.gains/0' must be"),
        (lambda d: d.update(convention="e = q_d - q"), r"convention='e = q_d - q' must be"),
        (lambda d: d["axes"][0].pop("eps"), r"axis 'axis1' is missing key\(s\) eps"),
        (lambda d: d["axes"][1]["alpha"].update(se_pos="x"), r"alpha: se_pos='x' must be a fin"),
        (lambda d: d.update(axes=[]), r"axes=\[\] must be a non-empty list"),
        (
            lambda d: d["axes"][2]["rest_bound"].update(F_max=-200.0),
            r"axis 'axis3': rest_bound: F_max=-200.0 must be >= F_min=-102.9",
        ),
        (
            lambda d: d["axes"][0]["identified"].update(J=-1.0),
            r"axis 'axis1': identified: J=-1.0 must be > 0",
        ),
        (
            lambda d: d["axes"][1]["identified"].update(B_stderr=-0.5),
            r"axis 'axis2': identified: B_stderr=-0.5 must be >= 0",
        ),
        (lambda d: d["axes"][3].update(identified=[]), r"axis 'axis4': identified=\[\] must be"),
    ],
)
def test_bad_gains_json_raises_data_error(scara, mutate, pattern):
    data = json.loads(json.dumps(scara[2].to_dict()))
    mutate(data)
    with pytest.raises(DataError, match=pattern):
        gains_from_dict(data)


def test_load_gains_rejects_invalid_json(tmp_path):
    path = tmp_path / "gains.json"
    path.write_text("{not json")
    with pytest.raises(DataError, match=r"gains.json: not valid JSON"):
        load_gains(path)


def test_every_design_reads_back_with_no_existence_violation(scara):
    from smc_design.design.gains_json import existence_violations

    _, _, design = scara
    assert existence_violations(gains_from_dict(json.loads(json.dumps(design.to_dict())))) == []


def test_a_replayed_violation_loads_with_a_warning_never_silently(scara):
    """A sweep of M1d replays gains against Eq. 15 on purpose: loaded, each violation a warning."""
    _, _, design = scara
    data = design.to_dict()
    data["axes"][2]["M1d"]["s_pos"] = -0.5
    with pytest.raises(DataError, match=r"axis 'axis3': M1d < F_rest/k \(M1d_s_pos\) fails"):
        gains_from_dict(data)
    replayed = gains_from_dict(data, replay=True)
    assert replayed.axis("axis3").M1d.pos == -0.5
    new = [w for w in replayed.warnings if w not in design.warnings]
    assert len(new) == 2  # the inequality, and the margin the file records for it
    assert new[0].startswith("replayed against Eq. 15: axis 'axis3': M1d < F_rest/k")
    assert "margins: M1d_s_pos=0.1 recorded" in new[1]
