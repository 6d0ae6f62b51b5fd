"""Compiled kernels of the performance costs of a regulator grid (seed 000, eqs. 2.23–2.25).

A study evaluates the costs of millions of parameter sets on one robot. In numpy each cost is
a dozen passes over (sets × samples) arrays; these numba kernels make one pass per parameter
set without temporaries, with the arithmetic of :func:`~compliant.twoport.amplification_cost`,
:func:`~compliant.twoport.transparency_cost` and :func:`~compliant.twoport.itae` (sums in
sample order, moduli as √(x² + y²): the results agree with those functions to rounding,
~1e-15 relative, ``tests/test_twoport_kernels.py``). They are compiled once per machine
(numba's cache).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["first_order_itae", "frequency_costs", "rational_response"]


@numba.njit(cache=True)
def rational_response(num: NDArray, den: NDArray, s: NDArray) -> NDArray:
    """N(s)/D(s) of every row of coefficients (highest power first) at every s, (P, n_s);
    ∞ where D(s) = 0 (a regulator pole on the grid), as numpy's division gives."""
    out = np.empty((num.shape[0], s.size), dtype=np.complex128)
    for p in range(num.shape[0]):
        for i in range(s.size):
            n = 0j
            for c in num[p]:
                n = n * s[i] + c
            d = 0j
            for c in den[p]:
                d = d * s[i] + c
            out[p, i] = complex(np.inf, 0.0) if d == 0 else n / d
    return out


@numba.njit(cache=True, inline="always")
def _modulus(z: complex) -> float:
    """|z| as √(x² + y²): a quarter of the time of ``hypot``, which guards against overflow
    and underflow the two-port's entries (|Y| ≪ 10¹⁵⁰) never reach; within an ulp of it."""
    return np.sqrt(z.real * z.real + z.imag * z.imag)


@numba.njit(cache=True)
def frequency_costs(
    y0: NDArray, n: NDArray, g_o: NDArray, g_e: NDArray, beta: float
) -> tuple[NDArray, NDArray]:
    """C_β and C_T (eqs. 2.23–2.24) of Y = Y₀ + n [g_o, g_e] for every regulator pair.

    Parameters
    ----------
    y0 : ndarray, shape (n_omega, 2, 2), complex
        The per-axis two-port with the regulators off.
    n : ndarray, shape (n_omega, 2), complex
        The port velocities' response to the regulator path.
    g_o, g_e : ndarray, shape (P, n_omega), complex
        Regulator responses.
    beta : float
        β of C_β.

    Returns
    -------
    C_beta, C_T : ndarray, shape (P,)
        ∞ where Y_ee vanishes at some frequency.
    """
    n_pt, n_w = g_o.shape
    c_beta = np.empty(n_pt)
    c_t = np.empty(n_pt)
    for p in range(n_pt):
        sum_b = 0.0
        sum_t = 0.0
        for i in range(n_w):
            yoo = y0[i, 0, 0] + n[i, 0] * g_o[p, i]
            yoe = y0[i, 0, 1] + n[i, 0] * g_e[p, i]
            yeo = y0[i, 1, 0] + n[i, 1] * g_o[p, i]
            yee = y0[i, 1, 1] + n[i, 1] * g_e[p, i]
            a_ee = _modulus(yee)
            if a_ee == 0.0:
                sum_b = np.inf
                sum_t = np.inf
            else:
                a_eo = _modulus(yeo)
                sum_b += abs(beta - a_eo / a_ee)
                sum_t += abs(_modulus(yoo) - _modulus(yoe) * a_eo / a_ee)
        c_beta[p] = sum_b / n_w
        c_t[p] = sum_t / n_w
    return c_beta, c_t


@numba.njit(cache=True)
def first_order_itae(
    t: NDArray,
    y1: NDArray,
    w: NDArray,
    x: NDArray,
    inverse: NDArray,
    d: NDArray,
    c: NDArray,
    a0: NDArray,
    a1: NDArray,
) -> NDArray:
    """ITAE ∫ t |y − y_sp| dt (trapezoid rule, eq. 2.25) of y = y₁ + D w + C x[inverse].

    Parameters
    ----------
    t : ndarray, shape (n_t,)
        Sample times (s).
    y1, w : ndarray, shape (n_t,)
        The mechanical path's and H₂'s step responses.
    x : ndarray, shape (U, n_t)
        H₂'s step response filtered by each distinct regulator pole.
    inverse : ndarray of int, shape (P,)
        Row of ``x`` of each set.
    d, c : ndarray, shape (P,)
        The regulators' feedthrough and residue.
    a0, a1 : ndarray, shape (P,)
        Set point y_sp(t) = a₀ + a₁ t; a₀ NaN where there is none.

    Returns
    -------
    ndarray, shape (P,)
        NaN where there is no set point, ∞ where the response is not finite.
    """
    out = np.empty(d.size)
    for p in range(d.size):
        if np.isnan(a0[p]):
            out[p] = np.nan
            continue
        acc = 0.0
        previous = 0.0
        finite = True
        for k in range(t.size):
            y = y1[k] + d[p] * w[k] + c[p] * x[inverse[p], k]
            if not np.isfinite(y):
                finite = False
                break
            f = t[k] * abs(y - (a0[p] + a1[p] * t[k]))
            if k > 0:
                acc += (t[k] - t[k - 1]) * (f + previous) / 2.0
            previous = f
        out[p] = acc if finite else np.inf
    return out
