"""The per-frequency κ search of :mod:`compliant.robust.search`, compiled, two-port by two-port.

:func:`~compliant.robust.search.kappa_brackets` brackets κ(ω), the smallest box scale with a
zero of det(I + Y Z) at jω, by rounds of :data:`~compliant.robust.search.LEVELS_PER_ROUND`
levels of the exact zero test, each pair pruned once it cannot lower its two-port's running
minimum. In numpy each round is a pass over the open pairs with its temporaries; here
:func:`pruned_brackets` runs the same rounds over one two-port's points in one loop, with the
same levels, the same pruning and the exact test of
:func:`~compliant.robust.exact_kernel.zero_possible_one`, and :func:`grid_brackets` runs the
pruned grid search of :func:`~compliant.robust.search.kappa_search` (every
:data:`~compliant.robust.search.SCOUT_STEP`-th frequency first, their minimum pruning the
others) two-port by two-port, and :func:`grid_witness_frequencies` the coarse-to-fine witness
test of :func:`~compliant.robust.search.grid_witness`. Compiled once per machine (numba's
cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from compliant._complex_kernel import numpy_div as _div
from compliant.robust.exact_kernel import zero_possible_one

__all__ = [
    "factored_witness_frequencies",
    "grid_brackets",
    "grid_witness_frequencies",
    "pruned_brackets",
]

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}

#: κ levels per round of the bisection, as :data:`compliant.robust.search.LEVELS_PER_ROUND`.
_LEVELS = 3


@numba.njit(**_JIT)
def _impedance_rectangle(imp: NDArray, w: float, kappa: float, floor: float) -> tuple:
    """The κ-scaled value set of Z(jω) (UncertainImpedance.rectangle, then
    :func:`compliant.robust.search.rectangle_sides`)."""
    mn, cn, kn, md, cd, kd = imp[0], imp[1], imp[2], imp[3], imp[4], imp[5]
    s = complex(0.0, w)
    centre = mn * s + cn + _div(complex(kn, 0.0), s)
    f = floor * abs(centre)
    return centre, max(kappa * cd, f), max(kappa * (md * w + kd / w), f)


@numba.njit(**_JIT)
def pruned_brackets(
    y_oo: NDArray, y_ee: NDArray, det: NDArray, w: NDArray, imp_o: NDArray, imp_e: NDArray,
    best: float, cap: float, tol: float, floor: float,
) -> tuple[NDArray, NDArray]:  # fmt: skip
    """Brackets lo ≤ κ(ω) ≤ hi at the points of one two-port, pruned against its running
    minimum ``best`` (:func:`compliant.robust.search.kappa_brackets` with ``prune``: a pair
    that cannot lower the minimum keeps a valid lo, and hi is NaN).

    Parameters
    ----------
    y_oo, y_ee, det : ndarray, complex, shape (n,)
        The two-port's entries and determinant at the points.
    w : ndarray, shape (n,)
        The points (rad/s).
    imp_o, imp_e : ndarray, shape (6,)
        Nominal (m, c, k) and deviation (m, c, k) of the operator and the environment.
    best : float
        The two-port's running minimum so far (∞ if none).
    cap, tol, floor : float
        The mass cap of κ, the bisection tolerance, the rectangles' relative floor.
    """
    n = w.size
    lo = np.zeros(n)
    hi = np.full(n, cap)
    near_top = np.zeros(n, dtype=np.bool_)
    active = np.zeros(n, dtype=np.bool_)
    finite_best = math.isfinite(best)
    for i in range(n):
        test = min(hi[i], best * (1.0 - tol))
        ro = _impedance_rectangle(imp_o, w[i], test, floor)
        re = _impedance_rectangle(imp_e, w[i], test, floor)
        zero = zero_possible_one(y_oo[i], y_ee[i], det[i], ro[0], ro[1], ro[2], re[0], re[1], re[2])
        if zero:
            hi[i] = test
            active[i] = True
            near_top[i] = test < cap and finite_best
        else:
            lo[i] = test
            hi[i] = math.nan if test < cap else math.inf
    gaps = np.empty(_LEVELS)
    for k in range(_LEVELS):
        gaps[k] = 0.5 * (2.0 * tol) ** (k / (_LEVELS - 1))
    levels = np.empty(_LEVELS)
    while True:
        for i in range(n):
            if active[i]:
                best = min(best, hi[i])
        any_active = False
        for i in range(n):
            if not active[i]:
                continue
            if not lo[i] < best * (1.0 - tol):
                active[i] = False
                if not hi[i] <= best:
                    hi[i] = math.nan
                continue
            if not hi[i] - lo[i] > tol * hi[i]:
                active[i] = False
                continue
            any_active = True
        if not any_active:
            break
        for i in range(n):
            if not active[i]:
                continue
            lo_a, hi_a = lo[i], hi[i]
            if near_top[i]:
                for k in range(_LEVELS):
                    levels[k] = hi_a - (hi_a - lo_a) * gaps[k]
                near_top[i] = False
            else:
                for k in range(_LEVELS):
                    levels[k] = lo_a + (hi_a - lo_a) * ((k + 1) / (_LEVELS + 1))
            first = _LEVELS
            for k in range(_LEVELS):
                ro = _impedance_rectangle(imp_o, w[i], levels[k], floor)
                re = _impedance_rectangle(imp_e, w[i], levels[k], floor)
                if zero_possible_one(
                    y_oo[i], y_ee[i], det[i], ro[0], ro[1], ro[2], re[0], re[1], re[2]
                ):
                    first = k
                    break
            if first < _LEVELS:
                hi[i] = levels[first]
            if first > 0:
                lo[i] = levels[first - 1]
    return lo, hi


@numba.njit(**_JIT)
def grid_brackets(
    Y: NDArray, omega: NDArray, imp_o: NDArray, imp_e: NDArray, cap: float, tol: float,
    step: int, floor: float,
) -> tuple[NDArray, NDArray]:  # fmt: skip
    """:func:`compliant.robust.search.kappa_search` with pruning for P two-ports on a grid.

    Parameters
    ----------
    Y : ndarray, shape (P, n, 2, 2), complex
        The two-ports on the grid.
    omega : ndarray, shape (n,)
        The grid (rad/s).
    imp_o, imp_e, cap, tol, floor
        As for :func:`pruned_brackets`.
    step : int
        Every step-th frequency is searched first.

    Returns
    -------
    lo, hi : ndarray, shape (P, n)
        Brackets of κ(ω) (hi NaN where pruned).
    """
    P, n = Y.shape[0], omega.size
    lo = np.empty((P, n))
    hi = np.empty((P, n))
    scout = np.arange(0, n, step)
    others = np.empty(n - scout.size, dtype=np.int64)
    k = 0
    for j in range(n):
        if j % step != 0:
            others[k] = j
            k += 1
    y_oo = np.empty(n, dtype=np.complex128)
    y_ee = np.empty(n, dtype=np.complex128)
    det = np.empty(n, dtype=np.complex128)
    for p in range(P):
        for j in range(n):
            a, b, c, d = Y[p, j, 0, 0], Y[p, j, 1, 1], Y[p, j, 0, 1], Y[p, j, 1, 0]
            y_oo[j], y_ee[j], det[j] = a, b, a * b - c * d
        best = math.inf
        for cols in (scout, others):
            if cols.size == 0:
                continue
            lo_c, hi_c = pruned_brackets(
                y_oo[cols], y_ee[cols], det[cols], omega[cols], imp_o, imp_e, best, cap, tol,
                floor,
            )  # fmt: skip
            for i in range(cols.size):
                lo[p, cols[i]] = lo_c[i]
                hi[p, cols[i]] = hi_c[i]
                if hi_c[i] == hi_c[i]:
                    best = min(best, hi_c[i])
    return lo, hi


@numba.njit(**_JIT)
def _witness_order(n: int, steps: NDArray) -> NDArray:
    """The frequencies in the order the witness passes test them (each once)."""
    order = np.empty(n, dtype=np.int64)
    seen = np.zeros(n, dtype=np.bool_)
    k = 0
    for step in steps:
        for j in range(0, n, step):
            if not seen[j]:
                seen[j] = True
                order[k] = j
                k += 1
    return order[:k]


@numba.njit(**_JIT)
def grid_witness_frequencies(
    Y: NDArray, omega: NDArray, imp_o: NDArray, imp_e: NDArray, level: float,
    steps: NDArray, floor: float,
) -> NDArray:  # fmt: skip
    """:func:`compliant.robust.search.grid_witness` two-port by two-port: the first frequency
    of each pass (every ``steps[0]``-th frequency, then every ``steps[1]``-th, ...; each
    frequency tested once) where the boxes scaled by ``level`` hold a destabilizing pair.

    Parameters
    ----------
    Y : ndarray, shape (P, n, 2, 2), complex
        The two-ports on the grid.
    omega : ndarray, shape (n,)
        The grid (rad/s).
    imp_o, imp_e : ndarray, shape (6,)
        Nominal and deviation (m, c, k) of the boxes.
    level : float
        The boxes' scale.
    steps : ndarray of int
        The passes' strides, the last 1.
    floor : float
        The rectangles' relative floor.

    Returns
    -------
    ndarray, shape (P,)
        rad/s, NaN where no frequency holds a pair.
    """
    P = Y.shape[0]
    found = np.full(P, math.nan)
    order = _witness_order(omega.size, steps)
    for p in range(P):
        for j in order:
            a, b = Y[p, j, 0, 0], Y[p, j, 1, 1]
            det = a * b - Y[p, j, 0, 1] * Y[p, j, 1, 0]
            ro = _impedance_rectangle(imp_o, omega[j], level, floor)
            re = _impedance_rectangle(imp_e, omega[j], level, floor)
            if zero_possible_one(a, b, det, ro[0], ro[1], ro[2], re[0], re[1], re[2]):
                found[p] = omega[j]
                break
    return found


@numba.njit(**_JIT)
def factored_witness_frequencies(
    H: NDArray, g_o: NDArray, g_e: NDArray, omega: NDArray, imp_o: NDArray, imp_e: NDArray,
    level: float, steps: NDArray, floor: float,
) -> NDArray:  # fmt: skip
    """:func:`grid_witness_frequencies` for two-ports Y = Y₀ + n gᵀ given by the robot's part
    H = [Y₀ | n] on the grid, shape (n, 2, 3), and the regulators' responses g_o, g_e, shape
    (P, n): Y is formed at the frequencies tested only (Y_ij = n_i g_j + Y₀ᵢⱼ)."""
    P = g_o.shape[0]
    found = np.full(P, math.nan)
    order = _witness_order(omega.size, steps)
    for p in range(P):
        for j in order:
            go, ge = g_o[p, j], g_e[p, j]
            n0, n1 = H[j, 0, 2], H[j, 1, 2]
            a = n0 * go + H[j, 0, 0]
            b = n1 * ge + H[j, 1, 1]
            det = a * b - (n0 * ge + H[j, 0, 1]) * (n1 * go + H[j, 1, 0])
            ro = _impedance_rectangle(imp_o, omega[j], level, floor)
            re = _impedance_rectangle(imp_e, omega[j], level, floor)
            if zero_possible_one(a, b, det, ro[0], ro[1], ro[2], re[0], re[1], re[2]):
                found[p] = omega[j]
                break
    return found
