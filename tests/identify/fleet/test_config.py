"""fleet.json's reader: the identification options it passes on, and its one-line errors."""

import json

import pytest

from smcid._common.errors import DataError
from smcid.identify.fleet._config import load_fleet_config, save_fleet_config


def _write(tmp_path, **options):
    model = {
        "time_col": "time_s",
        "axes": [{"name": "axis1", "input_col": "u", "output_col": "q", "gain": 2.0}],
        **options,
    }
    doc = {"schema": "smcid.fleet/1", "models": {"m": model}, "default_model": "m"}
    path = tmp_path / "fleet.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("timing", ["held", "sample"])
def test_input_timing_reaches_identify_and_round_trips(tmp_path, timing):
    config = load_fleet_config(_write(tmp_path, input_timing=timing))
    model = config.model_of("any robot")
    assert model.identify_options(model.axes[0])["input_timing"] == timing
    assert config.to_dict()["models"]["m"]["input_timing"] == timing


def test_input_timing_defaults_to_held(tmp_path):
    model = load_fleet_config(_write(tmp_path)).model_of("r")
    assert model.identify_options(model.axes[0])["input_timing"] == "held"


def test_an_unknown_input_timing_is_named(tmp_path):
    with pytest.raises(DataError, match=r"input_timing.*'delayed'.*one of held, sample"):
        load_fleet_config(_write(tmp_path, input_timing="delayed"))


def _scara_axes():
    # Rotary encoders in counts per rad, the vertical axis a linear scale in counts per mm.
    axes = [{"name": f"axis{i}", "input_col": f"u{i}", "output_col": f"q{i}"} for i in (1, 2, 3)]
    axes[2] |= {"counts_per_unit": 2000.0, "counts_unit": "mm"}
    return axes


def test_an_axis_may_have_its_own_output_unit_and_it_reaches_the_log(tmp_path):
    import numpy as np

    from smcid.identify.fleet._config import read_model_log

    path = _write(tmp_path, output_unit="counts", counts_per_unit=1e4, axes=_scara_axes())
    config = load_fleet_config(path)
    model = config.model_of("r")
    assert [a.output for a in model.axes[:2]] == [None, None]
    own = model.axes[2].output
    assert (own.unit, own.counts_per_unit, own.counts_unit) == ("counts", 2000.0, "mm")
    # Written back as read, and read again the same.
    save_fleet_config(config, path)
    assert json.loads(path.read_text(encoding="utf-8")) == config.to_dict()
    assert load_fleet_config(path).model_of("r") == model
    t = np.arange(200) / 1000.0
    table = np.column_stack([t, *[np.sin(9 * t + i) for i in range(3)] * 2])
    log = tmp_path / "log.csv"
    header = "time_s,u1,u2,u3,q1,q2,q3"
    np.savetxt(log, table, delimiter=",", header=header, comments="", fmt="%.17g")
    logs = read_model_log(log, model)
    assert [entry.linear for entry in logs] == [False, False, True]
    np.testing.assert_allclose(logs[0].y, table[:, 4] / 1e4)
    np.testing.assert_allclose(logs[2].y, table[:, 6] / 2000.0 * 1e-3)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"output_unit": "deg", "counts_per_unit": 5.0}, r"axes\[2\]: counts_per_unit=5.0 needs"),
        ({"output_unit": "furlong"}, r"axes\[2\].*output_unit"),
        ({"counts_unit": "inch"}, r"axes\[2\].*counts_unit"),
        ({"counts_per_unit": -1.0}, r"axes\[2\].*counts_per_unit"),
    ],
)
def test_a_bad_output_unit_of_an_axis_is_named(tmp_path, change, message):
    axes = _scara_axes()
    axes[2] = {k: v for k, v in axes[2].items() if k not in ("counts_per_unit", "counts_unit")}
    axes[2] |= change
    with pytest.raises(DataError, match=message):
        load_fleet_config(_write(tmp_path, output_unit="counts", counts_per_unit=1e4, axes=axes))


def test_a_model_unit_every_axis_overrides_is_not_checked(tmp_path):
    # The model says counts without a resolution; each axis gives its own: valid.
    axes = [{"name": "a", "input_col": "u", "output_col": "q", "output_unit": "deg"}]
    model = load_fleet_config(_write(tmp_path, output_unit="counts", axes=axes)).model_of("r")
    assert model.axes[0].output.unit == "deg"
    axes.append({"name": "b", "input_col": "u2", "output_col": "q2"})
    with pytest.raises(DataError, match=r"model 'm': output_unit='counts' needs counts_per_unit"):
        load_fleet_config(_write(tmp_path, output_unit="counts", axes=axes))
