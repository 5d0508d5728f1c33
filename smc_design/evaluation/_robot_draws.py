"""The robots of the robot's Monte-Carlo validation: each axis' J and B spread and the draws.

N virtual robots whose inertial parameters (link mass, link inertia, rotor inertia) of axis i
are scaled by ``a_i`` and whose damping parameters (link viscosity, rotor damping, back-EMF
constant, i.e. every term of B_i) by ``b_i``, with ``a_i ~ N(1, σ_J,i/J_i)`` and
``b_i ~ N(1, σ_B,i/B_i)`` truncated to ±``BOX_SIGMA``; the payload uniform over a range. The
spreads (:func:`uncertainty_sigmas`) come from the model's standard errors when the model is
given, else from the identified standard errors the gains carry, else from the design's box
read as ±3σ (:mod:`smcid.smc_design.evaluation._validation` runs the draws).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smcid.identify._model import IdentifiedModel
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.plant._params import ScaraParams
from smcid.smc_design.plant._scara import ScaraModel

#: Monte-Carlo draws are truncated at this many standard deviations; a box read as ±this.
BOX_SIGMA = 3.0


@dataclass(frozen=True)
class Uncertainty:
    """Relative one-sigma spread of each axis' J and B for the Monte Carlo, and its source.

    ``source`` is ``"model"`` (identified standard errors), ``"gains_identified"`` (the same
    standard errors as carried in gains.json) or ``"gains_box"`` (the design's J/B box read
    as ±3σ; the J box also holds the inertia's change with pose and payload, so it overstates
    σ_J: a conservative fallback for gains that carry no standard errors).
    """

    j_sigma_rel: tuple[float, ...]
    b_sigma_rel: tuple[float, ...]
    source: str


def uncertainty_sigmas(gains: GainDesign, model: IdentifiedModel | None = None) -> Uncertainty:
    """Relative spreads of J and B per axis: ``model``'s stderrs, else the gains', else their box.

    Parameters
    ----------
    gains : GainDesign
        Supplies the J/B box (``J_range``, ``B_range``) when ``model`` is None.
    model : IdentifiedModel, optional
        Identified J, B with standard errors, one axis per gains axis (matched by name).

    Returns
    -------
    Uncertainty
        0 where a standard error is None or the gains carry no finite box. The gains'
        identified standard errors are used only when every axis carries them.

    Raises
    ------
    DataError
        ``model`` lacks an axis of the gains.
    """
    if model is not None:
        axes = [model.axis(a.name) for a in gains.axes]
        return Uncertainty(
            tuple(float(a.J_stderr or 0.0) / a.J for a in axes),
            tuple(float(a.B_stderr or 0.0) / a.B for a in axes),
            "model",
        )
    identified = [a.identified for a in gains.axes]
    if all(v is not None for v in identified):
        return Uncertainty(
            tuple(float(v.J_stderr or 0.0) / v.J for v in identified),
            tuple(float(v.B_stderr or 0.0) / v.B for v in identified),
            "gains_identified",
        )

    def rel(box: tuple[float, float]) -> float:
        low, high = box
        if not (math.isfinite(low) and math.isfinite(high)) or high + low <= 0:
            return 0.0
        return (high - low) / (high + low) / BOX_SIGMA

    return Uncertainty(
        tuple(rel(a.J_range) for a in gains.axes),
        tuple(rel(a.B_range) for a in gains.axes),
        "gains_box",
    )


def perturbed_params(params: ScaraParams, j_scale: np.ndarray, b_scale: np.ndarray) -> ScaraParams:
    """The robot with axis i's inertia parameters times ``j_scale[i]``, damping ``b_scale[i]``.

    Inertial: link mass, link inertia, rotor inertia. Damping: link viscosity, rotor damping and
    the back-EMF constant (so every term of the axis' total viscous damping scales alike; the
    input gain k is unchanged).
    """
    return params.replace(
        link_mass_kg=params.link_mass_kg * j_scale,
        link_inertia_kgm2=params.link_inertia_kgm2 * j_scale,
        motor_inertia_kgm2=params.motor_inertia_kgm2 * j_scale,
        link_viscosity=params.link_viscosity * b_scale,
        motor_damping=params.motor_damping * b_scale,
        emf_constant=params.emf_constant * b_scale,
    )


def draw_robots(
    params: ScaraParams,
    uncertainty: Uncertainty,
    *,
    n_draws: int,
    payload_range_kg: tuple[float, float],
    seed: int,
) -> list[ScaraModel]:
    """``n_draws`` perturbed robots with random payloads (see the module docstring)."""
    rng = np.random.default_rng(seed)
    j_sigma = np.array(uncertainty.j_sigma_rel)
    b_sigma = np.array(uncertainty.b_sigma_rel)
    n_axes = len(j_sigma)
    z = np.clip(rng.standard_normal((n_draws, 2, n_axes)), -BOX_SIGMA, BOX_SIGMA)
    payloads = rng.uniform(payload_range_kg[0], payload_range_kg[1], n_draws)
    return [
        ScaraModel(
            perturbed_params(params, 1.0 + j_sigma * z[i, 0], 1.0 + b_sigma * z[i, 1]),
            payload_kg=float(payloads[i]),
        )
        for i in range(n_draws)
    ]
