"""The report of a design on a described plant: sections, units per axis, the F histogram."""

import dataclasses

import pytest
from matplotlib.figure import Figure

from smcid.identify._quality import quality_failures
from smcid.smc_design.design._disturbance_log import estimate_disturbance
from smcid.smc_design.evaluation._axis_validation import validate_plant
from smcid.smc_design.reporting._document import BulletList, Heading, Image, Table
from smcid.smc_design.reporting._plant_plots import plot_disturbance_histogram
from smcid.smc_design.reporting._plant_report import plant_report_document, write_plant_report


@pytest.fixture(scope="module")
def estimate(arm_work_log, arm_model_of):
    return estimate_disturbance(arm_work_log.log, arm_model_of())


def test_histogram_draws_the_range_and_the_bounds_into_a_given_axes(estimate):
    figure = Figure()
    ax = figure.subplots()
    handle = plot_disturbance_histogram(estimate, ax=ax)
    assert handle.axes == (ax,) and handle.figure is figure
    positions = [line.get_xdata()[0] for line in handle.lines]
    assert positions == [estimate.F_min_nominal, estimate.F_max_nominal, estimate.F_min,
                         estimate.F_max]  # fmt: skip
    assert ax.get_xlabel() == "F arm (N·m)"
    assert ax.get_xlim()[0] <= estimate.F_min and ax.get_xlim()[1] >= estimate.F_max


def test_the_plant_report_holds_every_section_with_each_axis_units(two_axis, estimate, tmp_path):
    model, plant, design = two_axis
    validation = validate_plant(design, plant, controllers=["smc", "pd"], model=model)
    document = plant_report_document(design, validation, model=model, disturbance=[estimate])
    headings = [b.text for b in document.blocks if isinstance(b, Heading)]
    for name in ("Summary", "Identification evidence", "Plant", "Measured disturbance",
                 "Switching gains and the existence condition (Eq. 15)",
                 "Validation in simulation", "Sign convention"):  # fmt: skip
        assert name in headings
    tables = [b for b in document.blocks if isinstance(b, Table)]
    gains_headers = [t.headers for t in tables if t.headers[0] == "branch"]
    assert "φα (V/rad)" in gains_headers[0] and "φα (V/m)" in gains_headers[1]  # arm, slide
    images = [b.name for b in document.images()]
    assert "disturbance_arm" in images and "tracking_errors" in images
    files = write_plant_report(design, validation, tmp_path / "r.html", model=model)
    assert files.html_path.read_text().count("<img") == len(files.image_paths)
    text = files.markdown_path.read_text()
    # Eq. 15's margins, the two existence checks, the sign changes at rest, the identification
    assert "PASS: the gains meet all 5 sign-off checks." in text
    assert all(isinstance(b, Image) for b in document.images())


def test_the_phase_plane_labels_the_unit_its_ticks_are_in(two_axis):
    """The ticks read in mrad and mm (SI × 1000): the labels must say so for every axis."""
    from smcid.smc_design.reporting._plant_plots import plant_validation_figures
    from smcid.smc_design.reporting._plots import plot_phase_plane

    model, plant, design = two_axis
    validation = validate_plant(design, plant, controllers=["smc"], model=model)
    figures = plant_validation_figures(validation, design)
    panels = figures["phase_plane"].axes
    for panel, unit, name in zip(panels, ("mrad", "mm"), ("arm", "slide"), strict=True):
        assert panel.get_xlabel() == f"e {name} ({unit})"
        assert panel.get_ylabel() == f"de/dt {name} ({unit}/s)"
        assert panel.xaxis.get_major_formatter()(1e-3, 0) == "1"  # 1e-3 m reads 1 mm
    # An off-scale line is named in the axis' own unit, also for a linear axis that is not
    # the SCARA's axis 3.
    slide = design.axes[1]
    handle = plot_phase_plane(validation.simulations[0], c=slide.c, axis_index=1,
                              eps=1e3 * slide.eps, linear=True)  # fmt: skip
    assert "mm/s" in handle.axes[0].get_legend().get_title().get_text()


def test_a_model_whose_identification_failed_fails_the_sign_off_with_the_cause(two_axis):
    """identify exits 3 on a relative J standard error above 20 %: the report says FAIL."""
    model, plant, design = two_axis
    arm = model.axes[0]
    loose = dataclasses.replace(
        arm, parameters=dataclasses.replace(arm.parameters, J_stderr=0.3 * arm.J)
    )
    failed = dataclasses.replace(model, axes=(loose, *model.axes[1:]))
    assert quality_failures(loose)  # what made identify exit 3
    validation = validate_plant(design, plant, controllers=["smc"], model=failed)
    document = plant_report_document(design, validation, model=failed)
    verdict = next(b.text for b in document.blocks if getattr(b, "css_class", None) == "verdict")
    assert verdict.startswith("FAIL: 1 of 5 sign-off checks fail: identification quality")
    steps = next(b for b in document.blocks if isinstance(b, BulletList))
    assert any(step.startswith("re-identify: axis 'arm'") for step in steps.items)
