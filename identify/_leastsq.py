"""Least squares for long, thin regressors (IDIM's rows), and the norms it needs.

Apart from the QR fallback for an ill-conditioned regressor, no step calls BLAS or holds the
GIL for long, so the axes of a log solve in parallel threads: numpy's linalg routines (QR) hold
the GIL, and OpenBLAS would run long products on its own threads, which then spin and take the
core that the next axis' thread needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError


def rms_of(values: np.ndarray) -> float:
    """Root mean square (overflow-safe, no temporary array)."""
    return norm_of(values) / math.sqrt(values.size) if values.size else 0.0


#: Above this condition number of the normalised regressor, the least squares use a QR
#: factorisation instead of the normal equations (whose accuracy goes with its square).
NORMAL_EQUATIONS_MAX_CONDITION = 1e6


@dataclass(frozen=True)
class LeastSquaresFit:
    """The solution of one least-squares problem ``target ~ theta @ columns``.

    Attributes
    ----------
    names : tuple of str
        The parameters, in column order.
    theta : numpy.ndarray
        Estimates, shape (n_par,), in the target's unit per column unit.
    stderr : numpy.ndarray
        Their one-sigma standard errors from the residual variance, shape (n_par,).
    condition_number : float
        Condition number of the column-normalised regressor.
    relative_error_norm : float
        ``|target - theta @ columns| / |target|``.
    fit_percent : float
        NRMSE fit of the target, %: ``100 (1 - |r| / |target - mean(target)|)``.
    residual_variance : float
        The residual's variance per row, ``|r|^2 / (rows - n_par)``, in the target's unit
        squared: ``stderr**2 / residual_variance`` is the unscaled variance ``(X^T X)^-1`` on
        the diagonal, so fits of nested rows or columns can share one residual variance.
    covariance : numpy.ndarray or None
        The estimates' covariance matrix ``(X^T X)^-1 sigma^2``, shape (n_par, n_par), in the
        units of theta squared (its diagonal is ``stderr**2``); for combinations of them.
    """

    names: tuple[str, ...]
    theta: np.ndarray
    stderr: np.ndarray
    condition_number: float
    relative_error_norm: float
    fit_percent: float
    residual_variance: float
    covariance: np.ndarray | None = None

    def value(self, name: str) -> float:
        """The estimate of parameter ``name``."""
        return float(self.theta[self.names.index(name)])

    def error(self, name: str) -> float:
        """The standard error of parameter ``name``."""
        return float(self.stderr[self.names.index(name)])


def least_squares(
    columns: Sequence[np.ndarray], target: np.ndarray, names: Sequence[str], axis: str
) -> LeastSquaresFit:
    """Least squares of ``target`` on the regressor ``columns`` (1-D, equal length).

    The columns are scaled to unit norm (the target to a peak of 1) and stacked as the rows of
    one matrix. A well-conditioned regressor (the usual case) is solved by the normal equations
    with one step of iterative refinement (the corrected semi-normal equations), which is as
    accurate as QR at this condition and runs in matrix products that release the GIL, so axes
    solve in parallel threads. Above NORMAL_EQUATIONS_MAX_CONDITION a Householder QR is used.
    The singular values of the normalised regressor give its condition number and the
    covariance ``V S^-2 V^T sigma^2``.
    """
    n_par = len(names)
    rows = np.empty((n_par + 1, target.size))
    scale = np.empty(n_par)
    for j, column in enumerate(columns):
        norm = norm_of(column)
        if norm == 0:
            raise InsufficientExcitationError(
                f"axis {axis!r}: regressor column(s) {[names[j]]} are zero"
            )
        scale[j] = norm
        np.divide(column, norm, out=rows[j])
    target_scale = peak_of(target)
    if target_scale == 0:
        raise InsufficientExcitationError(f"axis {axis!r}: the filtered force k*u is zero")
    np.divide(target, target_scale, out=rows[n_par])
    regressor, target = rows[:n_par], rows[n_par]
    # Dot products by einsum, not BLAS: OpenBLAS would run these long products on its own
    # threads, which then spin and take the core that the next axis' thread needs.
    gram = np.empty((n_par + 1, n_par + 1))
    for i in range(n_par + 1):
        for j in range(i, n_par + 1):
            gram[i, j] = gram[j, i] = _dot(rows[i], rows[j])
    eigenvalues, vectors = np.linalg.eigh(gram[:n_par, :n_par])
    cond = _condition(eigenvalues)
    if cond <= NORMAL_EQUATIONS_MAX_CONDITION:
        sv = np.sqrt(eigenvalues)
        theta_n = vectors @ ((vectors.T @ gram[:n_par, n_par]) / eigenvalues)
        correction, _ = _residual_products(target, regressor, theta_n)
        theta_n += vectors @ ((vectors.T @ correction) / eigenvalues)
        _, residual_norm = _residual_products(target, regressor, theta_n)
        vt = vectors.T
    else:
        r_aug = np.linalg.qr(rows.T, mode="r")
        u_r, sv, vt = np.linalg.svd(r_aug[:n_par, :n_par])
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
        theta_n = vt.T @ ((u_r.T @ r_aug[:n_par, n_par]) / sv)
        residual_norm = abs(float(r_aug[n_par, n_par]))
    if not math.isfinite(cond) or cond > 1e10:
        raise InsufficientExcitationError(
            f"axis {axis!r}: regressor is rank deficient (condition number {cond:.3g}); "
            f"the log does not excite {', '.join(names)} independently"
        )
    dof = max(target.size - n_par, 1)
    sigma2 = residual_norm**2 / dof
    cov_n = (vt.T / sv**2) @ vt * sigma2
    theta = theta_n / scale * target_scale
    stderr = np.sqrt(np.diag(cov_n)) / scale * target_scale
    covariance = cov_n / np.outer(scale, scale) * target_scale**2
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(stderr))):
        raise DataError(
            f"axis {axis!r}: estimates {dict(zip(names, theta.tolist(), strict=True))} leave the "
            f"float range; rescale the input or output column (its unit)"
        )
    centred_norm = norm_of(target - target.mean())
    return LeastSquaresFit(
        names=tuple(names),
        theta=theta,
        stderr=stderr,
        condition_number=cond,
        relative_error_norm=residual_norm / math.sqrt(float(gram[n_par, n_par])),
        fit_percent=float(100.0 * (1.0 - residual_norm / centred_norm)),
        residual_variance=sigma2 * target_scale**2,
        covariance=covariance,
    )


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.einsum("i,i->", a, b))


#: Rows per block of the least squares' residual passes (the block's temporaries stay in cache).
RESIDUAL_BLOCK = 1 << 15


def _residual_products(
    target: np.ndarray, regressor: np.ndarray, theta: np.ndarray
) -> tuple[np.ndarray, float]:
    """``X^T r`` and ``|r|`` for ``r = target - theta @ X``, a block of rows at a time.

    No full-length residual is built, and no BLAS is called (see least_squares).
    """
    products = np.zeros(len(regressor))
    squares = 0.0
    residual = np.empty(min(RESIDUAL_BLOCK, target.size))
    term = np.empty_like(residual)
    for start in range(0, target.size, RESIDUAL_BLOCK):
        stop = min(start + RESIDUAL_BLOCK, target.size)
        r, t = residual[: stop - start], term[: stop - start]
        r[:] = target[start:stop]
        for column, value in zip(regressor, theta, strict=True):
            r -= np.multiply(column[start:stop], value, out=t)
        for j, column in enumerate(regressor):
            products[j] += _dot(column[start:stop], r)
        squares += _dot(r, r)
    return products, math.sqrt(squares)


def _condition(eigenvalues: np.ndarray) -> float:
    """Condition number of a matrix from the eigenvalues of its Gram matrix (ascending)."""
    if not np.all(np.isfinite(eigenvalues)) or eigenvalues[0] <= 0:
        return math.inf
    return math.sqrt(float(eigenvalues[-1] / eigenvalues[0]))


def peak_of(values: np.ndarray) -> float:
    """Largest absolute value (two reductions, no temporary array)."""
    return max(float(values.max()), -float(values.min())) if values.size else 0.0


def norm_of(values: np.ndarray) -> float:
    """Euclidean norm; rescaled by the peak only where the squares overflow or underflow."""
    squares = float(np.einsum("i,i->", values, values))
    if 1e-200 < squares < math.inf:
        return math.sqrt(squares)
    peak = peak_of(values)
    if peak == 0.0 or not math.isfinite(peak):
        return peak
    scaled = values / peak
    return peak * math.sqrt(float(np.einsum("i,i->", scaled, scaled)))
