"""Robust (complementary) stability margin of a two-port between uncertain impedances.

Seed 000, §2.4 and app. 2.9.2. The margin is the largest scale κ of both parameter boxes
(about their nominal values) for which every operator and environment in the boxes gives a
stable coupled loop; κ ≥ 1 means complementary stable (eq. 2.11). ``docs/robust.md`` gives the
method and its guarantees.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import state_space_response
from compliant._validation import frequency_grid, positive_frequencies
from compliant.errors import (
    GridLimitedWarning,
    ParameterError,
    ShapeError,
    SingularMatrixError,
    UnstableNominalLoopError,
    UnsupportedModelError,
)
from compliant.response import FrequencyResponse
from compliant.robust.certify import ModalForm, certified_minimum
from compliant.robust.exact import zero_possible, zero_witness
from compliant.robust.mu import (
    destabilizing_parameters,
    mu_lower_bound,
    mu_peak_search,
    mu_upper_bound,
)
from compliant.twoport.model import TwoPort
from compliant.uncertainty import (
    PARAMETER_NAMES,
    UncertainImpedance,
    lft_matrix,
    require_uncertain_impedance,
)

__all__ = ["DEFAULT_OMEGA", "RobustStabilityMargin", "nominal_stability", "robust_stability_margin"]

#: The seed's grid: 200 log-spaced frequencies in [1e-2, 1e2] rad/s.
DEFAULT_OMEGA = np.logspace(-2, 2, 200)
#: Decades searched below and above the requested grid (see :func:`extended_grid`).
EXTENSION_BELOW = 2.0
EXTENSION_ABOVE = 3.0
#: Maximum zoom rounds around the critical frequency (each shrinks the bracket 4x).
REFINE_ROUNDS = 16


@dataclass(frozen=True, kw_only=True)
class RobustStabilityMargin:
    """Result of :func:`robust_stability_margin`; arrays have the two-ports' batch shape.

    Attributes
    ----------
    method : {"exact", "mu"}
    margin : float or ndarray
        The stability margin κ: exact method, the bracket's upper end (a destabilizing
        parameter set exists at κ ≤ upper, none below lower on the analysed frequencies);
        μ method, 1/sup μ_upper over the grid, a lower bound of the margin on that grid.
        ≥ 1 means complementary stable.
    lower, upper : float or ndarray
        Bounds on the margin.
    critical_frequency : float or ndarray
        ω (rad/s) where the margin is attained (0 for a real pole through s = 0, NaN when the
        margin is capped).
    destabilizing : dict of str to float or ndarray
        m_o, c_o, k_o, m_e, c_e, k_e of a destabilizing pair at the margin (NaN if capped).
    omega : ndarray
        Frequency grid analysed (rad/s): the requested one, extended unless ``extend`` is
        False; refinement points are not listed.
    per_frequency : ndarray, shape (..., n_omega)
        Exact: κ(ω), the smallest box scale with det(I + Y Z) = 0 at jω (∞ where ≥ the cap;
        NaN where pruned because it cannot lower the minimum). μ: 1/μ_upper(ω).
    mu_upper, mu_lower : ndarray or None
        μ bounds per frequency (μ method).
    nominal_stable : bool or ndarray
        Whether the nominal loop is stable, from its closed-loop poles.
    nominal_stability_method : str
        "poles" (exact closed-loop eigenvalues), "pade" (of the Padé realization of a
        delayed loop) or "stated" (given by the caller with a frequency response).
    capped_by : str or ndarray
        "" when a destabilizing set bounds the margin, "mass" when a mass of the scaled box
        reaches zero first (the loop's degree would change), "zero frequency" when a real
        pole crosses s = 0, "infinite frequency" when roots escape through s = ∞.
    grid_limited : bool
        True when the verdict holds on the sampled frequencies only (a frequency response,
        a delayed model, or ``search`` "grid"/"refined"); a :class:`GridLimitedWarning` was
        emitted.
    certified : bool or ndarray
        The certified search closed: no destabilizing pair exists at any frequency of
        ``band`` below ``lower`` (False wherever ``grid_limited``).
    band : tuple of float
        Frequencies the verdict covers (rad/s): (ε, ∞) for the certified search, with s = 0
        and s = ∞ decided in closed form; the grid's ends otherwise.
    notes : tuple of str
        What the analysis could not check for this input.
    """

    method: Literal["exact", "mu"]
    margin: float | NDArray
    lower: float | NDArray
    upper: float | NDArray
    critical_frequency: float | NDArray
    destabilizing: dict[str, float | NDArray]
    omega: NDArray
    per_frequency: NDArray
    mu_upper: NDArray | None
    mu_lower: NDArray | None
    nominal_stable: bool | NDArray
    nominal_stability_method: str
    capped_by: str | NDArray
    grid_limited: bool = False
    certified: bool | NDArray = False
    band: tuple[float, float] = (0.0, np.inf)
    notes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        shape = np.shape(self.margin)
        what = f"margin={self.margin:.6g}" if shape == () else f"batch of {shape}"
        if self.grid_limited:
            scope = "grid-limited"
        elif np.all(self.certified):
            scope = "certified over all frequencies"
        else:
            scope = "certified search not closed everywhere"
        return f"RobustStabilityMargin({self.method}, {what}, {scope})"

    @property
    def complementary_stable(self) -> bool | NDArray:
        """Margin ≥ 1 with a stable nominal loop (eq. 2.11)."""
        out = np.asarray(self.margin) >= 1.0
        out &= np.asarray(self.nominal_stable)
        return bool(out) if out.ndim == 0 else out


def _grid(omega: ArrayLike | None) -> NDArray:
    """The analysis grid: positive frequencies, sorted, without repeats."""
    if omega is None:
        return DEFAULT_OMEGA
    return np.unique(positive_frequencies(omega, "the impedances have a pole at s = 0"))


def extended_grid(omega: ArrayLike) -> NDArray:
    """``omega`` with EXTENSION_BELOW decades below and EXTENSION_ABOVE above, at its density.

    Parameters
    ----------
    omega : array_like, shape (n_omega,)
        Positive, increasing frequencies (rad/s).
    """
    w = np.unique(frequency_grid(omega))
    decades = max(np.log10(w[-1] / w[0]), 1.0)
    density = max(w.size / decades, 20.0)
    below = np.logspace(
        np.log10(w[0]) - EXTENSION_BELOW, np.log10(w[0]), int(density * EXTENSION_BELOW) + 1
    )[:-1]
    above = np.logspace(
        np.log10(w[-1]), np.log10(w[-1]) + EXTENSION_ABOVE, int(density * EXTENSION_ABOVE) + 1
    )[1:]
    return np.concatenate([below, w, above])


# -- nominal stability -----------------------------------------------------------------------


def nominal_stability(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
) -> tuple[NDArray, NDArray]:
    """Closed-loop poles of a strictly proper two-port with the nominal impedances.

    The loop u = −diag(Z_o, Z_e) V with Z = m s + c + k/s is realized with the port positions
    ξ = ∫V of the ports with k ≠ 0; the mass term uses V̇ = C A x + C B u (D = 0), which
    needs I + diag(m) C B invertible. When Y(0) K has rank r < n_k, the realization carries
    n_k − r structural eigenvalues at s = 0 (the port positions are not independent of the
    two-port's states); they are not closed-loop poles of det(I + Y Z) and are removed.

    Parameters
    ----------
    A, B, C : array_like, shapes (..., N, N), (..., N, 2), (..., 2, N)
        Two-port realization (stable, strictly proper).
    operator, environment : UncertainImpedance

    Returns
    -------
    stable : ndarray of bool, shape (...)
    poles : ndarray, shape (..., N + n_k)
        Closed-loop poles, the structural zeros set to NaN.
    """
    A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
    (mo, co, ko), (me, ce, ke) = operator.nominal, environment.nominal
    m, c, k = np.array([mo, me]), np.array([co, ce]), np.array([ko, ke])
    springs = np.flatnonzero(k != 0)
    CB = C @ B
    G = np.eye(2) + m[:, None] * CB
    if np.any(np.linalg.cond(G) > 1e12):
        raise SingularMatrixError("I + diag(m) C B is singular: the coupled loop is not well posed")
    if np.any(np.linalg.cond(A) > 1e14):
        raise SingularMatrixError("the two-port's A is singular: it has a pole at s = 0")
    Ux = -np.linalg.solve(G, m[:, None] * (C @ A) + c[:, None] * C)
    Uxi = -np.linalg.solve(
        G, np.broadcast_to(np.diag(k)[:, springs], (*G.shape[:-2], 2, springs.size))
    )
    N, nk = A.shape[-1], springs.size
    Acl = np.zeros((*A.shape[:-2], N + nk, N + nk))
    Acl[..., :N, :N] = A + B @ Ux
    Acl[..., :N, N:] = B @ Uxi
    Acl[..., N:, :N] = C[..., springs, :]
    poles = np.linalg.eigvals(Acl)
    AinvB = np.linalg.solve(A, B)
    Y0 = -C @ AinvB
    YK = Y0[..., :, springs] * k[springs]
    # Rank against ‖C‖‖A⁻¹B‖‖K‖, the size Y(0)K has without cancellation (YK may vanish).
    size = (
        np.linalg.norm(C, axis=(-2, -1))
        * np.linalg.norm(AinvB, axis=(-2, -1))
        * float(np.abs(k).max(initial=1.0))
    )
    rank = np.linalg.matrix_rank(YK, tol=1e-9 * size)
    structural = nk - rank
    order = np.argsort(np.abs(poles), axis=-1)
    poles = np.take_along_axis(poles, order, axis=-1)
    drop = np.arange(N + nk) < np.asarray(structural)[..., None]
    scale = np.maximum(1.0, np.abs(poles).max(axis=-1, keepdims=True))
    if np.any(drop & (np.abs(poles) > 1e-6 * scale)):
        raise ShapeError("could not identify the structural zero poles of the port positions")
    poles = np.where(drop, np.nan, poles)
    stable = np.all(np.where(drop, -1.0, poles.real) < 0, axis=-1)
    return stable, poles


# -- sources ---------------------------------------------------------------------------------

#: Relative size of D (against the largest |Y(jω)| on the grid) treated as rounding of D = 0.
D_TOLERANCE = 1e-9


@dataclass(frozen=True)
class _Problem:
    Y: NDArray  # (..., n_omega, 2, 2)
    omega: NDArray
    response_at: object  # callable ω of shape (..., k) -> (..., k, 2, 2), or None
    realization: tuple[NDArray, NDArray, NDArray] | None
    stability_method: str
    rational: bool  # the response is the realization's (no delay): certifiable


def _lti_realization(sys: control.LTI) -> control.StateSpace:
    """A stable-where-the-model-is realization of a python-control 2x2 system.

    A transfer function is realized entry by entry (each entry's own poles), never through
    a common-denominator realization: for high-order mechanical models the latter can carry
    spurious unstable poles (the entries' polynomials hold coefficients over 100 decades).
    """
    if isinstance(sys, control.StateSpace):
        return sys
    blocks = [[control.ss(sys[i, j]) for j in range(2)] for i in range(2)]
    n = [[b.nstates for b in row] for row in blocks]
    N = sum(map(sum, n))
    A = np.zeros((N, N))
    B = np.zeros((N, 2))
    C = np.zeros((2, N))
    D = np.zeros((2, 2))
    k = 0
    for i in range(2):
        for j in range(2):
            blk, m = blocks[i][j], n[i][j]
            A[k : k + m, k : k + m] = blk.A
            B[k : k + m, j] = blk.B[:, 0]
            C[i, k : k + m] = blk.C[0]
            D[i, j] = blk.D[0, 0]
            k += m
    return control.ss(A, B, C, D)


def _problem(twoport: object, omega: NDArray, axis: int | str | None) -> _Problem:
    if isinstance(twoport, TwoPort):
        if axis is None:
            raise ParameterError(
                "a TwoPort is reduced to one Cartesian axis: pass axis= ('x', 'y', 'z', "
                "'rx', 'ry' or 'rz')"
            )

        def response_at(w: NDArray) -> NDArray:
            return twoport.axis_response_at(w, axis)

        delayed = twoport.outer_loop.delay > 0
        return _Problem(
            twoport.axis_response(omega, axis),
            omega,
            response_at,
            twoport.axis_realization(axis),
            "pade" if delayed else "poles",
            not delayed,
        )
    if isinstance(twoport, control.TransferFunction | control.StateSpace):
        if twoport.ninputs != 2 or twoport.noutputs != 2:
            raise ShapeError(f"the two-port must be 2x2, got {twoport.noutputs}x{twoport.ninputs}")
        if not twoport.isctime():
            raise UnsupportedModelError("the two-port must be a continuous-time system")
        sys = _lti_realization(twoport)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
        Y = state_space_response(A, B, C, omega)
        size = float(np.abs(Y).max(initial=0.0))
        if np.abs(D).max(initial=0.0) > D_TOLERANCE * size:
            raise UnsupportedModelError(
                f"the two-port must be strictly proper: |D| = {np.abs(D).max():.3g} exceeds "
                f"{D_TOLERANCE:g} x max|Y(jω)| = {D_TOLERANCE * size:.3g} (a mechanical "
                "admittance with mass has D = 0)"
            )

        def response_at(w: NDArray) -> NDArray:
            return state_space_response(A, B, C, w.ravel()).reshape(*w.shape, 2, 2)

        return _Problem(Y, omega, response_at, (A, B, C), "poles", True)
    raise ParameterError(
        "twoport must be a TwoPort, a python-control 2x2 StateSpace or TransferFunction, a "
        f"FrequencyResponse or FrequencyResponseData; got {type(twoport).__name__}"
    )


def _frequency_response(twoport: object, omega: NDArray | None) -> FrequencyResponse | None:
    """The input as a validated FrequencyResponse, or None for a model."""
    if isinstance(twoport, FrequencyResponse):
        fr = twoport
    elif isinstance(twoport, control.FrequencyResponseData):
        fr = FrequencyResponse.from_frd(twoport)
    elif isinstance(twoport, np.ndarray | list | tuple):
        if omega is None:
            raise ParameterError("a response given as an array needs its omega")
        fr = FrequencyResponse(np.asarray(omega, dtype=float), np.asarray(twoport))
    else:
        return None
    if fr.shape != (2, 2):
        raise ShapeError(f"the two-port response must be 2x2 per frequency, got {fr.shape}")
    if omega is not None and not (
        np.shape(omega) == fr.omega.shape and np.allclose(omega, fr.omega, rtol=1e-12)
    ):
        raise ShapeError("omega does not match the frequencies of the response given")
    return fr


#: Relative floor of the rectangles' half-widths: a parameter with a zero-width range makes
#: the rectangle a segment or a point, which the crossing tests treat as a sliver this thin.
WIDTH_FLOOR = 1e-10


def _sides(center: NDArray, a: NDArray, b: NDArray, kappa: NDArray) -> tuple:
    floor = WIDTH_FLOOR * np.abs(center)
    return center, np.maximum(kappa * a, floor), np.maximum(kappa * b, floor)


def _decide(Y: NDArray, ro: tuple, re: tuple, kappa: NDArray) -> NDArray:
    """Exact zero test for flat arrays of pairs, after the cheap disk prefilter."""
    det = Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0]
    return zero_possible(Y[..., 0, 0], Y[..., 1, 1], det, *_sides(*ro, kappa), *_sides(*re, kappa))


def _kappa_pairs(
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
    zero = _decide(Y, ro, re, test)
    lo[~zero] = test[~zero]
    hi[~zero] = np.where(test[~zero] < cap, np.nan, np.inf)
    hi[zero] = test[zero]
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
        mid = 0.5 * (lo[active] + hi[active])
        z = _decide(Y[active], tuple(r[active] for r in ro), tuple(r[active] for r in re), mid)
        hi[active] = np.where(z, mid, hi[active])
        lo[active] = np.where(z, lo[active], mid)
    return lo, hi


def _kappa_search(
    Y: NDArray,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    cap: float,
    tol: float,
    prune: bool,
) -> tuple[NDArray, NDArray]:
    """Brackets of κ(ω) on a common grid, shape (..., n_omega)."""
    batch = Y.shape[:-3]
    n_pt, n_w = int(np.prod(batch)), omega.size
    pt = np.repeat(np.arange(n_pt), n_w)
    lo, hi = _kappa_pairs(
        Y.reshape(n_pt * n_w, 2, 2),
        np.tile(omega, n_pt),
        pt,
        n_pt,
        operator,
        environment,
        cap,
        tol,
        prune,
    )
    return lo.reshape(*batch, n_w), hi.reshape(*batch, n_w)


def _refine(
    prob: _Problem,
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
        Yc = prob.response_at(np.where(full > 0, full, 1.0).reshape(*batch, -1))
        Yc = Yc.reshape(n_pt, -1, 2, 2)[active]
        pt = np.repeat(active, cand.shape[1])
        lo_c, hi_c = _kappa_pairs(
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
    Ybest = prob.response_at(np.where(np.isfinite(w_best), w_best, 1.0).reshape(*batch, 1))
    return (
        k_best.reshape(batch),
        k_low.reshape(batch),
        w_best.reshape(batch),
        Ybest.reshape(*batch, 2, 2),
    )


def _zero_frequency(
    realization: tuple,
    omega: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    batch: tuple,
) -> NDArray:
    """Smallest κ at which a real closed-loop pole crosses s = 0 (∞ if none).

    At real s = ε (1e-6 ω_min) the characteristic function is real and bilinear in the two
    real impedance values Z(ε) = m ε + c + k/ε, whose box ranges are intervals; its range over
    the boxes is spanned by the four corner pairs, along each of which it is quadratic in κ.
    """
    A, B, C = realization
    eps = 1e-6 * float(omega.min())
    N = A.shape[-1]
    Y = C @ np.linalg.solve(eps * np.eye(N) - A, B)
    Y = np.broadcast_to(Y, (*batch, 2, 2)).real
    z = []
    for imp in (operator, environment):
        (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
        z.append((mn * eps + cn + kn / eps, md * eps + cd + kd / eps))
    (zo, wo), (ze, we) = z
    return _corner_crossing(Y, zo, wo, ze, we)


def _positive_roots(a2: NDArray, a1: NDArray, a0: NDArray) -> list[NDArray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = a1**2 - 4 * a2 * a0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quad = np.abs(a2) > 0
        r1 = np.where(quad, (-a1 - sq) / (2 * a2), -a0 / a1)
        r2 = np.where(quad, (-a1 + sq) / (2 * a2), np.nan)
    return [np.where(np.isfinite(r) & (r > 0), r, np.inf) for r in (r1, r2)]


def _parameters(z: NDArray, omega: NDArray, imp: UncertainImpedance) -> dict[str, NDArray]:
    """Split Z(jω) into (m, c, k) with the same normalized deviation for m and k."""
    (mn, _, kn), (md, _, kd) = imp.nominal, imp.deviation
    with np.errstate(invalid="ignore", divide="ignore"):
        width = md * omega + kd / omega
        t = np.where(width > 0, (z.imag - (mn * omega - kn / omega)) / width, 0.0)
    return {"m": mn + t * md, "c": z.real, "k": kn - t * kd}


def _scalar(x: NDArray) -> float | NDArray:
    x = np.asarray(x)
    return x.item() if x.ndim == 0 else x


def _mu_method(
    prob: _Problem,
    w: NDArray,
    stable: NDArray,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    complexify: float,
) -> dict:
    """The μ path (:mod:`compliant.robust.mu`), independent of the exact zero test.

    Per two-port: μ_upper (ab13md) and a verified μ_lower on the grid, their peaks refined
    between grid points for a model (:func:`mu_peak_search`); for a frequency response, the
    grid only. Bounds per grid frequency, margin bounds 1/peak, the frequency of the upper
    peak and the physical parameters of the verified destabilizing Δ.
    """
    batch = prob.Y.shape[:-3]
    n_pt = int(np.prod(batch))
    Yflat = prob.Y.reshape(n_pt, w.size, 2, 2)
    out = {
        "lower": np.zeros(n_pt),
        "upper": np.full(n_pt, np.inf),
        "frequency": np.full(n_pt, np.nan),
        "mu_upper": np.zeros((n_pt, w.size)),
        "mu_lower": np.zeros((n_pt, w.size)),
        "destabilizing": {name: np.full(n_pt, np.nan) for name in PARAMETER_NAMES},
    }
    for i in np.flatnonzero(np.broadcast_to(stable, batch).ravel()):
        if prob.response_at is not None:

            def lft(x: NDArray, i: int = i) -> NDArray:
                grid = np.broadcast_to(x, (*batch, x.size)) if batch else x
                Yx = prob.response_at(np.ascontiguousarray(grid))
                Yx = Yx.reshape(n_pt, x.size, 2, 2)[i]
                return lft_matrix(Yx, operator, environment, x)

            res = mu_peak_search(lft, w, complexify=complexify)
            on = res.on_grid
            out["mu_upper"][i] = res.mu_upper[on]
            out["mu_lower"][i] = res.mu_lower[on]
            peak_up, peak_low = res.peak_upper, res.peak_lower
            w_peak, delta = res.peak_lower_frequency, res.peak_delta
        else:
            M = lft_matrix(Yflat[i], operator, environment, w)
            up = mu_upper_bound(M, complexify)
            low = mu_lower_bound(M)
            out["mu_upper"][i], out["mu_lower"][i] = up, low.mu_lower
            j = int(np.argmax(low.mu_lower))
            peak_up, peak_low = float(up.max()), float(low.mu_lower[j])
            w_peak, delta = float(w[j]), low.delta[j]
        out["lower"][i] = 1.0 / peak_up if peak_up > 0 else np.inf
        if peak_low > 0:
            out["upper"][i] = 1.0 / peak_low
            out["frequency"][i] = w_peak
            values = destabilizing_parameters(np.real(delta), operator, environment)
            for name in PARAMETER_NAMES:
                out["destabilizing"][name][i] = values[name]
    skip = ("mu_upper", "mu_lower", "destabilizing")
    shaped = {k: v.reshape(batch) for k, v in out.items() if k not in skip}
    shaped["destabilizing"] = {k: v.reshape(batch) for k, v in out["destabilizing"].items()}
    shaped["mu_upper"] = out["mu_upper"].reshape(*batch, w.size)
    shaped["mu_lower"] = out["mu_lower"].reshape(*batch, w.size)
    return shaped


def _infinite_frequency(
    realization: tuple, operator: UncertainImpedance, environment: UncertainImpedance, batch: tuple
) -> NDArray:
    """Smallest κ at which a root escapes through s = ∞ (∞ if none below the masses' cap).

    As s → ∞, Y ≈ C B/s and Z ≈ m s, so f → det(I + C B diag(m_o, m_e)), real and bilinear
    in the two masses; it vanishes inside the κ-box first at a corner pair, along which it
    is quadratic in κ (as in :func:`_zero_frequency`). A sign change there changes the loop's
    degree: roots pass through infinity without crossing the finite jω axis.
    """
    _, B, C = realization
    CB = np.broadcast_to(C @ B, (*batch, 2, 2))
    (mo, _, _), (wo, _, _) = operator.nominal, operator.deviation
    (me, _, _), (we, _, _) = environment.nominal, environment.deviation
    return _corner_crossing(CB, mo, wo, me, we)


def _limit(
    upper: NDArray, w_star: NDArray, kappa0: NDArray, kappa_inf: NDArray, cap: float
) -> tuple[NDArray, NDArray]:
    """What bounds the margin (``capped_by``) and the critical frequency that goes with it.

    A destabilizing pair at ``upper`` found at ``w_star`` (""), a real pole through s = 0
    (ω = 0), roots through s = ∞ (ω = ∞) or the mass cap (ω NaN), whichever is smallest.
    """
    capped = np.where(
        np.minimum(kappa0, kappa_inf) < np.minimum(upper, cap),
        np.where(kappa0 <= kappa_inf, "zero frequency", "infinite frequency"),
        np.where(upper >= cap, "mass", ""),
    )
    w_crit = np.where(
        capped == "",
        w_star,
        np.where(capped == "zero frequency", 0.0, np.where(capped == "mass", np.nan, np.inf)),
    )
    return capped, w_crit


def _corner_crossing(Y: NDArray, zo: float, wo: float, ze: float, we: float) -> NDArray:
    """Smallest κ > 0 with 1 + Y_oo z_o + Y_ee z_e + det(Y) z_o z_e = 0, z = z_n ± κ w.

    Y is real, shape (..., 2, 2), and the two real values range over intervals: the bilinear
    function's range over the box is spanned by its four corner pairs, along each of which
    it is quadratic in κ. ∞ where no corner pair reaches zero.
    """
    det = Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0]
    f0 = 1.0 + Y[..., 0, 0] * zo + Y[..., 1, 1] * ze + det * zo * ze
    kappa = np.full(np.shape(f0), np.inf)
    for so in (-1.0, 1.0):
        for se in (-1.0, 1.0):
            a1 = (
                Y[..., 0, 0] * so * wo
                + Y[..., 1, 1] * se * we
                + det * (so * wo * ze + se * we * zo)
            )
            a2 = det * so * se * wo * we
            for root in _positive_roots(a2, a1, f0):
                kappa = np.minimum(kappa, root)
    return kappa


def _check_impedance(name: str, value: object, axis: int | str | None) -> UncertainImpedance:
    """The impedance box, refused if its kind does not match the axis's motion."""
    value = require_uncertain_impedance(name, value)
    rotational = axis in ("rx", "ry", "rz", 3, 4, 5)
    if axis is not None and rotational != (value.motion == "rotational"):
        wanted = "rotational" if rotational else "translational"
        raise ParameterError(
            f"{name} is a {value.motion} impedance box but axis {axis!r} is {wanted}: give "
            f"{wanted} ranges (UncertainImpedance(..., motion={wanted!r}))"
        )
    return value


SEARCHES = ("certified", "refined", "grid")
#: Relative certification gap of a margin equal to the mass cap (see robust_stability_margin).
CAP_GAP = 1e-3


def robust_stability_margin(
    twoport: TwoPort | control.LTI | FrequencyResponse | control.FrequencyResponseData | ArrayLike,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    method: Literal["exact", "mu"] = "exact",
    *,
    axis: int | str | None = None,
    nominal_stable: bool | ArrayLike | None = None,
    complexify: float = 0.0,
    tol: float = 1e-6,
    search: Literal["certified", "refined", "grid"] = "certified",
    extend: bool = True,
) -> RobustStabilityMargin:
    """Robust stability margin of a per-axis two-port against two uncertain impedances.

    Parameters
    ----------
    twoport : TwoPort, python-control 2x2 LTI, FrequencyResponse or FrequencyResponseData
        The per-axis two-port (eq. 2.3). A :class:`TwoPort` (with ``axis``) may hold a whole
        regulator grid. A transfer function is realized entry by entry. A frequency
        response (also an array of shape (..., n_omega, 2, 2) with its ``omega``) needs
        ``nominal_stable`` and gives a verdict on its grid only.
    operator, environment : UncertainImpedance
        The uncertain impedances (eqs. 2.7–2.8).
    omega : array_like, optional
        Frequency grid (rad/s), positive: where per-frequency curves are reported and the
        search starts; the seed's 200 points in [1e-2, 1e2] by default.
    method : {"exact", "mu"}
        "exact": zero exclusion on the rectangles' Möbius images (docs/robust.md). "mu": the
        mixed-μ upper bound of slycot ``ab13md`` (a lower bound on the margin) with a μ lower
        bound from a verified destabilizing Δ per frequency.
    axis : int or str
        Cartesian axis of a :class:`TwoPort` ("x", "y", "z", "rx", "ry", "rz"); required for
        a TwoPort. Rotational axes need rotational impedance boxes.
    nominal_stable : bool or array_like, optional
        Required with a frequency-response input: the caller's statement that the nominal
        loop is stable.
    complexify : float
        μ method: relative complex uncertainty added to each real parameter (the seed uses
        0.05), making the bound continuous in ω at the price of conservatism.
    tol : float
        Relative width of the margin's bracket, (upper − lower)/upper.
    search : {"certified", "refined", "grid"}
        "certified" (default, models without delay): the margin is decided over all
        frequencies in [ε, ∞) by the certified interval search (:mod:`compliant.robust.certify`),
        independent of the grid. "refined": the grid plus a zoom on its minimum. "grid": the
        grid only, as the seed does. The last two, and any frequency-response input or
        delayed model, give ``grid_limited=True`` and a :class:`GridLimitedWarning`.
    extend : bool
        Extend the grid EXTENSION_BELOW decades below and EXTENSION_ABOVE above
        (:func:`extended_grid`) for a model; ``False`` analyses the given grid only.

    Returns
    -------
    RobustStabilityMargin

    Raises
    ------
    UnstableNominalLoopError
        If the nominal loop is unstable (for a grid, if every point is).
    ParameterError
        On an unknown method or search, a bad tolerance, an impedance of the wrong kind.
    ShapeError
        On malformed arrays.
    """
    if method not in ("exact", "mu"):
        raise ParameterError(f"method must be 'exact' or 'mu', got {method!r}")
    if search not in SEARCHES:
        raise ParameterError(f"search must be one of {SEARCHES}, got {search!r}")
    if not (isinstance(tol, float | int) and np.isfinite(tol) and 0 < tol < 0.1):
        raise ParameterError(f"tol must lie in (0, 0.1), got {tol!r}")
    axis_used = axis if isinstance(twoport, TwoPort) else None
    operator = _check_impedance("operator", operator, axis_used)
    environment = _check_impedance("environment", environment, axis_used)
    fr = _frequency_response(twoport, omega)
    notes: list[str] = []
    if fr is not None:
        w = fr.omega
        if nominal_stable is None:
            raise ParameterError(
                "a frequency-response input needs nominal_stable: the margin is "
                "meaningless without a stable nominal loop"
            )
        prob = _Problem(fr.data, w, None, None, "stated", False)
        stable = np.broadcast_to(np.asarray(nominal_stable, dtype=bool), fr.batch_shape)
        notes.append(
            "a frequency response cannot be searched between or beyond its grid, nor at s = 0"
        )
    else:
        w = _grid(omega)
        if extend:
            w = extended_grid(w)
        if nominal_stable is not None:
            raise ParameterError("nominal_stable is decided from the model; do not state it")
        prob = _problem(twoport, w, axis)
        stable, _ = nominal_stability(*prob.realization, operator, environment)
    if method == "mu":
        search = "grid"
    elif search == "certified" and not prob.rational:
        search = "refined" if prob.response_at is not None else "grid"
        if prob.realization is not None:
            notes.append(
                "the loop's delay makes the model non-rational: the certified search is not "
                "applied (a Padé model would be certified instead of the loop); searched "
                "on the grid with refinement"
            )
    batch = prob.Y.shape[:-3]
    stable = np.broadcast_to(stable, batch)
    if not np.any(stable):
        raise UnstableNominalLoopError(
            "the nominal loop is unstable: no zero crossing can bound a margin "
            f"(nominal stability from {prob.stability_method})"
        )
    cap = min(operator.mass_limit, environment.mass_limit)
    cap = cap if np.isfinite(cap) else 1e6
    n_pt = int(np.prod(batch))
    tol_b = tol / 4.0  # bisection at points, inside the certification gap
    prune = method == "exact" and batch != ()
    lo, hi = _kappa_search(prob.Y, w, operator, environment, cap, tol_b, prune)
    hi_f = np.where(np.isnan(hi), np.inf, hi)
    k_idx = np.argmin(hi_f, axis=-1)
    upper = np.take_along_axis(hi_f, k_idx[..., None], axis=-1)[..., 0]
    lower = np.min(lo, axis=-1)
    w_star = w[k_idx]
    kappa0 = np.full(batch, np.inf)
    kappa_inf = np.full(batch, np.inf)
    if prob.realization is not None:
        kappa0 = _zero_frequency(prob.realization, w, operator, environment, batch)
        kappa_inf = _infinite_frequency(prob.realization, operator, environment, batch)
    ends = np.minimum(np.minimum(kappa0, kappa_inf), cap)
    certified = np.zeros(batch, dtype=bool)
    certified_lower = np.zeros(batch)
    if search == "certified":
        # Nominally stable two-ports only: an unstable one has no margin to certify.
        idx = np.flatnonzero(stable.ravel())
        A, B, C = (
            np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(n_pt, *x.shape[-2:])[idx]
            for x in prob.realization
        )
        form = ModalForm.from_realization(A, B, C, w, prob.Y.reshape(n_pt, w.size, 2, 2)[idx])

        def evaluate(owner: NDArray, points: NDArray, best: NDArray) -> tuple[NDArray, NDArray]:
            # The modal form, within its checked accuracy of the model, costs O(N) per point.
            Yq = form.at(owner, points)
            return _kappa_pairs(
                Yq, points, owner, idx.size, operator, environment, cap, tol_b, True, start=best
            )

        start = np.minimum(upper, ends).ravel()[idx]
        # A margin pinned at the mass cap is certified to CAP_GAP below it: κ(ω) can stay
        # within rounding of the cap over whole bands, where a tighter gap costs without end.
        gap = np.where(start >= cap, max(tol, CAP_GAP), tol)
        cs = certified_minimum(form, w, start, evaluate, operator, environment, gap)
        improved = np.zeros(n_pt, dtype=bool)
        improved[idx] = cs.upper < start
        new_upper = np.full(n_pt, np.inf)
        new_upper[idx] = cs.upper
        new_w = np.full(n_pt, np.nan)
        new_w[idx] = cs.frequency
        improved = improved.reshape(batch)
        upper = np.where(improved, new_upper.reshape(batch), upper)
        w_star = np.where(improved, new_w.reshape(batch), w_star)
        flat_cert = np.zeros(n_pt, dtype=bool)
        flat_cert[idx] = cs.certified
        certified = flat_cert.reshape(batch)
        flat_lower = np.zeros(n_pt)
        flat_lower[idx] = cs.lower
        certified_lower = flat_lower.reshape(batch)
    elif search == "refined" and prob.response_at is not None:
        k_ref, k_ref_low, w_ref, _ = _refine(prob, w, hi, operator, environment, cap, tol_b)
        found = k_ref < upper
        upper = np.where(found, k_ref, upper)
        lower = np.where(found, np.minimum(lower, k_ref_low), lower)
        w_star = np.where(found, w_ref, w_star)
    capped, w_crit = _limit(upper, w_star, kappa0, kappa_inf, cap)
    upper = np.minimum(upper, ends)
    lower = np.where(certified, certified_lower, np.minimum(lower, ends))
    # Destabilizing parameters at (ω*, κ = upper), from the model's own response there.
    wc = np.where(np.isfinite(w_crit) & (w_crit > 0), w_crit, float(w[0]))
    if prob.response_at is not None:
        Yc = prob.response_at(np.reshape(wc, (*batch, 1))).reshape(*batch, 2, 2)
    else:
        Yc = np.take_along_axis(prob.Y, k_idx[..., None, None, None], axis=-3)[..., 0, :, :]
    det = Yc[..., 0, 0] * Yc[..., 1, 1] - Yc[..., 0, 1] * Yc[..., 1, 0]
    (co, ao, bo), (ce, ae, be) = operator.rectangle(wc.ravel()), environment.rectangle(wc.ravel())
    shape = np.shape(wc)
    rect = [x.reshape(shape) for x in (co, ao, bo, ce, ae, be)]
    witness, zo, ze = zero_witness(
        Yc[..., 0, 0],
        Yc[..., 1, 1],
        det,
        *_sides(rect[0], rect[1], rect[2], upper),
        *_sides(rect[3], rect[4], rect[5], upper),
    )
    params = {}
    for port, z, imp in (("o", zo, operator), ("e", ze, environment)):
        for name, value in _parameters(z, wc, imp).items():
            params[f"{name}_{port}"] = np.where(capped == "", value, np.nan)
    per_frequency = hi
    mu_up = mu_low = None
    margin = upper
    if method == "mu":
        mu = _mu_method(prob, w, stable, operator, environment, complexify)
        lower = np.minimum(mu["lower"], ends)
        upper = np.minimum(mu["upper"], ends)
        margin = lower
        capped, w_crit = _limit(mu["upper"], mu["frequency"], kappa0, kappa_inf, cap)
        for name in PARAMETER_NAMES:
            params[name] = np.where(capped == "", mu["destabilizing"][name], np.nan)
        witness = np.ones(batch, dtype=bool)
        mu_up, mu_low = mu["mu_upper"], mu["mu_lower"]
        per_frequency = 1.0 / np.where(mu_up > 0, mu_up, np.nan)
        notes.append(
            "μ bounds on the grid with their peaks refined between grid points; the lower "
            "bound assumes each refined peak unimodal between its grid neighbours"
        )
    grid_limited = search != "certified"
    band = (float(w[0]), float(w[-1]) if grid_limited else np.inf)
    if grid_limited:
        warnings.warn(
            f"the margin was searched on {w.size} frequencies in [{w[0]:.3g}, {w[-1]:.3g}] "
            "rad/s only: a critical frequency between or beyond them can be missed, so the "
            "margin may be optimistic",
            GridLimitedWarning,
            stacklevel=2,
        )
    elif not np.all(certified | ~stable):
        notes.append(
            "the certified search did not close at some points (floating-point resolution "
            "reached): their lower bound is the grid's"
        )
    unstable = ~stable
    margin = np.where(unstable, 0.0, margin)
    lower = np.where(unstable, 0.0, lower)
    upper = np.where(unstable, 0.0, upper)
    ordered = {name: _scalar(params[name]) for name in PARAMETER_NAMES}
    return RobustStabilityMargin(
        method=method,
        margin=_scalar(margin),
        lower=_scalar(lower),
        upper=_scalar(upper),
        critical_frequency=_scalar(np.where(unstable, np.nan, w_crit)),
        destabilizing=ordered,
        omega=w,
        per_frequency=per_frequency,
        mu_upper=mu_up,
        mu_lower=mu_low,
        nominal_stable=_scalar(stable),
        nominal_stability_method=prob.stability_method,
        capped_by=_scalar(np.where(unstable, "unstable nominal", capped)),
        grid_limited=grid_limited,
        certified=_scalar(certified),
        band=band,
        notes=tuple(notes)
        + (
            ()
            if witness.all() or np.all(capped != "")
            else ("no destabilizing witness found at some points",)
        ),
    )


def complementary_stability(
    twoport: TwoPort | control.LTI,
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    omega: ArrayLike | None = None,
    *,
    axis: int | str | None = None,
    extend: bool = True,
) -> bool | NDArray:
    """Whether the margin is ≥ 1 (eq. 2.11), decided over all frequencies.

    Stable nominal loop, no zero of det(I + Y Z) on the unscaled boxes at any frequency in
    [ε, ∞) — the grid's points tested exactly, the rest excluded by the certified interval
    search at κ = 1 — no real pole through s = 0, none through ∞, and no mass reaching zero
    inside the boxes. Points the search cannot close (a margin of exactly 1 to floating-point
    resolution) are decided by the exact margin.

    Parameters
    ----------
    twoport : TwoPort or python-control 2x2 LTI (without delay)
    operator, environment : UncertainImpedance
    omega : array_like, optional
        Frequencies where the search starts (rad/s); the seed's grid by default.
    axis : int or str
        Cartesian axis of a :class:`TwoPort`; required for a TwoPort.
    extend : bool
        Start from the extended grid, as :func:`robust_stability_margin` does.
    """
    axis_used = axis if isinstance(twoport, TwoPort) else None
    operator = _check_impedance("operator", operator, axis_used)
    environment = _check_impedance("environment", environment, axis_used)
    w = _grid(omega)
    w = extended_grid(w) if extend else w
    prob = _problem(twoport, w, axis)
    if not prob.rational:
        raise UnsupportedModelError(
            "complementary_stability needs a rational model (no delay); use "
            "robust_stability_margin, which states what it could check"
        )
    stable, _ = nominal_stability(*prob.realization, operator, environment)
    batch = prob.Y.shape[:-3]
    n = int(np.prod(batch))
    wi = np.tile(np.arange(w.size), n)
    ro, re = operator.rectangle(w), environment.rectangle(w)
    zero = _decide(
        prob.Y.reshape(-1, 2, 2),
        tuple(r[wi] for r in ro),
        tuple(r[wi] for r in re),
        np.ones(wi.size),
    ).reshape(*batch, w.size)
    kappa0 = _zero_frequency(prob.realization, w, operator, environment, batch)
    kappa_inf = _infinite_frequency(prob.realization, operator, environment, batch)
    cap = min(operator.mass_limit, environment.mass_limit)
    out = np.broadcast_to(stable, batch) & ~zero.any(axis=-1)
    out &= (kappa0 >= 1.0) & (kappa_inf >= 1.0) & (cap >= 1.0)
    todo = np.flatnonzero(out.ravel())
    if todo.size:
        A, B, C = (np.broadcast_to(x, (*batch, *x.shape[-2:])) for x in prob.realization)
        flat = [x.reshape(n, *x.shape[-2:])[todo] for x in (A, B, C)]
        form = ModalForm.from_realization(*flat, w, prob.Y.reshape(n, w.size, 2, 2)[todo])

        def evaluate(owner: NDArray, points: NDArray, best: NDArray) -> tuple[NDArray, NDArray]:
            Yq = form.at(owner, points)
            z = _decide(
                Yq, operator.rectangle(points), environment.rectangle(points), np.ones(points.size)
            )
            return np.zeros(points.size), np.where(z, 1.0 - 1e-3, np.inf)

        tol = 1e-9
        cs = certified_minimum(
            form,
            w,
            np.full(todo.size, 1.0 / (1.0 - tol)),
            evaluate,
            operator,
            environment,
            tol,
            stop_below=1.0,
            widen=False,
        )
        # A two-port the search cannot close (margin within rounding of 1) counts as not
        # complementary stable: the verdict never errs on the optimistic side.
        verdict = cs.certified & (cs.upper >= 1.0)
        flat_out = out.ravel().copy()
        flat_out[todo] = verdict
        out = flat_out.reshape(batch)
    return _scalar(out)
