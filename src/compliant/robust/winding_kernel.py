"""The discs of :mod:`compliant.robust.winding`, compiled: one pass per interval.

For each interval [lo, hi] of a two-port, a disc holding f(jω) = 1 + Y_oo Z_o + Y_ee Z_e +
det(Y) Z_o Z_e for every ω of the interval, from the Taylor terms of the factored modal form
(:class:`~compliant.robust.certify.FactoredModalForm`): H's terms, shared by the two-ports and
computed per distinct interval by :func:`compliant.robust.certify._modal_terms`, and each
regulator's, g_j(ω) = d_j + Σᵢ Rᵢ/(jω − μᵢ), computed here. Every factor is put in the form
q = q₀ + t·q₁ + e (t = (ω − ω_c)/h ∈ [−1, 1], |e| ≤ r) — from q = a₀ + a₁δ + a₂δ² + ρ,
|ρ| ≤ h³E: q₁ = h a₁ and r = h²|a₂| + h³E plus twice the form's checked accuracy — and
products by (a₀ + t a₁ + e_a)(b₀ + t b₁ + e_b) = a₀b₀ + t(a₀b₁ + b₀a₁) + e with
|e| ≤ |a₁||b₁| + (|a₀| + |a₁|) r_b + (|b₀| + |b₁|) r_a + r_a r_b. With
Y_oo = H₀₀ + H₀₂ g_o, Y_ee = H₁₁ + H₁₂ g_e and det Y = m₁₂ − g_o m₂₃ + g_e m₁₃ (Cauchy–Binet
on H's minors), and Z(jω) = c + j(mω − k/ω) = Z_c + t·jh(m + k/ω_c²) + e with
|e| ≤ |k| h²/(lo ω_c²), the disc has centre f₀ and radius |f₁| + r_f (plus a relative rounding
allowance on the terms). In numpy each of these steps was a pass over the intervals with its
temporaries, and the bisections ask for a few intervals at a time, so call overhead dominated.
Compiled once per machine (numba's cache).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from compliant.robust.certify_kernel import regulator_terms

__all__ = ["interval_discs"]

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


@numba.njit(inline="always", **_JIT)
def _product(
    a0: complex, a1: complex, ra: float, b0: complex, b1: complex, rb: float
) -> tuple[complex, complex, float]:
    A1, B1 = abs(a1), abs(b1)
    rest = A1 * B1 + (abs(a0) + A1) * rb + (abs(b0) + B1) * ra + ra * rb
    return a0 * b0, a0 * b1 + b0 * a1, rest


@numba.njit(inline="always", **_JIT)
def _regulator(
    poles: NDArray, residues: NDArray, feed: float, accuracy: float, h: float, lo: float,
    hi: float,
) -> tuple[complex, complex, float]:  # fmt: skip
    """g_j over the interval in the form (g₀, g₁, r), from its Taylor terms
    (:func:`compliant.robust.certify_kernel.regulator_terms`)."""
    f0, f1, f2, E = regulator_terms(poles, residues, feed, lo, hi)
    return f0, h * f1, h * h * abs(f2) + h * h * h * E + 2.0 * accuracy


@numba.njit(inline="always", **_JIT)
def _shared(
    f0: NDArray, f1: NDArray, f2: NDArray, E: NDArray, col: int, u: int, h: float, acc: float
) -> tuple[complex, complex, float]:
    """Column ``col`` of H's terms (or its minors') at distinct interval u, as (q₀, q₁, r)."""
    return (
        f0[col, u],
        h * f1[col, u],
        h * h * abs(f2[col, u]) + h * h * h * E[col, u] + 2.0 * acc,
    )


@numba.njit(inline="always", **_JIT)
def _impedance(m: float, c: float, k: float, wc: float, h: float, lo: float) -> tuple:
    """Z(jω) = c + j(mω − k/ω) over the interval in the form (Z₀, Z₁, r)."""
    return c + 1j * (m * wc - k / wc), 1j * h * (m + k / (wc * wc)), abs(k) * h * h / (lo * wc * wc)


@numba.njit(**_JIT)
def interval_discs(
    f0: NDArray, f1: NDArray, f2: NDArray, E: NDArray, accuracy: float, minor_accuracy: float,
    unique: NDArray, lo: NDArray, hi: NDArray, p: NDArray,
    poles_o: NDArray, residues_o: NDArray, feed_o: NDArray, acc_o: NDArray,
    poles_e: NDArray, residues_e: NDArray, feed_e: NDArray, acc_e: NDArray,
    imp_o: NDArray, imp_e: NDArray, rounding: float,
) -> tuple[NDArray, NDArray]:  # fmt: skip
    """Centre and radius of the disc holding f(jω) over each interval.

    Parameters
    ----------
    f0, f1, f2 : ndarray, shape (9, k), complex
        Taylor terms of H (row-major, 6 columns) and of its minors m₁₂, m₁₃, m₂₃ at the k
        distinct intervals.
    E : ndarray, shape (9, k)
        Their third-order remainder coefficients.
    accuracy, minor_accuracy : float
        Checked accuracy of H's and the minors' modal forms.
    unique : ndarray of int, shape (n,)
        Distinct interval of each interval.
    lo, hi : ndarray, shape (n,)
        The intervals (rad/s).
    p : ndarray of int, shape (n,)
        Two-port of each interval.
    poles_o, residues_o : ndarray, shape (P, r), complex
        The operator regulators' modal forms.
    feed_o, acc_o : ndarray, shape (P,)
        Feedthrough and checked accuracy.
    poles_e, residues_e, feed_e, acc_e
        The same for the environment regulators.
    imp_o, imp_e : ndarray, shape (3,)
        Nominal (m, c, k) of the operator and the environment.
    rounding : float
        Relative rounding allowance on the terms of f.

    Returns
    -------
    centre : ndarray, shape (n,), complex
    radius : ndarray, shape (n,)
    """
    n = lo.size
    centre = np.empty(n, dtype=np.complex128)
    radius = np.empty(n)
    for i in range(n):
        a, b, u, q = lo[i], hi[i], unique[i], p[i]
        wc, h = 0.5 * (a + b), 0.5 * (b - a)
        go = _regulator(poles_o[q], residues_o[q], feed_o[q], acc_o[q], h, a, b)
        ge = _regulator(poles_e[q], residues_e[q], feed_e[q], acc_e[q], h, a, b)
        h00 = _shared(f0, f1, f2, E, 0, u, h, accuracy)
        h02 = _shared(f0, f1, f2, E, 2, u, h, accuracy)
        h11 = _shared(f0, f1, f2, E, 4, u, h, accuracy)
        h12 = _shared(f0, f1, f2, E, 5, u, h, accuracy)
        m12 = _shared(f0, f1, f2, E, 6, u, h, minor_accuracy)
        m13 = _shared(f0, f1, f2, E, 7, u, h, minor_accuracy)
        m23 = _shared(f0, f1, f2, E, 8, u, h, minor_accuracy)
        p1 = _product(h02[0], h02[1], h02[2], go[0], go[1], go[2])
        yoo = (h00[0] + p1[0], h00[1] + p1[1], h00[2] + p1[2])
        p2 = _product(h12[0], h12[1], h12[2], ge[0], ge[1], ge[2])
        yee = (h11[0] + p2[0], h11[1] + p2[1], h11[2] + p2[2])
        p3 = _product(m23[0], m23[1], m23[2], go[0], go[1], go[2])
        p4 = _product(m13[0], m13[1], m13[2], ge[0], ge[1], ge[2])
        det = (m12[0] - p3[0] + p4[0], m12[1] - p3[1] + p4[1], m12[2] + p3[2] + p4[2])
        zo = _impedance(imp_o[0], imp_o[1], imp_o[2], wc, h, a)
        ze = _impedance(imp_e[0], imp_e[1], imp_e[2], wc, h, a)
        t1 = _product(yoo[0], yoo[1], yoo[2], zo[0], zo[1], zo[2])
        t2 = _product(yee[0], yee[1], yee[2], ze[0], ze[1], ze[2])
        w = _product(zo[0], zo[1], zo[2], ze[0], ze[1], ze[2])
        t3 = _product(det[0], det[1], det[2], w[0], w[1], w[2])
        centre[i] = 1.0 + t1[0] + t2[0] + t3[0]
        size = 1.0 + abs(t1[0]) + abs(t2[0]) + abs(t3[0])
        radius[i] = abs(t1[1] + t2[1] + t3[1]) + t1[2] + t2[2] + t3[2] + rounding * size
    return centre, radius
