"""Build any of the five validation controllers by name (as ``smcid validate --controllers``)."""

from __future__ import annotations

from smcid._common.errors import DataError
from smcid.smc_design.control._baselines import (
    ComputedTorqueController,
    PDController,
    paper_pd_gains,
)
from smcid.smc_design.control._smc import SlidingModeController
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import Controller

#: Every controller ``smcid validate --controllers`` accepts, in report order.
CONTROLLER_NAMES = ("smc", "smc-deadzone", "smc-plain", "pd", "ct")


def make_controller(name: str, gains: GainDesign | None, nominal_model: ScaraModel) -> Controller:
    """A fresh controller called ``name``.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLER_NAMES`.
    gains : GainDesign or None
        Switching gains; required by the three sliding-mode variants.
    nominal_model : ScaraModel
        The model computed torque believes in (e.g. without the payload); unused otherwise.

    Returns
    -------
    Controller
        A new controller: the paper's PD, critically damped computed torque on
        ``nominal_model``, or a sliding-mode variant of ``gains``.

    Raises
    ------
    DataError
        Unknown name (the valid names are listed), or an SMC variant without gains.
    """
    if name not in CONTROLLER_NAMES:
        raise DataError(f"controller={name!r} must be one of {', '.join(CONTROLLER_NAMES)}")
    if name == "pd":
        return PDController.from_gains(paper_pd_gains())
    if name == "ct":
        return ComputedTorqueController.critically_damped(nominal_model)
    if gains is None:
        raise DataError(f"controller={name!r} needs switching gains (gains=None)")
    return SlidingModeController(gains, variant=name)
