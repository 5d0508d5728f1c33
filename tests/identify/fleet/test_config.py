"""fleet.json's reader: the identification options it passes on, and its one-line errors."""

import json

import pytest

from identify.fleet.config import read_fleet_config
from smcid_common.errors import DataError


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
    config = read_fleet_config(_write(tmp_path, input_timing=timing))
    model = config.model_of("any robot")
    assert model.identify_options(model.axes[0])["input_timing"] == timing
    assert config.to_dict()["models"]["m"]["input_timing"] == timing


def test_input_timing_defaults_to_held(tmp_path):
    model = read_fleet_config(_write(tmp_path)).model_of("r")
    assert model.identify_options(model.axes[0])["input_timing"] == "held"


def test_an_unknown_input_timing_is_named(tmp_path):
    with pytest.raises(DataError, match=r"input_timing.*'delayed'.*one of held, sample"):
        read_fleet_config(_write(tmp_path, input_timing="delayed"))
