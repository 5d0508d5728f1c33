"""The designed sliding-mode controller as C99 source for a DSP, and a compiled twin for testing.

:func:`generate_c` turns a :class:`~smcid.smc_design.design._gains.GainDesign` into
``smcid_controller.h`` and
``smcid_controller.c``: C99, no dynamic memory, nothing beyond ``<math.h>``, the gains as
constants and the hierarchy latch, the last branch decisions and (for the boundary-layer
``smc``) the load estimate in a struct. The law is the one of
:class:`~smcid.smc_design.control._smc.SlidingModeController` (same variant names, the same branch
tie rule, the same order of floating-point operations, so a double build reproduces it bit for bit
on hardware without fused multiply-add)::

    void smcid_init(smcid_controller *c);
    void smcid_step(smcid_controller *c, const SMCID_REAL q[], const SMCID_REAL dq[],
                    const SMCID_REAL qd[], const SMCID_REAL dqd[], const SMCID_REAL ddqd[],
                    SMCID_REAL u[]);

called once per controller sample (the paper's DSPs ran it every 1 ms) with positions in rad
(m on a linear axis), velocities in rad/s (m/s), accelerations in rad/s² (m/s²), u in the
drive's input unit (gains.json's ``input_unit``: V, A, N*m or N; the comments say which).
``SMCID_REAL`` is ``double`` unless the header was generated with ``real="float"`` or the build
passes ``-DSMCID_REAL=float``; literals and ``fabs``/``fabsf`` follow it.

:func:`compile_controller` builds the files into a shared library with a small batch harness
and wraps it as a Python controller (``reset`` / ``__call__``) for back-to-back checks against
the Python reference and closed-loop runs on the simulated plant.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.metadata
import math
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError, SmcidError
from smcid.smc_design.control import _c_templates as c_templates
from smcid.smc_design.control._smc import VARIANTS, layer_constants
from smcid.smc_design.design._gains import CONVENTION, LAW_BOUNDARY_LAYER, SCHEMA, GainDesign
from smcid.smc_design.design._gains_json import load_gains

REALS = ("double", "float")
HEADER_NAME = "smcid_controller.h"
SOURCE_NAME = "smcid_controller.c"
#: Bits of ``smcid_controller.branch[i]``: the switching decisions of the last step.
BRANCH_BITS = {
    "s_pos": 0x01,  # s > 0
    "se_pos": 0x02,  # s*e > 0: alpha se_pos, M1L (Eq. 14)
    "s_dqd_pos": 0x04,  # s*dq_d > 0
    "s_ddqd_pos": 0x08,  # s*ddq_d > 0
    "dead_zone": 0x10,  # D < dead_zone_D (smc-deadzone), D < DH (Fig. 18 smc), |s| < phi (layer)
    "inside_eps": 0x20,  # |s| < eps (hierarchy threshold)
    "integrating": 0x40,  # the load estimate integrated s this step (boundary-layer smc only)
}
#: Flags of every build :func:`compile_controller` makes: strict C99, every warning an error.
CFLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2", "-fPIC")

_HARNESS_NAME = "smcid_harness.c"


class CompileError(SmcidError):
    """The C compiler is missing or rejected the generated code (names the command)."""


@dataclass(frozen=True)
class CExport:
    """The generated C controller: header and source text plus what they were made from.

    Attributes
    ----------
    header, source : str
        Text of ``smcid_controller.h`` and ``smcid_controller.c``.
    variant : str
        ``"smc"``, ``"smc-deadzone"`` or ``"smc-plain"``.
    real : str
        Default ``SMCID_REAL`` of the header, ``"double"`` or ``"float"``.
    axis_names : tuple of str
        Axes in hierarchy order (index i of the C arrays).
    gains_file : str or None
        Base name of the gains.json the design came from.
    gains_sha256 : str or None
        SHA-256 of that file's bytes.
    law : str
        The law the step runs: the variant, or ``"smc-layer"`` for the boundary-layer ``smc``.
    """

    header: str
    source: str
    variant: str
    real: str
    axis_names: tuple[str, ...]
    gains_file: str | None = None
    gains_sha256: str | None = None
    law: str = ""

    @property
    def files(self) -> dict[str, str]:
        """File name -> text of the two exported files."""
        return {HEADER_NAME: self.header, SOURCE_NAME: self.source}

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary (no file text)."""
        return {
            "files": list(self.files),
            "variant": self.variant,
            "real": self.real,
            "axes": list(self.axis_names),
            "gains_file": self.gains_file,
            "gains_sha256": self.gains_sha256,
            "law": self.law or self.variant,
        }


def generate_c(
    gains: GainDesign,
    *,
    variant: str = "smc",
    real: str = "double",
    gains_file: str | None = None,
    gains_sha256: str | None = None,
) -> CExport:
    """C99 header and source of the sliding-mode controller for ``gains``.

    Parameters
    ----------
    gains : GainDesign
        The designed gains (axis order = hierarchy order, first axis highest).
    variant : str
        ``"smc"`` (the boundary layer, or the continuous dead zone for gains without one),
        ``"smc-deadzone"`` or ``"smc-plain"``, as in
        :class:`~smcid.smc_design.control._smc.SlidingModeController`.
    real : str
        Default ``SMCID_REAL``, ``"double"`` or ``"float"`` (a build can still override it
        with ``-DSMCID_REAL=...``).
    gains_file, gains_sha256 : str or None
        Provenance recorded in the header comment (with the rates the band holds for).

    Returns
    -------
    CExport
        Same inputs give byte-identical text (no timestamps).

    Raises
    ------
    DataError
        Unknown variant or real type, a non-finite gain (names the axis and key), or with
        ``real="float"`` a constant that float cannot hold (overflows, or a nonzero one that
        rounds to 0).
    """
    if variant not in VARIANTS:
        raise DataError(f"variant={variant!r} must be one of {', '.join(VARIANTS)}")
    if real not in REALS:
        raise DataError(f"real={real!r} must be one of {', '.join(REALS)}")
    law = "smc-layer" if variant == "smc" and gains.law == LAW_BOUNDARY_LAYER else variant
    observed = law == "smc-layer" and any(a.velocity_observer is not None for a in gains.axes)
    rows = [_axis_constants(axis, law, observed) for axis in gains.axes]
    names = gains.names
    if real == "float":
        _check_float_range(names, rows)
    header = _header_text(
        gains,
        variant=variant,
        law=law,
        real=real,
        gains_file=gains_file,
        gains_sha256=gains_sha256,
        observed=observed,
    )
    source = _source_text(
        names,
        rows,
        variant=variant,
        law=law,
        observed=observed,
        unit=_unit_symbol(gains),
        length=_length_symbol(gains),
    )
    return CExport(
        header=header,
        source=source,
        variant=variant,
        real=real,
        axis_names=names,
        gains_file=gains_file,
        gains_sha256=gains_sha256,
        law=law,
    )


def export_c(gains_path: str | Path, *, variant: str = "smc", real: str = "double") -> CExport:
    """Read a gains.json file and generate the C controller (see :func:`generate_c`).

    Raises
    ------
    DataError
        Invalid gains file (see :func:`~smcid.smc_design.design._gains_json.load_gains`) or options.
    OSError
        The file cannot be read.
    """
    path = Path(gains_path)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    design = load_gains(path)
    return generate_c(design, variant=variant, real=real, gains_file=path.name, gains_sha256=digest)


@dataclass(frozen=True, eq=False)
class ControllerState:
    """The C struct ``smcid_controller`` after a step, per axis (and robot of a batch).

    Attributes
    ----------
    s : ndarray
        Last sliding variable ``s = c*e + de/dt``, rad/s (m/s), as float64.
    sliding : ndarray of bool
        The latched "in sliding mode" flags of the hierarchy.
    branch : ndarray of uint8
        The ``SMCID_BRANCH_*`` bits (:data:`BRANCH_BITS`) of the last step.
    w : ndarray
        The load estimate after the step, V (0 where the law keeps none), as float64.
    """

    s: np.ndarray
    sliding: np.ndarray
    branch: np.ndarray
    w: np.ndarray


class CompiledController:
    """The exported C controller compiled into a shared library, as a Python controller.

    Implements the controller protocol of :mod:`smcid.smc_design.control._baselines`:
    ``reset(n_batch)`` then ``u = controller(t_s, q, dq, qd, dqd, ddqd)`` with arrays (n_axes,) or
    (n_batch, n_axes) in rad (m), rad/s (m/s), rad/s² (m/s²); u in V as float64. Inputs are
    rounded to ``SMCID_REAL`` first, as the DSP would see them.

    Use :func:`compile_controller` to build one. ``library`` is the loaded ``ctypes.CDLL``
    (extra sources compiled alongside are reachable through it).
    """

    def __init__(self, library: ctypes.CDLL, path: Path) -> None:
        self.library = library
        self.path = path
        lib = library
        lib.smcid_harness_state_size.restype = ctypes.c_size_t
        self.n_axes = int(lib.smcid_harness_axes())
        size = int(lib.smcid_harness_real_size())
        self.dtype = np.dtype(np.float32 if size == 4 else np.float64)
        self.real = "float" if size == 4 else "double"
        self._state_size = int(lib.smcid_harness_state_size())
        self._state: ctypes.Array | None = None
        self._n_batch = 0
        self._single = True

    def reset(self, n_batch: int | None = None) -> None:
        """Call ``smcid_init`` on one robot's state (None) or ``n_batch`` robots' states."""
        self._single = n_batch is None
        self._n_batch = 1 if n_batch is None else int(n_batch)
        self._state = ctypes.create_string_buffer(self._state_size * self._n_batch)
        self.library.smcid_harness_init(self._state, ctypes.c_long(self._n_batch))

    def __call__(self, t_s: float, q: Any, dq: Any, qd: Any, dqd: Any, ddqd: Any) -> np.ndarray:
        """Control voltages u (V) from ``smcid_step``; ``t_s`` (s) is unused, as in C."""
        arrays = [np.asarray(x, dtype=float) for x in (q, dq, qd, dqd, ddqd)]
        shape = arrays[0].shape
        if shape[-1] != self.n_axes:
            raise DataError(f"q has {shape[-1]} axes on its last dimension; C has {self.n_axes}")
        single = len(shape) == 1
        n_batch = 1 if single else shape[0]
        if self._state is None or single != self._single or n_batch != self._n_batch:
            self.reset(None if single else n_batch)
        packed = [np.ascontiguousarray(np.broadcast_to(x, shape), dtype=self.dtype) for x in arrays]
        u = np.empty(shape, dtype=self.dtype)
        self.library.smcid_harness_step(
            self._state, ctypes.c_long(n_batch), *(_pointer(x) for x in packed), _pointer(u)
        )
        return u.astype(float)

    def state(self) -> ControllerState:
        """The struct after the last step, shaped (n_axes,) or (n_batch, n_axes) like the call."""
        if self._state is None:
            self.reset()
        n = self._n_batch
        s = np.empty((n, self.n_axes), dtype=self.dtype)
        sliding = np.empty((n, self.n_axes), dtype=np.uint8)
        branch = np.empty((n, self.n_axes), dtype=np.uint8)
        w = np.empty((n, self.n_axes), dtype=self.dtype)
        self.library.smcid_harness_state(
            self._state,
            ctypes.c_long(n),
            _pointer(s),
            _pointer(sliding),
            _pointer(branch),
            _pointer(w),
        )
        if self._single:
            s, sliding, branch, w = s[0], sliding[0], branch[0], w[0]
        return ControllerState(
            s=s.astype(float), sliding=sliding.astype(bool), branch=branch, w=w.astype(float)
        )


def compile_controller(
    export: CExport,
    build_dir: str | Path,
    *,
    real: str | None = None,
    cc: str = "cc",
    extra_sources: dict[str, str] | None = None,
) -> CompiledController:
    """Write ``export`` into ``build_dir``, compile it with the harness and load it.

    Parameters
    ----------
    export : CExport
        The generated controller.
    build_dir : str or Path
        Directory for the sources and the shared library (created if missing).
    real : str or None
        Build with ``-DSMCID_REAL=<real>`` ("double" or "float"); None keeps the header default.
    cc : str
        C compiler command; flags are :data:`CFLAGS` plus ``-shared`` and ``-lm``.
    extra_sources : dict or None
        More C files (name -> text) compiled into the same library, e.g. a benchmark loop.

    Raises
    ------
    CompileError
        The compiler is not found or fails (its first error line is quoted).
    DataError
        ``real`` not in :data:`REALS`.
    """
    if real is not None and real not in REALS:
        raise DataError(f"real={real!r} must be one of {', '.join(REALS)} or None")
    compiler = shutil.which(cc)
    if compiler is None:
        raise CompileError(f"cc={cc!r}: C compiler not found on PATH")
    build = Path(build_dir)
    build.mkdir(parents=True, exist_ok=True)
    sources = {**export.files, _HARNESS_NAME: c_templates.HARNESS, **(extra_sources or {})}
    for name, text in sources.items():
        (build / name).write_text(text, encoding="utf-8")
    library = build / "libsmcid_controller.so"
    command = [compiler, *CFLAGS, "-shared"]
    if real is not None:
        command.append(f"-DSMCID_REAL={real}")
    command += [str(build / n) for n in sources if n.endswith(".c")]
    command += ["-o", str(library), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        first = next((line for line in done.stderr.splitlines() if "error" in line), done.stderr)
        raise CompileError(f"{' '.join(command)} failed (exit {done.returncode}): {first.strip()}")
    return CompiledController(ctypes.CDLL(str(library)), library)


def _pointer(array: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(array.ctypes.data)


# --- code generation ---------------------------------------------------------------------------

# (C field, comment) of the per-axis constants each variant reads, in struct order.
_COMMON_FIELDS = (
    ("c", "switching-line slope, 1/s"),
    ("alpha_pos", "phi_alpha when s*e > 0, {u}/{q}"),
    ("alpha_neg", "phi_alpha otherwise, {u}/{q}"),
    ("beta_pos", "phi_beta when s*dq_d > 0, {u}*s/{q}"),
    ("beta_neg", "phi_beta otherwise, {u}*s/{q}"),
    ("gamma_pos", "phi_gamma when s*ddq_d > 0, {u}*s^2/{q}"),
    ("gamma_neg", "phi_gamma otherwise, {u}*s^2/{q}"),
    ("m2_pos", "M2 when s > 0, {u}/{q}"),
    ("m2_neg", "M2 otherwise, {u}/{q}"),
    ("eps", "hierarchy threshold on |s|, {q}/s"),
    ("kp", "proportional gain before sliding, {u}/{q}"),
    ("s_gain", "K of the term in s, {u}*s/{q}"),
)
_M1_FIELDS = (
    ("m1l_pos", "M1L when s > 0 (s*e > 0), {u}"),
    ("m1l_neg", "M1L when s <= 0 (s*e > 0), {u}"),
    ("m1s_pos", "M1S when s > 0 (s*e <= 0), {u}"),
    ("m1s_neg", "M1S when s <= 0 (s*e <= 0), {u}"),
)
_LAYER_FIELDS = (
    ("phi", "boundary layer half-width in s, {q}/s"),
    ("slope", "slope of the disturbance term about w, {u}*s/{q}"),
    ("alpha_mid", "(alpha_pos + alpha_neg)/2, {u}/{q}"),
    ("alpha_half", "(alpha_neg - alpha_pos)/2, {u}/{q}"),
    ("beta_mid", "(beta_pos + beta_neg)/2, {u}*s/{q}"),
    ("beta_half", "(beta_neg - beta_pos)/2, {u}*s/{q}"),
    ("gamma_mid", "(gamma_pos + gamma_neg)/2, {u}*s^2/{q}"),
    ("gamma_half", "(gamma_neg - gamma_pos)/2, {u}*s^2/{q}"),
    ("m2_mid", "(M2 pos + M2 neg)/2, {u}/{q}"),
    ("m2_half", "(M2 neg - M2 pos)/2, {u}/{q}"),
    ("ki_ts", "integrator gain times the period, {u} per {q}/s"),
    ("w_min", "lower clamp of the load estimate, {u}"),
    ("w_max", "upper clamp of the load estimate, {u}"),
    ("w0", "start value of the load estimate, {u}"),
    ("resolution", "encoder step: w freezes while |e| <= it and |de| <= count_rate, {q}"),
    ("count_rate", "one encoder count per sample, {q}/s"),
    ("rest_band", "|e| within which a one-count velocity error is count flicker, {q}"),
)
_OBSERVER_FIELDS = (
    ("observed", "1 when the axis reads its q and dq from the velocity observer"),
    ("obs_tp", "observer: (J/B)(1 - a), s"),
    ("obs_ei", "observer: (k/B)(Ts - tp), {q} per {u}"),
    ("obs_a", "observer: exp(-B Ts/J)"),
    ("obs_g", "observer: (k/B)(1 - a), {q}/s per {u}"),
    ("obs_lq", "observer: correction of q per {q} of innovation"),
    ("obs_lv", "observer: correction of dq per {q} of innovation, 1/s"),
    ("obs_ld", "observer: correction of the missing force / k, {u}/{q}"),
    ("obs_limited", "1 when the observer clips its input to obs_u_limit"),
    ("obs_u_limit", "the drive limit, {u}"),
)
_VARIANT_FIELDS = {
    "smc-layer": (*_M1_FIELDS, *_LAYER_FIELDS),
    "smc-plain": _M1_FIELDS,
    "smc-deadzone": (
        *_M1_FIELDS,
        ("norm", "sqrt(c^2 + 1): D = |s|/norm (Eq. 16)"),
        ("dead_zone", "dead-zone width in D"),
        ("m1d_pos", "M1d when s > 0, {u}"),
        ("m1d_neg", "M1d otherwise, {u}"),
    ),
    "smc": (
        ("norm", "sqrt(c^2 + 1): D = |s|/norm (Eq. 16)"),
        ("center", "middle of the envelope's at-rest part / k, {u}"),
        ("ml", "switching magnitude ML at D <= DL, {u}"),
        ("rise", "MH - ML, {u}"),
        ("dl", "DL, start of the ramp in D"),
        ("dh", "DH, end of the ramp in D"),
        ("width", "DH - DL"),
    ),
}


#: The range of C's float (IEEE single): largest finite value and smallest positive subnormal.
FLOAT_MAX = float(np.finfo(np.float32).max)
FLOAT_TINY = float(np.finfo(np.float32).smallest_subnormal)


def _check_float_range(names: tuple[str, ...], rows: list[dict[str, float]]) -> None:
    """Every constant of a ``real="float"`` export must be a finite, faithful float."""
    for name, row in zip(names, rows, strict=True):
        for key, value in row.items():
            size = abs(value)
            if not size <= FLOAT_MAX or 0.0 < size < FLOAT_TINY:
                what = "overflows" if size > 1.0 else "rounds to 0 in"
                raise DataError(
                    f"axis {name!r}: constant {key}={value!r} {what} C float (range "
                    f"{FLOAT_TINY:.3g} to {FLOAT_MAX:.4g}); export with --real double"
                )


def _fields(law: str, observed: bool) -> tuple[tuple[str, str], ...]:
    """The struct's (field, comment) pairs of ``law``, with the observer's when it runs one."""
    return (*_COMMON_FIELDS, *_VARIANT_FIELDS[law], *(_OBSERVER_FIELDS if observed else ()))


def _axis_constants(axis: Any, law: str, observed: bool = False) -> dict[str, float]:
    cdz = axis.continuous_dead_zone
    # Derived constants are formed here in double exactly as the Python controller forms them.
    values = {
        "c": axis.c,
        "alpha_pos": axis.alpha.pos,
        "alpha_neg": axis.alpha.neg,
        "beta_pos": axis.beta.pos,
        "beta_neg": axis.beta.neg,
        "gamma_pos": axis.gamma.pos,
        "gamma_neg": axis.gamma.neg,
        "m2_pos": axis.M2.pos,
        "m2_neg": axis.M2.neg,
        "eps": axis.eps,
        "kp": axis.kp_before_sliding,
        "m1l_pos": axis.M1L.pos,
        "m1l_neg": axis.M1L.neg,
        "m1s_pos": axis.M1S.pos,
        "m1s_neg": axis.M1S.neg,
        "norm": math.sqrt(axis.c * axis.c + 1.0),
        "dead_zone": axis.dead_zone_D,
        "m1d_pos": axis.M1d.pos,
        "m1d_neg": axis.M1d.neg,
        "center": cdz.center,
        "ml": cdz.ML,
        "rise": cdz.MH - cdz.ML,
        "dl": cdz.DL,
        "dh": cdz.DH,
        "width": cdz.DH - cdz.DL,
        "s_gain": axis.s_gain,
    }
    if law == "smc-layer":
        values |= layer_constants(axis)
    fields = _fields(law, observed)
    out = {}
    for key, _ in fields:
        value = float(values[key])
        if not math.isfinite(value):
            raise DataError(f"axis {axis.name!r}: {key}={value} must be finite to export")
        out[key] = value
    return out


def _literal(value: float) -> str:
    """A C literal of ``value`` that reads back to the same double (shortest repr)."""
    text = repr(float(value))
    if text.startswith("-"):
        return f"-SMCID_LIT({text[1:]})"
    return f"SMCID_LIT({text})"


def _comment_safe(text: str) -> str:
    """ASCII text that can neither end a C comment nor open one inside it (-Wcomment)."""
    safe = text.encode("ascii", "backslashreplace").decode("ascii")
    while "*/" in safe or "/*" in safe:
        safe = safe.replace("*/", "* /").replace("/*", "/ *")
    return safe


def _generator() -> str:
    try:
        return f"smcid {importlib.metadata.version('smcid')}"
    except importlib.metadata.PackageNotFoundError:
        return "smcid (version unknown)"


def _header_text(
    gains: GainDesign,
    *,
    variant: str,
    law: str,
    real: str,
    gains_file: str | None,
    gains_sha256: str | None,
    observed: bool = False,
) -> str:
    names = gains.names
    bits = "\n".join(
        f"#define SMCID_BRANCH_{name.upper()} 0x{bit:02x}u" for name, bit in BRANCH_BITS.items()
    )
    return c_templates.HEADER.substitute(
        generator=_generator(),
        source="(not from a file)" if gains_file is None else _comment_safe(gains_file),
        sha256=gains_sha256 or "(none)",
        schema=SCHEMA,
        convention=CONVENTION,
        variant=variant,
        law=_LAW_NAMES[law],
        real=real,
        margin=repr(gains.margin),
        periods=", ".join(f"{value!r} s" for value in sorted({float(a.ts_s) for a in gains.axes})),
        axes=", ".join(f"[{i}] {_comment_safe(n)}" for i, n in enumerate(names)),
        rates="\n".join(_rates_line(axis) for axis in gains.axes),
        n_axes=len(names),
        load_estimate=1 if law == "smc-layer" else 0,
        observer=1 if observed else 0,
        bits=bits,
        output_unit=_output_text(gains),
        unit=_unit_symbol(gains),
    )


#: The header's one-line name of each law.
_LAW_NAMES = {
    "smc-plain": "Eq. 13-14 switching",
    "smc-deadzone": "Eq. 13-14 with the discrete dead zone (Eq. 16)",
    "smc": "the continuous dead zone (Fig. 18); the gains carry no boundary layer",
    "smc-layer": "Eq. 13-14 outside the boundary layer |s| < phi, a load estimate inside",
}


def _rates_line(axis: Any) -> str:
    """Header comment lines: the rates the axis' sampled band was computed for, and the
    measurement and drive its layer was sized for, where the gains record them."""
    rates = axis.band_rates
    name = _comment_safe(axis.name)
    if rates is None:
        line = f" *                {name}: not recorded (an older gains file)"
    else:
        line = (
            f" *                {name}: |dq_d| <= {rates.dqd_max:.6g}, "
            f"|ddq_d| <= {rates.ddqd_max:.6g}, |e| <= {rates.e_max:.6g}"
        )
    if axis.measurement is None:
        return line
    length = axis.position_unit or "rad"
    m, a = axis.measurement, axis.actuator
    read = f"encoder step {m.encoder_step:.6g} {length}" if m.encoder_step else "ideal position"
    observer = axis.velocity_observer
    if observer is not None:
        read += f", q and dq from a velocity observer at {observer.bandwidth_hz:.4g} Hz"
    else:
        read += ", dq by differencing"
    if m.velocity_filter_hz is not None:
        read += f" through a {m.velocity_filter_hz:.6g} Hz low-pass"
    if m.delay_samples:
        read += f", read {m.delay_samples} sample(s) late"
    drive = (
        []
        if a is None
        else [
            *([f"step {a.resolution:.6g} {axis.input_unit}"] if a.resolution else []),
            *([f"current loop {a.bandwidth_hz:.6g} Hz"] if a.bandwidth_hz else []),
            *([f"{a.delay_samples} sample(s) late"] if a.delay_samples else []),
        ]
    )
    text = f"{read}; drive {', '.join(drive) if drive else 'exact'}"
    return f"{line}\n *                {name} designed for: {_comment_safe(text)}"


def _length_symbol(gains: GainDesign) -> str:
    """The position unit the constants' comments write: the axes' one recorded unit, else
    ``rad`` (the header says m on a linear axis)."""
    units = {axis.position_unit for axis in gains.axes}
    return units.pop() if len(units) == 1 and None not in units else "rad"


def _unit_symbol(gains: GainDesign) -> str:
    """The unit the constants' comments write for u: the axes' one input unit, or ``U`` (each
    axis' own, which the header lists) where the axes differ."""
    units = {str(axis.input_unit) for axis in gains.axes}
    return _comment_safe(units.pop()) if len(units) == 1 else "U"


def _output_text(gains: GainDesign) -> str:
    """What u comes out in, for the header: the one input unit, or each axis' own."""
    unit = _unit_symbol(gains)
    if unit != "U":
        return unit
    listed = ", ".join(f"{_comment_safe(a.name)} {_comment_safe(a.input_unit)}" for a in gains.axes)
    return f"each axis' input unit U ({listed})"


def _source_text(
    names: tuple[str, ...],
    rows: list[dict[str, float]],
    *,
    variant: str,
    law: str,
    unit: str = "V",
    length: str = "rad",
    observed: bool = False,
) -> str:
    fields = _fields(law, observed)
    width = max(len(key) for key, _ in fields)
    members = "\n".join(
        f"    SMCID_REAL {key + ';':<{width + 1}} /* {note.format(u=unit, q=length)} */"
        for key, note in fields
    )
    blocks = []
    for name, row in zip(names, rows, strict=True):
        lines = [f"    {{ /* {_comment_safe(name)} */"]
        lines += [f"        .{key:<{width}} = {_literal(row[key])}," for key, _ in fields]
        lines.append("    },")
        blocks.append("\n".join(lines))
    return c_templates.SOURCE.substitute(
        variant=variant,
        law_text=c_templates.LAW_TEXT[law],
        members=members,
        table="\n".join(blocks),
        locals=c_templates.LOCALS[law],
        law_code=c_templates.LAW_CODE[law].replace(
            c_templates.NOT_OBSERVED, c_templates.NOT_OBSERVED_CODE if observed else ""
        ),
        update_code=c_templates.UPDATE_CODE[law],
        reading=c_templates.OBSERVER_READING if observed else "",
        store=c_templates.OBSERVER_STORE if observed else "",
        finish=c_templates.OBSERVER_FINISH if observed else "",
    )
