"""The slide of the quiet-law acceptance: one linear axis with its real 1e-5 m encoder.

J 3.2 kg (6.4 kg at full load), B 18 N·s/m, Coulomb friction 4 N, a 5 A drive of 10 N/A, read
by a 1e-5 m encoder at 1 kHz. ``slide_design()`` designs it as a user would: a slope of
``SLOPE`` 1/s with the term in s it needs (``--slope 20 --s-gain auto``).
"""

from smcid.identify._model import model_from_dict
from smcid.smc_design.design._plant_design import design_for_plant
from smcid.smc_design.plant._description import plant_from_dict

MODEL = {"schema": "smcid.model/1", "axes": [{
    "name": "slide", "method": "idim", "k": 10.0, "J": 3.2, "J_stderr": 0.005, "B": 18.0,
    "B_stderr": 0.05, "Fc": 4.0, "Fc_stderr": 0.02, "offset": 0.0, "offset_stderr": 0.01,
    "delay_s": 0.0, "fit_percent": 98.0, "fs_hz": 1000.0, "n_samples": 30000,
    "units": {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"}, "warnings": [],
    "input_timing": "held", "input_unit": "A"}]}  # fmt: skip
AXIS = {"name": "slide", "linear": True, "F_min": -10.0, "F_max": 10.0, "qd_max": 0.3,
        "qdd_max": 2.0, "u_max": 5.0, "range": [0.0, 0.5], "force_unit": "N",
        "J_range": [3.2, 6.4]}  # fmt: skip
ENCODER_STEP = 1e-5
SLOPE = 20.0


def slide_plant(**extra):
    """The slide's plant description, with ``extra`` axis keys (a measurement, ...)."""
    return plant_from_dict({"schema": "smcid.plant/1", "axes": [{**AXIS, **extra}]})


def slide_design(step=ENCODER_STEP, **options):
    """(model, plant, gains) of the slide with an encoder of ``step`` m."""
    model = model_from_dict(MODEL)
    plant = slide_plant(measurement={"encoder_step": step})
    options = {"slopes": SLOPE, "s_gain": "auto", **options}
    return model, plant, design_for_plant(model, plant, **options).design
