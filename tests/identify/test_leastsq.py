"""IDIM's least squares against LAPACK."""

import numpy as np
import pytest


@pytest.mark.parametrize("condition", [1e2, 1e5, 1e8])
def test_least_squares_agrees_with_lapack_at_any_conditioning(condition):
    """Normal equations (cond <= 1e6) and the QR fallback (above) both match numpy's lstsq."""
    from smcid.identify._leastsq import least_squares

    rng = np.random.default_rng(13)
    n = 20_000
    a = rng.standard_normal(n)
    b = a + rng.standard_normal(n) * (2.0 / condition)  # nearly collinear: cond ~ condition
    c = np.ones(n)
    theta = np.array([2.0, -1.0, 0.3])
    X = np.column_stack([a, b, c])
    f = X @ theta + 1e-3 * rng.standard_normal(n)
    fit = least_squares([a, b, c], f, ["J", "B", "offset"], "axis1")
    reference, residual, _, sv = np.linalg.lstsq(X / np.linalg.norm(X, axis=0), f, rcond=None)
    reference /= np.linalg.norm(X, axis=0)
    assert fit.condition_number == pytest.approx(sv[0] / sv[-1], rel=1e-4)
    np.testing.assert_allclose(fit.theta, reference, rtol=1e-13 * condition, atol=0)
    assert fit.relative_error_norm == pytest.approx(
        np.sqrt(residual[0]) / np.linalg.norm(f), rel=1e-6
    )
    assert fit.names == ("J", "B", "offset")
    assert fit.value("B") == fit.theta[1] and fit.error("offset") == fit.stderr[2]
    centred = np.linalg.norm(f - f.mean())
    assert fit.fit_percent == pytest.approx(100 * (1 - np.sqrt(residual[0]) / centred), rel=1e-9)
