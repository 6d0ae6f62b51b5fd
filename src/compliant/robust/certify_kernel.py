"""The certified frequency search of :mod:`compliant.robust.certify`, compiled, for the factored
modal form of a regulator grid on one robot.

:func:`~compliant.robust.certify.certified_minimum` runs its branch and bound on all two-ports
at once, one bisection level per pass: at each level it bounds every open interval
(:meth:`~compliant.robust.certify.FactoredModalForm.interval`), tests it
(:func:`~compliant.robust.certify.excluded`), splits what stays open and brackets κ at the
midpoints (:func:`~compliant.robust.search.certified_brackets`). In numpy each of these steps
is a few dozen passes over the open intervals with their temporaries; a study's margin unit
holds a few parameter sets, so the open intervals are a handful per level, and the calls' fixed
cost made a one-set margin cost tens of milliseconds. :func:`certified_search` runs the same
search on one two-port at a time, every step of a level in one loop over its intervals: the
same bounds, the same tests, the same order of intervals and of midpoints, the same
bisection of κ. Each two-port's search depends on its own data alone (as in numpy), so a
two-port's result is the same whatever batch it is searched in. Floating-point sums and
products are rounded as a loop rounds them, not as numpy's vectorized kernels do, so a
decision within rounding of its flip may differ from the numpy path's; both are rigorous
(``tests/test_certify_kernel.py`` compares them). Compiled once per machine (numba's cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from compliant._complex_kernel import numpy_div as _div
from compliant.robust.exact_kernel import zero_possible_one
from compliant.robust.search_kernel import pruned_brackets

__all__ = ["certified_search", "regulator_mismatch", "regulator_terms"]

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}

#: Relative rounding of det2 (4 ε), as :func:`compliant.robust.certify._entrywise_det`.
_DET_ROUNDING = 4.0 * np.finfo(float).eps
#: Channels of H's shared form: H row-major (6), then its minors m₁₂, m₁₃, m₂₃.
_CHANNELS = 9
_FLOAT_MAX = float(np.finfo(float).max)
#: Rows of H's terms kept per call (distinct intervals; past it, terms are recomputed).
CACHE_ROWS = 1 << 17
CACHE_START = 1 << 10
_INTERVAL = numba.types.UniTuple(numba.types.float64, 2)


@numba.njit(inline="always", **_JIT)
def _recip(z: complex) -> complex:
    return _div(1.0 + 0j, z)


@numba.njit(**_JIT)
def _modal_terms(
    poles: NDArray, residues: NDArray, moduli: NDArray, lo: float, hi: float,
    f0: NDArray, f1: NDArray, f2: NDArray, E: NDArray,
) -> None:  # fmt: skip
    """Taylor terms of H's channels over [lo, hi] (:func:`compliant.robust.certify._modal_terms`
    with shared poles; ``moduli`` = |residues|), written into f0, f1, f2, E of shape (9,)."""
    wc = 0.5 * (lo + hi)
    for c in range(_CHANNELS):
        f0[c] = 0j
        f1[c] = 0j
        f2[c] = 0j
        E[c] = 0.0
    for n in range(poles.size):
        lam = poles[n]
        # 1/(jω_c − λ) = (x − jy)/d² and |·|³/dist(λ, jI) without hypot (a few ulps of the
        # numpy path's division and moduli; the bounds carry their rounding allowances).
        x, y = -lam.real, wc - lam.imag
        d2 = x * x + y * y
        inv = complex(x / d2, -y / d2)
        inv2 = inv * inv
        inv3 = inv2 * inv
        gap = max(max(lo - lam.imag, lam.imag - hi), 0.0)
        bound = 1.0 / (d2 * math.sqrt(d2 * (lam.real * lam.real + gap * gap)))
        for c in range(_CHANNELS):
            R = residues[n, c]
            f0[c] += R * inv
            f1[c] += R * inv2
            f2[c] += R * inv3
            E[c] += moduli[n, c] * bound
    for c in range(_CHANNELS):
        f1[c] = complex(f1[c].imag, -f1[c].real)  # −j Σ R/a²
        f2[c] = -f2[c]


@numba.njit(**_JIT)
def _grown(table: NDArray, rows: int) -> NDArray:
    """``table`` with room for ``rows`` rows (its rows kept)."""
    out = np.empty((rows, table.shape[1]), dtype=table.dtype)
    out[: table.shape[0]] = table
    return out


@numba.njit(inline="always", **_JIT)
def regulator_terms(
    poles: NDArray, residues: NDArray, feed: float, lo: float, hi: float
) -> tuple[complex, complex, complex, float]:
    """Taylor terms (g₀, g₁, g₂, E) of g(ω) = d + Σᵢ Rᵢ/(jω − μᵢ) over [lo, hi]."""
    wc = 0.5 * (lo + hi)
    f0, f1, f2, E = 0j, 0j, 0j, 0.0
    for i in range(poles.size):
        mu, R = poles[i], residues[i]
        inv = _recip(complex(-mu.real, wc - mu.imag))
        inv2 = inv * inv
        f0 += inv * R
        f1 += inv2 * R
        f2 += inv2 * inv * R
        gap = max(max(lo - mu.imag, mu.imag - hi), 0.0)
        m = abs(inv)
        den = math.hypot(mu.real, gap)
        E += (m * m * m / den if den > 0.0 else math.inf) * abs(R)
    return f0 + feed, complex(f1.imag, -f1.real), -f2, E


@numba.njit(inline="always", **_JIT)
def _product(
    a0: complex, a1: complex, a2: complex, Ea: float, eps_a: float,
    g0: complex, g1: complex, g2: complex, Eg: float, eps_g: float, h: float,
) -> tuple[complex, complex, complex, float, float]:  # fmt: skip
    """:func:`compliant.robust.certify._product_terms` for one pair of functions."""
    A0, A1, A2 = abs(a0), abs(a1), abs(a2)
    G0, G1, G2 = abs(g0), abs(g1), abs(g2)
    g_max = G0 + h * (G1 + h * (G2 + h * Eg))
    a_poly = A0 + h * (A1 + h * A2)
    third = A1 * G2 + A2 * (G1 + h * G2) + Ea * g_max + a_poly * Eg
    accuracy = eps_a * (g_max + eps_g) + (a_poly + h * h * h * Ea) * eps_g
    return a0 * g0, a1 * g0 + a0 * g1, a2 * g0 + a1 * g1 + a0 * g2, third, accuracy


@numba.njit(inline="always", **_JIT)
def _sum(
    b0: complex, b1: complex, b2: complex, Eb: float, eps_b: float,
    p0: complex, p1: complex, p2: complex, third: float, accuracy: float, h: float,
) -> tuple[complex, complex, float]:  # fmt: skip
    """:func:`compliant.robust.certify._sum_terms`: (centre, step, rest)."""
    rest = h * h * (abs(b2 + p2) + h * (Eb + third))
    return b0 + p0, h * (b1 + p1), rest + 2.0 * (eps_b + accuracy)


@numba.njit(inline="always", **_JIT)
def _entry(
    f0: NDArray, f1: NDArray, f2: NDArray, E: NDArray, acc: float, b: int, a: int,
    g: tuple, eps: float, h: float,
) -> tuple[complex, complex, float]:  # fmt: skip
    """Y_ij = H_ij + n_i g_j (channels b = 3i + j, a = 3i + 2) as (centre, step, rest)."""
    p = _product(f0[a], f1[a], f2[a], E[a], acc, g[0], g[1], g[2], g[3], eps, h)
    return _sum(f0[b], f1[b], f2[b], E[b], acc, p[0], p[1], p[2], p[3], p[4], h)


@numba.njit(**_JIT)
def _interval_bound(
    f0: NDArray, f1: NDArray, f2: NDArray, E: NDArray, acc: float, macc: float,
    g: tuple, eps_g: tuple, h: float, out_c: NDArray, out_s: NDArray, out_q: NDArray,
) -> None:  # fmt: skip
    """(Y_oo, Y_ee, det Y) over the interval as centre, step and rest, written into out_c,
    out_s (complex) and out_q (real), shape (3,): :meth:`FactoredModalForm._combine` and
    :func:`compliant.robust.certify._det_bound`."""
    go, ge = g[0], g[1]
    eo, ee = eps_g[0], eps_g[1]
    c00, s00, q00 = _entry(f0, f1, f2, E, acc, 0, 2, go, eo, h)
    c01, s01, q01 = _entry(f0, f1, f2, E, acc, 1, 2, ge, ee, h)
    c10, s10, q10 = _entry(f0, f1, f2, E, acc, 3, 5, go, eo, h)
    c11, s11, q11 = _entry(f0, f1, f2, E, acc, 4, 5, ge, ee, h)
    # Entrywise det (compliant.robust.certify._entrywise_det).
    d_det = c00 * c11 - c01 * c10
    d_step = (s00 * c11 + c00 * s11) - (s01 * c10 + c01 * s10)
    a00, a01, a10, a11 = abs(c00), abs(c01), abs(c10), abs(c11)
    m00, m01, m10, m11 = abs(s00), abs(s01), abs(s10), abs(s11)
    pair1 = q00 * (a11 + m11) + q11 * (a00 + m00 + q00)
    pair2 = q01 * (a10 + m10) + q10 * (a01 + m01 + q01)
    d_rest = abs(s00 * s11 - s01 * s10) + pair1 + pair2 + _DET_ROUNDING * (a00 * a11 + a01 * a10)
    # det Y's own form: m₁₂ − g_o m₂₃ + g_e m₁₃ (Cauchy–Binet).
    po = _product(-f0[8], -f1[8], -f2[8], E[8], macc, go[0], go[1], go[2], go[3], eo, h)
    pe = _product(f0[7], f1[7], f2[7], E[7], macc, ge[0], ge[1], ge[2], ge[3], ee, h)
    o_det, o_step, o_rest = _sum(
        f0[6], f1[6], f2[6], E[6], macc,
        po[0] + pe[0], po[1] + pe[1], po[2] + pe[2], po[3] + pe[3], po[4] + pe[4], h,
    )  # fmt: skip
    if math.isfinite(o_rest) and abs(o_step) + o_rest < abs(d_step) + d_rest:
        d_det, d_step, d_rest = o_det, o_step, o_rest
    out_c[0], out_c[1], out_c[2] = c00, c11, d_det
    out_s[0], out_s[1], out_s[2] = s00, s11, d_step
    out_q[0], out_q[1], out_q[2] = q00, q11, d_rest


@numba.njit(inline="always", **_JIT)
def _hull(imp: NDArray, kappa: float, lo: float, hi: float, floor: float) -> tuple:
    """:func:`compliant.robust.certify.hull_rectangle` for one interval: (centre, a, b)."""
    mn, cn, kn, md, cd, kd = imp[0], imp[1], imp[2], imp[3], imp[4], imp[5]
    m_lo, m_hi = mn - kappa * md, mn + kappa * md
    k_lo, k_hi = kn - kappa * kd, kn + kappa * kd
    turn = math.sqrt(max(-k_hi, 0.0) / m_lo)
    turn = min(max(turn, lo), hi) if turn == turn else turn
    low_at = lo if k_hi >= 0 else turn
    im_lo = m_lo * low_at - k_hi / low_at
    im_hi = max(m_hi * hi - k_lo / hi, m_hi * lo - k_lo / lo)
    centre = complex(cn, 0.5 * (im_lo + im_hi))
    f = floor * abs(centre)
    return centre, max(kappa * cd, f), max(0.5 * (im_hi - im_lo), f)


@numba.njit(inline="always", **_JIT)
def _tail_hull(imp: NDArray, kappa: float, lo: float, floor: float) -> tuple:
    """:func:`compliant.robust.certify.tail_rectangle`: Z(jω)/(jω) for ω ≥ lo."""
    mn, cn, kn, md, cd, kd = imp[0], imp[1], imp[2], imp[3], imp[4], imp[5]
    m_lo, m_hi = mn - kappa * md, mn + kappa * md
    k_lo, k_hi = kn - kappa * kd, kn + kappa * kd
    c_lo, c_hi = cn - kappa * cd, cn + kappa * cd
    lo2 = lo * lo
    re_lo = m_lo - max(k_hi, 0.0) / lo2
    re_hi = m_hi - min(k_lo, 0.0) / lo2
    im_lo = -max(c_hi, 0.0) / lo
    im_hi = -min(c_lo, 0.0) / lo
    centre = complex(0.5 * (re_lo + re_hi), 0.5 * (im_lo + im_hi))
    f = floor * abs(centre)
    return centre, max(0.5 * (re_hi - re_lo), f), max(0.5 * (im_hi - im_lo), f)


@numba.njit(inline="always", **_JIT)
def _distance(z: complex, c: complex, a: float, b: float) -> float:
    d = z - c
    return math.hypot(max(abs(d.real) - a, 0.0), max(abs(d.imag) - b, 0.0))


@numba.njit(inline="always", **_JIT)
def _min_modulus(y: complex, d: complex, c: complex, a: float, b: float) -> float:
    """:func:`compliant.robust.certify._min_modulus`."""
    if d != 0:
        exact = abs(d) * _distance(-_div(y, d), c, a, b)
        if exact != exact:
            exact = 0.0
        elif exact == math.inf:
            exact = _FLOAT_MAX
    else:
        exact = abs(y)
    return exact * (1.0 - 1e-12)


@numba.njit(inline="always", **_JIT)
def _components(a: float, b: float, x: complex) -> tuple[float, float]:
    re, im = abs(x.real), abs(x.imag)
    return a * re + b * im, a * im + b * re


@numba.njit(**_JIT)
def _directed_growth(
    s_a: complex, s_b: complex, s_det: complex, y_b: complex, y_det: complex,
    c1: complex, a1: float, b1: float, c2: complex, a2: float, b2: float,
    g: float, rest: float,
) -> tuple[float, float]:  # fmt: skip
    """:func:`compliant.robust.certify._directed_growth` for one interval."""
    beta_c = y_b + y_det * c1
    lam = _div(s_b + s_det * c1, beta_c)
    K = s_det * beta_c - (s_b + s_det * c1) * y_det
    L = _div(c2 * K + s_a * y_b, beta_c * beta_c)
    M = _div(s_a * c1, beta_c) + c2 * lam
    w1, w2 = math.hypot(a1, b1), math.hypot(a2, b2)
    rest_terms = rest / g + w2 * w1 * abs(K) / (g * abs(beta_c)) + w1 * w1 * abs(y_det * L) / g
    va, vb = _components(a2, b2, lam)
    la, lb = _components(a1, b1, L)
    grow_a = abs(M.real) + va + la + rest_terms
    grow_b = abs(M.imag) + vb + lb + rest_terms
    if not (math.isfinite(grow_a) and math.isfinite(grow_b)) or g <= 0.0:
        return math.inf, math.inf
    return grow_a, grow_b


@numba.njit(**_JIT)
def _excluded(c: NDArray, s: NDArray, q: NDArray, ro: tuple, re: tuple) -> bool:
    """:func:`compliant.robust.certify.excluded` for one interval: f ≠ 0 for every Y within
    (c, s, q) and every Z_o, Z_e in the rectangles ro, re = (centre, a, b)."""
    y1, y2, y3 = c[0], c[1], c[2]
    reach_o = abs(ro[0]) + math.hypot(ro[1], ro[2])
    reach_e = abs(re[0]) + math.hypot(re[1], re[2])
    first = 0.0
    for u in range(4):
        zo = complex(ro[0].real + (1.0 if 0 < u < 3 else -1.0) * ro[1],
                     ro[0].imag + (1.0 if u >= 2 else -1.0) * ro[2])  # fmt: skip
        lin = s[0] * zo
        quad = s[1] + s[2] * zo
        for v in range(4):
            ze = complex(re[0].real + (1.0 if 0 < v < 3 else -1.0) * re[1],
                         re[0].imag + (1.0 if v >= 2 else -1.0) * re[2])  # fmt: skip
            first = max(first, abs(lin + ze * quad))
    rest = q[0] * reach_o + q[1] * reach_e + q[2] * reach_o * reach_e
    rho = first + rest
    for swap in (True, False):
        f_rect, s_rect = (re, ro) if swap else (ro, re)
        ya, yb = (y2, y1) if swap else (y1, y2)
        g = _min_modulus(yb, y3, f_rect[0], f_rect[1], f_rect[2])
        reach = abs(s_rect[0]) + math.hypot(s_rect[1], s_rect[2])
        if y3 != 0:
            pole_value = abs(1.0 + ya * -_div(yb, y3))
            beta0 = 0.5 * (pole_value - rho) / (abs(ya) / abs(y3) + reach)
            if math.isfinite(beta0) and beta0 > 0.0:
                g = max(g, beta0)
        grow = rho / g if g > 0.0 else math.inf
        if not math.isfinite(grow):
            continue
        sa, sb = (s[1], s[0]) if swap else (s[0], s[1])
        grow_a, grow_b = _directed_growth(
            sa, sb, s[2], yb, y3, f_rect[0], f_rect[1], f_rect[2],
            s_rect[0], s_rect[1], s_rect[2], g, rest,
        )  # fmt: skip
        wide_a = s_rect[1] + (grow if grow <= grow_a else grow_a)
        wide_b = s_rect[2] + (grow if grow <= grow_b else grow_b)
        if not zero_possible_one(
            ya, yb, y3, f_rect[0], f_rect[1], f_rect[2], s_rect[0], wide_a, wide_b
        ):
            return True
    return False


@numba.njit(**_JIT)
def _responses(
    hp: NDArray, hr: NDArray, reg_poles: NDArray, reg_res: NDArray, reg_feed: NDArray, q: int,
    w: NDArray,
) -> NDArray:  # fmt: skip
    """(Y_oo, Y_ee, det Y) of two-port q at the points w from the modal forms
    (:meth:`FactoredModalForm.at`), shape (n, 3)."""
    n = w.size
    out = np.empty((n, 3), dtype=np.complex128)
    H = np.empty(6, dtype=np.complex128)
    g = np.empty(2, dtype=np.complex128)
    for i in range(n):
        for c in range(6):
            H[c] = 0j
        for k in range(hp.size):
            inv = _recip(complex(-hp[k].real, w[i] - hp[k].imag))
            for c in range(6):
                H[c] += inv * hr[k, c]
        for j in range(2):
            poles, residues, feed = reg_poles[j, q], reg_res[j, q], reg_feed[j, q]
            acc = 0j
            for k in range(poles.size):
                acc += _div(residues[k], complex(-poles[k].real, w[i] - poles[k].imag))
            g[j] = feed + acc
        y00 = H[0] + H[2] * g[0]
        y01 = H[1] + H[2] * g[1]
        y10 = H[3] + H[5] * g[0]
        y11 = H[4] + H[5] * g[1]
        out[i, 0], out[i, 1], out[i, 2] = y00, y11, y00 * y11 - y01 * y10
    return out


@numba.njit(**_JIT)
def _on_grid(point: float, known: NDArray) -> bool:
    """:func:`compliant.robust.certify._on_grid` for one point."""
    n = known.size
    if n == 0:
        return False
    i = np.searchsorted(known, point)
    i = min(max(i, 1), max(n - 1, 1))
    near = min(abs(point - known[i - 1]), abs(point - known[i % n]))
    return near <= 1e-12 * point


@numba.njit(**_JIT)
def _tail_bound(
    hp: NDArray, hr: NDArray, hfeed: NDArray, acc: float, reg_poles: NDArray,
    reg_res: NDArray, reg_feed: NDArray, reg_acc: NDArray, q: int, lo: float,
    out_c: NDArray, out_s: NDArray, out_q: NDArray,
) -> None:  # fmt: skip
    """:meth:`FactoredModalForm.tail` for one tail [lo, ∞) of two-port q."""
    cab = np.zeros(6, dtype=np.complex128)
    rest = np.zeros(6)
    total = np.zeros(6, dtype=np.complex128)
    for k in range(hp.size):
        lam = hp[k]
        above = max(lam.imag, lo)
        d = math.hypot(lam.real, above - lam.imag)
        weight = abs(lam) ** 2 / d
        for c in range(6):
            R = hr[k, c]
            cab[c] += lam * R
            rest[c] += weight * abs(R)
            total[c] += R
    rH = np.empty(6)
    for c in range(6):
        rH[c] = (abs(cab[c]) + rest[c]) / lo + abs(hfeed[c] - total[c]) + 2.0 * (acc * lo)
    rg = np.empty(2)
    dg = np.empty(2)
    for j in range(2):
        poles, residues = reg_poles[j, q], reg_res[j, q]
        r = 0.0
        for k in range(poles.size):
            mu = poles[k]
            dist = math.hypot(mu.real, max(mu.imag, lo) - mu.imag)
            r += abs(residues[k]) / dist
        rg[j] = r + reg_acc[j, q]
        dg[j] = reg_feed[j, q]
    cc = np.empty((2, 2), dtype=np.complex128)
    rr = np.empty((2, 2))
    for i in range(2):
        n_c, n_r = hfeed[3 * i + 2], rH[3 * i + 2]
        for j in range(2):
            cc[i, j] = hfeed[3 * i + j] + n_c * dg[j]
            rr[i, j] = rH[3 * i + j] + abs(n_c) * rg[j] + n_r * abs(dg[j]) + n_r * rg[j]
    a00, a01, a10, a11 = abs(cc[0, 0]), abs(cc[0, 1]), abs(cc[1, 0]), abs(cc[1, 1])
    pair1 = rr[0, 0] * a11 + rr[1, 1] * (a00 + rr[0, 0])
    pair2 = rr[0, 1] * a10 + rr[1, 0] * (a01 + rr[0, 1])
    out_c[0], out_c[1] = cc[0, 0], cc[1, 1]
    out_c[2] = cc[0, 0] * cc[1, 1] - cc[0, 1] * cc[1, 0]
    out_s[0], out_s[1], out_s[2] = 0j, 0j, 0j
    out_q[0], out_q[1] = rr[0, 0], rr[1, 1]
    out_q[2] = pair1 + pair2 + _DET_ROUNDING * (a00 * a11 + a01 * a10)


@numba.njit(**_JIT)
def certified_search(
    hp: NDArray, hr: NDArray, hfeed: NDArray, acc: float, macc: float, reg_poles: NDArray,
    reg_res: NDArray, reg_feed: NDArray, reg_acc: NDArray, imp_o: NDArray, imp_e: NDArray,
    grid: NDArray, start: NDArray, gap: NDArray, origin: NDArray, known: NDArray, cap: float,
    tol: float, widen: bool, budget: int, max_levels: int, max_gap: float, min_width: float,
    hull_floor: float, box_floor: float,
) -> tuple:  # fmt: skip
    """:func:`compliant.robust.certify.certified_minimum` with the κ brackets of
    :func:`compliant.robust.search.certified_brackets`, two-port by two-port.

    Parameters
    ----------
    hp, hr : ndarray, shapes (N,), (N, 9), complex
        H's poles and the residues of H (row-major) and of its minors m₁₂, m₁₃, m₂₃.
    hfeed : ndarray, shape (6,)
        C B of H, row-major.
    acc, macc : float
        Checked accuracies of H's and the minors' forms.
    reg_poles, reg_res : ndarray, shape (2, P, r), complex
        The operator's (0) and the environment's (1) regulators' modal forms (padded with
        zero residues to a common order r).
    reg_feed, reg_acc : ndarray, shape (2, P)
        Their feedthroughs and checked accuracies.
    imp_o, imp_e : ndarray, shape (6,)
        Nominal (m, c, k) and deviation (m, c, k) of the operator and the environment.
    grid : ndarray, shape (n,)
        The first intervals' ends (rad/s).
    start, gap, origin : ndarray, shape (P,)
        Starting upper bounds, relative certification gaps and the searches' first
        frequencies.
    known : ndarray
        Sorted frequencies whose κ brackets are known (not evaluated again).
    cap, tol : float
        The mass cap of κ and the bisection tolerance of the brackets.
    widen : bool, budget : int, max_levels : int, max_gap, min_width : float
        :func:`certified_minimum`'s widening, INTERVAL_BUDGET, MAX_LEVELS, MAX_GAP and
        MIN_RELATIVE_WIDTH.
    hull_floor, box_floor : float
        Relative floors of the rectangles' half-widths (interval hulls, κ boxes at points).

    Returns
    -------
    upper, lower, frequency : ndarray, shape (P,)
    certified : ndarray of bool, shape (P,)
    intervals : ndarray of int, shape (P,)
    """
    P = start.size
    n_grid = grid.size
    hm = np.abs(hr)
    # H's terms per distinct interval, shared by the two-ports (bisection from the same seeds
    # gives the same intervals): rows of T0..TE, found by the interval's ends.
    cache = numba.typed.Dict.empty(_INTERVAL, numba.types.int64)
    n_rows = 0
    T0 = np.empty((CACHE_START, _CHANNELS), dtype=np.complex128)
    T1 = np.empty((CACHE_START, _CHANNELS), dtype=np.complex128)
    T2 = np.empty((CACHE_START, _CHANNELS), dtype=np.complex128)
    TE = np.empty((CACHE_START, _CHANNELS))
    upper_out = np.empty(P)
    lower_out = np.empty(P)
    where_out = np.full(P, math.nan)
    certified = np.zeros(P, dtype=np.bool_)
    count_out = np.zeros(P, dtype=np.int64)
    f0 = np.empty(_CHANNELS, dtype=np.complex128)
    f1 = np.empty(_CHANNELS, dtype=np.complex128)
    f2 = np.empty(_CHANNELS, dtype=np.complex128)
    fE = np.empty(_CHANNELS)
    bc = np.empty(3, dtype=np.complex128)
    bs = np.empty(3, dtype=np.complex128)
    bq = np.empty(3)
    for q in range(P):
        upper = start[q]
        where = math.nan
        unresolved = False
        count = 0
        g = gap[q]
        w0 = origin[q]
        # Level 0: the partial interval [origin, next grid point], then the grid's intervals
        # above the origin.
        lo = np.empty(n_grid)
        hi = np.empty(n_grid)
        n = 0
        partial = 0
        nxt = np.searchsorted(grid, w0 * (1.0 + 1e-12), side="right")
        in_grid = False
        for j in range(n_grid):
            if grid[j] == w0:
                in_grid = True
        if not in_grid and nxt < n_grid:
            lo[n], hi[n] = w0, grid[nxt]
            n += 1
            partial = 1
        for j in range(n_grid - 1):
            if grid[j] >= w0 * (1.0 - 1e-12):
                lo[n], hi[n] = grid[j], grid[j + 1]
                n += 1
        tail = True
        tail_lo = grid[n_grid - 1]
        for level in range(max_levels):
            if n == 0 and not tail:
                break
            # certified_minimum counts the partial interval from the next level on.
            opened = n - (partial if level == 0 else 0) + (1 if tail else 0)
            count += opened
            if widen and opened > max(budget, n_grid):
                g = g * 10.0
            if g > max_gap:
                unresolved = True
                n = 0
                tail = False
                break
            threshold = upper * (1.0 - g)
            # Exclusion of the open intervals and the tail.
            keep = np.zeros(n, dtype=np.bool_)
            for i in range(n):
                a, b = lo[i], hi[i]
                h = 0.5 * (b - a)
                r = -1
                if (a, b) in cache:
                    r = cache[(a, b)]
                if r < 0 and n_rows < CACHE_ROWS:
                    if n_rows == T0.shape[0]:
                        rows = min(2 * n_rows, CACHE_ROWS)
                        T0, T1, T2 = _grown(T0, rows), _grown(T1, rows), _grown(T2, rows)
                        TE = _grown(TE, rows)
                    r = n_rows
                    _modal_terms(hp, hr, hm, a, b, T0[r], T1[r], T2[r], TE[r])
                    cache[(a, b)] = r
                    n_rows += 1
                if r >= 0:
                    terms = (T0[r], T1[r], T2[r], TE[r])
                else:
                    _modal_terms(hp, hr, hm, a, b, f0, f1, f2, fE)
                    terms = (f0, f1, f2, fE)
                go = regulator_terms(reg_poles[0, q], reg_res[0, q], reg_feed[0, q], a, b)
                ge = regulator_terms(reg_poles[1, q], reg_res[1, q], reg_feed[1, q], a, b)
                _interval_bound(
                    terms[0], terms[1], terms[2], terms[3], acc, macc,
                    (go, ge), (reg_acc[0, q], reg_acc[1, q]), h, bc, bs, bq,
                )  # fmt: skip
                ro = _hull(imp_o, threshold, a, b, hull_floor)
                re = _hull(imp_e, threshold, a, b, hull_floor)
                keep[i] = not _excluded(bc, bs, bq, ro, re)
            if tail:
                _tail_bound(
                    hp, hr, hfeed, acc, reg_poles, reg_res, reg_feed, reg_acc, q, tail_lo,
                    bc, bs, bq,
                )  # fmt: skip
                ro = _tail_hull(imp_o, threshold, tail_lo, hull_floor)
                re = _tail_hull(imp_e, threshold, tail_lo, hull_floor)
                tail = not _excluded(bc, bs, bq, ro, re)
            m = 0
            for i in range(n):
                if keep[i]:
                    if hi[i] <= lo[i] * (1.0 + min_width):
                        unresolved = True
                    else:
                        lo[m], hi[m] = lo[i], hi[i]
                        m += 1
            # Split at the geometric means, the tail at 4Ω; bracket κ at the new points.
            new_tail = 4.0 * tail_lo
            mids = np.sqrt(lo[:m] * hi[:m])
            points = np.empty(m + 1)
            n_pt = 0
            for i in range(m):
                if not _on_grid(mids[i], known):
                    points[n_pt] = mids[i]
                    n_pt += 1
            if tail and not _on_grid(new_tail, known):
                points[n_pt] = new_tail
                n_pt += 1
            if n_pt:
                pts = points[:n_pt]
                Yq = _responses(hp, hr, reg_poles, reg_res, reg_feed, q, pts)
                _, k_hi = pruned_brackets(
                    Yq[:, 0], Yq[:, 1], Yq[:, 2], pts, imp_o, imp_e, upper, cap, tol, box_floor
                )
                best = math.inf
                for i in range(n_pt):
                    if not math.isfinite(k_hi[i]):
                        k_hi[i] = math.inf
                    best = min(best, k_hi[i])
                for i in range(n_pt):
                    if k_hi[i] == best and k_hi[i] < upper:
                        where = pts[i]
                upper = min(upper, best)
            size = 2 * m + (1 if tail else 0)
            lo2 = np.empty(max(size, n_grid))
            hi2 = np.empty(max(size, n_grid))
            for i in range(m):
                lo2[i], hi2[i] = lo[i], mids[i]
                lo2[m + i], hi2[m + i] = mids[i], hi[i]
            if tail:
                lo2[2 * m], hi2[2 * m] = tail_lo, new_tail
                tail_lo = new_tail
            lo, hi, n = lo2, hi2, size
        if n > 0 or tail:  # intervals left after MAX_LEVELS
            unresolved = True
        upper_out[q] = upper
        lower_out[q] = upper * (1.0 - min(g, max_gap))
        where_out[q] = where
        certified[q] = not unresolved
        count_out[q] = count
    return upper_out, lower_out, where_out, certified, count_out


@numba.njit(**_JIT)
def regulator_mismatch(
    feed: NDArray, poles: NDArray, residues: NDArray, omega: NDArray, response: NDArray
) -> tuple[NDArray, NDArray]:
    """Largest disagreement of regulators' modal forms with their responses on a grid.

    Parameters
    ----------
    feed : ndarray, shape (P,)
        Feedthroughs d.
    poles, residues : ndarray, shape (P, r), complex
        g(s) = d + Σᵢ Rᵢ/(s − μᵢ).
    omega : ndarray, shape (n,)
        The check grid (rad/s).
    response : ndarray, shape (P, n), complex
        The regulators' own responses there.

    Returns
    -------
    miss, scale : ndarray, shape (P,)
        max |g_modal(jω) − response| and max |response| over the grid (NaN if any value is
        NaN), as numpy computes them for :meth:`FactoredModalForm.from_factors`.
    """
    P, n, r = poles.shape[0], omega.size, poles.shape[1]
    miss = np.zeros(P)
    scale = np.zeros(P)
    for p in range(P):
        m, s = 0.0, 0.0
        for k in range(n):
            total = 0j
            for i in range(r):
                mu = poles[p, i]
                total += _div(residues[p, i], complex(0.0 - mu.real, omega[k] - mu.imag))
            value = response[p, k]
            e = abs(feed[p] + total - value)
            a = abs(value)
            if m == m and (e != e or e > m):  # NaN propagates, as in numpy's max
                m = e
            if s == s and (a != a or a > s):
                s = a
        miss[p], scale[p] = m, s
    return miss, scale
