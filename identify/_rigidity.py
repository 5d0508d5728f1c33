"""Is the axis rigid? The compression fit's own adequacy, and rigid against two-mass.

The rigid fit of a compressed response (:mod:`smcid.identify._fit`) reports its reduced
chi-square with the per-bin variances the compression measured, and its delay. Both say when
the rigid model is wrong (docs/method.md §12.3):

* **a resonance pair**: the two-mass model (:mod:`smcid.identify._twomass`) is fitted to the same
  bins with the same weights; the likelihood-ratio statistic ``LR = (chi2_rigid - chi2_2m) /
  max(1, chi2_red_2m)`` is significant when it exceeds the chi-square (4 degrees of freedom:
  the pair's four numbers) quantile at ``1 - ALPHA / K``, K the bins fitted (a Bonferroni bound
  over the frequencies where a pair could sit, which the rigid model does not have), and the
  pair is material when it moves the response by at least :data:`PAIR_MATERIAL_DB` somewhere
  in the fitted band, with both frequencies inside it and a physical decomposition;
* **an acausal delay**: a delay below ``-max(DELAY_SIGMAS sigma, DELAY_MATERIAL_SAMPLES Ts)``
  (the hold is modelled exactly and drives only add delay: a fit that needs to look ahead is
  explaining a phase lead it has no term for, the zeros of an anti-resonance);
* **a misfit far above the noise**: a reduced chi-square above :data:`CHI2_FAR` *and* a model
  error material against the response, an RMS relative misfit beyond the noise above
  :data:`MISFIT_MATERIAL` where the response stands above its noise.

``model="auto"`` takes the two-mass model when the pair is significant and material; the rigid
model otherwise. A rigid model that fails one of the checks fails the quality check (exit 3),
naming the likely cause (the resonance and its frequency where the two-mass fit finds one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from smcid._common.errors import DataError, InsufficientExcitationError

from ._fit import VARIANCE_SMOOTHING_BINS, FirstOrderFit, _bin_sigma, _response, _usable_bins
from ._twomass import TwoMassFit, physical_problems
from ._twomass_fit import fit_two_mass

MODELS = ("auto", "rigid", "two-mass")
#: Family-wise false-alarm rate of the likelihood-ratio test over the K fitted bins.
ALPHA = 0.01
#: A resonance pair is material when N/D moves the response by this much (dB) in the band.
PAIR_MATERIAL_DB = 1.0
#: A negative delay fails beyond this many standard errors ...
DELAY_SIGMAS = 3.0
#: ... and beyond this many samples.
DELAY_MATERIAL_SAMPLES = 0.25
#: A reduced chi-square far above 1: the misfit's RMS twice the noise's.
CHI2_FAR = 4.0
#: ... counts only with an RMS relative model error beyond the noise above this share,
MISFIT_MATERIAL = 0.05
#: ... over the bins whose power stands this many times above their noise variance.
CLEAR_SNR = 100.0


@dataclass(frozen=True)
class RigidityCheck:
    """The compression fit's adequacy and the choice between rigid and two-mass.

    Attributes
    ----------
    model : str
        The model chosen: ``"rigid"`` or ``"two-mass"``.
    requested : str
        ``"auto"``, ``"rigid"`` or ``"two-mass"``.
    rigid_chi2_reduced : float or None
        The rigid fit's reduced chi-square (None without scatter).
    rigid_misfit : float or None
        Its RMS relative model error beyond the noise, over the bins where the response stands
        20 dB above its noise (a share; 0 when the noise explains the misfit).
    delay_s, delay_stderr_s : float, float or None
        The rigid fit's delay and its standard error, s.
    two_mass : TwoMassFit or None
        The two-mass fit of the same bins (None when none could be made; ``note`` says why).
    lr_statistic, lr_threshold : float or None
        The likelihood-ratio statistic and its threshold (see the module notes).
    pair_effect_db : float or None
        The largest change of the response (dB) the fitted pair makes inside the band.
    pair_in_band : bool
        Both fitted frequencies lie inside the fitted band and the physical decomposition holds.
    failures : tuple of str
        Why the chosen model fails the quality check (empty when it passes).
    note : str or None
        Why no two-mass fit was made, or why it was not taken.
    rigid_J, rigid_B : float or None
        The rigid fit's J and B (model units), which the Bode plot draws beside the two-mass
        fit.
    """

    model: str
    requested: str
    rigid_chi2_reduced: float | None
    rigid_misfit: float | None
    delay_s: float
    delay_stderr_s: float | None
    two_mass: TwoMassFit | None
    lr_statistic: float | None
    lr_threshold: float | None
    pair_effect_db: float | None
    pair_in_band: bool
    failures: tuple[str, ...]
    note: str | None = None
    rigid_J: float | None = None
    rigid_B: float | None = None

    @property
    def pair_significant(self) -> bool:
        """The likelihood ratio says the pair is significant, and it is material and in band."""
        return (
            self.lr_statistic is not None
            and self.lr_threshold is not None
            and self.lr_statistic > self.lr_threshold
            and self.pair_in_band
            and (self.pair_effect_db or 0.0) >= PAIR_MATERIAL_DB
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (model.json ``diagnostics.rigidity``)."""
        pair = None
        if self.two_mass is not None:
            p = self.two_mass.parameters
            pair = {
                "f_ar_hz": p.f_ar_hz,
                "f_r_hz": p.f_r_hz,
                "zeta_ar": p.zeta_ar,
                "zeta_r": p.zeta_r,
                "chi2_reduced": self.two_mass.chi2_reduced,
            }
        return {
            "model": self.model,
            "requested": self.requested,
            "rigid_chi2_reduced": self.rigid_chi2_reduced,
            "rigid_misfit": self.rigid_misfit,
            "delay_s": self.delay_s,
            "delay_stderr_s": self.delay_stderr_s,
            "lr_statistic": self.lr_statistic,
            "lr_threshold": self.lr_threshold,
            "pair_effect_db": self.pair_effect_db,
            "pair_in_band": self.pair_in_band,
            "pair_significant": self.pair_significant,
            "two_mass_pair": pair,
            "rigid_fit": {
                "J": _finite_or_none(self.rigid_J),
                "B": _finite_or_none(self.rigid_B),
                "delay_s": float(self.delay_s),
            },
            "two_mass_fit": None if self.two_mass is None else self.two_mass.to_dict(),
            "thresholds": {
                "alpha": ALPHA,
                "pair_material_db": PAIR_MATERIAL_DB,
                "delay_sigmas": DELAY_SIGMAS,
                "delay_material_samples": DELAY_MATERIAL_SAMPLES,
                "chi2_far": CHI2_FAR,
                "misfit_material": MISFIT_MATERIAL,
            },
            "failed": bool(self.failures),
            "failures": list(self.failures),
            "note": self.note,
        }


def check_rigidity(
    frequency_hz: np.ndarray,
    response: np.ndarray,
    *,
    rigid: FirstOrderFit,
    fs_hz: float,
    variance: np.ndarray | None,
    mask: np.ndarray | None = None,
    k: float = 1.0,
    kind: str = "velocity",
    smoothing_bins: int = VARIANCE_SMOOTHING_BINS,
    model: str = "auto",
    axis: str = "axis",
) -> RigidityCheck:
    """Judge the rigid fit of a compressed response and choose rigid or two-mass.

    Parameters
    ----------
    frequency_hz, response, variance, mask, kind, smoothing_bins
        The bins the rigid fit used, as :func:`smcid.identify._fit.fit_first_order` takes them
        (Hz, output units per input unit, their variance).
    rigid : FirstOrderFit
        The rigid fit of those bins.
    fs_hz : float
        Sampling rate, Hz.
    k : float
        Drive gain.
    model : str
        ``"auto"``, ``"rigid"`` or ``"two-mass"`` (see the module notes).
    axis : str
        Axis name, for the messages.

    Returns
    -------
    RigidityCheck

    Raises
    ------
    DataError
        ``model`` is not one of :data:`MODELS`.
    InsufficientExcitationError
        ``model="two-mass"`` and no two-mass model can be fitted to the bins.
    """
    if model not in MODELS:
        raise DataError(f"model={model!r} must be one of {', '.join(MODELS)}")
    f = np.asarray(frequency_hz, dtype=float)
    g_all = np.asarray(response, dtype=complex)
    use = _usable_bins(f, fs_hz, mask)
    g = g_all[use]
    omega = 2.0 * np.pi * f[use] / fs_hz
    weighted = variance is not None
    sigma = _bin_sigma(variance, use, g, smoothing_bins)
    rigid_model = _response(
        omega,
        c=k / rigid.B,
        tau_samples=rigid.J / rigid.B * fs_hz,
        delay_samples=rigid.delay_s * fs_hz,
        kind=kind,
    )
    misfit = _relative_misfit(g, rigid_model, sigma) if weighted else None
    two_mass, note = None, None
    try:
        if not (rigid.J > 0 and rigid.B > 0):
            # The quality check names the unphysical rigid fit; a two-mass model needs J, B > 0.
            raise InsufficientExcitationError(
                f"the rigid fit (J={rigid.J:.4g}, B={rigid.B:.4g}) is not physical"
            )
        two_mass = fit_two_mass(
            f, g_all, fs_hz=fs_hz, variance=variance, mask=mask, k=k, kind=kind,
            smoothing_bins=smoothing_bins, rigid=rigid,
        )  # fmt: skip
    except InsufficientExcitationError as exc:
        if model == "two-mass":
            raise InsufficientExcitationError(f"axis {axis!r}: --model two-mass: {exc}") from None
        note = f"no two-mass fit: {exc}"
    lr, threshold, effect, in_band = None, None, None, False
    if two_mass is not None:
        band = (float(f[use].min()), float(f[use].max()))
        effect = _pair_effect_db(two_mass, f[use])
        p = two_mass.parameters
        wrong = physical_problems(two_mass.physical(), tolerance=_damping_tolerance(two_mass))
        in_band = band[0] <= p.f_ar_hz < p.f_r_hz <= band[1] and not wrong
        if wrong and note is None:
            note = f"the two-mass fit is not physical ({', '.join(wrong)})"
        if weighted and rigid.chi2_reduced is not None and two_mass.chi2_reduced is not None:
            n_res = 2 * g.size
            chi2_rigid = rigid.chi2_reduced * (n_res - 3)
            chi2_two = two_mass.chi2_reduced * (n_res - 7)
            lr = (chi2_rigid - chi2_two) / max(1.0, two_mass.chi2_reduced)
            threshold = float(stats.chi2.isf(ALPHA / g.size, 4))
    check = RigidityCheck(
        model="rigid", requested=model, rigid_chi2_reduced=rigid.chi2_reduced,
        rigid_misfit=misfit, delay_s=rigid.delay_s, delay_stderr_s=rigid.delay_stderr_s,
        two_mass=two_mass, lr_statistic=lr, lr_threshold=threshold, pair_effect_db=effect,
        pair_in_band=in_band, failures=(), note=note, rigid_J=float(rigid.J),
        rigid_B=float(rigid.B),
    )  # fmt: skip
    chosen = (
        "two-mass"
        if model == "two-mass" or (model == "auto" and check.pair_significant)
        else "rigid"
    )
    if chosen == "rigid" and model == "auto" and two_mass is not None and note is None:
        note = _why_rigid(check)
    failures = _rigid_failures(check, axis=axis, fs_hz=fs_hz) if chosen == "rigid" else ()
    if chosen == "two-mass":
        failures = _two_mass_failures(check, axis=axis, fs_hz=fs_hz)
    return RigidityCheck(
        **{**check.__dict__, "model": chosen, "failures": tuple(failures), "note": note}
    )


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _damping_tolerance(fit: TwoMassFit) -> float:
    """A damping may be negative by 3 standard errors before it counts as unphysical."""
    errors = [fit.stderr.get(n) for n in ("coupling_damping", "B_motor", "B_load")]
    return 3.0 * max((e for e in errors if e is not None), default=0.0)


def _relative_misfit(g: np.ndarray, model: np.ndarray, sigma: np.ndarray) -> float:
    """RMS of ``(|g - model|² - noise) / |model|²`` over the bins where the model's power stands
    :data:`CLEAR_SNR` times above its noise (the variance of a bin is ``2 sigma²``), floored at
    0: the model error the noise does not explain, as a share of the response."""
    noise = 2.0 * sigma**2
    power = np.abs(model) ** 2
    clear = power > CLEAR_SNR * noise
    if not np.any(clear):
        return 0.0
    excess = (np.abs(g - model) ** 2 - noise)[clear] / power[clear]
    return math.sqrt(max(float(np.mean(excess)), 0.0))


def _pair_effect_db(fit: TwoMassFit, frequency_hz: np.ndarray) -> float:
    """Largest ``|20 log10 |N/D||`` over ``frequency_hz`` (Hz): what the pair does to the
    rigid response inside the band."""
    p = fit.parameters
    s = 2j * np.pi * frequency_hz
    n = (s / p.w_ar) ** 2 + 2.0 * p.zeta_ar * s / p.w_ar + 1.0
    d = (s / p.w_r) ** 2 + 2.0 * p.zeta_r * s / p.w_r + 1.0
    return float(np.max(np.abs(20.0 * np.log10(np.abs(n / d)))))


def _pair_text(check: RigidityCheck) -> str:
    p = check.two_mass.parameters if check.two_mass is not None else None
    if p is None:
        return ""
    return (
        f"a resonance at {p.f_r_hz:.4g} Hz with an anti-resonance at {p.f_ar_hz:.4g} Hz "
        f"(two-mass fit: likelihood ratio {check.lr_statistic:.4g}, threshold "
        f"{check.lr_threshold:.3g}; the pair moves the response by {check.pair_effect_db:.3g} dB)"
    )


def _why_rigid(check: RigidityCheck) -> str:
    """Why auto kept the rigid model although a two-mass fit was made."""
    if check.lr_statistic is None:
        return "no scatter to test the two-mass fit against the rigid one: rigid kept"
    if check.lr_statistic <= (check.lr_threshold or math.inf):
        return (
            f"the two-mass fit is not significantly better (likelihood ratio "
            f"{check.lr_statistic:.3g} <= {check.lr_threshold:.3g}): rigid kept"
        )
    if not check.pair_in_band:
        return "the two-mass fit's pair lies outside the fitted band: rigid kept"
    return (
        f"the two-mass fit's pair moves the response by {check.pair_effect_db:.2g} dB "
        f"(< {PAIR_MATERIAL_DB:g} dB, immaterial): rigid kept"
    )


def _rigid_failures(check: RigidityCheck, *, axis: str, fs_hz: float) -> list[str]:
    """The rigid model's failure (module notes): one reason naming what failed and the likely
    cause; empty when it passes."""
    symptoms = []
    chi2, misfit = check.rigid_chi2_reduced, check.rigid_misfit
    if chi2 is not None and misfit is not None and chi2 > CHI2_FAR and misfit > MISFIT_MATERIAL:
        symptoms.append(
            f"reduced chi-square {chi2:.4g} with the measured bin variances (a model error of "
            f"{100 * misfit:.2g} % of the response beyond the noise)"
        )
    bar = max(DELAY_SIGMAS * (check.delay_stderr_s or 0.0), DELAY_MATERIAL_SAMPLES / fs_hz)
    if check.delay_s < -bar:
        symptoms.append(
            f"a negative (acausal) delay of {1e3 * check.delay_s:.3g} ms, beyond "
            f"{1e3 * bar:.2g} ms: a phase lead it has no term for"
        )
    if check.pair_significant:
        return [
            f"axis {axis!r}: the rigid model misses {_pair_text(check)}"
            + (f" ({'; '.join(symptoms)})" if symptoms else "")
            + "; identify it with --model two-mass (or auto)"
        ]
    if not symptoms:
        return []
    return [
        f"axis {axis!r}: the rigid model does not explain the compressed response "
        f"({'; '.join(symptoms)}); likely {_likely_cause(check)}"
    ]


def _likely_cause(check: RigidityCheck) -> str:
    """The likely cause of a rigid misfit without a significant pair."""
    fit = check.two_mass
    if fit is not None and check.pair_in_band:
        p = fit.parameters
        return (
            f"a resonance near {p.f_r_hz:.4g} Hz (anti-resonance {p.f_ar_hz:.4g} Hz; the "
            f"two-mass fit's pair is not significant by itself)"
        )
    return (
        "an unmodelled dynamic: a resonance outside the band, a current-loop lag, or a "
        "nonlinearity the test signal excites"
    )


def _two_mass_failures(check: RigidityCheck, *, axis: str, fs_hz: float) -> list[str]:
    """A two-mass model that fails: not significant when forced, not physical, acausal."""
    out = []
    fit = check.two_mass
    if fit is None:
        return out
    if not check.pair_significant:
        out.append(
            f"axis {axis!r}: --model two-mass: the pair is not supported by the data "
            f"({_why_rigid(check).removesuffix(': rigid kept')}); its estimates may be wrong"
        )
    delay_err = fit.stderr.get("delay_s") or 0.0
    bar = max(DELAY_SIGMAS * delay_err, DELAY_MATERIAL_SAMPLES / fs_hz)
    if fit.delay_s < -bar:
        out.append(
            f"axis {axis!r}: the two-mass fit's delay {1e3 * fit.delay_s:.3g} ms is negative "
            f"(acausal, beyond {1e3 * bar:.2g} ms): a further dynamic the model lacks"
        )
    return out
