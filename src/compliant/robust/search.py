"""The per-frequency exact search: κ(ω), the smallest box scale with a zero of det(I + Y Z) at
jω, bracketed by bisection on the closed-form zero test, and its refinement around the
critical frequency (seed 000, app. 2.9.2; ``docs/robust.md``, "Exact method")."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from compliant._frequency import det2
from compliant.robust.exact import Rectangle, zero_possible
from compliant.robust.search_kernel import (
    factored_witness_frequencies,
    grid_brackets,
    grid_witness_frequencies,
)
from compliant.uncertainty import (
    UncertainImpedance,
)

__all__ = [
    "box_parameters",
    "certified_brackets",
    "factored_grid_witness",
    "grid_witness",
    "kappa_brackets",
    "kappa_search",
    "rectangle_sides",
    "refine_critical",
    "threshold_brackets",
    "zero_exists",
]


#: Maximum zoom rounds around the critical frequency (each shrinks the bracket 4x).
REFINE_ROUNDS = 16
#: κ levels tested per pair and round (a (m+1)-ary search). Fixed, so that a pair's bracket
#: depends on that pair alone, not on how many others share the call: a parameter set's
#: margin is the same bits whatever batch it is evaluated in.
LEVELS_PER_ROUND = 3
#: A pruned grid search first brackets every SCOUT_STEP-th frequency.
SCOUT_STEP = 4
#: The grid witness first tests every WITNESS_STEP-th frequency (a multiple of SCOUT_STEP).
WITNESS_STEP = 16


#: Relative floor of the rectangles' half-widths: a parameter with a zero-width range makes
#: the rectangle a segment or a point, which the crossing tests treat as a sliver this thin.
WIDTH_FLOOR = 1e-10


def rectangle_sides(center: NDArray, a: NDArray, b: NDArray, kappa: NDArray) -> tuple:
    floor = WIDTH_FLOOR * np.abs(center)
    return center, np.maximum(kappa * a, floor), np.maximum(kappa * b, floor)


def box_parameters(impedance: UncertainImpedance) -> NDArray:
    """Nominal (m, c, k) and deviation (m, c, k) of a box, shape (6,): the compiled searches'
    description of an impedance."""
    return np.array([*impedance.nominal, *impedance.deviation], dtype=float)


def zero_exists(Y: NDArray, ro: tuple, re: tuple, kappa: NDArray) -> NDArray:
    """Exact zero test for flat arrays of pairs, after the cheap disk prefilter."""
    det = det2(Y)
    return zero_possible(
        Y[..., 0, 0],
        Y[..., 1, 1],
        det,
        Rectangle(*rectangle_sides(*ro, kappa)),
        Rectangle(*rectangle_sides(*re, kappa)),
    )


def kappa_brackets(
    Y: NDArray,
    w: NDArray,
    pt: NDArray,
    n_pt: int,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    prune: bool,
    start: NDArray | None = None,
) -> tuple[NDArray, NDArray]:
    """Brackets lo ≤ κ(ω) ≤ hi for (two-port, frequency) pairs by bisection on the exact test.

    Y (P, 2, 2) at frequencies w (P,) of two-ports pt (P,). With ``prune``, pairs that cannot
    lower their two-port's running minimum (``start`` or found so far) are dropped: their lo
    stays a valid lower bound and hi becomes NaN.
    """
    ro, re = operator.rectangle(w), environment.rectangle(w)
    lo = np.zeros(w.size)
    hi = np.full(w.size, cap)
    best = np.full(n_pt, np.inf) if start is None else np.asarray(start, float).ravel().copy()
    test = np.minimum(hi, best[pt] * (1.0 - tol)) if prune else hi
    zero = zero_exists(Y, ro, re, test)
    lo[~zero] = test[~zero]
    hi[~zero] = np.where(test[~zero] < cap, np.nan, np.inf)
    hi[zero] = test[zero]
    # A pair with a zero just below its two-port's running minimum usually has κ close to it:
    # its first round of levels approaches hi geometrically (gaps from ½ down to tol of hi).
    near_top = zero & (test < cap) & prune & np.isfinite(best[pt])
    active = np.flatnonzero(zero)
    while active.size:
        if prune:
            np.minimum.at(best, pt[active], hi[active])
            keep = lo[active] < best[pt[active]] * (1.0 - tol)
            dropped = active[~keep]
            hi[dropped] = np.where(hi[dropped] <= best[pt[dropped]], hi[dropped], np.nan)
            active = active[keep]
        active = active[hi[active] - lo[active] > tol * hi[active]]
        if not active.size:
            break
        m = LEVELS_PER_ROUND
        frac = np.arange(1, m + 1) / (m + 1)
        lo_a, hi_a = lo[active], hi[active]
        levels = lo_a[:, None] + (hi_a - lo_a)[:, None] * frac
        top = near_top[active]
        if top.any():
            gaps = 0.5 * (2.0 * tol) ** (np.arange(m) / (m - 1))
            levels[top] = hi_a[top, None] - (hi_a - lo_a)[top, None] * gaps
            near_top[active] = False
        rep = np.repeat(active, m)
        z = zero_exists(
            Y[rep], tuple(r[rep] for r in ro), tuple(r[rep] for r in re), levels.ravel()
        ).reshape(active.size, m)
        # The zero sets are nested in κ: the first level with a zero bounds κ from above, the
        # level below it from below.
        first = np.where(z.any(axis=1), np.argmax(z, axis=1), m)
        rows = np.arange(active.size)
        hi[active] = np.where(first < m, levels[rows, np.minimum(first, m - 1)], hi_a)
        lo[active] = np.where(first > 0, levels[rows, np.maximum(first - 1, 0)], lo_a)
    return lo, hi


def certified_brackets(
    form: object,
    owner: NDArray,
    points: NDArray,
    best: NDArray,
    *,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
) -> tuple[NDArray, NDArray]:
    """The κ brackets the certified search asks for at ``points`` (of the two-ports
    ``owner``), from their modal form (O(N) per point, within its checked accuracy), each
    stopped once it cannot beat the two-port's ``best``."""
    Yq = form.at(owner, points)
    return kappa_brackets(
        Yq, points, owner, best.size, operator, environment, cap, tol, True, start=best
    )


def threshold_brackets(
    form: object,
    owner: NDArray,
    points: NDArray,
    best: NDArray,
    *,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> tuple[NDArray, NDArray]:
    """Brackets of the test at κ = 1 only: a zero of det(I + Y Z) in the unscaled boxes at a
    point gives the bracket (0, 1 − 10⁻³) (below the threshold), none gives (0, ∞)."""
    Yq = form.at(owner, points)
    z = zero_exists(
        Yq, operator.rectangle(points), environment.rectangle(points), np.ones(points.size)
    )
    return np.zeros(points.size), np.where(z, 1.0 - 1e-3, np.inf)


def kappa_search(
    Y: NDArray,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    prune: bool,
) -> tuple[NDArray, NDArray]:
    """Brackets of κ(ω) on a common grid, shape (..., n_omega).

    With ``prune``, every :data:`SCOUT_STEP`-th frequency is searched first; the running
    minima found there prune the other frequencies from their first test on, so most pairs
    cost a single exact test. The pruned brackets keep their meaning (a valid lower bound, hi
    NaN where the pair cannot lower its two-port's minimum). The pruned search runs compiled,
    two-port by two-port (:func:`~compliant.robust.search_kernel.grid_brackets`, the rounds and
    levels of :func:`kappa_brackets`).
    """
    batch = Y.shape[:-3]
    n_pt, n_w = int(np.prod(batch)), omega.size
    Yf = Y.reshape(n_pt, n_w, 2, 2)
    if prune:  # compiled, two-port by two-port: the same rounds, levels and pruning
        lo, hi = grid_brackets(
            np.ascontiguousarray(Yf, dtype=complex),
            np.ascontiguousarray(omega, dtype=float),
            box_parameters(operator),
            box_parameters(environment),
            float(cap),
            float(tol),
            SCOUT_STEP,
            WIDTH_FLOOR,
        )
        return lo.reshape(*batch, n_w), hi.reshape(*batch, n_w)
    lo, hi = kappa_brackets(
        Yf.reshape(-1, 2, 2),
        np.tile(omega, n_pt),
        np.repeat(np.arange(n_pt), n_w),
        n_pt,
        operator,
        environment,
        cap,
        tol,
        False,
    )
    return lo.reshape(*batch, n_w), hi.reshape(*batch, n_w)


def grid_witness(
    Y: NDArray,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    level: float,
) -> NDArray:
    """The first frequency of ``omega`` (every :data:`WITNESS_STEP`-th first, then every
    :data:`SCOUT_STEP`-th, then the rest) where the boxes scaled by ``level`` hold a
    destabilizing pair, by the exact zero test; NaN where none.

    A zero at ω of the loop with both boxes scaled by κ = ``level`` proves κ(ω) ≤ ``level``,
    so the margin is at most ``level`` (seed 000, eq. 2.11). Each two-port is tested on its
    own: the answer does not depend on the others of the batch.

    Parameters
    ----------
    Y : ndarray, shape (P, n_omega, 2, 2)
        Per-axis two-ports on ``omega``.
    omega : ndarray, shape (n_omega,)
        Frequencies (rad/s).
    operator, environment : UncertainImpedance
    level : float
        The scale κ of the boxes tested, > 0.

    Returns
    -------
    ndarray, shape (P,)
        rad/s, NaN where no frequency of ``omega`` holds a destabilizing pair at ``level``.
    """
    return grid_witness_frequencies(
        np.ascontiguousarray(Y, dtype=complex),
        np.ascontiguousarray(omega, dtype=float),
        *_witness_test(operator, environment, level),
    )


def _witness_test(
    operator: UncertainImpedance, environment: UncertainImpedance, level: float
) -> tuple:
    """The witness kernels' boxes, scale, passes and rectangle floor."""
    return (
        box_parameters(operator),
        box_parameters(environment),
        float(level),
        np.array([WITNESS_STEP, SCOUT_STEP, 1]),
        WIDTH_FLOOR,
    )


def factored_grid_witness(
    H: NDArray,
    g_o: NDArray,
    g_e: NDArray,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    level: float,
) -> NDArray:
    """:func:`grid_witness` for a regulator grid on one robot, Y = Y₀ + n gᵀ, from the robot's
    part H = [Y₀ | n] on ``omega`` (shape (n_omega, 2, 3)) and the regulators' responses
    ``g_o``, ``g_e`` (shape (P, n_omega)): Y is formed only at the frequencies tested."""
    return factored_witness_frequencies(
        np.ascontiguousarray(H, dtype=complex),
        np.ascontiguousarray(g_o, dtype=complex),
        np.ascontiguousarray(g_e, dtype=complex),
        np.ascontiguousarray(omega, dtype=float),
        *_witness_test(operator, environment, level),
    )


def refine_critical(
    response_at: Callable[[NDArray], NDArray],
    omega: NDArray,
    hi: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Zoom on each two-port's critical frequency between its grid neighbours.

    Returns the refined (κ upper, κ lower at the critical frequency, ω*, Y(jω*)) per two-port.
    """
    batch = hi.shape[:-1]
    n_pt = int(np.prod(batch))
    h = np.where(np.isnan(hi), np.inf, hi).reshape(n_pt, omega.size)
    j = np.argmin(h, axis=1)
    k_best = h[np.arange(n_pt), j]
    w_best = omega[j]
    w_left = omega[np.maximum(j - 1, 0)]
    w_right = omega[np.minimum(j + 1, omega.size - 1)]
    k_low = k_best.copy()
    for _ in range(REFINE_ROUNDS):
        active = np.flatnonzero(np.isfinite(k_best) & (w_right > w_left * (1 + tol)))
        if not active.size:
            break
        frac = np.linspace(0.0, 1.0, 9)[1:-1]
        cand = w_left[active, None] * (w_right[active] / w_left[active])[:, None] ** frac
        full = np.zeros((n_pt, cand.shape[1]))
        full[active] = cand
        Yc = response_at(np.where(full > 0, full, 1.0).reshape(*batch, -1))
        Yc = Yc.reshape(n_pt, -1, 2, 2)[active]
        pt = np.repeat(active, cand.shape[1])
        lo_c, hi_c = kappa_brackets(
            Yc.reshape(-1, 2, 2),
            cand.ravel(),
            pt,
            n_pt,
            operator,
            environment,
            cap,
            tol,
            True,
            start=k_best,
        )
        hi_c = np.where(np.isnan(hi_c), np.inf, hi_c).reshape(active.size, -1)
        lo_c = lo_c.reshape(active.size, -1)
        # Candidate list per two-port: left end, the new points, right end; the old best sits
        # between two new points or at an end and is kept unless beaten.
        grid_w = np.concatenate([w_left[active, None], cand, w_right[active, None]], axis=1)
        grid_k = np.concatenate(
            [np.full((active.size, 1), np.inf), hi_c, np.full((active.size, 1), np.inf)], axis=1
        )
        i = np.argmin(grid_k, axis=1)
        improved = grid_k[np.arange(active.size), i] < k_best[active]
        a = active[improved]
        ii = i[improved]
        k_best[a] = grid_k[improved, ii]
        k_low[a] = lo_c[improved, ii - 1]
        w_best[a] = grid_w[improved, ii]
        # New bracket: the sampled neighbours of the best point (a candidate, or the old best
        # lying between two candidates).
        below = np.sum(grid_w < w_best[active, None], axis=1) - 1
        above = np.sum(grid_w <= w_best[active, None], axis=1)
        rows = np.arange(active.size)
        w_left[active] = grid_w[rows, np.clip(below, 0, grid_w.shape[1] - 1)]
        w_right[active] = grid_w[rows, np.clip(above, 0, grid_w.shape[1] - 1)]
    Ybest = response_at(np.where(np.isfinite(w_best), w_best, 1.0).reshape(*batch, 1))
    return (
        k_best.reshape(batch),
        k_low.reshape(batch),
        w_best.reshape(batch),
        Ybest.reshape(*batch, 2, 2),
    )
