"""Every validation and report figure is readable: no overlapping labels, legends off the data.

Checked from the figure objects with matplotlib's own bounding boxes (``figure_problems`` in
the shared conftest), at the size the report shows them, for every plot kind; plus what each
plot kind is built to show (the symmetric log scale, the chattering band, the phase plane's
off-scale lines, one colour per controller in every figure).
"""

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgb
from matplotlib.ticker import LinearLocator

from smcid.smc_design.evaluation._validation import validate
from smcid.smc_design.reporting._plots import (
    plot_control_input,
    plot_envelope_series,
    plot_phase_plane,
    plot_tracking_errors,
    validation_figure_makers,
)
from smcid.smc_design.reporting._style import CONTROLLER_STYLES, FIGURE_WIDTH_IN, controller_style

KINDS = ("tracking_errors", "ee_error", "control_input", "chattering", "phase_plane")


@pytest.fixture(scope="module")
def validation(scara_design, scara_params):
    return validate(scara_design.design, params=scara_params)


@pytest.fixture(scope="module")
def makers(validation, scara_design, scara_params):
    return validation_figure_makers(validation, scara_design.design, scara_params)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("payload", ["0kg", "8kg"])
def test_validation_figure_is_readable(makers, figure_problems, kind, payload):
    handle = makers[f"{kind}_paper-sim_{payload}"]()
    assert handle.figure.get_size_inches()[0] == pytest.approx(FIGURE_WIDTH_IN)
    assert figure_problems(handle.figure) == []


def test_envelope_figure_is_readable(scara_design, figure_problems):
    env = scara_design.envelope
    series = {
        float(m): np.stack([a.F_series[j] for a in env.axes]) for j, m in enumerate(env.payloads_kg)
    }
    handle = plot_envelope_series(
        np.asarray(env.t_s), series, [a.F_min for a in env.axes], [a.F_max for a in env.axes]
    )
    handle.figure.suptitle("disturbance F(t)")
    assert figure_problems(handle.figure) == []


def test_the_readability_check_catches_overlaps_and_a_legend_on_the_data(
    validation, figure_problems
):
    sims = {"smc": validation.simulation("smc", 8.0), "pd": validation.simulation("pd", 8.0)}
    handle = plot_tracking_errors(sims, axis_indices=(0,))
    panel = handle.axes[0]
    panel.set_yscale("linear")
    panel.yaxis.set_major_locator(LinearLocator(60))
    panel.legend(loc="center", fontsize=40, markerscale=10)
    problems = figure_problems(handle.figure)
    assert any("overlaps" in p and "tick" in p for p in problems)
    assert any("covers" in p for p in problems)


def test_tracking_errors_use_a_symmetric_log_scale_spanning_every_run(validation):
    sims = {name: validation.simulation(name, 8.0) for name in ("smc", "pd", "ct")}
    handle = plot_tracking_errors(sims)
    for panel, i in zip(handle.axes, range(4), strict=True):
        assert panel.get_yscale() == "symlog"
        low, high = panel.get_ylim()
        for sim in sims.values():
            e = 1e3 * (np.asarray(sim.q)[i] - np.asarray(sim.qd)[i])
            assert low <= e.min() and e.max() <= high
        # the linear band lies below every run's peak error: no trace is flattened onto zero
        linthresh = panel.yaxis.get_transform().linthresh
        peaks = [
            np.max(np.abs(1e3 * (np.asarray(s.q)[i] - np.asarray(s.qd)[i]))) for s in sims.values()
        ]
        assert linthresh < min(peaks)


def test_control_input_draws_a_chattering_law_as_a_band_beneath_the_others(validation):
    sims = {name: validation.simulation(name, 8.0) for name in ("smc-plain", "pd", "ct")}
    handle = plot_control_input(sims, zoom_s=0.02)
    main, zoom = handle.axes[0], handle.axes[4]
    bands = [c for c in main.collections if isinstance(c, PolyCollection)]
    assert [b.get_label() for b in bands] == ["smc-plain (min–max band)"]
    band_z = bands[0].get_zorder()
    smooth = [ln for ln in main.lines if ln.get_label() in ("pd", "ct")]
    assert len(smooth) == 2 and all(ln.get_zorder() > band_z for ln in smooth)
    # the band holds the plain law's extremes; the zoom shows its samples themselves
    u = np.asarray(sims["smc-plain"].u)[0]
    vertices = bands[0].get_paths()[0].vertices[:, 1]
    assert vertices.min() == pytest.approx(u.min()) and vertices.max() == pytest.approx(u.max())
    t0, t1 = zoom.get_xlim()
    assert t1 - t0 == pytest.approx(0.02)
    assert len(zoom.lines) == 3


def test_phase_plane_legend_lists_only_the_lines_in_view(validation, scara_design):
    gains = scara_design.design.axes[1]
    sim = validation.simulation("smc", 8.0)
    handle = plot_phase_plane(
        sim, c=gains.c, axis_index=1, eps=gains.eps, dead_zone_d=gains.dead_zone_D, label="smc"
    )
    panel = handle.axes[0]
    legend = panel.get_legend()
    listed = [t.get_text() for t in legend.get_texts()]
    y0, y1 = panel.get_ylim()
    for line in handle.lines[2:]:
        y = line.get_ydata()
        in_view = max(y) >= y0 and min(y) <= y1
        name = line.get_label()
        if not name.startswith("_"):
            assert in_view and name in listed
    off = legend.get_title().get_text()
    eps_line = next(ln for ln in handle.lines if ln.get_linestyle() == ":")
    eps_in_view = max(eps_line.get_ydata()) >= y0 and min(eps_line.get_ydata()) <= y1
    assert ("|s| = ε" in off) == (not eps_in_view)
    assert ("|s| = ε" in listed) == eps_in_view


def test_each_controller_has_one_colour_in_every_figure(makers):
    colours = {name: style.color for name, style in CONTROLLER_STYLES.items()}
    assert len(set(colours.values())) == len(colours)
    for stem in (
        "tracking_errors_paper-sim_8kg",
        "ee_error_paper-sim_8kg",
        "chattering_paper-sim_8kg",
    ):
        handle = makers[stem]()
        for line in handle.lines:
            if line.get_label() in colours:
                assert line.get_color() == colours[line.get_label()], (stem, line.get_label())


#: Linear RGB -> LMS cone responses (Viénot, Brettel & Mollon 1999).
_LMS = np.array(
    [[17.8824, 43.5161, 4.11935], [3.45565, 27.1554, 3.86714], [0.0299566, 0.184309, 1.46709]]
)


def _as_deuteranope_sees(color):
    """Linear RGB of ``color`` as a deuteranope sees it (the M cone response replaced)."""
    rgb = np.array(to_rgb(color))
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    lms = _LMS @ linear
    lms[1] = 0.494207 * lms[0] + 1.24827 * lms[2]
    return np.linalg.solve(_LMS, lms)


def _closest_pair(colors):
    seen = [_as_deuteranope_sees(c) for c in colors]
    return min(np.linalg.norm(a - b) for i, a in enumerate(seen) for b in seen[i + 1 :])


def test_the_controller_colours_stay_apart_for_a_deuteranope():
    assert _closest_pair([controller_style(n).color for n in CONTROLLER_STYLES]) > 0.15
    # the yardstick rejects what it should: matplotlib's default green and red merge
    assert _closest_pair(["C2", "C3"]) < 0.15
