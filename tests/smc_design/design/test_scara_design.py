"""The design on the built-in SCARA: payload range, and model axes matched to the plant."""

import dataclasses

import pytest

from smcid._common.errors import DataError
from smcid.smc_design.design._scara_design import design_for_scara


def test_design_for_scara_uses_the_payload_range(scara):
    model, _, design = scara
    result = design_for_scara(model, payload_max_kg=4.0)
    assert result.envelope.payloads_kg == (0.0, 1.0, 2.0, 3.0, 4.0)
    assert [a.c for a in result.design.axes] == [15.0, 15.0, 12.0, 20.0]
    # a lighter payload range narrows axis 3's gravity envelope
    assert result.design.axis("axis3").F_min > design.axis("axis3").F_min
    with pytest.raises(DataError, match=r"payload_max_kg=nan must be a finite number >= 0"):
        design_for_scara(model, payload_max_kg=float("nan"))


def test_model_axes_are_matched_to_the_plant_by_name(scara):
    """A model.json listing axis3, axis1, axis4, axis2 designs the same gains per axis."""
    import dataclasses

    model, _, design = scara
    shuffled = dataclasses.replace(
        model, axes=tuple(model.axis(n) for n in ("axis3", "axis1", "axis4", "axis2"))
    )
    result = design_for_scara(shuffled)
    assert result.design.names == design.names
    assert result.design.to_dict() == design.to_dict()
    renamed = dataclasses.replace(
        model,
        axes=tuple(dataclasses.replace(a, name=f"joint{i}") for i, a in enumerate(model.axes)),
    )
    warned = design_for_scara(renamed).design
    assert warned.names == ("joint0", "joint1", "joint2", "joint3")
    assert warned.warnings[0] == (
        "model axes joint0, joint1, joint2, joint3 are not named axis1, axis2, axis3, axis4: "
        "they are taken as the plant's axes in file order"
    )


def test_paper_experiment_axes_1_and_2_give_table4_asymmetric_m1(scara_params):
    """§4 drives axes 1 and 2 along paper-exp, the others held: M1 leans opposite ways.

    Table 4's M1 of axis 1 is larger for one sign of s (0.0625 / -0.1719), of axis 2 for the
    other (0.156 / -0.0547): the one-signed friction of a one-way move and the coupling push
    the two axes' envelopes to opposite sides. The magnitudes' pattern, not the signs, carries
    over (docs/method.md §8.9). It is the pattern of the move's own envelope, which Table 4's
    design used; the design then also covers Coulomb friction of either sign where the closed
    loop may reverse the velocity (§8.5, the start and the end of every move), which widens
    axis 2's envelope to both sides: its M1 no longer leans, axis 1's still does.
    """
    from smcid.smc_design.design._envelope import disturbance_envelope
    from smcid.smc_design.design._options import DesignOptions
    from smcid.smc_design.design._scara_design import _restricted
    from smcid.smc_design.design._synthesis import design_gains
    from smcid.smc_design.plant._scara import ScaraModel
    from smcid.smc_design.plant._trajectory import hold_axes, paper_trajectory
    from smcid.smc_design.workflows._experiments import true_model

    start = paper_trajectory("paper-exp", scara_params).start
    model = true_model(ScaraModel(scara_params), start, rel_stderr=0.01)
    result = design_for_scara(
        model, trajectory="paper-exp", axes=("axis1", "axis2"), slopes=4.0, params=scara_params
    )
    assert result.design.names == ("axis1", "axis2")
    assert result.envelope.names == ("axis1", "axis2")
    # the move's own envelope (held axes 3-4), designed as Table 4 was
    move = hold_axes(paper_trajectory("paper-exp", scara_params), [2, 3])
    own = disturbance_envelope(scara_params, model, move, payload_range_kg=(0.0, 8.0))
    two = dataclasses.replace(model, axes=model.axes[:2])
    options = [DesignOptions(u_limit_v=10.0)] * 2
    envelope = _restricted(own, ("axis1", "axis2"))
    table4 = design_gains(two, envelope, slopes=4.0, options=options)
    leaning = []
    for g in table4.axes:
        assert g.M1S.pos < 0 < g.M1S.neg
        big, small = sorted((abs(g.M1S.pos), abs(g.M1S.neg)), reverse=True)
        assert big > 1.4 * small
        leaning.append(abs(g.M1S.pos) > abs(g.M1S.neg))
    assert leaning == [True, False]
    # the design's envelope holds the move's, widened for the friction reversal
    for mine, move_own in zip(result.envelope.axes, envelope.axes, strict=True):
        assert mine.F_min <= move_own.F_min and mine.F_max >= move_own.F_max
    axis1, axis2 = result.design.axes
    assert abs(axis1.M1S.pos) > 1.2 * abs(axis1.M1S.neg)
    assert abs(axis2.M1S.pos) == pytest.approx(abs(axis2.M1S.neg), rel=0.01)
    # the coupling rows are cut to the designed axes
    assert all(len(a.input_coupling) == 2 for a in result.envelope.axes)


def test_a_model_of_some_axes_designs_those_with_the_others_held(scara, scara_params):
    model, _, design = scara
    one = dataclasses.replace(model, axes=(model.axis("axis2"),))
    result = design_for_scara(one, params=scara_params)
    assert result.design.names == ("axis2",)
    assert result.design.axis("axis2").c == 15.0  # Table 2's slope of axis 2
    # axis 2 alone, the others held still: a smaller envelope than along the whole move
    alone, moving = result.design.axis("axis2"), design.axis("axis2")
    assert alone.F_max - alone.F_min < moving.F_max - moving.F_min
    chosen = design_for_scara(model, axes=("axis4", "axis2"), slopes=(10.0, 12.0))
    assert chosen.design.names == ("axis2", "axis4")
    with pytest.raises(DataError, match=r"axes: 'axis3' is not in the model \(axis2\)"):
        design_for_scara(one, axes=("axis3",))
    with pytest.raises(DataError, match=r"axes=axis1,axis1 must list one or more axes, each once"):
        design_for_scara(model, axes=("axis1", "axis1"))
    other = dataclasses.replace(model, axes=(dataclasses.replace(model.axes[0], name="x"),))
    with pytest.raises(DataError) as info:
        design_for_scara(other)
    assert str(info.value) == (
        "model axes x are not the built-in robot's axes (axis1, axis2, axis3, axis4); name them "
        "so, or describe your own machine with --plant plant.json"
    )
