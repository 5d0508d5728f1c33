"""Empirical frequency responses and the Bode plot (smcid.identify._bode)."""

import control
import numpy as np
import pytest
from matplotlib.figure import Figure
from scipy import signal

from smcid.identify._bode import BodePlot, bode_plots, empirical_response, model_response, plot_bode
from smcid.identify._model import AxisModel, IdentifiedModel, parameter_units
from smcid.identify._parameters import ParameterEstimate
from smcid.sigcomp._signals import oatsp

J, B, FS = 0.01, 0.1, 1000.0


def _model(j=J, b=B, units=None):
    return AxisModel(
        name="axis1",
        method="sigcomp",
        k=1.0,
        parameters=ParameterEstimate(J=j, B=b),
        delay_s=0.0,
        fit_percent=None,
        fs_hz=FS,
        n_samples=0,
        units=units or {},
    )


@pytest.mark.parametrize("kind", ["velocity", "position"])
def test_compressed_response_matches_the_zoh_model(sim, kind):
    sig = oatsp(2048, 512, fs_hz=FS, periods=3, warmup=1)
    u = sig.waveform()
    y = (sim.zoh_velocity if kind == "velocity" else sim.zoh_position)(u, J=J, B=B)
    emp = empirical_response(sim.axis_log(u, y, kind), excitation=sig)
    assert emp.source == "compression"
    expected = model_response(_model(), emp.frequency_hz, fs_hz=FS, kind=emp.kind)
    np.testing.assert_allclose(
        emp.response, expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max()
    )


def test_h1_estimate_matches_the_model_where_coherent(sim):
    rng = np.random.default_rng(2)
    u = rng.standard_normal(40000)
    v = sim.zoh_velocity(u, J=J, B=B)
    y = v + 0.05 * np.std(v) * rng.standard_normal(v.size)
    emp = empirical_response(sim.axis_log(u, y, "velocity"))
    assert emp.source == "h1"
    good = emp.mask
    assert np.count_nonzero(good) > 100
    expected = model_response(_model(), emp.frequency_hz, fs_hz=FS)
    err = np.abs(emp.response - expected)[good]
    # within 4 sigma of the H1 random error everywhere it is reliable
    assert np.all(err < 4 * emp.std[good] + 1e-12)
    assert emp.frd().omega.size == np.count_nonzero(good)


def test_plot_bode_returns_handle_and_draws_on_given_axes(sim):
    rng = np.random.default_rng(3)
    u = signal.lfilter([1.0], [1.0, -0.5], rng.standard_normal(20000))
    v = sim.zoh_velocity(u, J=J, B=B) + 0.01 * rng.standard_normal(u.size)
    emp = empirical_response(sim.axis_log(u, v, "velocity"))
    fig = Figure()
    axes = tuple(fig.subplots(2, 1))
    plot = plot_bode(emp, _model(), reference=_model(0.012, 0.1), ax=axes)
    assert isinstance(plot, BodePlot)
    assert plot.figure is fig and plot.magnitude_axes is axes[0]
    assert {"measured", "model", "reference", "band"} <= set(plot.lines)


def test_plot_bode_accepts_a_python_control_frd():
    tf = _model().transfer_function()
    omega = 2 * np.pi * np.logspace(-1, 2, 50)
    frd = control.frd(tf, omega)
    plot = plot_bode(frd, _model())
    mag = plot.lines["model"][0].get_ydata()
    measured = plot.lines["measured"][0].get_ydata()
    np.testing.assert_allclose(mag, measured, rtol=1e-9)


def _tsp_plot(sim, kind="position"):
    sig = oatsp(2048, 512, fs_hz=FS, periods=3, warmup=1)
    u = sig.waveform()
    rng = np.random.default_rng(4)
    y = (sim.zoh_velocity if kind == "velocity" else sim.zoh_position)(u, J=J, B=B)
    y = y + 1e-6 * rng.standard_normal(y.size)
    units = parameter_units(linear=False, input_unit="V", physical=False)
    model = IdentifiedModel((_model(units=units),))
    truth = IdentifiedModel((_model(0.0102, 0.1, units=units),))
    (plot,) = bode_plots((sim.axis_log(u, y, kind),), model, excitation=sig, reference=truth)
    return plot


def test_bode_figure_is_readable(sim, figure_problems):
    plot = _tsp_plot(sim)
    assert figure_problems(plot.figure) == []


def test_bode_says_what_the_db_are_relative_to_and_names_the_truth(sim):
    plot = _tsp_plot(sim)
    assert plot.magnitude_axes.get_ylabel() == "|G| (dB re 1 (rad/s)/V)"
    labels = [t.get_text() for t in plot.figure.legends[0].get_texts()]
    model_label = next(t for t in labels if t.startswith("model: "))
    assert model_label == "model: J = 0.01 V·s²/rad, B = 0.1 V·s/rad"
    assert any(t.startswith("truth: J = 0.0102 V·s²/rad") for t in labels)
    assert not any("reference" in t for t in labels)


def test_bode_marks_the_band_where_the_sampled_model_phase_shows(sim):
    plot = _tsp_plot(sim)
    span = plot.lines["nyquist"]
    start, width = span.get_x(), span.get_width()
    assert start == pytest.approx(FS / 4) and start + width == pytest.approx(FS / 2)
    assert "fs/2" in span.get_label()
    # what the band marks: below it the sampled model is the continuous lag delayed by the
    # hold and the backward difference (half a sample each); in it, aliasing folds the phase
    line = plot.phase_axes.get_lines()[2]  # measured, masked, model: the model's phase
    f, phase = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    delayed = -np.degrees(np.arctan(2 * np.pi * f * J / B)) - 360.0 * f / FS
    assert np.max(np.abs(phase - delayed)[f < FS / 10]) < 1.0
    assert np.max(np.abs(phase - delayed)[f > FS / 4]) > 45.0
    # and at fs/2 every sampled response is real: a multiple of 180°
    at_nyquist = model_response(_model(), np.array([FS / 2]), fs_hz=FS, kind="position-difference")
    assert abs(at_nyquist.imag[0]) < 1e-9 * abs(at_nyquist.real[0])


def test_bode_response_carries_its_unit(sim):
    rng = np.random.default_rng(5)
    u = rng.standard_normal(20000)
    v = sim.zoh_velocity(u, J=J, B=B)
    emp = empirical_response(sim.axis_log(u, v, "velocity"))
    assert emp.unit == "(rad/s)/V" and emp.to_dict()["unit"] == "(rad/s)/V"
