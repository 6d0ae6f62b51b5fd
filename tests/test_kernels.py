"""Small compiled kernels against the numpy expressions they replace: the regulators' rational
responses (compliant._rational_kernel) and the check of their modal forms
(compliant.robust.certify_kernel.regulator_mismatch)."""

import numpy as np

from compliant._rational_kernel import rational_on_grid
from compliant.robust.certify_kernel import regulator_mismatch


def _horner(coefficients, s):
    out = np.zeros((*coefficients.shape[:-1], s.size), dtype=complex)
    for c in np.moveaxis(coefficients, -1, 0):
        out = out * s + c[..., None]
    return out


def test_rational_on_grid_is_numpy_horner_and_division():
    rng = np.random.default_rng(4)
    s = np.concatenate([[0j], 1j * np.logspace(-4, 5, 300), rng.normal(size=20) * (1 + 2j)])
    for n_num, n_den in ((1, 2), (2, 2), (3, 5), (1, 1)):
        num = rng.normal(size=(7, n_num)) * 10.0 ** rng.uniform(-3, 3, (7, 1))
        den = rng.normal(size=(7, n_den)) * 10.0 ** rng.uniform(-3, 3, (7, 1))
        got = rational_on_grid(num, den, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            ref = _horner(num, s) / _horner(den, s)
        # On the imaginary axis (where regulators are evaluated) the same bits as numpy; off
        # it numpy's vectorized complex products may round differently (fused operations).
        axis = s.real == 0
        np.testing.assert_array_equal(got[:, axis], ref[:, axis])
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=0)
        # and an independent evaluation (numpy's polyval) to rounding
        poly = np.array(
            [np.polyval(n, s) / np.polyval(d, s) for n, d in zip(num, den, strict=True)]
        )
        np.testing.assert_allclose(got, poly, rtol=1e-12, atol=0)
    # a root of the denominator on the grid: numpy's inf/NaN, not an exception
    out = rational_on_grid(np.array([[1.0]]), np.array([[1.0, 0.0]]), np.array([0j, 1j]))
    assert not np.isfinite(out[0, 0]) and out[0, 1] == -1j


def test_regulator_mismatch_is_the_numpy_maximum():
    rng = np.random.default_rng(5)
    P, r = 9, 2
    w = np.logspace(-3, 4, 200)
    poles = -rng.uniform(0.1, 100, (P, r)) + 1j * rng.uniform(-5, 5, (P, r))
    residues = rng.normal(size=(P, r)) + 1j * rng.normal(size=(P, r))
    feed = rng.normal(size=P)
    exact = feed[:, None] + (
        residues[:, None, :] / (1j * w[None, :, None] - poles[:, None, :])
    ).sum(-1)
    response = exact + 1e-9 * rng.normal(size=exact.shape)
    response[3, 50] = np.nan
    miss, scale = regulator_mismatch(feed, poles, residues, w, response)
    ref_miss = np.abs(exact - response).max(axis=-1)
    ref_scale = np.abs(response).max(axis=-1)
    np.testing.assert_array_equal(np.isnan(miss), np.isnan(ref_miss))
    np.testing.assert_array_equal(miss[~np.isnan(miss)], ref_miss[~np.isnan(ref_miss)])
    np.testing.assert_array_equal(np.isnan(scale), np.isnan(ref_scale))
    assert np.isnan(miss[3]) and np.all(miss[np.arange(P) != 3] > 1e-10)
