"""Numbers entering a sweep or a gains file are checked where they enter: a swept M1d beyond the
drive limit, and a tampered hierarchy (eps, kp_before_sliding) the re-check used to pass. Each
test fails on the commit before its check."""

import copy
import json

import pytest
from click.testing import CliRunner

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.workflows._sweep import _check_drive_limit, _drive_limits, sweep, with_value


def test_an_m1d_beyond_the_drive_limit_is_refused_before_any_run(scara_design, scara_params):
    """Before: --values 1e300 ran as a normal point."""
    design = scara_design.design
    with pytest.raises(
        DataError,
        match=r"value=1e\+300 of M1d puts axis axis3's M1d at .* beyond "
        r"its drive limit \|u\| <= ",
    ):
        sweep(design, "M1d", [0.4, 1e300], axes=["axis3"], params=scara_params)
    with pytest.raises(DataError, match=r"beyond its drive limit"):
        sweep(design, "M1d", [1e9], axes=["axis3"], relative=True, params=scara_params)


def test_m1d_values_inside_the_drive_limit_pass(scara_design, scara_params):
    """No false alarm: the paper's range of M1d (Tables 5-6) and the design's own."""
    design = scara_design.design
    limits = _drive_limits(design, None, scara_params, design.names)
    assert set(limits) == set(design.names) and all(v > 0 for v in limits.values())
    for value in (0.0, 0.2, 0.6, 1.0):
        variant = with_value(design, "M1d", value, axes=["axis3"], relative=False)
        _check_drive_limit(variant, "M1d", value, limits)
    # D has no drive limit: a wide zone is the M1d-only law, not an impossible one.
    _check_drive_limit(
        with_value(design, "D", 1e6, axes=["axis3"], relative=False), "D", 1e6, limits
    )


def test_the_cli_sweep_refuses_it_in_one_line(scara_files, tmp_path):
    out = tmp_path / "sweep"
    result = CliRunner().invoke(
        main,
        [
            "sweep",
            str(scara_files.gains),
            "--param",
            "M1d",
            "--values",
            "0.3,1e300",
            "--axes",
            "axis3",
            "-o",
            str(out),
        ],
    )
    assert result.exit_code == 1 and result.stderr.count("\n") == 1, result.output
    assert "beyond its drive limit" in result.stderr and not out.exists()


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("eps", 1e300, "eps=1e+300 is not the design's 1.5 max(D sqrt(c^2 + 1), sampled_band)"),
        ("kp_before_sliding", 1e9, "kp_before_sliding=1e+09 is not the design's c B_min / (2 k)"),
        ("eps", 1e-9, "eps=1e-09 is not the design's"),
    ],
)
def test_a_tampered_hierarchy_is_refused(scara_design, key, value, fragment):
    """Before: eps 1e300 and kp_before_sliding 1e9 loaded and were exported."""
    data = copy.deepcopy(scara_design.design.to_dict())
    data["axes"][0][key] = value
    with pytest.raises(DataError, match="axis 'axis1': ") as info:
        gains_from_dict(data, source="gains.json")
    assert fragment in str(info.value) and "refused: not a design smcid made" in str(info.value)
    replayed = gains_from_dict(data, source="gains.json", replay=True)
    assert any(fragment in w for w in replayed.warnings)


def test_a_file_without_the_band_keeps_the_zone_bound(scara_design):
    """A file from before sampled_band was recorded: eps only has to clear the dead zone."""
    data = copy.deepcopy(scara_design.design.to_dict())
    for axis in data["axes"]:
        del axis["sampled_band"]
    gains_from_dict(json.loads(json.dumps(data)), source="old.json")
    data["axes"][1]["eps"] = 1e-12
    with pytest.raises(DataError, match=r"axis 'axis2': eps=1e-12 is below 1.5 D sqrt"):
        gains_from_dict(data, source="old.json")


def test_the_export_of_a_tampered_hierarchy_is_refused(scara_files, tmp_path):
    data = json.loads(scara_files.gains.read_text(encoding="utf-8"))
    data["axes"][2]["kp_before_sliding"] = 1e9
    src = tmp_path / "gains.json"
    src.write_text(json.dumps(data), encoding="utf-8")
    result = CliRunner().invoke(main, ["export-c", str(src), "-o", str(tmp_path / "c")])
    assert result.exit_code == 1 and "kp_before_sliding=1e+09 is not the design's" in (
        result.stderr
    )
    assert not (tmp_path / "c").exists()
