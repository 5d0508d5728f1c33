"""gains.json: the contract keys, the round trip and every rejection of a bad file."""

import json
import re

import pytest

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._gains_json import gains_from_dict, load_gains, save_gains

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
    save_gains(loaded, tmp_path / "saved.json")
    assert json.loads((tmp_path / "saved.json").read_text(encoding="utf-8")) == data
    assert load_gains(tmp_path / "saved.json").to_dict() == data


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
        (lambda d: d.update(smc_law="fast"), r"smc_law='fast' must be one of boundary-layer, cont"),
        (lambda d: d["axes"][0].update(s_gain=-1.0), r"axis 'axis1': s_gain=-1.0 must be >= 0"),
        (
            lambda d: d["axes"][2].update(c=60.0),
            r"axis 'axis3': c=60.0 must be < B_min/J_max=37\.\d+ \(Eq. 15: c < B/J\)",
        ),
        (
            lambda d: d["axes"][2].update(c=60.0, s_gain=0.5),
            r"axis3': c=60.0 must be < \(B_min \+ k\*s_gain\)/J_max=4\d\.\d+ \(Eq. 15: c < \(B",
        ),
        (lambda d: d["axes"][1].pop("boundary_layer"), r"axis 'axis2' is missing key\(s\) bound"),
        (
            lambda d: d["axes"][1]["boundary_layer"].update(phi=0.0),
            r"axis 'axis2': boundary_layer: phi=0.0 must be > 0",
        ),
        (
            lambda d: d["axes"][1]["boundary_layer"].update(rho=1.0),
            r"axis 'axis2': boundary_layer: rho=1.0 must be < 1",
        ),
        (
            lambda d: d["axes"][1]["boundary_layer"].update(slope=-1.0),
            r"boundary_layer: slope=-1.0 must be >= 0",
        ),
        (lambda d: d["axes"][0]["load_estimate"].update(ki=-2.0), r"load_estimate: ki=-2.0 must"),
        (
            lambda d: d["axes"][2]["load_estimate"].update(w0=5.0),
            r"axis 'axis3': load_estimate: w0=5.0 must be in \[w_min, w_max\]=\[-1.0",
        ),
        (
            lambda d: d["axes"][2]["load_estimate"].update(w_max=-2.0),
            r"load_estimate: w_max=-2.0 must be >= w_min=-1.0",
        ),
        (
            lambda d: d["axes"][2]["load_estimate"].update(resolution=-1e-6),
            r"load_estimate: resolution=-1e-06 must be >= 0",
        ),
        (
            lambda d: d["axes"][0]["band_rates"].update(dqd_max=-1.0),
            r"axis 'axis1': band_rates: dqd_max=-1.0 must be >= 0",
        ),
        (
            lambda d: d["axes"][0]["band_rates"].update(trajectories="paper-sim"),
            r"band_rates: trajectories='paper-sim' must be a list of strings",
        ),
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


def test_a_file_without_smc_law_is_read_as_the_continuous_dead_zone_design(scara):
    """An older gains.json: smc runs Fig. 18 as when it was written, with a notice."""
    data = json.loads(json.dumps(scara[2].to_dict()))
    del data["smc_law"]
    old = gains_from_dict(data)
    assert old.law == "continuous-dead-zone" and "Fig. 18" in old.law_notice
    assert all(a.boundary_layer is None and a.load_estimate is None for a in old.axes)
    assert [a.band_rates for a in old.axes] == [a.band_rates for a in scara[2].axes]
    assert "smc_law" not in old.to_dict()
    for axis in data["axes"]:  # a file written before the layer has none of its keys
        for key in ("boundary_layer", "load_estimate", "band_rates", "s_gain", "existence_band"):
            del axis[key]
    older = gains_from_dict(data)
    assert all(a.s_gain == 0.0 and a.band_rates is None for a in older.axes)
    assert older.axes[0].existence_band == older.axes[0].sampled_band
    explicit = gains_from_dict(data | {"smc_law": "continuous-dead-zone"})
    assert explicit.law == "continuous-dead-zone"


def test_the_boundary_layer_keys_round_trip(scara):
    design = scara[2]
    assert design.law == "boundary-layer" and design.law_notice is None
    data = design.to_dict()
    assert data["smc_law"] == "boundary-layer"
    for axis, entry in zip(design.axes, data["axes"], strict=True):
        assert set(entry["boundary_layer"]) == {"phi", "slope", "rho"}
        assert set(entry["load_estimate"]) == {"ki", "w_min", "w_max", "w0", "resolution"}
        assert set(entry["band_rates"]) == {"dqd_max", "ddqd_max", "e_max", "trajectories"}
        assert entry["existence_band"] == axis.existence_band >= entry["sampled_band"]
        zone = entry["continuous_dead_zone"]  # the layer as a continuous zone (ML = DL = 0)
        assert zone["ML"] == zone["DL"] == 0.0 and zone["center"] == entry["load_estimate"]["w0"]
    loaded = gains_from_dict(json.loads(json.dumps(data)))
    assert loaded.axes == design.axes


def test_a_design_runs_one_law_on_every_axis(scara):
    from dataclasses import replace

    axes = scara[2].axes
    mixed = (replace(axes[0], boundary_layer=None, load_estimate=None), *axes[1:])
    with pytest.raises(DataError, match=r"axes axis1 carry no boundary layer while the others"):
        GainDesign(axes=mixed, margin=0.1)


def test_every_design_reads_back_with_no_existence_violation(scara):
    from smcid.smc_design.design._gains_json import existence_violations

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


def _violations(design_dict, edit):
    """Every line of the re-check of ``design_dict`` after ``edit`` (replayed: none raised)."""
    data = json.loads(json.dumps(design_dict))
    edit(data)
    loaded = gains_from_dict(data, replay=True)
    return [w.removeprefix("replayed against Eq. 15: ") for w in loaded.warnings if "replayed" in w]


def test_a_layer_whose_slope_does_not_reach_the_branches_is_refused(scara):
    """slope·phi short of max(w_max - P, N - w_min): outside |s| >= phi the law is not Eq. 14."""
    data = scara[2].to_dict()
    layer = data["axes"][1]["boundary_layer"]

    def short(d):
        d["axes"][1]["boundary_layer"]["slope"] = layer["slope"] * 0.9

    found = _violations(data, short)
    reach = re.match(
        r"axis 'axis2': boundary_layer slope\*phi=(\S+) does not reach "
        r".*max\(w_max - P, N - w_min\)=([-+.\deE]+)",
        found[0],
    )
    assert reach, found[0]
    mh = data["axes"][1]["continuous_dead_zone"]["MH"]
    phi = data["axes"][1]["boundary_layer"]["phi"]
    assert float(reach[1]) == pytest.approx(0.9 * layer["slope"] * phi, rel=1e-4)
    assert float(reach[2]) == pytest.approx(mh, rel=1e-5)
    zone = re.match(r"axis 'axis2': continuous_dead_zone MH=(\S+) is not", found[1])
    assert zone and float(zone[1]) == mh
    edited = json.loads(json.dumps(data))
    short(edited)
    with pytest.raises(DataError, match=r"axis 'axis2': boundary_layer slope\*phi=.* \(1 more\)"):
        gains_from_dict(edited)


@pytest.mark.parametrize("key, value", [("w_min", -1.2), ("w_max", 0.1)])
def test_a_load_estimate_clamp_beyond_the_envelope_is_refused(scara, key, value):
    def edit(d):
        d["axes"][2]["load_estimate"][key] = value

    found = _violations(scara[2].to_dict(), edit)
    assert any(
        line.startswith("axis 'axis3': load_estimate clamp [")
        and "is not inside the disturbance bound [F_min, F_max]/k = [-1.0052, -0.0416926] V" in line
        for line in found
    ), found


def test_a_term_in_s_beyond_the_layer_budget_is_refused(scara):
    found = _violations(scara[2].to_dict(), lambda d: d["axes"][0].update(s_gain=20.0))
    assert found[0].startswith("axis 'axis1': boundary_layer slope + s_gain = 25.233 exceeds")
    assert "rho*G0=13.3263 at J_min=1.9097" in found[0]
    assert "margins: c_all=0.827179 recorded" in found[1]


@pytest.mark.parametrize(
    "key, factor, fragment",
    [
        ("center", 1.02, "continuous_dead_zone center=-0.549"),
        ("DH", 1.01, "continuous_dead_zone DH="),
        ("MH", 1.01, "continuous_dead_zone MH="),
    ],
)
def test_a_fig18_zone_that_is_not_the_layer_is_refused(scara, key, factor, fragment):
    def edit(d):
        d["axes"][2]["continuous_dead_zone"][key] *= factor

    found = _violations(scara[2].to_dict(), edit)
    assert any(line.startswith(f"axis 'axis3': {fragment}") for line in found), found


def test_the_term_in_s_row_is_re_checked_from_the_file(scara):
    """c = 15 on a torque-mode axis holds only with its K: without it the file is refused."""
    from smcid.smc_design.workflows._torque_axis import FAST_SLOPE, TorqueAxis, design_torque_axis

    data = design_torque_axis(TorqueAxis(), c=FAST_SLOPE, s_gain="auto").to_dict()
    assert gains_from_dict(json.loads(json.dumps(data))).axes[0].s_gain > 0.7
    data["axes"][0]["s_gain"] = 0.0
    with pytest.raises(DataError, match=r"axis 'torque': c=15.0 must be < B_min/J_max=1.88"):
        gains_from_dict(data)
    data["axes"][0]["s_gain"] = 0.5  # a K that leaves c on the wrong side of (B + k K)/J
    with pytest.raises(DataError, match=r"c=15.0 must be < \(B_min \+ k\*s_gain\)/J_max=11.5"):
        gains_from_dict(data)
