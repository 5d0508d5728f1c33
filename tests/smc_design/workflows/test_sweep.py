"""The dead zone's sweep: the paper's trade-off on the SCARA, replay warnings, the plant path."""

import dataclasses
import itertools
import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import Branches
from smcid.smc_design.design._gains_json import load_gains
from smcid.smc_design.reporting._sweep_report import write_sweep_dir
from smcid.smc_design.workflows._sweep import (
    replay_warnings,
    sweep,
    with_value,
)

#: M1d's half-width about axis 3's zone centre, V: the design holds gravity over 0-8 kg at
#: about 0.39 V; below it the zone lets the axis sag.
AXIS3_M1D = (0.2, 0.3, 0.4, 0.5, 0.6)


@pytest.fixture(scope="module")
def scara_sweep(scara_design, scara_params):
    return sweep(scara_design.design, "M1d", AXIS3_M1D, axes=["axis3"], params=scara_params)


def test_smaller_m1d_chatters_less_and_tracks_worse(scara_sweep):
    """Tables 5-6, Figs. 16-17: the smaller M1d, the less chattering and the larger error."""
    points = scara_sweep.points
    tv = [p.tv_rate[0] for p in points]
    assert all(b > a for a, b in itertools.pairwise(tv))  # more M1d, more chattering
    smallest, largest = points[0], points[-1]
    assert smallest.rms_error[0] > 2 * largest.rms_error[0]
    assert smallest.max_error[0] > 2 * largest.max_error[0]
    assert smallest.ee_max_error_mm > 2 * largest.ee_max_error_mm
    assert smallest.sign_changes_per_s[0] <= largest.sign_changes_per_s[0]


def test_values_below_the_at_rest_load_run_with_a_warning(scara_sweep, scara_design):
    held = scara_design.design.axis("axis3")
    designed_half = 0.5 * (held.M1d.neg - held.M1d.pos)
    for point in scara_sweep.points:
        if point.value < designed_half:
            assert point.warnings, point.value
            assert all("axis3: M1d_s_" in w and "(Eq. 15 at rest)" in w for w in point.warnings)
        else:
            assert point.warnings == ()
    data = scara_sweep.to_dict()
    assert data["schema"] == "smcid.sweep/1" and data["controller"] == "smc-deadzone"
    assert [p["value"] for p in data["points"]] == list(AXIS3_M1D)
    json.dumps(data, allow_nan=False)
    # the robot's axis 3 is its linear one (m), in volts; neither is a sweep.json key
    assert scara_sweep.linear == (True,) and scara_sweep.input_units == ("V",)
    assert "linear" not in data and "input_units" not in data


def test_setting_the_values(scara_design):
    design = scara_design.design
    axis3 = design.axis("axis3")
    center = 0.5 * (axis3.F_rest_min + axis3.F_rest_max) / axis3.k  # the at-rest load's middle
    m1d = with_value(design, "M1d", 0.25, axes=["axis3"], relative=False).axis("axis3").M1d
    assert (m1d.pos, m1d.neg) == pytest.approx((center - 0.25, center + 0.25))
    same = with_value(design, "M1d", 1.0, axes=["axis3"], relative=True).axis("axis3").M1d
    assert (same.pos, same.neg) == pytest.approx((axis3.M1d.pos, axis3.M1d.neg))
    wide = with_value(design, "D", 3.0, axes=["axis1"], relative=True)
    assert wide.axis("axis1").dead_zone_D == pytest.approx(3 * design.axis("axis1").dead_zone_D)
    assert wide.axis("axis2") == design.axis("axis2")
    narrow = with_value(design, "D", 0.5, axes=["axis1"], relative=True)
    (warning,) = replay_warnings(narrow, reference=design)
    assert warning.startswith("axis1: dead_zone_D=") and "holds the zone relay's" in warning
    assert replay_warnings(design, reference=design) == []


def test_a_hand_edited_file_replays_with_warnings(scara_files, tmp_path):
    data = json.loads(scara_files.gains.read_text())
    axis3 = data["axes"][2]
    rest = axis3["rest_bound"]
    center = 0.5 * (rest["F_min"] + rest["F_max"]) / axis3["k"]
    axis3["M1d"] = {"s_pos": center - 0.1, "s_neg": center + 0.1}  # the paper's small M1d
    path = tmp_path / "table6.json"
    path.write_text(json.dumps(data))
    replayed = load_gains(path, replay=True)
    prefix = "replayed against Eq. 15: axis 'axis3': M1d < F_rest/k (M1d_s_"
    assert [w for w in replayed.warnings if w.startswith(prefix)]
    assert load_gains(scara_files.gains, replay=True).warnings == ()


def test_a_sweep_on_a_described_plant(two_axis, tmp_path):
    _, plant, design = two_axis
    result = sweep(design, "D", [1.0, 4.0], relative=True, plant=plant)
    assert result.runs_on == "plant" and result.axes == ("arm", "slide")
    assert all(p.ee_max_error_mm is None and len(p.rms_error) == 2 for p in result.points)
    assert result.linear == (False, True) and result.input_units == ("V", "V")
    files = write_sweep_dir(result, tmp_path / "out")
    assert files == ["sweep.json", "tradeoff.png", "sweep.html", "sweep.md"]
    html = (tmp_path / "out" / "sweep.html").read_text()
    assert "RMS error, arm (mrad) / slide (mm)" in html and "<img" in html
    assert "end-effector" not in html
    assert "input TV at rest (V/s)" in html  # gains in V unless told otherwise


def test_the_sweep_report_names_the_drives_input_unit(two_axis, tmp_path):
    _, plant, design = two_axis
    result = sweep(design, "M1d", [0.5], plant=plant)
    write_sweep_dir(dataclasses.replace(result, input_units=("A", "A")), tmp_path / "a")
    html = (tmp_path / "a" / "sweep.html").read_text()
    assert "M1d (A)" in html and "input TV at rest (A/s)" in html
    assert "(V" not in html and "1/s × input" not in html
    write_sweep_dir(dataclasses.replace(result, input_units=("A", "V")), tmp_path / "b")
    html = (tmp_path / "b" / "sweep.html").read_text()
    assert "M1d (A / V)" in html and "input TV at rest (A / V, per s)" in html


def test_bad_sweeps(scara_design):
    design = scara_design.design
    with pytest.raises(DataError, match=r"param='M2' must be one of M1d, D"):
        sweep(design, "M2", [1.0])
    with pytest.raises(DataError, match=r"values is empty"):
        sweep(design, "D", [])
    with pytest.raises(DataError, match=r"value=-1.0 of D must be a finite number >= 0"):
        sweep(design, "D", [-1.0])
    with pytest.raises(DataError, match=r"axes: 'axis9' is not in the gains"):
        sweep(design, "D", [1.0], axes=["axis9"])


def test_zero_m1d_of_a_gravity_free_axis_is_the_design(scara_design):
    """Axes 1, 2, 4 carry no load at rest: the designer's M1d is 0, and a sweep value of 0
    is no replay."""
    design = scara_design.design
    for name in ("axis1", "axis2", "axis4"):
        assert design.axis(name).M1d == Branches(0.0, 0.0)
    zero = with_value(design, "M1d", 0.0, axes=["axis1", "axis2", "axis4"], relative=False)
    assert replay_warnings(zero, reference=design) == []
    np.testing.assert_equal(zero.axis("axis3").M1d.pos, design.axis("axis3").M1d.pos)
    assert dataclasses.asdict(zero.axis("axis1")) == dataclasses.asdict(design.axis("axis1"))
