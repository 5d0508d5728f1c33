"""The two-mass axis: a motor and a load coupled by a spring and a damper (docs/method.md §12).

Physical form (rotary: rad, N·m; linear: m, N), the drive force ``k u`` on the motor::

    J_motor qm'' + B_motor qm' + K (qm - ql) + c (qm' - ql') = k u
    J_load  ql'' + B_load  ql' = K (qm - ql) + c (qm' - ql')

Only the motor side is measured. Its velocity response is, exactly,

    Vm/U = k N(s) / ((J s + B) D(s)),   N = s²/w_ar² + 2 z_ar s/w_ar + 1,
                                        D = s²/w_r²  + 2 z_r  s/w_r  + 1,

the **modal form**: the rigid ``k / (J s + B)`` (J about J_motor + J_load, B = B_motor + B_load)
times the anti-resonance (the zeros, ``w_ar² = K / J_load``) over the resonance (the complex
poles). Its six numbers map one to one onto the six physical ones
(:meth:`TwoMassParameters.physical`); J_motor is ``J w_ar² / w_r²`` exactly. Every fit here is
made in the modal form, which keeps the parameters nearly independent; the physical values are
derived.

The sampled responses are ZOH-exact, from the partial fractions of the continuous response
(the same conventions as :mod:`smcid.identify._fit`: u[n] held over [n Ts, (n+1) Ts), y[n]
sampled at n Ts): with ``G(s)/s = G(0)/s + sum_i r_i / (s - p_i)`` and ``a_i = exp(p_i Ts)``,

* sampled velocity: ``G(z) = G(0) + (1 - z^-1) sum_i r_i / (1 - a_i z^-1)``;
* position difference ``(q[n] - q[n-1]) / Ts``: with ``rho_i = r_i / p_i``, ``G(z) =
  G(0) z^-1 - (1 - z^-1) sum_i rho_i / Ts + (1 - z^-1)^2 / Ts sum_i rho_i / (1 - a_i z^-1)``.

With N = D both reduce to the first-order responses of :mod:`smcid.identify._fit`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import NONNEGATIVE, Bound, Fields

from ._parameters import PHYSICAL, STDERR

if TYPE_CHECKING:
    import control

#: The modal parameters, in file order; each has a ``<name>_stderr`` beside it.
MODAL_NAMES = ("J", "B", "f_ar_hz", "zeta_ar", "f_r_hz", "zeta_r")
#: The physical parameters derived from them.
PHYSICAL_NAMES = ("J_motor", "J_load", "stiffness", "coupling_damping", "B_motor", "B_load")
#: The ``model`` of model.json's ``flexible`` block.
FLEXIBLE_MODEL = "two-mass"


@dataclass(frozen=True)
class TwoMassParameters:
    """The modal form of a two-mass axis (see the module notes), parameters in the units of k·u.

    Attributes
    ----------
    J : float
        Rigid inertia, kg·m² (kg); per unit input when k = 1. About J_motor + J_load.
    B : float
        Viscous damping, N·m·s/rad (N·s/m): B_motor + B_load.
    f_ar_hz, zeta_ar : float
        Anti-resonance frequency (Hz) and damping ratio: the zeros of the motor's response.
    f_r_hz, zeta_r : float
        Resonance frequency (Hz) and damping ratio: its complex poles.
    k : float
        Drive gain, force per input unit (1 for parameters per unit input).
    """

    J: float
    B: float
    f_ar_hz: float
    zeta_ar: float
    f_r_hz: float
    zeta_r: float
    k: float = 1.0

    def __post_init__(self) -> None:
        for name in MODAL_NAMES:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise DataError(f"two-mass {name}={value!r} must be a finite number > 0")
        if not (math.isfinite(self.k) and self.k != 0.0):
            raise DataError(f"two-mass k={self.k!r} must be a finite nonzero number")

    @classmethod
    def from_physical(
        cls,
        *,
        J_motor: float,
        J_load: float,
        stiffness: float,
        coupling_damping: float,
        B_motor: float,
        B_load: float = 0.0,
        k: float = 1.0,
    ) -> TwoMassParameters:
        """The modal form of a physical two-mass axis.

        Parameters
        ----------
        J_motor, J_load : float
            Inertias, kg·m² (kg), > 0.
        stiffness : float
            Coupling stiffness K, N·m/rad (N/m), > 0.
        coupling_damping : float
            Coupling damping c, N·m·s/rad (N·s/m), >= 0.
        B_motor, B_load : float
            Viscous damping of each side, N·m·s/rad (N·s/m), >= 0, with B_motor + B_load > 0.
        k : float
            Drive gain, force per input unit.

        Raises
        ------
        DataError
            A parameter out of range, or a coupling so damped that it has no resonance left
            (the two non-rigid poles are real and equal).
        """
        values = dict(J_motor=J_motor, J_load=J_load, stiffness=stiffness)
        values.update(coupling_damping=coupling_damping, B_motor=B_motor, B_load=B_load)
        for name, value in values.items():
            positive = name in ("J_motor", "J_load", "stiffness")
            if not math.isfinite(value) or value < 0 or (positive and value == 0):
                rule = "> 0" if positive else ">= 0"
                raise DataError(f"two-mass {name}={value!r} must be a finite number {rule}")
        if B_motor + B_load <= 0:
            raise DataError("two-mass B_motor + B_load must be > 0 (the rigid mode's damping)")
        jm, jl, kk, c, bm, bl = J_motor, J_load, stiffness, coupling_damping, B_motor, B_load
        den = [jm * jl, jm * (bl + c) + jl * (bm + c), kk * (jm + jl) + bm * bl + c * (bm + bl)]
        den.append(kk * (bm + bl))
        rigid, pair = _split_poles(np.roots(den))
        B = bm + bl
        w_r = math.sqrt((pair[0] * pair[1]).real)
        return cls(
            J=-B / rigid,
            B=B,
            f_ar_hz=math.sqrt(kk / jl) / (2.0 * math.pi),
            zeta_ar=(bl + c) / (2.0 * math.sqrt(kk * jl)),
            f_r_hz=w_r / (2.0 * math.pi),
            zeta_r=-(pair[0] + pair[1]).real / (2.0 * w_r),
            k=k,
        )

    @property
    def w_ar(self) -> float:
        """Anti-resonance, rad/s."""
        return 2.0 * math.pi * self.f_ar_hz

    @property
    def w_r(self) -> float:
        """Resonance, rad/s."""
        return 2.0 * math.pi * self.f_r_hz

    def physical(self) -> dict[str, float]:
        """J_motor, J_load, stiffness, coupling_damping, B_motor, B_load (units of k·u).

        The inverse of :meth:`from_physical`: J_motor is ``J w_ar²/w_r²``; the stiffness solves
        the quadratic the s-coefficient of the denominator leaves (the root nearest
        ``(J - J_motor) w_ar²``). A response whose modal numbers no physical axis has (a load
        heavier than the rigid inertia, a negative damping) gives the values as computed: the
        caller judges them (:func:`physical_problems`).
        """
        J, B, wa, za, wr, zr = self.J, self.B, self.w_ar, self.zeta_ar, self.w_r, self.zeta_r
        jm = J * wa**2 / wr**2
        alpha = 2.0 * za / wa
        s2 = wa**2 * (2.0 * J * zr / wr + B / wr**2 - 2.0 * jm * za / wa)
        c0, m0, l0 = 0.5 * (s2 - B), 0.5 * (s2 + B), 0.5 * (B - s2)
        q0 = m0 * l0 + B * c0
        q1 = 0.5 * alpha * (m0 - l0) + 0.5 * alpha * B
        rest = J - jm + 2.0 * B * zr / wr
        roots = np.roots([(1.0 - za**2) / wa**2, q1 - rest, q0])
        guess = (J - jm) * wa**2
        real = [r.real for r in roots if abs(r.imag) <= 1e-9 * abs(r)] or [guess]
        stiffness = min(real, key=lambda r: abs(r - guess))
        c = c0 + 0.5 * alpha * stiffness
        return {
            "J_motor": jm,
            "J_load": stiffness / wa**2,
            "stiffness": stiffness,
            "coupling_damping": c,
            "B_motor": s2 - c,
            "B_load": alpha * stiffness - c,
        }

    def to_dict(self) -> dict[str, float]:
        """The modal parameters and k, JSON-safe."""
        return {name: float(getattr(self, name)) for name in (*MODAL_NAMES, "k")}


def physical_problems(physical: dict[str, float], *, tolerance: float = 0.0) -> list[str]:
    """What no real two-mass axis has: a non-positive inertia or stiffness, a damping below
    ``-tolerance`` (its unit); an empty list for a physical set."""
    wrong = []
    for name in ("J_motor", "J_load", "stiffness"):
        if not physical[name] > 0:
            wrong.append(f"{name}={physical[name]:.4g} <= 0")
    for name in ("coupling_damping", "B_motor", "B_load"):
        if physical[name] < -tolerance:
            wrong.append(f"{name}={physical[name]:.4g} < 0")
    return wrong


def _split_poles(poles: np.ndarray) -> tuple[float, np.ndarray]:
    """The rigid (real, slowest) pole and the other two of a cubic's roots."""
    poles = np.asarray(poles, dtype=complex)
    real = np.flatnonzero(np.abs(poles.imag) <= 1e-9 * np.abs(poles))
    if real.size == 0:
        raise DataError("two-mass model: no real (rigid) pole")
    rigid = int(real[np.argmin(np.abs(poles[real]))])
    pair = np.delete(poles, rigid)
    if abs(pair[0] - pair[1]) <= 1e-9 * abs(pair[0]):
        raise DataError("two-mass model: the coupling is critically damped (no resonance)")
    return float(poles[rigid].real), pair


def two_mass_response(
    frequency_hz: np.ndarray,
    parameters: TwoMassParameters,
    *,
    fs_hz: float,
    delay_s: float = 0.0,
    kind: str = "velocity",
) -> np.ndarray:
    """Exact discrete (ZOH) motor-side response of a two-mass axis at ``frequency_hz``.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz (below fs/2).
    parameters : TwoMassParameters
        The axis.
    fs_hz : float
        Sampling rate, Hz.
    delay_s : float
        Extra delay, s (linear phase).
    kind : str
        ``"velocity"`` (sampled motor velocity) or ``"position-difference"`` (first difference
        of the sampled motor position divided by Ts).

    Returns
    -------
    numpy.ndarray
        Complex response, output units per input unit.
    """
    p = parameters
    return modal_response(
        2.0 * np.pi * np.asarray(frequency_hz, dtype=float) / fs_hz,
        c=p.k / p.B,
        tau_samples=p.J / p.B * fs_hz,
        w_ar=p.w_ar / fs_hz,
        zeta_ar=p.zeta_ar,
        w_r=p.w_r / fs_hz,
        zeta_r=p.zeta_r,
        delay_samples=delay_s * fs_hz,
        kind=kind,
    )


def continuous_response(
    frequency_hz: np.ndarray, parameters: TwoMassParameters, *, delay_s: float = 0.0
) -> np.ndarray:
    """Continuous-time motor velocity response ``k e^{-s delay} N(s) / ((J s + B) D(s))``."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    n = (s / p.w_ar) ** 2 + 2.0 * p.zeta_ar * s / p.w_ar + 1.0
    d = (s / p.w_r) ** 2 + 2.0 * p.zeta_r * s / p.w_r + 1.0
    return p.k * np.exp(-s * delay_s) * n / ((p.J * s + p.B) * d)


def modal_response(
    omega: np.ndarray,
    *,
    c: float,
    tau_samples: float,
    w_ar: float,
    zeta_ar: float,
    w_r: float,
    zeta_r: float,
    delay_samples: float,
    kind: str,
) -> np.ndarray:
    """The ZOH response (module notes) at ``omega`` (rad/sample), time in samples (Ts = 1).

    ``c = k/B`` is the DC gain, ``tau_samples = J/B`` in samples, ``w_ar``, ``w_r`` in
    rad/sample.
    """
    theta = np.log([[c, tau_samples, w_ar, zeta_ar, w_r, zeta_r]])
    theta = np.hstack([theta, [[delay_samples]]])
    return _batch_response(np.asarray(omega, dtype=float), theta, kind)[0]


def _batch_response(omega: np.ndarray, theta: np.ndarray, kind: str) -> np.ndarray:
    """The response for each row of ``theta`` = (ln c, ln tau, ln w_ar, ln zeta_ar, ln w_r,
    ln zeta_r, delay), shape (m, 7), at ``omega`` (K,): shape (m, K). One pass for many
    parameter sets, as the finite-difference Jacobian of the fit needs."""
    c, tau, wa, za, wr, zr = (np.exp(theta[:, i])[:, None] for i in range(6))
    delay = theta[:, 6][:, None]
    root = np.sqrt(zr.astype(complex) ** 2 - 1.0)
    poles = np.concatenate([-1.0 / tau + 0j, wr * (-zr + root), wr * (-zr - root)], axis=1)
    numerator = (poles / wa) ** 2 + 2.0 * za * poles / wa + 1.0
    d = (poles / wr) ** 2 + 2.0 * zr * poles / wr + 1.0
    slope = tau * d + (tau * poles + 1.0) * (2.0 * poles / wr**2 + 2.0 * zr / wr)
    # Residues of G(s)/s at the poles of G (all simple and away from 0): (m, 3).
    residues = c * numerator / (poles * slope)
    a = np.exp(poles)
    z1 = np.exp(-1j * omega)
    first = 1.0 - z1
    fractions = 1.0 / (1.0 - a[:, :, None] * z1[None, None, :])
    if kind == "velocity":
        g = c + first * np.einsum("mp,mpk->mk", residues, fractions)
    else:
        rho = residues / poles
        g = c * z1 - first * rho.sum(axis=1, keepdims=True)
        g = g + first**2 * np.einsum("mp,mpk->mk", rho, fractions)
    return g * np.exp(-1j * omega[None, :] * delay)


@dataclass(frozen=True)
class TwoMassFit:
    """A two-mass model fitted to a compressed frequency response.

    Attributes
    ----------
    parameters : TwoMassParameters
        The modal form.
    stderr : dict
        One-sigma standard errors of every :data:`MODAL_NAMES` and :data:`PHYSICAL_NAMES`
        entry (their units), and of ``delay_s``; None where undefined (no scatter).
    delay_s : float
        Fitted delay, s.
    chi2_reduced : float or None
        Weighted residual sum of squares per degree of freedom; None without scatter.
    n_bins : int
        Bins used.
    correlation : dict
        Correlation coefficients of the modal estimates that matter for a design (``J_B``,
        ``f_ar_f_r``); None without scatter.
    """

    parameters: TwoMassParameters
    stderr: dict[str, float | None] = field(hash=False)
    delay_s: float
    chi2_reduced: float | None
    n_bins: int
    correlation: dict[str, float | None] = field(hash=False, default_factory=dict)

    def physical(self) -> dict[str, float]:
        """The physical parameters (:meth:`TwoMassParameters.physical`)."""
        return self.parameters.physical()

    def response(
        self, frequency_hz: np.ndarray, *, fs_hz: float, kind: str = "velocity"
    ) -> np.ndarray:
        """The fitted ZOH response (with its delay) at ``frequency_hz`` (Hz)."""
        return two_mass_response(
            frequency_hz, self.parameters, fs_hz=fs_hz, delay_s=self.delay_s, kind=kind
        )

    def frequency_response(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Continuous-time motor velocity response with the delay at ``frequency_hz`` (Hz)."""
        return continuous_response(frequency_hz, self.parameters, delay_s=self.delay_s)

    def transfer_function(self) -> control.TransferFunction:
        """Motor velocity response ``k N(s) / ((J s + B) D(s))`` from u (no delay), s in rad/s."""
        import control  # about 1 s to import: only when a python-control object is wanted

        p = self.parameters
        n = [1.0 / p.w_ar**2, 2.0 * p.zeta_ar / p.w_ar, 1.0]
        d = [1.0 / p.w_r**2, 2.0 * p.zeta_r / p.w_r, 1.0]
        return control.tf(p.k * np.asarray(n), np.polymul([p.J, p.B], d))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (model.json's ``flexible`` block without its units): ``"model":
        "two-mass"``, every modal and physical value with its ``<name>_stderr``, the delay,
        the fit's chi-square and its correlations."""
        out: dict[str, Any] = {"model": FLEXIBLE_MODEL}
        values = {**{n: getattr(self.parameters, n) for n in MODAL_NAMES}, **self.physical()}
        for name, value in values.items():
            out[name] = float(value)
            out[f"{name}_stderr"] = _finite(self.stderr.get(name))
        out["delay_s"] = float(self.delay_s)
        out["delay_stderr_s"] = _finite(self.stderr.get("delay_s"))
        out["chi2_reduced"] = _finite(self.chi2_reduced)
        out["n_bins"] = int(self.n_bins)
        out["correlation"] = {k: _finite(v) for k, v in self.correlation.items()}
        return out


def _finite(value: float | None) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def flexible_units(units: dict[str, str]) -> dict[str, str]:
    """Units of the ``flexible`` block's values, from the axis' ``units`` (J and B)."""
    inertia, damping = units.get("J", ""), units.get("B", "")
    return {
        "J": inertia,
        "B": damping,
        "f_ar_hz": "Hz",
        "f_r_hz": "Hz",
        "zeta_ar": "1",
        "zeta_r": "1",
        "J_motor": inertia,
        "J_load": inertia,
        "stiffness": damping.replace("*s/", "/"),
        "coupling_damping": damping,
        "B_motor": damping,
        "B_load": damping,
        "delay_s": "s",
    }


_CHI2 = Bound(lambda v: v >= 0, ">= 0 or null")
_DELAY = Bound(lambda v: abs(v) <= 1e3, "at most 1000 s in size")
_CORRELATION = Bound(lambda v: abs(v) <= 1.0 + 1e-9, "in [-1, 1] or null")


def two_mass_from_fields(fields: Fields, *, k: float) -> TwoMassFit:
    """The ``flexible`` block of a model.json axis (see :meth:`TwoMassFit.to_dict`).

    The modal values are read (each > 0) with their standard errors (>= 0 or null); the
    physical values are derived from them again, their standard errors read as written.

    Raises
    ------
    DataError
        A missing or invalid key, named with its value; ``model`` other than ``"two-mass"``.
    """
    fields.string("model", choices=(FLEXIBLE_MODEL,))
    fields.missing(*MODAL_NAMES)
    values = {name: fields.number(name, PHYSICAL) for name in MODAL_NAMES}
    try:
        parameters = TwoMassParameters(**values, k=k)
    except DataError as exc:
        raise DataError(f"{fields.where}: {exc}") from None
    if not parameters.f_ar_hz < parameters.f_r_hz:
        raise fields.fail("f_r_hz", parameters.f_r_hz, f"above f_ar_hz={parameters.f_ar_hz:g}")
    stderr = {
        name: fields.number(f"{name}_stderr", STDERR, default=None, nullable=True)
        for name in (*MODAL_NAMES, *PHYSICAL_NAMES)
    }
    stderr["delay_s"] = fields.number("delay_stderr_s", STDERR, default=None, nullable=True)
    correlation = {}
    if fields.data.get("correlation") is not None:
        block = fields.obj("correlation")
        for key in block.data:
            correlation[key] = block.number(
                key, Bound(lambda v: abs(v) <= 1.0 + 1e-9, "in [-1, 1] or null"), nullable=True
            )
    return TwoMassFit(
        parameters=parameters,
        stderr=stderr,
        delay_s=fields.number("delay_s", _DELAY, default=0.0),
        chi2_reduced=fields.number("chi2_reduced", _CHI2, default=None, nullable=True),
        n_bins=fields.integer("n_bins", NONNEGATIVE, default=0),
        correlation=correlation,
    )
