"""Structured singular value bounds of M_x(jω), independent of the exact zero test.

Seed 000, §2.4, eqs. 2.9–2.11 and app. 2.9.2. For the six real scalar uncertainties
Δ_x = diag(δ_mo, δ_co, δ_ko, δ_me, δ_ce, δ_ke) ∈ Γ (2.9–2.10), robust stability for
‖Δ_x‖_∞ < κ holds iff sup_ω μ_Γ(M_x(jω)) ≤ 1/κ (2.11), with M_x built by
:func:`compliant.uncertainty.lft_matrix`. This module bounds μ_Γ from both sides:

- :func:`mu_upper_bound`: the mixed-μ upper bound of slycot ``ab13md`` (D, G scalings), with
  a small complexification of each real parameter;
- :func:`mu_lower_bound`: a lower bound from an explicit, verified destabilizing real Δ,
  found by a ray sweep on the rank-2 structure of M_x (closed form along each ray);
- :func:`mu_peak_search`: both bounds over a frequency band, with the peaks of the bounds
  located between grid points by successive zoom.

Nothing here uses the exact zero-exclusion solver (:mod:`compliant.robust.exact`), so its
margins can be checked against these bounds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import slycot
from numpy.typing import ArrayLike, NDArray

from compliant.errors import NonFiniteError, ParameterError, ShapeError
from compliant.uncertainty import PARAMETER_NAMES, UncertainImpedance

__all__ = [
    "MU_REGULARIZATION",
    "VERIFY_TOL",
    "MuLowerBound",
    "MuPeakSearch",
    "destabilizing_parameters",
    "mu_lower_bound",
    "mu_peak_search",
    "mu_upper_bound",
]

#: Smallest complex part α added to each real parameter for ``ab13md`` (see mu_upper_bound).
MU_REGULARIZATION = 1e-3
#: Default verification tolerance: |det(I − Δ M)| ≤ VERIFY_TOL · (1 + σ₁(ΔM))(1 + σ₂(ΔM)).
VERIFY_TOL = 1e-8

# Relative size of the phantom generator that gives a degenerate value set (a segment or a
# point: a parameter with zero deviation) a nonzero width; it is dropped from the returned Δ,
# whose verification then measures its effect.
_PHANTOM = 1e-9


def _as_stack(M: ArrayLike, n: int | None = None) -> NDArray:
    M = np.asarray(M, dtype=complex)
    if M.ndim < 2 or M.shape[-1] != M.shape[-2] or (n is not None and M.shape[-1] != n):
        size = f"{n}x{n}" if n is not None else "square"
        raise ShapeError(f"M must have shape (..., {size}), got {M.shape}")
    if not np.all(np.isfinite(M)):
        raise NonFiniteError("M contains NaN or infinite entries")
    return M


def mu_upper_bound(M: ArrayLike, complexify: float = 0.0) -> NDArray:
    """Mixed-μ upper bound for n real scalar blocks (slycot ``ab13md``), per matrix.

    Each real δ_i becomes δ_i + α δ_i^c with δ_i^c complex, |δ_i^c| ≤ 1 and
    α = max(complexify, MU_REGULARIZATION) (MATLAB's ``complexify``). This is
    M̃ = [[M, M], [αM, αM]] with n real and n complex 1×1 blocks, since
    det(I − diag(Δ_r, Δ_c) M̃) = det(I − (Δ_r + αΔ_c) M). The set only grows, so
    μ_upper(M̃) bounds the real μ_Γ(M) of seed 000 eqs. 2.9–2.11 from above. The floor of
    10⁻³ is there because ab13md's purely real iteration stalls on the rank-2 matrices M_x
    (13–16 s for one frequency of the KUKA z-axis two-port, against ~10 ms).

    Parameters
    ----------
    M : array_like, shape (..., n, n), complex
        Matrices M_x(jω), e.g. from :func:`compliant.uncertainty.lft_matrix` (n = 6).
    complexify : float
        Relative complex uncertainty α ≥ 0 added to every real parameter (the seed uses
        0.05); values below MU_REGULARIZATION are raised to it.

    Returns
    -------
    ndarray, shape (...)
        Upper bound of μ_Γ(M) per matrix (dimensionless, 1/κ with κ a box scale).

    Raises
    ------
    ShapeError, NonFiniteError
        On a malformed or non-finite M.
    ParameterError
        On a negative or non-finite ``complexify``.
    """
    if not (np.isfinite(complexify) and complexify >= 0):
        raise ParameterError(f"complexify must be finite and >= 0, got {complexify}")
    M = _as_stack(M)
    n = M.shape[-1]
    alpha = max(float(complexify), MU_REGULARIZATION)
    flat = M.reshape(-1, n, n)
    top = np.concatenate([flat, flat], axis=-1)
    big = np.concatenate([top, alpha * top], axis=-2)
    itype = np.array([1] * n + [2] * n)
    nblock = np.ones(2 * n, dtype=int)
    out = np.empty(flat.shape[0])
    for i, Z in enumerate(big):
        out[i] = slycot.ab13md(np.asfortranarray(Z), nblock, itype)[0]
    return out.reshape(M.shape[:-2])


def _complex_upper_bound(M: NDArray) -> NDArray:
    """ab13md upper bound with the six δ_i complex (a superset of Γ), per matrix (..., 6, 6).

    Cheap (a few ms, no real-block iteration) and an upper bound of μ_Γ(M) as well, since
    Γ lies inside the complex set.
    """
    flat = M.reshape(-1, M.shape[-2], M.shape[-1])
    n = flat.shape[-1]
    itype = np.full(n, 2)
    nblock = np.ones(n, dtype=int)
    out = np.empty(flat.shape[0])
    for i, Z in enumerate(flat):
        out[i] = slycot.ab13md(np.asfortranarray(Z), nblock, itype)[0]
    return out.reshape(M.shape[:-2])


# --------------------------------------------------------------------------------------
# Lower bound: verified destabilizing real Δ from the rank-2 structure of M_x
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Zonogon:
    """Unit value set {Σ_j δ_j w_j : |δ_j| ≤ 1} ⊂ ℂ of one port, as a convex polygon."""

    w: NDArray  # (3,) complex generators of the port's real parameters
    vertices: NDArray  # (V,) counterclockwise
    normals: NDArray  # (V,) unit outward normal of edge v_k → v_{k+1}
    support: NDArray  # (V,) h_k = ⟨n_k, v_k⟩ > 0


def _zonogon(w: NDArray) -> _Zonogon:
    scale = float(np.sum(np.abs(w)))
    gens = [g for g in w if abs(g) > 1e-14 * scale] if scale > 0 else []
    # Fold into the half-plane arg ∈ [0, π) and merge parallel generators.
    folded = []
    for g in gens:
        g = -g if (g.imag < 0 or (g.imag == 0 and g.real < 0)) else g
        for i, h in enumerate(folded):
            if abs((np.conj(h) * g).imag) <= 1e-9 * abs(h) * abs(g):
                folded[i] = h + g * np.sign((np.conj(h) * g).real)
                break
        else:
            folded.append(complex(g))
    if not folded:  # every deviation zero: the point {0}, given a unit phantom square
        folded = [1.0 + 0j, 1j]
    elif len(folded) == 1:  # a segment: a thin phantom width perpendicular to it
        folded.append(1j * folded[0] * _PHANTOM)
    # Angles in [0, π) after the merge (a merged generator can fall just below the axis).
    folded = [-g if (np.angle(g) < -1e-12 or np.angle(g) > np.pi - 1e-12) else g for g in folded]
    folded.sort(key=lambda g: min(max(np.angle(g), 0.0), np.pi))
    g = np.array(folded)
    steps = np.concatenate([2 * g, -2 * g])
    vertices = -np.sum(g) + np.concatenate([[0.0], np.cumsum(steps)[:-1]])
    edges = steps / np.abs(steps)
    normals = -1j * edges
    support = np.real(np.conj(normals) * vertices)
    if np.any(support <= 0):  # cannot happen for a counterclockwise polygon around 0
        raise ShapeError("degenerate value set of the port parameters")
    return _Zonogon(np.asarray(w, dtype=complex), vertices, normals, support)


def _gauge_delta(zeta: complex, port: _Zonogon) -> NDArray:
    """Real δ (3,) of smallest ‖δ‖_∞ with Σ δ_j w_j = ζ (phantom part dropped)."""
    values = np.real(np.conj(port.normals) * zeta) / port.support
    k = int(np.argmax(values))
    gamma = max(float(values[k]), 0.0)
    n = port.normals[k]
    edge = 1j * n
    delta = np.zeros(3)
    proj = np.real(np.conj(n) * port.w)
    along = np.real(np.conj(edge) * port.w)
    parallel = np.abs(proj) <= 1e-8 * np.abs(port.w)
    delta[~parallel] = gamma * np.sign(proj[~parallel])
    rho = zeta - np.sum(delta * port.w)
    width = float(np.sum(np.abs(along[parallel])))
    if width > 0:
        tau = float(np.real(np.conj(edge) * rho)) / width
        delta[parallel] = tau * np.sign(along[parallel])
    return delta


def _reduce(M: NDArray) -> tuple[NDArray, NDArray]:
    """Generators w (N, 2, 3) and rows ℓ (N, 2, 2) with M = P E, P[3p + i] = w[p, i] ℓ[p]."""
    N = M.shape[0]
    norm = np.max(np.abs(M), axis=(-2, -1))
    tol = 1e-9 * np.where(norm > 0, norm, 1.0)
    spread = np.max(np.abs(M[:, :, [1, 2, 4, 5]] - M[:, :, [0, 0, 3, 3]]), axis=(-2, -1))
    if np.any(spread > tol):
        raise ShapeError(
            "M must have the LFT structure of lft_matrix (M = -W (I + Y Z_n)^-1 Y E): "
            "columns 0-2 and 3-5 must be equal"
        )
    P = M[:, :, [0, 3]]
    w = np.zeros((N, 2, 3), dtype=complex)
    ell = np.zeros((N, 2, 2), dtype=complex)
    for p in range(2):
        rows = P[:, 3 * p : 3 * p + 3, :]  # (N, 3, 2)
        big = np.argmax(np.linalg.norm(rows, axis=-1), axis=-1)
        ell[:, p] = rows[np.arange(N), big]
        size = np.sum(np.abs(ell[:, p]) ** 2, axis=-1)
        safe = np.where(size > 0, size, 1.0)
        w[:, p] = np.einsum("nik,nk->ni", rows, np.conj(ell[:, p])) / safe[:, None]
        resid = np.max(np.abs(rows - w[:, p, :, None] * ell[:, p, None, :]), axis=(-2, -1))
        if np.any(resid > tol):
            raise ShapeError(
                "M must have the LFT structure of lft_matrix: each port's rows must be "
                "multiples of one row"
            )
    return w, ell


def _real_cubic_roots(c: NDArray) -> NDArray:
    """Real roots of c3 x³ + c2 x² + c1 x + c0 (c[..., 3] … c[..., 0]); NaN where absent.

    Closed form (Cardano for one real root, the trigonometric form for three; a quadratic
    or linear equation when the leading coefficients vanish), then two Newton steps.
    """
    scale = np.max(np.abs(c), axis=-1, keepdims=True)
    c = c / np.where(scale > 0, scale, 1.0)
    c3, c2, c1, c0 = c[..., 3], c[..., 2], c[..., 1], c[..., 0]
    cubic = np.abs(c3) > 1e-10
    with np.errstate(all="ignore"):
        B, C, E = c2 / c3, c1 / c3, c0 / c3
        p = C - B**2 / 3
        q = 2 * B**3 / 27 - B * C / 3 + E
        disc = (q / 2) ** 2 + (p / 3) ** 3
        sq = np.sqrt(np.maximum(disc, 0.0))
        one = np.cbrt(-q / 2 + sq) + np.cbrt(-q / 2 - sq) - B / 3
        rad = np.sqrt(np.maximum(-p / 3, 0.0))
        phi = np.arccos(np.clip(-q / 2 / np.where(rad > 0, rad**3, 1.0), -1.0, 1.0))
        k = np.arange(3)
        three = 2 * rad[..., None] * np.cos((phi[..., None] - 2 * np.pi * k) / 3) - B[..., None] / 3
        cub = np.where(
            (disc > 0)[..., None], np.stack([one, one * np.nan, one * np.nan], axis=-1), three
        )
        # Quadratic (or linear) fallback.
        qd = c1**2 - 4 * c2 * c0
        sqq = np.sqrt(np.where(qd >= 0, qd, np.nan))
        big = -(c1 + np.where(c1 >= 0, sqq, -sqq)) / 2
        quad = np.stack(
            [
                np.where(np.abs(c2) > 1e-12, big / c2, -c0 / c1),
                np.where(np.abs(c2) > 1e-12, c0 / big, np.nan),
                np.full(c3.shape, np.nan),
            ],
            axis=-1,
        )
        x = np.where(cubic[..., None], cub, quad)
        for _ in range(2):
            f = ((c3[..., None] * x + c2[..., None]) * x + c1[..., None]) * x + c0[..., None]
            df = (3 * c3[..., None] * x + 2 * c2[..., None]) * x + c1[..., None]
            step = f / df
            x = np.where(np.abs(step) < 1e-3 * np.abs(x), x - step, x)
    return np.where(np.isfinite(x), x, np.nan)


def _ray_kappa(
    u: NDArray, p: NDArray, q: NDArray, D: NDArray, normals: NDArray, support: NDArray
) -> NDArray:
    """Smallest κ > 0 with γ_other((1 − p κ u)/(q − D κ u)) ≤ κ, per ray (∞ if none).

    u (N, R) are points on the unit boundary of the ray's port, p, q, D (N,) the reduced
    coefficients, normals, support (N, F) the facets of the other port's value set. Facet k
    holds iff the cubic c_k(κ) = κ h_k |q − Dκu|² − Re(n̄_k (1 − pκu)(q − Dκu)*) ≥ 0; the
    first feasible κ is a root of one of the cubics at which all of them are ≥ 0.
    """
    n = normals[:, None, :]
    h = support[:, None, :]
    u3 = u[..., None]
    pp, qq, DD = (x[:, None, None] for x in (p, q, D))
    Du = DD * u3
    coef = np.empty((*np.broadcast_shapes(n.shape, u3.shape), 4))
    coef[..., 3] = h * np.abs(Du) ** 2
    coef[..., 2] = (
        -2 * h * np.real(np.conj(qq) * Du)
        - np.real(np.conj(n) * pp * np.conj(DD)) * np.abs(u3) ** 2
    )
    coef[..., 1] = h * np.abs(qq) ** 2 + np.real(
        np.conj(n) * (pp * u3 * np.conj(qq) + np.conj(DD) * np.conj(u3))
    )
    coef[..., 0] = -np.real(np.conj(n) * np.conj(qq))
    roots = _real_cubic_roots(coef)  # (N, R, F, 3)
    r = roots.reshape(*roots.shape[:2], -1)  # (N, R, 3F)
    # All facets' cubics at every candidate root (Horner), against the size of their terms.
    x = r[..., None]  # (N, R, 3F, 1)
    cf = coef[:, :, None, :, :]  # (N, R, 1, F, 4)
    val = ((cf[..., 3] * x + cf[..., 2]) * x + cf[..., 1]) * x + cf[..., 0]
    ax = np.abs(x)
    size = ((np.abs(cf[..., 3]) * ax + np.abs(cf[..., 2])) * ax + np.abs(cf[..., 1])) * ax
    size = size + np.abs(cf[..., 0])
    feasible = np.all(val >= -1e-9 * size, axis=-1)
    pole = np.abs(q[:, None, None] - D[:, None, None] * r * u[..., None])
    away = pole > 1e-9 * (
        np.abs(q)[:, None, None] + np.abs(D)[:, None, None] * np.abs(r * u[..., None])
    )
    ok = feasible & away & (r > 0) & np.isfinite(r)
    return np.min(np.where(ok, r, np.inf), axis=-1)


def _boundary(vertices: NDArray, t: NDArray) -> NDArray:
    """Points at arc-length fraction t (N, R) of closed polygons vertices (N, V)."""
    closed = np.concatenate([vertices, vertices[:, :1]], axis=1)
    length = np.abs(np.diff(closed, axis=1))
    cum = np.concatenate([np.zeros((vertices.shape[0], 1)), np.cumsum(length, axis=1)], axis=1)
    cum /= cum[:, -1:]
    t = np.mod(t, 1.0)
    idx = np.sum(cum[:, None, 1:-1] <= t[..., None], axis=-1)
    rows = np.arange(vertices.shape[0])[:, None]
    seg = length[rows, idx] / np.sum(length, axis=1, keepdims=True)
    frac = np.where(seg > 0, (t - cum[rows, idx]) / np.where(seg > 0, seg, 1.0), 0.0)
    return closed[rows, idx] + frac * (closed[rows, idx + 1] - closed[rows, idx])


def _pad(items: list[NDArray], first: bool) -> NDArray:
    size = max(x.size for x in items)
    out = np.empty((len(items), size), dtype=items[0].dtype)
    for i, x in enumerate(items):
        out[i, : x.size] = x
        out[i, x.size :] = x[0] if first else x[-1]
    return out


@dataclass(frozen=True, kw_only=True)
class MuLowerBound:
    """Result of :func:`mu_lower_bound`; arrays have the batch shape of M.

    Attributes
    ----------
    mu_lower : ndarray, shape (...)
        1/‖Δ‖_∞ of the verified destabilizing Δ (0 where none was verified).
    delta : ndarray, shape (..., 6)
        The real diagonal of Δ = diag(δ_mo, δ_co, δ_ko, δ_me, δ_ce, δ_ke) with
        det(I − Δ M) = 0 (NaN where none was verified).
    residual : ndarray, shape (...)
        |det(I − Δ M)| / ((1 + σ₁(ΔM))(1 + σ₂(ΔM))) of the returned Δ (NaN where none).
    verified : ndarray of bool, shape (...)
        residual ≤ the tolerance used.
    """

    mu_lower: NDArray
    delta: NDArray
    residual: NDArray
    verified: NDArray


def mu_lower_bound(
    M: ArrayLike,
    *,
    rays: int = 128,
    starts: int = 3,
    iterations: int = 60,
    verify_tol: float = VERIFY_TOL,
) -> MuLowerBound:
    """μ lower bound of M_x(jω) from a verified destabilizing real Δ (seed 000, eqs. 2.9–2.11).

    **Reduction.** M_x = −W (I + Y Z_n)⁻¹ Y E has columns 0–2 equal and columns 3–5 equal,
    so M = P E with P = M[:, [0, 3]] (6×2) and det(I₆ − Δ M) = det(I₂ − E Δ P). Each port's
    three rows of P are multiples w_i ℓ_p of one row ℓ_p (the rows of W are), so
    E Δ P = diag(ζ_o, ζ_e) [ℓ_o; ℓ_e] with ζ_p = Σ_i δ_i w_i and

        det(I − Δ M) = f(ζ_o, ζ_e) = 1 − a ζ_o − d ζ_e + (ad − bc) ζ_o ζ_e,

    [a, b] = ℓ_o, [c, d] = ℓ_e. For real |δ_i| ≤ κ, ζ_p ranges over κ Z_p, Z_p the zonogon
    spanned by the w_i (a rectangle for M_x: c_d is real, m_d jω and k_d/(jω) imaginary), and
    the smallest ‖δ‖_∞ giving ζ_p is the gauge γ_p(ζ_p) = max_k ⟨n_k, ζ_p⟩/h_k over its facets.
    So 1/μ_Γ(M) = min {max(γ_o(ζ_o), γ_e(ζ_e)) : f = 0}.

    **Ray sweep.** Take ζ_o = κ u with u on the boundary ∂Z_o; f = 0 gives
    ζ_e = (1 − a κ u)/(d − D κ u), D = ad − bc, and every facet condition
    ⟨n_k, ζ_e⟩ ≤ κ h_k is, after multiplying by |d − D κ u|², a cubic inequality in κ. The
    smallest κ along the ray with γ_e(ζ_e) ≤ κ is therefore the smallest positive real root
    of these cubics at which all of them hold: closed form, no search in κ. The same with
    the ports swapped covers the minimizers with γ_e ≥ γ_o. κ(u) is sampled at ``rays``
    points of each boundary (uniform in arc length), the ``starts`` best local minima of
    each family are refined by ``iterations`` golden-section steps in the arc length between
    their neighbours, and the best point found gives Δ (each port's δ of smallest ‖·‖_∞,
    m and k sharing one deviation when their generators are parallel).

    **Verification.** Any candidate is destabilizing by construction; the returned Δ is
    checked on the full 6×6 matrix: |det(I − Δ M)| ≤ ``verify_tol`` ·
    (1 + σ₁(ΔM))(1 + σ₂(ΔM)), the right side bounding |det(I − ΔM)| for the rank-2 ΔM. Only
    a verified Δ gives μ_lower = 1/‖Δ‖_∞; otherwise the next-best candidates are tried, and
    μ_lower = 0 if none passes. The algorithm is deterministic. It does not prove the bound
    tight (a global minimum between sampled rays can be missed), but the bound is always
    valid: μ_Γ(M) ≥ μ_lower.

    Parameters
    ----------
    M : array_like, shape (..., 6, 6), complex
        Matrices M_x(jω) of :func:`compliant.uncertainty.lft_matrix` (columns 0–2 equal,
        3–5 equal, each port's rows rank one, to 1e-9 relative).
    rays : int
        Samples per port boundary (≥ 8).
    starts : int
        Local minima refined per family (≥ 1).
    iterations : int
        Golden-section steps per refinement (each shrinks the bracket by 0.618).
    verify_tol : float
        Relative tolerance of the determinant check.

    Returns
    -------
    MuLowerBound

    Raises
    ------
    ShapeError
        If M is not 6×6 or lacks the LFT structure.
    NonFiniteError
        On NaN or infinite entries.
    ParameterError
        On invalid ``rays``, ``starts``, ``iterations`` or ``verify_tol``.
    """
    if rays < 8 or starts < 1 or iterations < 0:
        raise ParameterError("need rays >= 8, starts >= 1 and iterations >= 0")
    if not (np.isfinite(verify_tol) and verify_tol > 0):
        raise ParameterError(f"verify_tol must be positive, got {verify_tol}")
    M = _as_stack(M, 6)
    batch = M.shape[:-2]
    flat = M.reshape(-1, 6, 6)
    N = flat.shape[0]
    mu = np.zeros(N)
    delta = np.full((N, 6), np.nan)
    residual = np.full(N, np.nan)
    verified = np.zeros(N, dtype=bool)
    if N == 0:
        return MuLowerBound(
            mu_lower=mu.reshape(batch),
            delta=delta.reshape(*batch, 6),
            residual=residual.reshape(batch),
            verified=verified.reshape(batch),
        )
    w, ell = _reduce(flat)
    ports = [[_zonogon(w[i, p]) for i in range(N)] for p in range(2)]
    a, b = ell[:, 0, 0], ell[:, 0, 1]
    c, d = ell[:, 1, 0], ell[:, 1, 1]
    D = a * d - b * c
    # family 0: ray on the operator's boundary; family 1: on the environment's.
    fam = []
    for ray_port, other, p, q in ((0, 1, a, d), (1, 0, d, a)):
        verts = _pad([z.vertices for z in ports[ray_port]], first=True)
        normals = _pad([z.normals for z in ports[other]], first=True)
        support = _pad([z.support for z in ports[other]], first=True)

        def kappa(t, verts=verts, normals=normals, support=support, p=p, q=q):
            return _ray_kappa(_boundary(verts, t), p, q, D, normals, support)

        fam.append(kappa)
    t0 = (np.arange(rays) + 0.5) / rays
    cand_t, cand_k = [], []
    golden = (np.sqrt(5.0) - 1) / 2
    for kappa in fam:
        k0 = kappa(np.broadcast_to(t0, (N, rays)))
        cand_t.append(np.broadcast_to(t0, (N, rays)))
        cand_k.append(k0)
        # Local minima on the closed boundary (circular neighbours), best `starts` of them.
        left, right = np.roll(k0, 1, axis=1), np.roll(k0, -1, axis=1)
        local = np.isfinite(k0) & (k0 <= left) & (k0 <= right)
        score = np.where(local, k0, np.inf)
        order = np.argsort(score, axis=1)[:, :starts]
        lo = t0[order] - 1.0 / rays
        hi = t0[order] + 1.0 / rays
        x1 = hi - golden * (hi - lo)
        x2 = lo + golden * (hi - lo)
        f1, f2 = kappa(x1), kappa(x2)
        seen_t, seen_k = [x1, x2], [f1, f2]
        for _ in range(iterations):
            left_better = f1 <= f2
            hi = np.where(left_better, x2, hi)
            lo = np.where(left_better, lo, x1)
            new = np.where(left_better, hi - golden * (hi - lo), lo + golden * (hi - lo))
            fn = kappa(new)
            x1, x2 = np.where(left_better, new, x2), np.where(left_better, x1, new)
            f1, f2 = np.where(left_better, fn, f2), np.where(left_better, f1, fn)
            seen_t.append(new)
            seen_k.append(fn)
        cand_t.append(np.concatenate(seen_t, axis=1))
        cand_k.append(np.concatenate(seen_k, axis=1))
    family = np.concatenate([np.full(x.shape, i // 2) for i, x in enumerate(cand_t)], axis=1)
    all_t = np.concatenate(cand_t, axis=1)
    all_k = np.concatenate(cand_k, axis=1)
    order = np.argsort(all_k, axis=1)
    for i in range(N):
        for j in order[i, :8]:
            if not np.isfinite(all_k[i, j]):
                break
            f = int(family[i, j])
            ray_port, other = (0, 1) if f == 0 else (1, 0)
            p_, q_ = (a[i], d[i]) if f == 0 else (d[i], a[i])
            u = _boundary(ports[ray_port][i].vertices[None, :], np.array([[all_t[i, j]]]))[0, 0]
            zeta = all_k[i, j] * u
            zeta_other = (1 - p_ * zeta) / (q_ - D[i] * zeta)
            dz = [None, None]
            dz[ray_port] = _gauge_delta(zeta, ports[ray_port][i])
            dz[other] = _gauge_delta(zeta_other, ports[other][i])
            dl = np.concatenate(dz)
            norm = float(np.max(np.abs(dl)))
            if norm == 0:
                continue
            X = dl[:, None] * flat[i]
            sv = np.linalg.svd(X, compute_uv=False)
            res = abs(np.linalg.det(np.eye(6) - X)) / ((1 + sv[0]) * (1 + sv[1]))
            if res <= verify_tol:
                mu[i], delta[i], residual[i], verified[i] = 1.0 / norm, dl, res, True
                break
    return MuLowerBound(
        mu_lower=mu.reshape(batch),
        delta=delta.reshape(*batch, 6),
        residual=residual.reshape(batch),
        verified=verified.reshape(batch),
    )


# --------------------------------------------------------------------------------------
# Frequency search
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class MuPeakSearch:
    """Result of :func:`mu_peak_search` for one two-port.

    Attributes
    ----------
    omega : ndarray, shape (n,)
        Every frequency evaluated (rad/s), increasing: the grid and the zoom points.
    on_grid : ndarray of bool, shape (n,)
        Whether the frequency belongs to the input grid.
    mu_upper : ndarray, shape (n,)
        Upper bound of μ_Γ(M_x(jω)): the smaller of the ab13md mixed bound and the ab13md
        complex bound, or the complex bound alone where it lies below the peak (NaN at points
        added by the lower bound's zoom, where it was not evaluated).
    mu_lower : ndarray, shape (n,)
        Verified lower bound of μ_Γ(M_x(jω)) (0 where no Δ was verified).
    delta : ndarray, shape (n, 6)
        The verified destabilizing Δ per frequency (NaN where none).
    peak_upper, peak_upper_frequency : float
        max μ_upper over the evaluated frequencies, and where (rad/s).
    peak_lower, peak_lower_frequency : float
        max μ_lower over the evaluated frequencies, and where (rad/s; NaN if none).
    peak_delta : ndarray, shape (6,)
        The verified Δ at ``peak_lower_frequency``: det(I − Δ M_x) = 0 there.
    converged : bool
        Every refined peak stopped growing (by ``rtol``) before ``max_rounds``.
    upper_evaluations : int
        Number of mixed-μ ab13md calls (:func:`mu_upper_bound`; the cheap complex bound is
        computed at every frequency of ``mu_upper`` besides).
    """

    omega: NDArray
    on_grid: NDArray
    mu_upper: NDArray
    mu_lower: NDArray
    delta: NDArray
    peak_upper: float
    peak_upper_frequency: float
    peak_lower: float
    peak_lower_frequency: float
    peak_delta: NDArray
    converged: bool
    upper_evaluations: int

    @property
    def margin_lower(self) -> float:
        """1/peak_upper: no destabilizing Δ with smaller ‖Δ‖_∞ at the evaluated frequencies."""
        return 1.0 / self.peak_upper if self.peak_upper > 0 else np.inf

    @property
    def margin_upper(self) -> float:
        """1/peak_lower: ‖Δ‖_∞ of a verified destabilizing Δ (∞ if none was found)."""
        return 1.0 / self.peak_lower if self.peak_lower > 0 else np.inf


def _local_maxima(v: NDArray, ratio: float, count: int) -> NDArray:
    """Indices of the local maxima of v (ends included) within ``ratio`` of the best."""
    if v.size == 0 or not np.any(v > 0):
        return np.zeros(0, dtype=int)
    left = np.concatenate([[-np.inf], v[:-1]])
    right = np.concatenate([v[1:], [-np.inf]])
    idx = np.flatnonzero((v >= left) & (v > right) & (v >= ratio * np.max(v)) & (v > 0))
    return idx[np.argsort(-v[idx], kind="stable")][:count]


def _peak_estimate(x: NDArray, v: NDArray, b: int) -> float:
    """Height of the peak next to the best sample b (x in log ω), by secant extrapolation.

    For a function concave around its peak, the secant through two samples on one side,
    extended towards the peak, lies above it; the peak is at most where the two sides'
    extensions meet (exact for a kink between linear pieces). Missing samples beyond the
    band's ends leave one side only.
    """
    n = x.size

    def line(i: int, j: int) -> tuple[float, float] | None:
        if min(i, j) < 0 or max(i, j) >= n or x[i] == x[j]:
            return None
        return (v[j] - v[i]) / (x[j] - x[i]), v[i]

    best = v[b]
    for side in (1, -1):
        k = b + side
        if k < 0 or k >= n:
            continue
        inner = line(b - side, b)  # through b and its other neighbour
        outer = line(k + side, k)  # through the far neighbour and the one beyond
        if inner is None and outer is None:
            est = max(v[b], v[k])
        elif outer is None:
            est = v[b] + max(inner[0] * (x[k] - x[b]), 0.0)
        elif inner is None:
            est = v[k] + max(outer[0] * (x[b] - x[k]), 0.0)
        else:
            (s1, _), (s2, _) = inner, outer
            if (s1 - s2) * side > 0:
                t = (v[k] - v[b] + s1 * x[b] - s2 * x[k]) / (s1 - s2)
                t = min(max(t, min(x[b], x[k])), max(x[b], x[k]))
                est = max(v[b] + s1 * (t - x[b]), v[k] + s2 * (t - x[k]))
            else:
                est = max(v[b], v[k])
        best = max(best, est)
    return float(best)


def _zoom(
    evaluate: Callable[[NDArray], NDArray],
    w: NDArray,
    v: NDArray,
    *,
    ratio: float,
    count: int,
    rtol: float,
    points: int,
    rounds: int,
) -> tuple[NDArray, NDArray, bool]:
    """Successive zoom on the local maxima of v(w); returns the new points and values.

    Each round places ``points`` // 2 log-spaced points on each side of a peak's best
    sample, between it and its neighbours, so the bracket (the best sample's neighbours)
    shrinks by points // 2 + 1 per round and keeps a peak that is unimodal in it. A peak
    is done after two consecutive rounds that raise it by at most ``rtol`` (relative) if
    its secant estimate (:func:`_peak_estimate`) also exceeds the best sample by at most
    ``rtol``, or when its bracket is below 1e-12 relative.
    """
    W, V = np.array(w, dtype=float), np.array(v, dtype=float)
    peaks = [float(W[i]) for i in _local_maxima(V, ratio, count)]
    side = max(points // 2, 1)
    frac = np.arange(1, side + 1) / (side + 1)
    new_w: list[NDArray] = []
    new_v: list[NDArray] = []

    def status(wb: float, flat: int) -> tuple[int, bool]:
        b = int(np.flatnonzero(W == wb)[0])
        lo, hi = W[max(b - 1, 0)], W[min(b + 1, W.size - 1)]
        est = _peak_estimate(np.log(W), V, b)
        done = (flat >= 2 and est - V[b] <= rtol * V[b]) or hi / lo - 1 <= 1e-12
        return b, done

    active = {wb: 0 for wb in peaks}  # best sample of each peak -> rounds without growth
    for _ in range(rounds):
        if not active:
            break
        batch = []
        for wb in active:
            b = int(np.flatnonzero(W == wb)[0])
            lo, hi = W[max(b - 1, 0)], W[min(b + 1, W.size - 1)]
            left = wb * (lo / wb) ** frac[::-1] if lo < wb else np.zeros(0)
            right = wb * (hi / wb) ** frac if hi > wb else np.zeros(0)
            batch.append(np.concatenate([left, right]))
        pts = np.concatenate(batch)
        vals = np.asarray(evaluate(pts), dtype=float)
        new_w.append(pts)
        new_v.append(vals)
        before = {wb: V[np.flatnonzero(W == wb)[0]] for wb in active}
        W, V = np.concatenate([W, pts]), np.concatenate([V, vals])
        order = np.argsort(W, kind="stable")
        W, V = W[order], V[order]
        moved: dict[float, int] = {}
        for wb, flat in active.items():
            b = int(np.flatnonzero(W == wb)[0])
            lo, hi = max(b - side - 1, 0), min(b + side + 2, W.size)
            j = lo + int(np.argmax(V[lo:hi]))  # best of the points just added around b
            grew = V[j] - before[wb] > rtol * before[wb]
            moved[float(W[j])] = 0 if grew else flat + 1
        active = {wb: flat for wb, flat in moved.items() if not status(wb, flat)[1]}
    converged = not active
    cat = (lambda x: np.concatenate(x)) if new_w else (lambda x: np.zeros(0))
    return cat(new_w), cat(new_v), converged


def mu_peak_search(
    lft: Callable[[NDArray], ArrayLike],
    omega: ArrayLike,
    *,
    complexify: float = 0.0,
    rtol: float = 1e-6,
    peak_ratio: float = 0.5,
    max_peaks: int = 4,
    points_per_round: int = 4,
    max_rounds: int = 40,
) -> MuPeakSearch:
    """μ bounds of M_x(jω) over a band, with their peaks located between grid points.

    The robust stability margin over the band is 1/sup_ω μ_Γ(M_x(jω)) (seed 000, eq. 2.11),
    so the margin lies in [1/sup μ_upper, 1/sup μ_lower]. The procedure:

    1. μ_upper on the grid: the cheap ab13md bound with all six δ_i complex first, then
       the mixed bound of :func:`mu_upper_bound` in decreasing order of the complex one,
       until the complex bound no longer exceeds the largest μ_upper found (those
       frequencies cannot hold the peak). μ_upper(ω) is the smaller of the bounds computed
       there; both bound μ_Γ from above, so the peak is that of the mixed bound while the
       slow mixed iteration (up to seconds per call) is skipped where it cannot matter.
    2. Every local maximum of μ_upper on the grid (ends included) whose value is at least
       ``peak_ratio`` times the largest, at most ``max_peaks`` of them (the highest), is
       refined by successive zoom: each round evaluates ``points_per_round`` frequencies,
       log-spaced on both sides of the peak's best sample between it and its neighbours,
       and moves the bracket to the neighbours of the new best, dividing the spacing by
       points_per_round/2 + 1. A peak is done when two consecutive rounds raised it by at
       most ``rtol`` (relative) and the secant estimate agrees: the secants through the
       two samples on each side, extended towards the peak, meet at most ``rtol`` above
       the best sample (a bound for a peak concave in log ω, exact for a kink, the usual
       shape of real μ). All peaks' points of a round go to ``lft`` together.
    3. :func:`mu_lower_bound` at the grid and every zoom point, then the same zoom on the
       local maxima of μ_lower (a verified Δ at any frequency bounds the margin from above,
       so the best found is kept).

    Why the top few suffice: with complexification μ_upper is continuous in ω, and a
    local maximum below ``peak_ratio`` × the best on the grid could overtake the best only
    if its true peak exceeded its grid samples by a factor 1/peak_ratio (2 by default),
    a resonance much narrower than the grid spacing; a grid too coarse for that is not
    rescued by refining more peaks. Within these assumptions (each refined peak unimodal
    between its grid neighbours, no unsampled peak higher than the refined ones),
    1/peak_upper is a lower bound of the margin over the whole band [ω_0, ω_end], as MATLAB's
    ``robstab`` reports it; 1/peak_lower is always a valid upper bound (a verified Δ).
    Neither bound uses the exact zero-exclusion solver. The zero-frequency crossing and the
    mass cap of the margin (docs/robust.md) are not part of μ and must be applied by the
    caller.

    Parameters
    ----------
    lft : callable
        ``lft(w)`` with w of shape (k,) (rad/s) returns M_x(jw) of shape (k, 6, 6), e.g.
        ``lambda w: lft_matrix(Y(w), operator, environment, w)``.
    omega : array_like, shape (n,)
        Grid of the band (rad/s), positive; sorted and made unique here.
    complexify : float
        Relative complex uncertainty of :func:`mu_upper_bound` (floor MU_REGULARIZATION).
    rtol : float
        Relative growth of a peak, estimated from the secants, below which it is done.
    peak_ratio : float
        Local maxima within this factor of the best grid value are refined, in (0, 1].
    max_peaks : int
        Most local maxima refined per bound.
    points_per_round : int
        Frequencies evaluated per peak and round (even, ≥ 2).
    max_rounds : int
        Most zoom rounds per bound; ``converged`` is False if a peak was still growing.

    Returns
    -------
    MuPeakSearch

    Raises
    ------
    ShapeError
        If ``omega`` is empty or ``lft`` returns the wrong shape.
    ParameterError
        On non-positive frequencies or invalid options.
    """
    w = np.unique(np.asarray(omega, dtype=float).ravel())
    if w.size == 0:
        raise ShapeError("omega must hold at least one frequency")
    if not (np.all(np.isfinite(w)) and w[0] > 0):
        raise ParameterError("omega must hold finite positive frequencies (rad/s)")
    if not (0 < peak_ratio <= 1 and max_peaks >= 1 and max_rounds >= 1 and rtol >= 0):
        raise ParameterError("need 0 < peak_ratio <= 1, max_peaks >= 1, max_rounds >= 1, rtol >= 0")
    if points_per_round < 2 or points_per_round % 2:
        raise ParameterError(f"points_per_round must be even and >= 2, got {points_per_round}")

    def matrices(x: NDArray) -> NDArray:
        out = np.asarray(lft(x), dtype=complex)
        if out.shape != (x.size, 6, 6):
            raise ShapeError(f"lft must return shape ({x.size}, 6, 6), got {out.shape}")
        return out

    calls = [0]
    best = [0.0]

    def upper(x: NDArray) -> NDArray:
        # Mixed bound only where the complex bound could beat the best value so far, in
        # decreasing order of the complex bound; elsewhere the complex bound stands.
        M = matrices(x)
        cheap = _complex_upper_bound(M)
        out = cheap.copy()
        for k in np.argsort(-cheap, kind="stable"):
            if cheap[k] <= best[0]:
                break
            calls[0] += 1
            out[k] = min(cheap[k], float(mu_upper_bound(M[k], complexify)))
            best[0] = max(best[0], out[k])
        return out

    options = dict(rtol=rtol, count=max_peaks, ratio=peak_ratio, points=points_per_round)
    up_grid = upper(w)
    zw, zv, conv_up = _zoom(upper, w, up_grid, rounds=max_rounds, **options)
    w_up = np.concatenate([w, zw])
    v_up = np.concatenate([up_grid, zv])
    order = np.argsort(w_up)
    w_up, v_up = w_up[order], v_up[order]

    lows: list[MuLowerBound] = []

    def lower(x: NDArray) -> NDArray:
        res = mu_lower_bound(matrices(x))
        lows.append(res)
        return res.mu_lower

    low_first = lower(w_up)
    lw, _, conv_low = _zoom(lower, w_up, low_first, rounds=max_rounds, **options)
    w_all = np.concatenate([w_up, lw])
    mu_low = np.concatenate([r.mu_lower for r in lows])
    delta = np.concatenate([r.delta for r in lows], axis=0)
    mu_up = np.concatenate([v_up, np.full(lw.size, np.nan)])
    order = np.argsort(w_all, kind="stable")
    w_all, mu_low, mu_up, delta = w_all[order], mu_low[order], mu_up[order], delta[order]
    iu = int(np.nanargmax(mu_up))
    il = int(np.argmax(mu_low))
    found = mu_low[il] > 0
    return MuPeakSearch(
        omega=w_all,
        on_grid=np.isin(w_all, w),
        mu_upper=mu_up,
        mu_lower=mu_low,
        delta=delta,
        peak_upper=float(mu_up[iu]),
        peak_upper_frequency=float(w_all[iu]),
        peak_lower=float(mu_low[il]),
        peak_lower_frequency=float(w_all[il]) if found else np.nan,
        peak_delta=delta[il] if found else np.full(6, np.nan),
        converged=bool(conv_up and conv_low),
        upper_evaluations=calls[0],
    )


def destabilizing_parameters(
    delta: ArrayLike, operator: UncertainImpedance, environment: UncertainImpedance
) -> dict[str, NDArray]:
    """Physical m, c, k of both ports for a normalized Δ (seed 000, eqs. 2.7–2.9).

    m = m_n + m_d δ_m, c = c_n + c_d δ_c, k = k_n + k_d δ_k per port.

    Parameters
    ----------
    delta : array_like, shape (..., 6)
        diag(Δ_x) in the order δ_mo, δ_co, δ_ko, δ_me, δ_ce, δ_ke (e.g.
        :attr:`MuPeakSearch.peak_delta`).
    operator, environment : UncertainImpedance
        The boxes Δ_x is normalized by.

    Returns
    -------
    dict of str to ndarray
        Keys ``PARAMETER_NAMES`` ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e"), in kg, N·s/m, N/m.
    """
    d = np.asarray(delta, dtype=float)
    if d.shape[-1:] != (6,):
        raise ShapeError(f"delta must have shape (..., 6), got {d.shape}")
    nominal = np.array([*operator.nominal, *environment.nominal])
    deviation = np.array([*operator.deviation, *environment.deviation])
    values = nominal + deviation * d
    return {name: values[..., i] for i, name in enumerate(PARAMETER_NAMES)}
