"""The exact zero exclusion of :mod:`compliant.robust.exact`, compiled: one pass per problem.

:func:`compliant.robust.exact.zero_possible` decides, for each problem (a two-port at one
frequency and two impedance rectangles), whether f(Z_o, Z_e) = 1 + Y_oo Z_o + Y_ee Z_e +
det(Y) Z_o Z_e can vanish on R_o × R_e: the disk prefilter of
:func:`~compliant.robust.exact.disks_may_meet`, then the two containments and the 16 arc-side
crossings of :func:`~compliant.robust.exact.zero_in_rectangles`. In numpy each step is a pass
over the problems with its temporaries, and the certified search asks for a few hundred
problems at a time, so numpy's call overhead dominated its cost. :func:`zero_possible_flat`
runs the same operations on one problem at a time, in the same order and with numpy's complex
division (Smith's method with the reciprocal of the denominator). Its decisions are those of
the numpy path except where rounding decides them: ``tests/test_exact_kernel.py`` checks them
against :func:`~compliant.robust.exact.zero_in_rectangles` on random, degenerate and KUKA
problems, and on the KUKA problems they agree from 10⁻¹² relative in κ of the κ where the
decision flips (numpy rounds its vectorized complex products and moduli differently, so within
a few ulps of the flip the two may differ; both are exact to rounding). It is compiled once
per machine (numba's cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from compliant._complex_kernel import numpy_div as _div

__all__ = ["zero_possible_flat", "zero_possible_one"]

#: Relative rounding allowance of the prefilter's disk images (a few hundred ulps).
ROUNDING = 1e-13

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


@numba.njit(inline="always", **_JIT)
def _maximum(x: float, y: float) -> float:
    """np.maximum: NaN if either is NaN."""
    if x != x or y != y:
        return math.nan
    return x if x >= y else y


@numba.njit(inline="always", **_JIT)
def _inside(z: complex, c: complex, a: float, b: float) -> bool:
    return abs(z.real - c.real) <= a and abs(z.imag - c.imag) <= b


@numba.njit(**_JIT)
def _image_may_meet(
    y_a: complex,
    y_b: complex,
    det: complex,
    c_s: complex,
    a_s: float,
    b_s: float,
    c_t: complex,
    a_t: float,
    b_t: float,
) -> bool:
    """:func:`compliant.robust.exact._image_may_meet` for one problem."""
    rho_s = math.hypot(a_s, b_s)
    affine = abs(det) * (abs(c_s) + rho_s) <= 1e-12 * abs(y_b)
    if affine:
        center = _div(-(1.0 + y_a * c_s), y_b)
        radius = abs(_div(y_a, y_b)) * rho_s
        error = ROUNDING * (1.0 + abs(y_a * c_s)) / abs(y_b)
        gap = 0.0
    else:
        p = _div(-y_b, det)
        alpha = _div(-y_a, det)
        beta = _div(-(1.0 + y_a * p), det)
        q = c_s - p
        q_abs = abs(q)
        gap = q_abs * q_abs - rho_s * rho_s
        term = _div(beta * q.conjugate(), complex(gap, 0.0))
        center = alpha + term
        radius = abs(beta) * rho_s / gap
        cond = q_abs * q_abs / gap
        error = ROUNDING * ((abs(alpha) + abs(term) * cond) + radius * cond)
    d = center - c_t
    far = math.hypot(_maximum(abs(d.real) - a_t, 0.0), _maximum(abs(d.imag) - b_t, 0.0))
    slack = 1e-12 * (abs(c_t) + math.hypot(a_t, b_t)) + error
    miss = far > radius * (1.0 + 1e-9) + slack
    return not (miss and (affine or gap > 0.0))


@numba.njit(inline="always", **_JIT)
def _side_hit(
    n0: float,
    n1: float,
    n2: float,
    o0: float,
    o1: float,
    o2: float,
    d0: float,
    d1: float,
    d2: float,
    level: float,
    lo: float,
    hi: float,
) -> bool:
    """Whether an arc meets one side: :func:`compliant.robust.exact._arc_crossings`."""
    q2 = n2 - level * d2
    q1 = n1 - level * d1
    q0 = n0 - level * d0
    scale = _maximum(_maximum(abs(q2), abs(q1)), abs(q0))
    tiny = scale == 0.0
    quad = abs(q2) > 1e-12 * (1.0 if tiny else scale)
    disc = q1 * q1 - 4.0 * q2 * q0
    root = math.sqrt(disc) if disc >= 0.0 else math.nan
    qq = -0.5 * (q1 + math.copysign(root, q1))
    t_a = qq / q2 if quad else -q0 / q1
    t_b = q0 / qq if quad else math.nan
    for t in (t_a, t_b):
        ok = t >= 0.0 and t <= 1.0 and not tiny
        t = t if ok else 0.0
        den = d0 + t * (d1 + t * d2)
        other = o0 + t * (o1 + t * o2)
        if ok and den > 0.0 and other >= lo * den and other <= hi * den:
            return True
    return False


@numba.njit(**_JIT)
def _zero_in(
    y_oo: complex,
    y_ee: complex,
    det: complex,
    c_o: complex,
    a_o: float,
    b_o: float,
    c_e: complex,
    a_e: float,
    b_e: float,
) -> bool:
    """:func:`compliant.robust.exact._decide_block` for one problem."""
    if _inside(_div(-(1.0 + y_ee * c_e), y_oo + det * c_e), c_o, a_o, b_o):
        return True
    corners = (
        complex(c_o.real - a_o, c_o.imag - b_o),
        complex(c_o.real + a_o, c_o.imag - b_o),
        complex(c_o.real + a_o, c_o.imag + b_o),
        complex(c_o.real - a_o, c_o.imag + b_o),
    )
    for P in corners:
        if _inside(_div(-(1.0 + y_oo * P), y_ee + det * P), c_e, a_e, b_e):
            return True
    levels = (c_e.real - a_e, c_e.imag - b_e, c_e.real + a_e, c_e.imag + b_e)
    los = (c_e.imag - b_e, c_e.real - a_e, c_e.imag - b_e, c_e.real - a_e)
    his = (c_e.imag + b_e, c_e.real + a_e, c_e.imag + b_e, c_e.real + a_e)
    for k in range(4):
        P = corners[k]
        D = corners[(k + 1) % 4] - P
        A = -(1.0 + y_oo * P)
        B = -y_oo * D
        C = y_ee + det * P
        E = det * D
        n0 = A * C.conjugate()
        n1 = A * E.conjugate() + B * C.conjugate()
        n2 = B * E.conjugate()
        c_abs, e_abs = abs(C), abs(E)
        d0 = c_abs * c_abs
        d1 = 2.0 * (C * E.conjugate()).real
        d2 = e_abs * e_abs
        for side in range(4):
            if side % 2 == 0:  # a side Re w = level
                r0, r1, r2, i0, i1, i2 = n0.real, n1.real, n2.real, n0.imag, n1.imag, n2.imag
            else:  # a side Im w = level
                r0, r1, r2, i0, i1, i2 = n0.imag, n1.imag, n2.imag, n0.real, n1.real, n2.real
            if _side_hit(r0, r1, r2, i0, i1, i2, d0, d1, d2, levels[side], los[side], his[side]):
                return True
    return False


@numba.njit(**_JIT)
def zero_possible_flat(
    y_oo: NDArray,
    y_ee: NDArray,
    det: NDArray,
    c_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    c_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> NDArray:
    """:func:`compliant.robust.exact.zero_possible` on flat arrays of n problems.

    Parameters
    ----------
    y_oo, y_ee, det : ndarray, complex, shape (n,)
        Two-port entries and determinant.
    c_o, a_o, b_o, c_e, a_e, b_e : ndarray, shape (n,)
        The rectangles (complex centres, real half-widths ≥ 0).

    Returns
    -------
    ndarray of bool, shape (n,)
        False: certainly no zero on R_o × R_e; True: a zero exists (to rounding).
    """
    n = y_oo.size
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        out[i] = zero_possible_one(
            y_oo[i], y_ee[i], det[i], c_o[i], a_o[i], b_o[i], c_e[i], a_e[i], b_e[i]
        )
    return out


@numba.njit(**_JIT)
def zero_possible_one(
    y_oo: complex,
    y_ee: complex,
    det: complex,
    c_o: complex,
    a_o: float,
    b_o: float,
    c_e: complex,
    a_e: float,
    b_e: float,
) -> bool:
    """:func:`zero_possible_flat` for one problem (for other compiled kernels)."""
    if not _image_may_meet(y_oo, y_ee, det, c_o, a_o, b_o, c_e, a_e, b_e):
        return False
    if not _image_may_meet(y_ee, y_oo, det, c_e, a_e, b_e, c_o, a_o, b_o):
        return False
    return _zero_in(y_oo, y_ee, det, c_o, a_o, b_o, c_e, a_e, b_e)
