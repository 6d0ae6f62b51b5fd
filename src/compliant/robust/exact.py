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

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from compliant.robust.exact_kernel import ROUNDING, zero_possible_flat

__all__ = [
    "Rectangle",
    "disks_may_meet",
    "rectangle_corners",
    "zero_in_rectangles",
    "zero_possible",
    "zero_witness",
]


class Rectangle(NamedTuple):
    """An impedance's value set at jω over its box: center + [−a, a] + j[−b, b].

    Attributes
    ----------
    center : ndarray, complex
    a, b : ndarray
        Real and imaginary half-widths (≥ 0).
    """

    center: NDArray
    a: NDArray
    b: NDArray


def _inside(z: NDArray, center: NDArray, a: NDArray, b: NDArray) -> NDArray:
    d = z - center
    with np.errstate(invalid="ignore"):
        return (np.abs(d.real) <= a) & (np.abs(d.imag) <= b)


#: Elements per block of the exact test (bounds the memory of its 16 stacked crossings).
SEARCH_BLOCK = 1024


def _arc_crossings(
    A: NDArray, B: NDArray, C: NDArray, E: NDArray, center: NDArray, a: NDArray, b: NDArray
) -> tuple[NDArray, NDArray]:
    """Where the arcs w(t) = (A + B t)/(C + E t), t ∈ [0, 1], meet the sides of a rectangle.

    With N(t) D̄(t) = n₀ + n₁ t + n₂ t² (N = A + B t, D = C + E t) and
    |D(t)|² = d₀ + d₁ t + d₂ t², a side {Re w = L, Im w ∈ [lo, hi]} is met at the roots in
    [0, 1] of Re(n(t)) − L |D(t)|² = 0 where lo |D|² ≤ Im(n(t)) ≤ hi |D|² (and likewise with
    Re and Im exchanged): real quadratics, no complex division.

    Parameters
    ----------
    A, B, C, E : ndarray, complex, shape (k, n)
        k arcs for each of n problems.
    center, a, b : ndarray, shape (n,)
        The rectangle (centre, real and imaginary half-widths).

    Returns
    -------
    hit : ndarray of bool, shape (k, 4, n)
        Arc × side (Re = left, Im = bottom, Re = right, Im = top) crossings.
    t : ndarray, shape (k, 4, n)
        An arc parameter of the crossing (NaN where there is none).
    """
    n0 = A * np.conj(C)
    n1 = A * np.conj(E) + B * np.conj(C)
    n2 = B * np.conj(E)
    d0, d1, d2 = np.abs(C) ** 2, 2.0 * np.real(C * np.conj(E)), np.abs(E) ** 2
    # Sides in the order (sign −1: Re, Im), (sign +1: Re, Im).
    level = np.stack([center.real - a, center.imag - b, center.real + a, center.imag + b])[
        None
    ]  # (1, 4, n)
    lo = np.stack([center.imag - b, center.real - a] * 2)[None]
    hi = np.stack([center.imag + b, center.real + a] * 2)[None]
    re_im = lambda x: np.stack([x.real, x.imag, x.real, x.imag], axis=1)  # noqa: E731
    im_re = lambda x: np.stack([x.imag, x.real, x.imag, x.real], axis=1)  # noqa: E731
    d0, d1, d2 = (x[:, None] for x in (d0, d1, d2))
    q2 = re_im(n2) - level * d2
    q1 = re_im(n1) - level * d1
    q0 = re_im(n0) - level * d0
    scale = np.maximum(np.maximum(np.abs(q2), np.abs(q1)), np.abs(q0))
    tiny = scale == 0
    quad = np.abs(q2) > 1e-12 * np.where(tiny, 1.0, scale)
    disc = q1 * q1 - 4.0 * q2 * q0
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        # Numerically stable roots of q2 t² + q1 t + q0.
        qq = -0.5 * (q1 + np.copysign(root, q1))
        t_a = np.where(quad, qq / q2, -q0 / q1)
        t_b = np.where(quad, q0 / qq, np.nan)
    o0, o1, o2 = im_re(n0), im_re(n1), im_re(n2)
    hit = np.zeros(q0.shape, dtype=bool)
    where = np.full(q0.shape, np.nan)
    for t in (t_a, t_b):
        with np.errstate(invalid="ignore"):
            ok = (t >= 0.0) & (t <= 1.0) & ~tiny
        t = np.where(ok, t, 0.0)
        den = d0 + t * (d1 + t * d2)
        other = o0 + t * (o1 + t * o2)
        found = ok & (den > 0) & (other >= lo * den) & (other <= hi * den)
        where = np.where(found & ~hit, t, where)
        hit |= found
    return hit, where


def zero_in_rectangles(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> NDArray:
    """Whether 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e = 0 has a solution in two rectangles.

    Parameters
    ----------
    y_oo, y_ee, det_y : ndarray, complex
        Two-port entries and determinant at one frequency (any broadcastable shape).
    operator, environment : Rectangle
        The impedances' value sets (centre, real and imaginary half-widths ≥ 0), arrays
        broadcasting with the entries.

    Returns
    -------
    ndarray of bool
        Broadcast shape of the inputs.
    """
    return _in_blocks(_decide_block, (bool,), y_oo, y_ee, det_y, operator, environment)[0]


def _problems(
    y_oo: NDArray, y_ee: NDArray, det_y: NDArray, operator: Rectangle, environment: Rectangle
) -> tuple[tuple[int, ...], list[NDArray]]:
    """The broadcast shape of the problems and their nine arrays, flattened."""
    args = np.broadcast_arrays(y_oo, y_ee, det_y, *operator, *environment)
    return args[0].shape, [np.ravel(x) for x in args]


def _as_problem(flat: list[NDArray]) -> tuple[NDArray, NDArray, NDArray, Rectangle, Rectangle]:
    """(y_oo, y_ee, det_y, operator, environment) from the nine flat arrays."""
    return (*flat[:3], Rectangle(*flat[3:6]), Rectangle(*flat[6:]))


def _in_blocks(
    block: Callable[..., NDArray | tuple[NDArray, ...]],
    kinds: tuple[type, ...],
    *problem: NDArray | Rectangle,
) -> tuple[NDArray, ...]:
    """``block`` on runs of :data:`SEARCH_BLOCK` problems (bounding the memory of the 16
    stacked crossings); one output per entry of ``kinds`` (bool, or complex filled with NaN),
    each of the problems' broadcast shape."""
    shape, flat = _problems(*problem)
    n = flat[0].size
    outs = [np.zeros(n, bool) if k is bool else np.full(n, np.nan + 0j) for k in kinds]
    for start in range(0, n, SEARCH_BLOCK):
        sl = slice(start, start + SEARCH_BLOCK)
        result = block(*_as_problem([x[sl] for x in flat]))
        for out, value in zip(outs, result if len(kinds) > 1 else (result,), strict=True):
            out[sl] = value
    return tuple(out.reshape(shape) for out in outs)


def rectangle_corners(rect: Rectangle) -> tuple[NDArray, NDArray]:
    """Corners of rectangles, counter-clockwise from the lower left, and their edge vectors.

    Parameters
    ----------
    rect : Rectangle
        n rectangles (1-D arrays).

    Returns
    -------
    P, D : ndarray, shape (4, n), complex
        Corners and edges D[k] = P[k+1] − P[k].
    """
    signs = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    P = rect.center + signs[:, :1] * rect.a + 1j * signs[:, 1:] * rect.b
    return P, np.roll(P, -1, axis=0) - P


def _decide_block(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> NDArray:
    """The decision of :func:`_search_block` without the witness: the crossings are computed
    only where neither containment holds."""
    center_e, a_e, b_e = environment
    with np.errstate(invalid="ignore", divide="ignore"):
        m_center = -(1.0 + y_ee * center_e) / (y_oo + det_y * center_e)
    hit = _inside(m_center, *operator)
    P, D = rectangle_corners(operator)
    with np.errstate(invalid="ignore", divide="ignore"):
        w_p = -(1.0 + y_oo * P) / (y_ee + det_y * P)
    hit |= _inside(w_p, center_e, a_e, b_e).any(axis=0)
    rest = np.flatnonzero(~hit)
    if rest.size:
        P, D = P[:, rest], D[:, rest]
        yo, ye, dt = y_oo[rest], y_ee[rest], det_y[rest]
        found, _ = _arc_crossings(
            -(1.0 + yo * P), -yo * D, ye + dt * P, dt * D, center_e[rest], a_e[rest], b_e[rest]
        )
        hit[rest] = found.reshape(16, -1).any(axis=0)
    return hit


def zero_witness(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> tuple[NDArray, NDArray, NDArray]:
    """As :func:`zero_in_rectangles`, with a solution (Z_o, Z_e) where one exists (else NaN).

    Returns
    -------
    found : ndarray of bool
    z_o, z_e : ndarray, complex
        Impedance values in the rectangles with f(Z_o, Z_e) = 0.
    """
    return _in_blocks(
        _search_block, (bool, complex, complex), y_oo, y_ee, det_y, operator, environment
    )


def _search_block(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`zero_witness` on 1-D arrays: two containments, then the 16 arc-side crossings."""
    (center_o, a_o, b_o), (center_e, a_e, b_e) = operator, environment
    nan = np.full(y_oo.shape, np.nan + 0j)
    # Containment 1: the centre of R_e maps into R_o (M(z) = −(1 + Y_ee z)/(Y_oo + det z)).
    with np.errstate(invalid="ignore", divide="ignore"):
        m_center = -(1.0 + y_ee * center_e) / (y_oo + det_y * center_e)
    hit = _inside(m_center, center_o, a_o, b_o)
    z_o = np.where(hit, m_center, nan)
    z_e = np.where(hit, center_e, nan)
    P, D = rectangle_corners(operator)  # (4, n)
    # Containment 2: a corner of R_o maps (through M⁻¹) into R_e; it lies on ∂W.
    with np.errstate(invalid="ignore", divide="ignore"):
        w_p = -(1.0 + y_oo * P) / (y_ee + det_y * P)
    for k in range(4):
        new = _inside(w_p[k], center_e, a_e, b_e) & ~hit
        z_o, z_e = np.where(new, P[k], z_o), np.where(new, w_p[k], z_e)
        hit |= new
    A, B = -(1.0 + y_oo * P), -y_oo * D
    C, E = y_ee + det_y * P, det_y * D
    found, t = _arc_crossings(A, B, C, E, center_e, a_e, b_e)
    found = found.reshape(16, -1)
    first = np.argmax(found, axis=0)
    new = found.any(axis=0) & ~hit
    cols = np.arange(y_oo.size)
    edge = first // 4
    tt = np.where(new, t.reshape(16, -1)[first, cols], 0.0)
    Pk, Dk = P[edge, cols], D[edge, cols]
    Ak, Bk, Ck, Ek = A[edge, cols], B[edge, cols], C[edge, cols], E[edge, cols]
    with np.errstate(invalid="ignore", divide="ignore"):
        w_t = (Ak + Bk * tt) / (Ck + Ek * tt)
    z_o, z_e = np.where(new, Pk + Dk * tt, z_o), np.where(new, w_t, z_e)
    return hit | new, z_o, z_e


def disks_may_meet(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> NDArray:
    """Cheap necessary condition for :func:`zero_in_rectangles`, on circumscribed disks.

    The disk around R_o maps under N(z) = −(1 + Y_oo z)/(Y_ee + det(Y) z), the Möbius map
    solving f = 0 for Z_e given Z_o, to a disk unless it contains the pole; if that image
    misses R_e there is no zero. The same with the roles of the ports exchanged. False means
    "certainly no zero", True means "test exactly".

    Parameters
    ----------
    As for :func:`zero_in_rectangles`.
    """
    shape, flat = _problems(y_oo, y_ee, det_y, operator, environment)
    maybe = _image_may_meet(*_as_problem(flat))
    both = np.flatnonzero(maybe)
    if both.size:
        yo, ye, det, ro, re = _as_problem([x[both] for x in flat])
        maybe[both] = _image_may_meet(ye, yo, det, re, ro)
    return maybe.reshape(shape)


def _image_may_meet(
    y_a: NDArray, y_b: NDArray, det_y: NDArray, source: Rectangle, target: Rectangle
) -> NDArray:
    """Whether the image of the disk around ``source`` under z ↦ −(1 + y_a z)/(y_b + det z)
    may meet the rectangle ``target`` (False: certainly not)."""
    (center_s, a_s, b_s), (center_t, a_t, b_t) = source, target
    rho_s = np.hypot(a_s, b_s)
    # N(z) = −(1 + y_a z)/(y_b + det z) = α + β/(z − p), p = −y_b/det.
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        affine = np.abs(det_y) * (np.abs(center_s) + rho_s) <= 1e-12 * np.abs(y_b)
        p = -y_b / det_y
        alpha = -y_a / det_y
        beta = -(1.0 + y_a * p) / det_y
        q = center_s - p
        gap = np.abs(q) ** 2 - rho_s**2
        term = beta * np.conj(q) / gap
        center = alpha + term
        radius = np.abs(beta) * rho_s / gap
        # Rounding: α and the term cancel when the map is nearly affine (both ~|y_a|/|det|
        # against a centre ~|N|), and gap cancels when the disk nearly reaches the pole.
        cond = np.abs(q) ** 2 / gap
        error = ROUNDING * ((np.abs(alpha) + np.abs(term) * cond) + radius * cond)
        center_aff = -(1.0 + y_a * center_s) / y_b
        radius_aff = np.abs(y_a / y_b) * rho_s
        error_aff = ROUNDING * (1.0 + np.abs(y_a * center_s)) / np.abs(y_b)
        center = np.where(affine, center_aff, center)
        radius = np.where(affine, radius_aff, radius)
        error = np.where(affine, error_aff, error)
        d = center - center_t
        far = np.hypot(np.maximum(np.abs(d.real) - a_t, 0.0), np.maximum(np.abs(d.imag) - b_t, 0.0))
        slack = 1e-12 * (np.abs(center_t) + np.hypot(a_t, b_t)) + error
        miss = far > radius * (1.0 + 1e-9) + slack
    return ~(miss & (affine | (gap > 0)))


def zero_possible(
    y_oo: NDArray,
    y_ee: NDArray,
    det_y: NDArray,
    operator: Rectangle,
    environment: Rectangle,
) -> NDArray:
    """:func:`zero_in_rectangles` run only where :func:`disks_may_meet` allows a zero.

    Both steps run compiled, one problem at a time
    (:func:`~compliant.robust.exact_kernel.zero_possible_flat`), with the operations of the
    numpy functions and their decisions except within rounding of a decision's flip.

    Parameters
    ----------
    As for :func:`zero_in_rectangles`.
    """
    shape, flat = _problems(y_oo, y_ee, det_y, operator, environment)
    complex_ = (0, 1, 2, 3, 6)  # y_oo, y_ee, det Y and the two centres; the half-widths real
    args = [
        np.ascontiguousarray(x, dtype=complex if i in complex_ else float)
        for i, x in enumerate(flat)
    ]
    return zero_possible_flat(*args).reshape(shape)
