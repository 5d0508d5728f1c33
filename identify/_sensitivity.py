"""Sensitivity of an IDIM fit to its own choices: a narrower band, and the zero-velocity rows.

The inverse model is exact only if the differentiated noise is small in the band used and if
friction follows ``Fc sign(q')`` at every row kept. Neither can be proved from one fit, but both
show up when the fit is repeated with other choices (docs/method.md §6.10):

- **band**: the regressor and force columns, already filtered and decimated, are low-passed
  once more by the same zero-phase FIR (a narrower band for every column keeps the linear model
  exact) at ``1/√2`` and ``1/2`` of the band used. An estimate that moves when the band narrows
  is biased by the noise of the derivatives (errors in variables pull J towards zero);
- **zero-velocity rows**: the rows near zero velocity are put back (or, when every row was
  used, dropped). An estimate that moves then depends on the friction at low speed, which
  ``Fc sign(q')`` does not describe (stiction, Stribeck friction);
- **friction**: a Coulomb term below :data:`SIGNIFICANT_FRICTION_SHARE` of the RMS force is
  left out; J and B must not depend on it.

Each refit reuses the filtered columns on the decimated rows, so it costs a small fraction of
the fit itself (:func:`band_fit`; on every row, from the columns' spectra). The same refits on
a ladder of narrowing bands choose the band (:func:`choose_band`). When an estimate moves by
more than :data:`MAX_MOVE_SIGMAS` standard errors of the move and by more than
its tolerance (:class:`smcid.identify._tolerance.Tolerance`: 1 % of J and B, of the RMS force
for Fc and offset, by default), the check fails (exit 3) and names the cause. The significant
moves of refits that kept enough rows become a model-error term, reported apart from the
statistical standard error; the interval ``estimate ± 2 sqrt(stderr² + model_error²)`` then
covers the refits. An insignificant move is the refit's noise, not evidence: it adds nothing.

The standard error of a move: a zero-velocity or friction refit is the same least squares on
nested rows or columns, so the variance of the move is the difference of the two fits'
variances with one residual variance (Hausman's), :func:`nested_move_stderr`; a band refit
is not nested exactly, and its move is measured against at least the fit's own standard error
(:func:`band_move_stderr`). Friction that is negligible (:func:`friction_negligible`) leaves
the rows near zero velocity unprotected and its own moves (Fc's, and J's and B's without the
Coulomb term) unchecked, though counted in the model error: an axis without friction to hold
it cannot stick (docs/method.md §6.10).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._filterbank import fast_length, lowpass_taps
from ._idim_rows import WIDER_THRESHOLD
from ._leastsq import LeastSquaresFit, least_squares, rms_of
from ._tolerance import FORCE_RELATIVE, Tolerance

#: Narrower bands refitted by the check, as powers of LADDER_STEP below the band chosen (the
#: band search has fitted them already).
BAND_STEPS = (1, 2)
#: An estimate moving by more than this many standard errors fails the check, if the move is
#: also material: beyond its tolerance (:class:`smcid.identify._tolerance.Tolerance`).
MAX_MOVE_SIGMAS = 3.0
#: Parameters whose moves are checked (Fc only where friction is not negligible).
CHECKED = ("J", "B", "Fc", "offset")
#: A refit's move counts in the model-error term only when it is significant (above
#: MAX_MOVE_SIGMAS) and the refit kept at least this many rows per parameter: the term
#: comes from evidence, not from the noise of a refit on few rows.
MIN_EVIDENCE_ROWS_PER_PARAMETER = 20
#: Coulomb friction below this share of the RMS (filtered) force is small enough to leave out...
SIGNIFICANT_FRICTION_SHARE = 0.05
#: ... unless it is estimated beyond this many of its standard errors (it is friction then).
SUPPORTED_FRICTION_SIGMAS = 5.0
#: Friction is negligible when the Coulomb level (plus 3 of its standard errors) stays below
#: this share of the RMS (filtered) force at every band checked...
NEGLIGIBLE_FRICTION_SHARE = 0.005
#: ... and the force the fit leaves unexplained below this share.
NEGLIGIBLE_RESIDUAL_SHARE = 0.01
#: Standard errors added to |Fc| before it is compared with NEGLIGIBLE_FRICTION_SHARE.
NEGLIGIBLE_FRICTION_SIGMAS = 3.0
#: Above this share of the log at rest (:func:`smcid.identify._rest.rest_share`), the axis sticks.
STICKING_LOG_SHARE = 0.2
#: Half-length of the narrower FIR, in periods of its cut-off.
FIR_PERIODS = 3.0
#: The band search: each step narrows the band by this factor, at most LADDER_STEPS times.
LADDER_STEP = math.sqrt(2.0)
LADDER_STEPS = 4
#: Two bands agree when their J and B differ by at most this many standard errors.
AGREE_SIGMAS = 3.0
#: Parameters that must agree in the band search.
AGREEING = ("J", "B")

CAUSES = {
    "band": (
        "noise-dominated derivative: the estimates depend on the band (differentiated noise "
        "biases J and B towards zero); a lower --cutoff-hz, a finer encoder or a stronger "
        "excitation helps"
    ),
    "friction": (
        "friction model inadequate: J and B move when the (small) Coulomb term is left out, so "
        "it trades with them instead of describing friction; --no-friction may suit this axis"
    ),
    "missing_friction": (
        "friction is missing from the model: a Coulomb term and an offset, which the data "
        "hold beyond 5 standard errors, move J or B beyond their tolerance; fit friction "
        "(--friction auto)"
    ),
    "zero_velocity": (
        "friction model inadequate at low speed: the estimates depend on the rows near zero "
        "velocity (stiction or Stribeck friction is not Fc sign(q')); a velocity-biased "
        "excitation avoids the reversals"
    ),
}


#: The remedy to try for a failure near zero velocity on a position log, besides another
#: excitation: the output-error refinement, whose simulation of the position carries the
#: stops that Fc sign(q') misses (docs/identification.md, "Output-error refinement").
OUTPUT_ERROR_REMEDY = (
    "on a position log, try the output-error refinement (--estimator output-error), whose "
    "simulation carries the stops"
)


@dataclass(frozen=True, eq=False)
class BandFit:
    """A fit on the decimated rows after one more low-pass at ``ratio`` of the first band."""

    ratio: float
    n_rows: int
    fit: LeastSquaresFit

    @property
    def values(self) -> dict[str, float]:
        """The estimates by parameter name."""
        return dict(zip(self.fit.names, map(float, self.fit.theta), strict=True))

    @property
    def stderr(self) -> dict[str, float]:
        """Their standard errors by parameter name."""
        return dict(zip(self.fit.names, map(float, self.fit.stderr), strict=True))


@dataclass(frozen=True)
class Refit:
    """One refit: what was changed and the estimates it gave."""

    kind: str  # "band", "zero_velocity" or "friction"
    band_ratio: float
    zero_velocity: float
    n_rows: int
    values: dict[str, float]
    stderr: dict[str, float]
    #: The refit's residual variance per row (:attr:`LeastSquaresFit.residual_variance`).
    residual_variance: float = math.nan
    #: The move of each parameter in standard errors of the move (set by the summary).
    moved_sigmas: dict[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, kind: str, band_ratio: float, zero_velocity: float, fit: BandFit) -> Refit:
        """The refit of ``kind`` that gave ``fit``."""
        return cls(
            kind, band_ratio, zero_velocity, fit.n_rows, fit.values, fit.stderr,
            fit.fit.residual_variance,
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "band_ratio": self.band_ratio,
            "zero_velocity": self.zero_velocity,
            "n_rows": self.n_rows,
            **self.values,
            "moved_sigmas": dict(self.moved_sigmas),
        }


@dataclass(frozen=True)
class Failure:
    """One move that failed the check: significant and beyond its tolerance."""

    kind: str
    name: str
    value: float
    move: float
    sigmas: float
    limit: float
    share: float
    relative_to: str

    def describe(self) -> str:
        """``"B moved by 14.8 (7.2 % of B, 13.7 standard errors; tolerance 1 %)"``."""
        return (
            f"{self.name} moved by {self.move:.3g} ({100 * self.move / self.scale:.2g} % of "
            f"{self.relative_to}, {self.sigmas:.1f} standard errors; tolerance "
            f"{100 * self.share:g} %)"
        )

    @property
    def scale(self) -> float:
        """What the tolerance is a share of (|value|, or the RMS force)."""
        return self.limit / self.share

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "name": self.name,
            "move": self.move,
            "sigmas": self.sigmas,
            "limit": self.limit,
            "relative_to": self.relative_to,
        }


@dataclass(frozen=True)
class Sensitivity:
    """The refits of one IDIM fit and what they say.

    Attributes
    ----------
    refits : tuple of Refit
    moved_sigmas : dict
        Largest move of each checked parameter, in its standard errors.
    model_error : dict
        The model-error term of each parameter, in its unit: the largest significant move of
        a refit with enough rows (band refits extrapolated to a zero band), else 0.
    causes : tuple of str
        Kinds of refit (``"band"``, ``"zero_velocity"``) that moved an estimate too far.
    friction_negligible : bool or None
        Friction was negligible (:func:`friction_negligible`); None without friction.
    failures : tuple of Failure
        The moves that failed: significant and beyond their tolerance.
    tolerance : Tolerance
        The tolerances the moves were judged by.
    """

    refits: tuple[Refit, ...]
    moved_sigmas: dict[str, float]
    model_error: dict[str, float]
    causes: tuple[str, ...]
    friction_negligible: bool | None = None
    failures: tuple[Failure, ...] = ()
    tolerance: Tolerance = field(default_factory=Tolerance)

    @property
    def failed(self) -> bool:
        """An estimate moved by more than :data:`MAX_MOVE_SIGMAS` standard errors and by more
        than its tolerance."""
        return bool(self.causes)

    def warnings(self, axis: str, *, position: bool = False) -> list[str]:
        """One warning per cause, naming the moves that failed with their figures; on a
        position log (``position``), a failure near zero velocity names
        :data:`OUTPUT_ERROR_REMEDY`."""
        out = []
        for cause in self.causes:
            moves = "; ".join(f.describe() for f in self.failures if f.kind == cause)
            why = f"sensitivity check failed ({moves})" if moves else "sensitivity check failed"
            advice = CAUSES[cause]
            if position and cause == "zero_velocity":
                advice = f"{advice}; {OUTPUT_ERROR_REMEDY}"
            out.append(
                f"{why}: {advice}; the model-error term in diagnostics.sensitivity widens the "
                f"interval"
            )
        return out

    def total_stderr(self, stderr: dict[str, float | None]) -> dict[str, float | None]:
        """``sqrt(stderr² + model_error²)`` per parameter (None where the stderr is)."""
        return {
            name: None if error is None else math.hypot(error, self.model_error.get(name, 0.0))
            for name, error in stderr.items()
        }

    def to_dict(self, stderr: dict[str, float | None], *, position: bool = False) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics.sensitivity``; on a position log
        (``position``), a failure near zero velocity carries :data:`OUTPUT_ERROR_REMEDY` as
        ``remedy``."""
        remedy = position and "zero_velocity" in self.causes
        return {
            **({"remedy": OUTPUT_ERROR_REMEDY} if remedy else {}),
            "failed": self.failed,
            "causes": list(self.causes),
            "max_move_sigmas": MAX_MOVE_SIGMAS,
            "tolerance": self.tolerance.to_dict(),
            "model_error_rule": (
                f"the largest move of a refit that moved by more than {MAX_MOVE_SIGMAS:g} "
                f"standard errors and kept at least {MIN_EVIDENCE_ROWS_PER_PARAMETER} rows per "
                f"parameter (band refits: over 1 - ratio^2, a zero band); 0 without one"
            ),
            "failures": [f.to_dict() for f in self.failures],
            "moved_sigmas": dict(self.moved_sigmas),
            "model_error": dict(self.model_error),
            "total_stderr": self.total_stderr(stderr),
            "friction_negligible": self.friction_negligible,
            "refits": [r.to_dict() for r in self.refits],
        }


@dataclass(frozen=True)
class FilteredRows:
    """What an IDIM fit leaves on its decimation grid, for refits.

    Attributes
    ----------
    columns : list of numpy.ndarray
        The regressor columns at every grid row (the constant column as None), in ``names``
        order.
    force : numpy.ndarray
        The filtered force k u at every grid row.
    names : list of str
        Parameter names of the columns.
    candidates : numpy.ndarray of bool
        Grid rows away from the filter edges.
    slow : numpy.ndarray of bool or None
        Grid rows whose filter support holds a near-zero velocity at ``zero_velocity`` (None
        without friction).
    excluded : bool
        Whether the fit dropped the ``slow`` rows.
    zero_velocity : float
        Threshold of ``slow``, rad/s or m/s.
    band_hz, grid_hz : float
        Corner of the band used and rate of the grid, Hz.
    """

    columns: list[np.ndarray | None]
    force: np.ndarray
    names: list[str]
    candidates: np.ndarray
    slow: np.ndarray | None
    excluded: bool
    zero_velocity: float
    band_hz: float
    grid_hz: float
    #: Grid rows near zero velocity at WIDER_THRESHOLD times ``zero_velocity``, where the fit
    #: dropped the ``slow`` rows (the refit drops these instead); None otherwise.
    wider: np.ndarray | None = None
    #: Grid rows holding part of a stop (see :func:`smcid.identify._idim_rows.near_zero_rows`).
    stops: np.ndarray | None = None
    #: Without friction fitted: the sign(q') column at every grid row, for the refit that asks
    #: whether a Coulomb term left out matters; None otherwise.
    missing_coulomb: np.ndarray | None = None
    #: Spectra of the columns over the candidate rows, computed once for the refits.
    spectra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)


def band_fit(
    rows: FilteredRows,
    ratio: float,
    axis: str,
    *,
    excluded: bool | None = None,
    slow: np.ndarray | None = None,
) -> BandFit | None:
    """The fit after one more zero-phase low-pass of every column at ``ratio`` of the band
    (none at ratio 1), with the zero-velocity rows dropped or not (default: as the fit did;
    ``slow``: other rows to drop than ``rows.slow``). None when too few rows remain or the
    regressor is singular."""
    excluded = rows.excluded if excluded is None else excluded
    slow = rows.slow if slow is None else slow
    if ratio < 1.0 and not (excluded and slow is not None):
        return _spectral_fit(rows, ratio)
    keep = rows.candidates
    if excluded and slow is not None:
        keep = keep & ~slow
    columns, force = rows.columns, rows.force
    if ratio < 1.0:
        corner = ratio * rows.band_hz / rows.grid_hz
        half = math.ceil(FIR_PERIODS / corner)
        taps = lowpass_taps(2 * half + 1, corner)
        *columns, force = _smoothed(rows, taps)
        # The narrower filter reaches ``half`` rows further from the edges and, where rows
        # near zero velocity are dropped, its main lobe further from each stop (the rows of
        # a mere reversal are dropped as the fit drops them). On a log of one direction the
        # dropped rows are the axis at rest, where the force, the motion and the constant's
        # column (|sign(q')|, 0 at rest) are all zero, so the narrower filter reaching them
        # keeps the model exact; only the ends erode.
        keep = keep & _eroded(rows.candidates, half)
        one_direction = "constant" in rows.names
        if excluded and not one_direction and rows.stops is not None and np.any(rows.stops):
            keep &= _eroded(~rows.stops, math.ceil(2.0 / corner))
    # Rows at about the narrower band's Nyquist rate: no more than the band holds (the
    # residual stays about white, so the standard errors hold).
    index = np.flatnonzero(keep)[:: max(1, math.floor(1.0 / ratio))]
    if index.size < 10 * len(rows.names):
        return None
    regressor = [np.ones(index.size) if c is None else c[index] for c in columns]
    try:
        fit = least_squares(regressor, force[index], rows.names, axis)
    except (ValueError, ArithmeticError):
        return None
    return BandFit(ratio=ratio, n_rows=int(index.size), fit=fit)


def _spectral_fit(rows: FilteredRows, ratio: float) -> BandFit | None:
    """:func:`_spectral_refit`, once per band: the fallback's ladder and the fit's ladder ask
    for the same bands of the same rows."""
    fits = rows.spectra.setdefault("fits", {})
    if ratio not in fits:
        fits[ratio] = _spectral_refit(rows, ratio)
    return fits[ratio]


def _spectral_refit(rows: FilteredRows, ratio: float) -> BandFit | None:
    """:func:`band_fit` on every candidate row (one run), from the columns' spectra.

    The sums of products of two filtered columns over the rows are, by Parseval's theorem,
    sums over frequency of their cross-spectrum weighted by ``|H|^2`` of the narrower filter
    (circularly: the filter's reach at the two ends, a few of its lengths, is neglected). The
    spectra are computed once, so each refit costs a few weighted sums. The residual is
    white only at the band's Nyquist rate: ``n ratio`` rows count as independent.
    """
    spectra = rows.spectra
    if "products" not in spectra:
        index = np.flatnonzero(rows.candidates)
        run = slice(int(index[0]), int(index[-1]) + 1) if index.size else slice(0, 0)
        n = run.stop - run.start
        if n < 16 * len(rows.names):
            return None
        stacked = np.stack(
            [np.ones(n) if c is None else c[run] for c in rows.columns] + [rows.force[run]]
        )
        # Zero-padded to a length with small prime factors: an arbitrary row count can make
        # the FFT many times slower, and the padding only makes the sums less circular.
        n_fft = fast_length(n)
        transforms = np.fft.rfft(stacked, n=n_fft, axis=-1)
        weights = np.full(transforms.shape[-1], 2.0 / n_fft)
        weights[0] = 1.0 / n_fft
        if n_fft % 2 == 0:
            weights[-1] = 1.0 / n_fft
        # Every product of two columns' spectra, once: a refit is then one matrix-vector
        # product with the filter's gain.
        pairs = [(i, j) for i in range(len(stacked)) for j in range(i, len(stacked))]
        products = np.empty((len(pairs), transforms.shape[-1]))
        for row, (i, j) in enumerate(pairs):
            np.multiply(transforms[i].real, transforms[j].real, out=products[row])
            products[row] += transforms[i].imag * transforms[j].imag
        products *= weights
        spectra.update(
            n=n, n_fft=n_fft, pairs=pairs, products=products, mean=transforms[-1, 0].real / n
        )
    n, n_fft = spectra["n"], spectra["n_fft"]
    corner = ratio * rows.band_hz / rows.grid_hz
    taps = lowpass_taps(2 * math.ceil(FIR_PERIODS / corner) + 1, corner)
    placed = np.zeros(n_fft)
    placed[: taps.size] = taps
    sums = spectra["products"] @ (np.abs(np.fft.rfft(placed)) ** 2)
    size = len(rows.names) + 1
    gram = np.empty((size, size))
    for (i, j), value in zip(spectra["pairs"], sums, strict=True):
        gram[i, j] = gram[j, i] = value
    p = len(rows.names)
    xx, xy, yy = gram[:p, :p], gram[:p, p], gram[p, p]
    scale = np.sqrt(np.diag(xx))
    if not np.all(scale > 0):
        return None
    normal = xx / np.outer(scale, scale)
    eigenvalues = np.linalg.eigvalsh(normal)
    if eigenvalues[0] <= 1e-20 * eigenvalues[-1]:
        return None
    theta = np.linalg.solve(normal, xy / scale) / scale
    residual = max(float(yy - 2 * theta @ xy + theta @ xx @ theta), 0.0)
    dof = max(n * ratio - p, 1.0)
    cov = np.linalg.inv(normal) / np.outer(scale, scale) * residual / dof
    mean = float(spectra["mean"])  # the filter's DC gain is 1
    centred = yy - n * mean**2
    fit = LeastSquaresFit(
        names=tuple(rows.names),
        theta=theta,
        stderr=np.sqrt(np.diag(cov)),
        condition_number=float(math.sqrt(eigenvalues[-1] / eigenvalues[0])),
        relative_error_norm=math.sqrt(residual / yy) if yy > 0 else math.nan,
        fit_percent=100.0 * (1.0 - math.sqrt(residual / centred)) if centred > 0 else math.nan,
        # Per row of the grid, as a row fit at this band has it (on every 1/ratio-th row):
        # fits at one band then share a scale for their residual variances.
        residual_variance=ratio * residual / dof,
        covariance=cov,
    )
    return BandFit(ratio=ratio, n_rows=n, fit=fit)


def ladder_fits(rows: FilteredRows, first: BandFit, axis: str, steps: int) -> list[BandFit]:
    """The first fit, then fits on bands narrower by LADDER_STEP, up to ``steps`` of them
    (fewer where too few rows remain)."""
    ladder = [first]
    for step in range(1, steps + 1):
        fit = band_fit(rows, first.ratio * LADDER_STEP**-step, axis)
        if fit is None:
            break
        ladder.append(fit)
    return ladder


def choose_band(ladder: list[BandFit], tolerance: Tolerance | None = None) -> BandFit:
    """The widest band of a ladder (the first fit, then narrower by LADDER_STEP) whose J and
    B agree with those of every narrower band: below it the differentiated noise no longer
    biases them. Two bands agree when J and B differ by at most AGREE_SIGMAS standard errors
    or, given a ``tolerance``, by at most it (a difference that does not matter). The narrowest
    band when none does."""
    for i, candidate in enumerate(ladder):
        if all(_agree(candidate, other, tolerance) for other in ladder[i + 1 :]):
            return candidate
    return ladder[-1]


def _agree(a: BandFit, b: BandFit, tolerance: Tolerance | None) -> bool:
    for name in AGREEING:
        difference = abs(a.values[name] - b.values[name])
        spread = AGREE_SIGMAS * band_move_stderr(a.stderr[name], b.stderr[name])
        limit = 0.0 if tolerance is None else tolerance.limit(name, a.values[name], 0.0)
        if difference > spread and difference > limit:
            return False
    return True


def band_move_stderr(stderr: float, refit_stderr: float) -> float:
    """The standard error of the move of an estimate to a narrower band's: about the
    difference of the two variances, and at least the fit's own standard error.

    The narrower band sees part of the same data, but not a subset of its rows or columns, and
    its standard error counts about ``n ratio`` independent rows: the difference of variances is
    too rough to stand alone, so the fit's own standard error bounds it from below.
    """
    return max(stderr, math.sqrt(abs(refit_stderr**2 - stderr**2)))


def nested_move_stderr(
    stderr: float, residual_variance: float, refit_stderr: float, refit_variance: float
) -> float:
    """The standard error of the move between two least-squares fits of nested rows (some rows
    left out) or nested columns (some columns left out) at one band.

    Under the model, the fit on more rows (or with fewer columns) is the efficient one, and
    its estimate is uncorrelated with its difference from the other (Hausman 1978), so
    ``var(move) = var(less efficient) - var(efficient)``, both with one residual variance:
    that of the less efficient fit, which holds whether or not the rows (columns) left out
    obey the model. With each fit's own residual variance, rows that do not obey the model
    would inflate the efficient fit's and shrink the difference, even below zero.

    Parameters
    ----------
    stderr, refit_stderr : float
        The two fits' standard errors of the parameter (its unit).
    residual_variance, refit_variance : float
        Their residual variances per row (the force's unit squared).
    """
    if not (residual_variance > 0 and refit_variance > 0):
        return math.sqrt(abs(refit_stderr**2 - stderr**2))
    unscaled, refit_unscaled = stderr**2 / residual_variance, refit_stderr**2 / refit_variance
    common = residual_variance if unscaled >= refit_unscaled else refit_variance
    return math.sqrt(common * abs(unscaled - refit_unscaled))


def friction_negligible(fits: list[BandFit], force_rms: float) -> bool:
    """Whether friction is too small to matter: in the fit (``fits[0]``) the force left
    unexplained (its residual) stays below :data:`NEGLIGIBLE_RESIDUAL_SHARE`, and in it and
    its refits on narrower bands (the rest) the Coulomb level plus
    :data:`NEGLIGIBLE_FRICTION_SIGMAS` of its standard errors below
    :data:`NEGLIGIBLE_FRICTION_SHARE`, of ``force_rms``, the RMS of the filtered force.

    The residual is part of the test because a sticking axis's friction need not show in Fc:
    fitted through its rests, it goes into B (tens of times B), and Fc can come out small and
    uncertain; what friction holds then stays unexplained, at rest, in the residual. The
    narrower bands are, because a velocity that dithers about zero (an axis held by its loop
    and shaken by a broadband input) turns Coulomb friction into viscous damping in the band
    fitted (the dither's describing function): Fc comes out near zero and B too high, and
    only a narrower band, where the dither's share of the velocity differs, shows the Coulomb
    level again. Without a Coulomb column (one velocity sign) the lumped constant force (friction
    and offset) is compared with the force the same way: friction cannot hold an axis that
    never reverses, but a constant that large is not negligible against the drive force used.
    """
    if not (force_rms > 0 and fits):
        return False
    # |r| / |f| over the rows: the residual's RMS over the force's
    if not fits[0].fit.relative_error_norm <= NEGLIGIBLE_RESIDUAL_SHARE:
        return False
    for fit in fits:
        for name in ("Fc", "constant"):
            if name in fit.values:
                level = abs(fit.values[name]) + NEGLIGIBLE_FRICTION_SIGMAS * fit.stderr[name]
                if not level <= NEGLIGIBLE_FRICTION_SHARE * force_rms:
                    return False
    return True


def narrower_fits(
    rows: FilteredRows, ladder: list[BandFit], chosen: BandFit, axis: str
) -> list[BandFit]:
    """The refits of ``chosen`` on the bands :data:`BAND_STEPS` narrower (from ``ladder`` where
    it holds them), where enough rows remain."""
    at = next(i for i, fit in enumerate(ladder) if fit is chosen)
    narrower = ladder[at + 1 :]
    fits = []
    for step in BAND_STEPS:
        if step <= len(narrower):
            fit = narrower[step - 1]
        else:
            fit = band_fit(rows, chosen.ratio * LADDER_STEP**-step, axis)
        if fit is not None:
            fits.append(fit)
    return fits


def check_sensitivity(
    rows: FilteredRows,
    ladder: list[BandFit],
    chosen: BandFit,
    axis: str,
    tolerance: Tolerance | None = None,
) -> Sensitivity:
    """Refit ``rows`` with bands narrower than the chosen one and with the zero-velocity rows
    toggled.

    Friction that proves negligible (:func:`friction_negligible`, judged on the chosen fit and
    its band refits) bounds what its column can trade with J and B: the moves of Fc, and those
    of J and B when the Coulomb term is left out, then count in the model error but do not
    fail the check.

    Parameters
    ----------
    rows : FilteredRows
        The fit's filtered columns on its grid.
    ladder : list of BandFit
        Fits already made on narrowing bands (reused where they fall on the bands needed).
    chosen : BandFit
        The fit reported (its band, as a share of the rows' band).
    axis : str
        Axis name (for messages).
    tolerance : Tolerance, optional
        Moves within it do not fail the check (default 1 % for every parameter).

    Returns
    -------
    Sensitivity
        The refits made, the largest move of each checked parameter (in standard errors), the
        model-error terms, the failing moves and their causes, and whether friction was
        negligible.
    """
    tolerance = Tolerance() if tolerance is None else tolerance
    zero_velocity = rows.zero_velocity if rows.excluded else 0.0
    narrower = narrower_fits(rows, ladder, chosen, axis)
    refits = [Refit.of("band", fit.ratio / chosen.ratio, zero_velocity, fit) for fit in narrower]
    # On a log that never reverses (one constant for friction and offset) the rows near zero
    # velocity are the axis at rest before it starts and after it stops, which no constant
    # force describes: putting them back tests nothing the model claims.
    one_direction = "constant" in rows.names and rows.excluded
    if rows.excluded and rows.wider is not None:
        # The rows near zero velocity at a wider threshold left out: estimates that move
        # depend on the friction at low speed. (Putting the rows back would not test the
        # model: an axis that sticks there obeys no friction curve at all.)
        fit = band_fit(rows, chosen.ratio, axis, slow=rows.wider)
        if fit is not None:
            wider = WIDER_THRESHOLD * rows.zero_velocity
            refits.append(Refit.of("zero_velocity", 1.0, wider, fit))
    elif rows.slow is not None and not one_direction:
        fit = band_fit(rows, chosen.ratio, axis, excluded=not rows.excluded)
        if fit is not None:
            toggled = 0.0 if rows.excluded else rows.zero_velocity
            refits.append(Refit.of("zero_velocity", 1.0, toggled, fit))
    force_rms = rms_of(rows.force[rows.candidates])
    fc = abs(chosen.values.get("Fc", math.inf))
    fc_sigmas = fc / chosen.stderr["Fc"] if chosen.stderr.get("Fc") else math.inf
    if fc <= SIGNIFICANT_FRICTION_SHARE * force_rms and fc_sigmas <= SUPPORTED_FRICTION_SIGMAS:
        # Coulomb friction too small to matter and barely supported by the data: J and B must
        # not depend on fitting it (a sign(q') column fitted to a velocity that dithers about
        # zero can trade with B). A Coulomb level the data hold beyond SUPPORTED_FRICTION_SIGMAS
        # is friction: leaving it out would be the wrong model, not a check of this one.
        kept = [i for i, name in enumerate(rows.names) if name != "Fc"]
        without = dataclasses.replace(
            rows,
            columns=[rows.columns[i] for i in kept],
            names=[rows.names[i] for i in kept],
            spectra={},
        )
        fit = band_fit(without, chosen.ratio, axis)
        if fit is not None:
            refits.append(Refit.of("friction", 1.0, zero_velocity, fit))
    if rows.missing_coulomb is not None:
        with_friction = dataclasses.replace(
            rows,
            columns=[*rows.columns, rows.missing_coulomb, None],
            names=[*rows.names, "Fc", "offset"],
            spectra={},
        )
        fit = band_fit(with_friction, chosen.ratio, axis)
        if fit is not None and fit.stderr["Fc"] > 0:
            if abs(fit.values["Fc"]) / fit.stderr["Fc"] > SUPPORTED_FRICTION_SIGMAS:
                refits.append(Refit.of("missing_friction", 1.0, 0.0, fit))
    negligible = None
    if rows.slow is not None:  # friction fitted
        negligible = friction_negligible([chosen, *narrower], force_rms)
    checked = tuple(n for n in CHECKED if not (negligible and n == "Fc"))
    # Negligible friction holds nothing: the rows near zero velocity obey the model, and a
    # refit without them selects rows on a noisy regressor (|q'|), whose move is no evidence
    # against the friction model; it counts in the model error only.
    kinds = tuple(k for k in CAUSES if not (negligible and k in ("friction", "zero_velocity")))
    summary = _summary(tuple(refits), chosen, checked, kinds, tolerance, force_rms)
    return dataclasses.replace(summary, friction_negligible=negligible)


def _smoothed(rows: FilteredRows, taps: np.ndarray) -> list[np.ndarray | None]:
    """Every column of ``rows`` (None stays None), then the force, through the centred FIR
    ``taps`` (zero beyond their ends): the "same" part of the full convolution, by numpy's FFT
    (scipy.signal and scipy.fft stay off this path). The columns' spectra are computed once per
    FFT length (kept in ``rows.spectra``): the refits at several bands differ in ``taps``
    only."""
    size = rows.force.size
    n_fft = fast_length(size + taps.size - 1)
    cache = rows.spectra.setdefault("smoothing", {})
    if n_fft not in cache:
        stacked = np.stack([c for c in rows.columns if c is not None] + [rows.force])
        cache[n_fft] = np.fft.rfft(stacked, n_fft, axis=-1)
    full = np.fft.irfft(cache[n_fft] * np.fft.rfft(taps, n_fft), n_fft, axis=-1)
    start = (taps.size - 1) // 2
    smoothed = iter(full[:, start : start + size])
    return [None if c is None else next(smoothed) for c in rows.columns] + [next(smoothed)]


def _summary(
    refits: tuple[Refit, ...],
    chosen: BandFit,
    checked: tuple[str, ...],
    kinds: tuple[str, ...],
    tolerance: Tolerance,
    force_rms: float,
) -> Sensitivity:
    """The moves of ``refits`` from ``chosen``: those of the parameters ``checked`` in refits
    of the ``kinds`` judged fail the check when significant and beyond their tolerance; the
    significant moves of refits with enough rows are the model error."""
    values, stderr = chosen.values, chosen.stderr
    variance = chosen.fit.residual_variance
    model_error = {name: 0.0 for name in values}
    moved: dict[str, float] = {}
    causes = []
    failures = []
    summarised = []
    evidence_rows = MIN_EVIDENCE_ROWS_PER_PARAMETER * len(values)
    for refit in refits:
        sigmas = {}
        for name, value in refit.values.items():
            if name not in values:
                continue
            move = abs(value - values[name])
            error = stderr.get(name)
            if not error:
                continue
            if refit.kind == "band":
                spread = band_move_stderr(error, refit.stderr[name])
            else:
                spread = nested_move_stderr(
                    error, variance, refit.stderr[name], refit.residual_variance
                )
            if not spread > 0:
                continue  # the same rows and columns: nothing to compare
            sigmas[name] = move / spread
            significant = sigmas[name] > MAX_MOVE_SIGMAS
            if significant and refit.n_rows >= evidence_rows:
                # A band refit sees part of the bias: extrapolated to a zero band for a bias
                # that grows at least with the square of the band (the central differences'
                # error; the differentiated noise grows faster), the move over 1 - ratio².
                reach = move / (1.0 - refit.band_ratio**2) if refit.kind == "band" else move
                model_error[name] = max(model_error[name], reach)
            if name not in checked or refit.kind not in kinds:
                continue
            moved[name] = max(moved.get(name, 0.0), sigmas[name])
            limit = tolerance.limit(name, values[name], force_rms)
            if significant and move > limit:
                relative = "the RMS force" if name in FORCE_RELATIVE else name
                failures.append(
                    Failure(
                        refit.kind, name, values[name], move, sigmas[name], limit,
                        getattr(tolerance, name), relative,
                    )
                )  # fmt: skip
                if refit.kind not in causes:
                    causes.append(refit.kind)
        summarised.append(dataclasses.replace(refit, moved_sigmas=sigmas))
    return Sensitivity(
        tuple(summarised),
        moved,
        model_error,
        tuple(causes),
        failures=_worst_per_parameter(failures),
        tolerance=tolerance,
    )


def _worst_per_parameter(failures: list[Failure]) -> tuple[Failure, ...]:
    """The largest failing move of each (cause, parameter)."""
    worst: dict[tuple[str, str], Failure] = {}
    for failure in failures:
        key = (failure.kind, failure.name)
        if key not in worst or failure.move > worst[key].move:
            worst[key] = failure
    return tuple(worst.values())


def _eroded(keep: np.ndarray, reach: int) -> np.ndarray:
    """``keep`` without the rows within ``reach`` rows of a dropped row or of either end."""
    dropped = np.zeros(keep.size + 2 * reach + 1, dtype=np.int64)
    dropped[: reach + 1] = 1
    dropped[reach + 1 + keep.size :] = 1
    dropped[reach + 1 : reach + 1 + keep.size] = ~keep
    count = np.cumsum(dropped)
    # rows i - reach .. i + reach hold no dropped row
    return count[2 * reach + 1 :] - count[: keep.size] == 0


def after_fallback(
    rows: FilteredRows,
    every: BandFit,
    rest: float,
    axis: str,
    dropped: int,
    near_zero_share: float,
    *,
    band_search: bool = False,
    tolerance: Tolerance | None = None,
) -> tuple[BandFit, str]:
    """The fit to keep after fitting every row of a log that the zero-velocity threshold
    would have mostly dropped, and a note saying which and why.

    A log that reverses often but briefly (an axis held in closed loop) loses most rows to the
    filter support around each reversal; without significant Coulomb friction those rows need
    no protection, and every row is used. So is every row of an axis whose friction is
    negligible (:func:`friction_negligible`), however long it stands still: nothing holds it.
    An axis that stands still over long runs of samples, or significant Coulomb friction, gets
    them dropped after all; when too few rows would then remain, the note says that the axis
    sticks.

    ``rest`` is the share of the log at rest (:func:`smcid.identify._rest.rest_share`), ``dropped``
    the rows the threshold would drop and ``near_zero_share`` the share of the samples near
    zero velocity. With ``band_search``, friction is judged negligible or not at the band the
    search chooses on every row (:func:`choose_band`): at the widest band, the differentiated
    noise of a coarse encoder can hold the residual above the limit by itself.
    """
    candidates = int(np.count_nonzero(rows.candidates))
    share = f"{dropped} of {candidates} rows"
    fc = abs(every.values.get("Fc", 0.0))
    force_rms = rms_of(rows.force[rows.candidates])
    insignificant = (
        fc <= 3.0 * every.stderr.get("Fc", 0.0) or fc <= SIGNIFICANT_FRICTION_SHARE * force_rms
    )
    ladder = ladder_fits(rows, every, axis, LADDER_STEPS if band_search else len(BAND_STEPS))
    # Judged at the band the strict search (no tolerance) chooses: where the differentiated
    # noise no longer inflates the residual that the test reads.
    judged = choose_band(ladder) if band_search else every
    if friction_negligible([judged, *narrower_fits(rows, ladder, judged, axis)], force_rms):
        return every, (
            f"the zero-velocity exclusion (|q'| <= {rows.zero_velocity:.3g}) would drop "
            f"{share}, and friction is negligible (Coulomb level "
            f"{abs(judged.values.get('Fc', 0.0)):.3g} and a residual of "
            f"{100 * judged.fit.relative_error_norm:.2g} % against an RMS force "
            f"{force_rms:.3g}): every row is used"
        )
    if insignificant and rest <= STICKING_LOG_SHARE:
        return every, (
            f"the zero-velocity exclusion (|q'| <= {rows.zero_velocity:.3g}) would drop "
            f"{share} and Coulomb friction is not significant without it: every row is used"
        )
    fit = band_fit(rows, 1.0, axis, excluded=True)
    why = (
        f"Coulomb friction is significant (Fc = {every.values['Fc']:.3g})"
        if not insignificant
        else f"the axis is at rest over {100 * rest:.0f} % of the log"
    )
    if fit is None:
        return every, (
            f"the axis sticks: {100 * near_zero_share:.0f} % of the log is near zero velocity "
            f"(|q'| <= {rows.zero_velocity:.3g}) and {why}: Coulomb friction holds it where "
            f"the input reverses, and Fc sign(q') does not describe it there, but dropping "
            f"those rows would leave too few ({share} dropped): every row is used; add a "
            f"velocity bias (smcid excite --bias) so that it keeps moving one way"
        )
    return fit, (
        f"{why}: the rows near zero velocity (|q'| <= {rows.zero_velocity:.3g}, {share}) are "
        f"dropped"
    )
