"""Exact zero exclusion for a two-port between two interval impedances.

At s = jω the characteristic function of the coupled loop is bilinear in the two impedances,
f(Z_o, Z_e) = det(I + Y diag(Z_o, Z_e)) = 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e, and each
impedance's value set over its box is a rectangle R (:meth:`UncertainImpedance.rectangle`).
f has a zero on R_o × R_e iff the rectangle R_e meets W = M⁻¹(R_o), the image of R_o under the
Möbius map M⁻¹(z) = −(1 + Y_oo z)/(Y_ee + det(Y) z) that solves f = 0 for Z_e. Two compact
planar regions meet iff their boundaries cross or one contains a point of the other: the
test below checks the 16 crossings of the four arcs M⁻¹(edges of R_o) with the four sides
of R_e in closed form (each is a quadratic in the arc parameter) and two containments. It is
exact up to floating-point rounding, and vectorized over any leading axes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["disks_may_meet", "zero_in_rectangles", "zero_possible", "zero_witness"]


def _inside(z: NDArray, center: NDArray, a: NDArray, b: NDArray) -> NDArray:
    d = z - center
    with np.errstate(invalid="ignore"):
        return (np.abs(d.real) <= a) & (np.abs(d.imag) <= b)


def _arc_meets_side(
    A: NDArray,
    B: NDArray,
    C: NDArray,
    E: NDArray,
    level: NDArray,
    lo: NDArray,
    hi: NDArray,
    imaginary: bool,
) -> tuple[NDArray, NDArray]:
    """Whether w(t) = (A + B t)/(C + E t), t ∈ [0, 1], meets {Re w = level, Im w ∈ [lo, hi]}.

    ``imaginary=True`` swaps the roles: {Im w = level, Re w ∈ [lo, hi]}. Also returns the arc
    parameter t of a meeting point (NaN where there is none).
    """
    n0, n1, n2 = A * np.conj(C), A * np.conj(E) + B * np.conj(C), B * np.conj(E)
    part = np.imag if imaginary else np.real
    q2 = part(n2) - level * np.abs(E) ** 2
    q1 = part(n1) - 2.0 * level * np.real(C * np.conj(E))
    q0 = part(n0) - level * np.abs(C) ** 2
    scale = np.maximum(np.maximum(np.abs(q2), np.abs(q1)), np.abs(q0))
    tiny = scale == 0
    quad = np.abs(q2) > 1e-12 * np.where(tiny, 1.0, scale)
    disc = q1**2 - 4.0 * q2 * q0
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        # Numerically stable roots of q2 t² + q1 t + q0.
        qq = -0.5 * (q1 + np.copysign(root, q1))
        t_a = np.where(quad, qq / q2, -q0 / q1)
        t_b = np.where(quad, q0 / qq, np.nan)
    hit = np.zeros(np.shape(A), dtype=bool)
    where = np.full(np.shape(A), np.nan)
    for t in (t_a, t_b):
        ok = np.isfinite(t) & (t >= 0.0) & (t <= 1.0) & ~tiny
        den = C + E * np.where(ok, t, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = (A + B * np.where(ok, t, 0.0)) / den
        other = np.real(w) if imaginary else np.imag(w)
        with np.errstate(invalid="ignore"):
            found = ok & (np.abs(den) > 0) & (other >= lo) & (other <= hi)
        where = np.where(found & ~hit, t, where)
        hit |= found
    return hit, where


def zero_in_rectangles(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    center_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    center_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> NDArray:
    """Whether 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e = 0 has a solution in two rectangles.

    Parameters
    ----------
    y_oo, y_ee, det_y : ndarray, complex
        Two-port entries and determinant at one frequency (any broadcastable shape).
    center_o, a_o, b_o : ndarray
        Operator rectangle: centre (complex) and real/imaginary half-widths (≥ 0).
    center_e, a_e, b_e : ndarray
        Environment rectangle.

    Returns
    -------
    ndarray of bool
        Broadcast shape of the inputs.
    """
    return _search(y_oo, y_ee, det_y, center_o, a_o, b_o, center_e, a_e, b_e)[0]


def zero_witness(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    center_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    center_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """As :func:`zero_in_rectangles`, with a solution (Z_o, Z_e) where one exists (else NaN).

    Returns
    -------
    found : ndarray of bool
    z_o, z_e : ndarray, complex
        Impedance values in the rectangles with f(Z_o, Z_e) = 0.
    """
    return _search(y_oo, y_ee, det_y, center_o, a_o, b_o, center_e, a_e, b_e)


def _search(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    center_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    center_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    y_oo, y_ee, det_y, center_o, a_o, b_o, center_e, a_e, b_e = np.broadcast_arrays(
        y_oo, y_ee, det_y, center_o, a_o, b_o, center_e, a_e, b_e
    )
    nan = np.full(y_oo.shape, np.nan + 0j)
    # Containment 1: the centre of R_e maps into R_o (M(z) = −(1 + Y_ee z)/(Y_oo + det z)).
    with np.errstate(invalid="ignore", divide="ignore"):
        m_center = -(1.0 + y_ee * center_e) / (y_oo + det_y * center_e)
    hit = _inside(m_center, center_o, a_o, b_o)
    z_o = np.where(hit, m_center, nan)
    z_e = np.where(hit, center_e, nan)
    corners = [
        center_o + sx * a_o + 1j * sy * b_o for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]
    for k in range(4):
        P, Q = corners[k], corners[(k + 1) % 4]
        # Containment 2: a corner of R_o maps (through M⁻¹) into R_e; it lies on ∂W.
        with np.errstate(invalid="ignore", divide="ignore"):
            w_p = -(1.0 + y_oo * P) / (y_ee + det_y * P)
        new = _inside(w_p, center_e, a_e, b_e) & ~hit
        z_o, z_e = np.where(new, P, z_o), np.where(new, w_p, z_e)
        hit |= new
        D = Q - P
        A, B = -(1.0 + y_oo * P), -y_oo * D
        C, E = y_ee + det_y * P, det_y * D
        for sign in (-1.0, 1.0):
            for imaginary, level, lo, hi in (
                (False, center_e.real + sign * a_e, center_e.imag - b_e, center_e.imag + b_e),
                (True, center_e.imag + sign * b_e, center_e.real - a_e, center_e.real + a_e),
            ):
                found, t = _arc_meets_side(A, B, C, E, level, lo, hi, imaginary=imaginary)
                new = found & ~hit
                tt = np.where(new, t, 0.0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    w_t = (A + B * tt) / (C + E * tt)
                z_o, z_e = np.where(new, P + D * tt, z_o), np.where(new, w_t, z_e)
                hit |= found
    return hit, z_o, z_e


def disks_may_meet(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    center_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    center_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> NDArray:
    """Cheap necessary condition for :func:`zero_in_rectangles`, on circumscribed disks.

    The disk around R_o maps under N(z) = −(1 + Y_oo z)/(Y_ee + det(Y) z), the Möbius map
    solving f = 0 for Z_e given Z_o, to a disk unless it contains the pole; if that image
    misses the disk around R_e there is no zero. False means "certainly no zero", True
    means "test exactly".

    Parameters
    ----------
    As for :func:`zero_in_rectangles`.
    """
    rho_o = np.hypot(a_o, b_o)
    rho_e = np.hypot(a_e, b_e)
    # Z_e = N(Z_o) = −(1 + Y_oo z)/(Y_ee + det z) = α + β/(z − p), p = −Y_ee/det.
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        affine = np.abs(det_y) * (np.abs(center_o) + rho_o) <= 1e-12 * np.abs(y_ee)
        p = -y_ee / det_y
        alpha = -y_oo / det_y
        beta = -(1.0 + y_oo * p) / det_y
        q = center_o - p
        gap = np.abs(q) ** 2 - rho_o**2
        center = alpha + beta * np.conj(q) / gap
        radius = np.abs(beta) * rho_o / gap
        center_aff = -(1.0 + y_oo * center_o) / y_ee
        radius_aff = np.abs(y_oo / y_ee) * rho_o
        center = np.where(affine, center_aff, center)
        radius = np.where(affine, radius_aff, radius)
        miss = np.abs(center - center_e) > (radius + rho_e) * (1.0 + 1e-9)
    return ~(miss & (affine | (gap > 0)))


def zero_possible(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    center_o: NDArray,
    a_o: NDArray,
    b_o: NDArray,
    center_e: NDArray,
    a_e: NDArray,
    b_e: NDArray,
) -> NDArray:
    """:func:`zero_in_rectangles` run only where :func:`disks_may_meet` allows a zero.

    Parameters
    ----------
    As for :func:`zero_in_rectangles`.
    """
    args = np.broadcast_arrays(y_oo, y_ee, det_y, center_o, a_o, b_o, center_e, a_e, b_e)
    out = np.zeros(args[0].shape, dtype=bool)
    maybe = np.flatnonzero(disks_may_meet(*args))
    if maybe.size:
        out.flat[maybe] = zero_in_rectangles(*(x.ravel()[maybe] for x in args))
    return out
