"""Nominal stability of a two-port coupled to its nominal impedances, and the loop about s = 0.

Seed 000, eq. 2.11: the closed-loop poles with the fixed modes removed, and the Laurent
expansion of f = det(I + Y Z) at s = 0 that counts them, bounds the low band and gives the
margin's s = 0 limit (``docs/robust.md``, "Nominal stability", "Integrating regulators")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import det2
from compliant.errors import (
    ShapeError,
    SingularMatrixError,
)
from compliant.twoport.model import LAURENT_RTOL, ZeroExpansion
from compliant.uncertainty import (
    UncertainImpedance,
)

__all__ = ["Multilinear", "ZeroEnd", "nominal_loop", "nominal_stability"]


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
    needs I + diag(m) C B invertible. A may be singular: a regulator that integrates force
    into velocity (PI, a lead/lag with pole 0) puts eigenvalues of A at s = 0. The
    realization's characteristic polynomial is s^{n_k} det(sI − A) f(s) / det(I + diag(m) C B)
    with f = det(I + Y Z), and f has a pole of order P at s = 0 for generic impedances
    (its Laurent series, docs/robust.md, "Integrating regulators"), so n_k + n_0 − P of its
    eigenvalues at s = 0 (n_0 those of A) are fixed modes: a conserved combination of the
    port positions and the two-port's states, or an integrator combination that no port
    velocity sees. They are not closed-loop poles of det(I + Y Z) (seed 000, eqs. 2.3, 2.11)
    and are removed.

    Parameters
    ----------
    A, B, C : array_like, shapes (..., N, N), (..., N, 2), (..., 2, N)
        Two-port realization (strictly proper; A may have eigenvalues at s = 0).
    operator, environment : UncertainImpedance

    Returns
    -------
    stable : ndarray of bool, shape (...)
        All closed-loop poles in the open left half-plane, and no root of f's numerator at
        s = 0 (the leading coefficient of f at s = 0 non-zero).
    poles : ndarray, shape (..., N + n_k)
        Closed-loop poles, the fixed modes at s = 0 set to NaN.

    Raises
    ------
    SingularMatrixError
        If I + diag(m) C B is singular (the coupled loop is not well posed).
    ShapeError
        If the eigenvalues to remove are not at s = 0 (the fixed modes could not be told
        apart from the closed-loop poles).
    UnsupportedModelError
        If a non-zero pole of A is too close to s = 0 to separate (:class:`ZeroExpansion`).
    """
    stable, poles, _ = nominal_loop(
        tuple(np.asarray(x, dtype=float) for x in (A, B, C)), operator, environment
    )
    return stable, poles


def nominal_loop(
    realization: tuple[NDArray, NDArray, NDArray],
    operator: UncertainImpedance,
    environment: UncertainImpedance,
    expansion: ZeroExpansion | None = None,
) -> tuple[NDArray, NDArray, ZeroEnd]:
    """:func:`nominal_stability` and the loop's expansion at s = 0 it is decided with.

    ``expansion``: the two-ports sampled about s = 0 (flat batch), when known cheaper than
    from the realization (a regulator grid on one robot, :meth:`ZeroExpansion.from_factors`).
    """
    A, B, C = realization
    batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], C.shape[:-2])
    (mo, co, ko), (me, ce, ke) = operator.nominal, environment.nominal
    m, c, k = np.array([mo, me]), np.array([co, ce]), np.array([ko, ke])
    springs = np.flatnonzero(k != 0)
    CB = C @ B
    G = np.eye(2) + m[:, None] * CB
    if np.any(np.linalg.cond(G) > 1e12):
        raise SingularMatrixError("I + diag(m) C B is singular: the coupled loop is not well posed")
    Ux = -np.linalg.solve(G, m[:, None] * (C @ A) + c[:, None] * C)
    Uxi = -np.linalg.solve(
        G, np.broadcast_to(np.diag(k)[:, springs], (*G.shape[:-2], 2, springs.size))
    )
    N, nk = A.shape[-1], springs.size
    Acl = np.zeros((*batch, N + nk, N + nk))
    Acl[..., :N, :N] = A + B @ Ux
    Acl[..., :N, N:] = B @ Uxi
    Acl[..., N:, :N] = C[..., springs, :]
    poles = np.linalg.eigvals(Acl)
    if expansion is None:
        end = ZeroEnd.from_realization(realization, operator, environment, batch)
    else:
        end = ZeroEnd.from_expansion(expansion, operator, environment, batch)
    structural = nk + end.n_zero - end.order
    order = np.argsort(np.abs(poles), axis=-1)
    poles = np.take_along_axis(poles, order, axis=-1)
    drop = np.arange(N + nk) < structural[..., None]
    scale = np.maximum(1.0, np.abs(poles).max(axis=-1, keepdims=True))
    if np.any(structural < 0) or np.any(drop & (np.abs(poles) > 1e-6 * scale)):
        raise ShapeError(
            "could not identify the fixed modes at s = 0 (port positions, hidden integrators): "
            "the eigenvalues to remove are not at s = 0"
        )
    poles = np.where(drop, np.nan, poles)
    marginal = end.leading.vanishes(_vector(operator)[0], _vector(environment)[0])
    stable = np.all(np.where(drop, -1.0, poles.real) < 0, axis=-1) & ~marginal
    return stable, poles, end


@dataclass(frozen=True)
class Multilinear:
    """F(z_o, z_e) = constant + linear_o·z_o + linear_e·z_e + z_oᵀ bilinear z_e.

    z = (k, c, m) per port, the coefficients of s⁻¹, s⁰, s¹ in Z(s) = m s + c + k/s; arrays
    have a batch shape (...) before the parameter axes.
    """

    constant: NDArray  # (...,)
    linear_o: NDArray  # (..., 3)
    linear_e: NDArray  # (..., 3)
    bilinear: NDArray  # (..., 3, 3)

    def __call__(self, z_o: NDArray, z_e: NDArray) -> NDArray:
        return (
            self.constant
            + self.linear_o @ z_o
            + self.linear_e @ z_e
            + np.einsum("a,...ab,b->...", z_o, self.bilinear, z_e)
        )

    def term(self, j: int) -> Multilinear:
        """The j-th form of a stack of forms (the axis before the parameter axes)."""
        return Multilinear(
            self.constant[..., j],
            self.linear_o[..., j, :],
            self.linear_e[..., j, :],
            self.bilinear[..., j, :, :],
        )

    def at_vertices(self, v_o: NDArray, v_e: NDArray) -> NDArray:
        """F at every pair of points v_o[..., i, :], v_e[..., j, :]; shape (..., I, J)."""
        return (
            self.constant[..., None, None]
            + np.einsum("...ia,...a->...i", v_o, self.linear_o)[..., :, None]
            + np.einsum("...ja,...a->...j", v_e, self.linear_e)[..., None, :]
            + np.einsum("...ia,...ab,...jb->...ij", v_o, self.bilinear, v_e)
        )

    def size(self, z_o: NDArray, z_e: NDArray) -> NDArray:
        """The sum of the moduli of F's terms at (z_o, z_e): the scale of its rounding."""
        return (
            np.abs(self.constant)
            + np.abs(self.linear_o) @ np.abs(z_o)
            + np.abs(self.linear_e) @ np.abs(z_e)
            + np.einsum("a,...ab,b->...", np.abs(z_o), np.abs(self.bilinear), np.abs(z_e))
        )

    def vanishes(self, z_o: NDArray, z_e: NDArray) -> NDArray:
        """F = 0 to rounding (LAURENT_RTOL of the size of its terms)."""
        return np.abs(self(z_o, z_e)) <= LAURENT_RTOL * self.size(z_o, z_e)

    def first_zero(self, operator: UncertainImpedance, environment: UncertainImpedance) -> NDArray:
        """Smallest κ > 0 with F = 0 somewhere on the κ-boxes (∞ if none).

        F is affine in each of the six parameters, so its range over a box is spanned by the
        box's vertices, and along each vertex ray z = z_n + κ σ∘z_d (σ ∈ {±1}³ per port) it is
        quadratic in κ: the first κ at which the range reaches 0 is the smallest positive
        root over the 64 rays.
        """
        (zo, do), (ze, de) = _vector(operator), _vector(environment)
        f0 = self(zo, ze)
        Do, De = _SIGNS * do, _SIGNS * de  # (8, 3)
        Q = self.bilinear
        side_o = (self.linear_o + np.einsum("...ab,b->...a", Q, ze)) @ Do.T  # (..., 8)
        side_e = (self.linear_e + np.einsum("a,...ab->...b", zo, Q)) @ De.T
        a1 = side_o[..., :, None] + side_e[..., None, :]
        a2 = np.einsum("ia,...ab,jb->...ij", Do, Q, De)
        roots = _positive_roots(a2, a1, np.broadcast_to(f0[..., None, None], a1.shape))
        return np.minimum(*roots).min(axis=(-2, -1))


#: Taylor terms J of s^P f at s = 0 used explicitly by :meth:`ZeroEnd.band`.
ZERO_END_TERMS = 24
#: Decades below the expansion's radius where :meth:`ZeroEnd.band` starts (below: ω_L = 0).
BAND_DECADES = 12
#: Bisection steps in log ω for the band of :meth:`ZeroEnd.band` (12 decades / 2¹⁶: ω_L to
#: 0.05 %).
BAND_BISECTIONS = 16
#: Safety factor on the maxima of G_μ sampled on the circle (:attr:`ZeroEnd.bound`): the
#: samples resolve G_μ to 2^{−M}, and its maximum between them to a few per cent.
SAMPLING_SAFETY = 2.0
#: The eight sign patterns σ ∈ {±1}³ of a port's vertices.
_SIGNS = np.array([[a, b, c] for a in (-1.0, 1.0) for b in (-1.0, 1.0) for c in (-1.0, 1.0)])


def _vector(imp: UncertainImpedance) -> tuple[NDArray, NDArray]:
    """Nominal and deviation of z = (k, c, m), the Laurent coefficients of Z at s = 0."""
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    return np.array([kn, cn, mn]), np.array([kd, cd, md])


@dataclass(frozen=True)
class ZeroEnd:
    """f = det(I + Y Z) about s = 0 for a batch of two-ports (docs/robust.md, "ω → 0").

    With the Laurent series Y_oo = Σ y^o_j s^j, Y_ee = Σ y^e_j s^j, det Y = Σ D_j s^j
    (:class:`ZeroExpansion`; Y may have a pole at s = 0) and Z = k/s + c + m s, the
    coefficient of s^ℓ in f = 1 + Y_oo Z_o + Y_ee Z_e + det(Y) Z_o Z_e is

        f_ℓ = [ℓ = 0] + Σ_u y^o_{ℓ−u} z^o_u + Σ_u y^e_{ℓ−u} z^e_u + Σ_{u,v} D_{ℓ−u−v} z^o_u z^e_v,

    u, v ∈ {−1, 0, 1} indexing z = (k, c, m): multilinear in the six parameters, and a form
    vanishes identically only if every one of its coefficients does. P = −ℓ* for the lowest
    ℓ* whose form has a non-zero coefficient on parameters that are not identically 0 on the
    boxes (a spring or damper range (0, 0) is absent). Then s^P f = Σ_{j≥0} F_j(θ) s^j with
    F_j = f_{ℓ*+j}: f's numerator has a root at s = 0 exactly where F_0(θ) = 0.

    Attributes
    ----------
    n_zero : ndarray of int, shape batch
        Eigenvalues of A at s = 0.
    order : ndarray of int, shape batch
        P.
    forms : Multilinear
        F_0 … F_J (batch shape (*batch, J + 1)); F_0 is the leading coefficient.
    radius : ndarray, shape batch
        r, the circle of the expansion (rad/s).
    bound : ndarray, shape (*batch, 16)
        M_μ ≥ max_{|s| = r} |G_μ(s)| for the monomials μ = 1, z^o_u, z^e_v, z^o_u z^e_v (u and
        v fastest last) of s^P f = Σ_μ μ(θ) G_μ(s): the sampled maxima (of the rounding
        scales, ≥ the functions) times :data:`SAMPLING_SAFETY`.
    """

    n_zero: NDArray
    order: NDArray
    forms: Multilinear
    radius: NDArray
    bound: NDArray

    @classmethod
    def from_realization(
        cls,
        realization: tuple[NDArray, NDArray, NDArray],
        operator: UncertainImpedance,
        environment: UncertainImpedance,
        batch: tuple[int, ...],
    ) -> ZeroEnd:
        """Expand the two-ports (A, B, C), broadcast to ``batch``, about s = 0."""
        flat = [
            np.broadcast_to(x, (*batch, *x.shape[-2:])).reshape(-1, *x.shape[-2:])
            for x in realization
        ]
        return cls.from_expansion(
            ZeroExpansion.from_realization(*flat), operator, environment, batch
        )

    @classmethod
    def from_expansion(
        cls,
        ex: ZeroExpansion,
        operator: UncertainImpedance,
        environment: UncertainImpedance,
        batch: tuple[int, ...],
    ) -> ZeroEnd:
        """The loop about s = 0 from the two-ports' samples on their circles (flat batch)."""
        Y = ex.Y
        det = det2(Y)
        det_scale = np.abs(Y[..., 0, 0] * Y[..., 1, 1]) + np.abs(Y[..., 0, 1] * Y[..., 1, 0])
        lowest = -2 * int(ex.n_zero.max(initial=0)) - 4  # det Y has a pole of order ≤ 2 n_0
        orders = np.arange(lowest, ZERO_END_TERMS + 3)
        y_o = ex.coefficients(Y[..., 0, 0], orders)
        y_e = ex.coefficients(Y[..., 1, 1], orders)
        d = ex.coefficients(det, orders, det_scale)
        active_o, active_e = (
            np.array([v[0] != 0 or w[0] != 0, v[1] != 0 or w[1] != 0, True], dtype=float)
            for v, w in (_vector(operator), _vector(environment))
        )
        u = np.array([-1, 0, 1])

        def forms(ells: NDArray) -> Multilinear:
            # f_ℓ for orders ℓ of shape (P, L), as (P, L, ...) arrays
            lin = ells[..., None] - u - lowest
            bil = ells[..., None, None] - u[:, None] - u[None, :] - lowest
            rows = np.arange(ells.shape[0]).reshape(-1, *(1,) * (ells.ndim - 1))
            return Multilinear(
                constant=(ells == 0).astype(float),
                linear_o=y_o[rows[..., None], lin] * active_o,
                linear_e=y_e[rows[..., None], lin] * active_e,
                bilinear=d[rows[..., None, None], bil] * (active_o[:, None] * active_e[None, :]),
            )

        P_flat = ex.n_zero.size
        candidates = forms(np.broadcast_to(np.arange(lowest + 2, 1), (P_flat, -lowest - 1)))
        present = (
            (candidates.constant != 0)
            | np.any(candidates.linear_o != 0, axis=-1)
            | np.any(candidates.linear_e != 0, axis=-1)
            | np.any(candidates.bilinear != 0, axis=(-2, -1))
        )
        first = lowest + 2 + np.argmax(present, axis=-1)  # ℓ* (ℓ = 0 is always present)
        series = forms(first[:, None] + np.arange(ZERO_END_TERMS + 1))
        order = -first
        # G_μ on the circle: s^{P+u} Y_oo, s^{P+v} Y_ee, s^{P+u+v} det Y (and s^P for μ = 1),
        # with the rounding scales (≥ the functions' moduli) so that M_μ also bounds the floors.
        power = np.abs(ex.s[:, :, None]) ** (order[:, None, None] + np.arange(-2, 3))
        pairs = np.add.outer(np.arange(3), np.arange(3))
        parts = [
            power[..., 2:3],
            power[..., 1:4] * np.abs(Y[..., 0, 0, None]),
            power[..., 1:4] * np.abs(Y[..., 1, 1, None]),
            (power[..., pairs] * det_scale[..., None, None]).reshape(*det.shape, 9),
        ]
        bound = SAMPLING_SAFETY * np.concatenate(parts, axis=-1).max(axis=1)
        J = ZERO_END_TERMS + 1
        return cls(
            n_zero=ex.n_zero.reshape(batch),
            order=order.reshape(batch),
            forms=Multilinear(
                constant=series.constant.reshape(*batch, J),
                linear_o=series.linear_o.reshape(*batch, J, 3),
                linear_e=series.linear_e.reshape(*batch, J, 3),
                bilinear=series.bilinear.reshape(*batch, J, 3, 3),
            ),
            radius=ex.radius.reshape(batch),
            bound=bound.reshape(*batch, 16),
        )

    @property
    def leading(self) -> Multilinear:
        """F_0, the leading coefficient of f at s = 0 (batch shape)."""
        return self.forms.term(0)

    def kappa(self, operator: UncertainImpedance, environment: UncertainImpedance) -> NDArray:
        """Smallest κ at which a real closed-loop pole crosses s = 0 (∞ if none).

        f's numerator has a root at s = 0 exactly where F_0(θ) = 0, and F_0 is multilinear,
        so the first κ with a zero of F_0 on the κ-boxes lies on a vertex ray
        (:meth:`Multilinear.first_zero`). This holds whether or not Y has a pole at s = 0
        (an integrating regulator): Y(jω) → ∞ only raises P.
        """
        return self.leading.first_zero(operator, environment)

    def band(
        self, kappa: ArrayLike, operator: UncertainImpedance, environment: UncertainImpedance
    ) -> NDArray:
        """ω_L such that f ≠ 0 on jω, 0 < ω ≤ ω_L, for every pair in the κ-boxes (0 if none).

        On s = jω the real part of s^P f is F_0(θ) − ω² F_2(θ) + R, with
        R = Σ_{i≥2} (−1)^i F_{2i}(θ) ω^{2i}. Each F_j = Σ_μ μ(θ) g_{μ,j} (g_{μ,j} the Taylor
        coefficients of G_μ), so with |μ| at most m_μ on the box, the coefficients known to
        j = J and Cauchy's estimate |g_{μ,j}| ≤ M_μ r^{−j} beyond (q = ω/r),

            |R| ≤ Σ_μ m_μ (Σ_{4 ≤ j ≤ J, even} |g_{μ,j}| ω^j + M_μ (q^{J+1} + ε)/(1 − q)),

        ε = LAURENT_RTOL for the coefficients' rounding floors. F_0 − ω² F_2 is multilinear
        for each ω and affine in ω², so while its values at the boxes' vertices keep one sign
        at ω = 0 and ω = ω_L, min over the box and over [0, ω_L] of |F_0 − ω² F_2| is the
        smallest of |F_0| and |F_0 − ω_L² F_2| at the vertices; no zero exists while that
        exceeds the bound of |R| at ω_L. The test is monotone in ω_L (the range of
        F_0 − ω² F_2 over [0, ω_L] only widens and the bound of |R| only grows with it), so
        ω_L, the largest such frequency below r, is found by bisection in log ω from
        r·10^−BAND_DECADES (0 where even that fails).

        Parameters
        ----------
        kappa : array_like, broadcastable to the batch shape
            Box scale.
        """
        k = np.asarray(kappa, dtype=float)[..., None, None]
        (zo, do), (ze, de) = _vector(operator), _vector(environment)
        # At κ = 0 every vertex is the nominal point: one stands for the eight.
        signs = _SIGNS[:1] if not np.any(k) else _SIGNS
        vo, ve = zo + k * signs * do, ze + k * signs * de  # (..., 8 or 1, 3)
        F0 = self.forms.term(0).at_vertices(vo, ve)
        F2 = self.forms.term(2).at_vertices(vo, ve)
        mo, me = np.abs(zo) + k[..., 0] * do, np.abs(ze) + k[..., 0] * de  # (..., 3)
        m = np.concatenate(
            [
                np.ones((*mo.shape[:-1], 1)),
                mo,
                me,
                (mo[..., :, None] * me[..., None, :]).reshape(*mo.shape[:-1], 9),
            ],
            axis=-1,
        )
        f = self.forms
        coeff = np.concatenate(  # |g_{μ,j}|, shape (..., J + 1, 16)
            [
                np.abs(f.constant)[..., None],
                np.abs(f.linear_o),
                np.abs(f.linear_e),
                np.abs(f.bilinear).reshape(*f.bilinear.shape[:-2], 9),
            ],
            axis=-1,
        )
        weights = np.einsum("...jm,...m->...j", coeff, np.broadcast_to(m, (*coeff.shape[:-2], 16)))
        high = np.arange(weights.shape[-1])
        weights = np.where((high >= 4) & (high % 2 == 0), weights, 0.0)
        cauchy = np.sum(self.bound * m, axis=-1)
        r = self.radius
        J = weights.shape[-1] - 1

        def holds(w: NDArray) -> NDArray:
            q = w / r
            tail = np.sum(weights * w[..., None] ** high, axis=-1)
            tail = tail + cauchy * (q ** (J + 1) + LAURENT_RTOL) / (1.0 - q)
            at_w = F0 - (w**2)[..., None, None] * F2
            lows, highs = np.minimum(F0, at_w), np.maximum(F0, at_w)
            one_sign = (lows.min(axis=(-2, -1)) > 0) | (highs.max(axis=(-2, -1)) < 0)
            least = np.minimum(np.abs(F0), np.abs(at_w)).min(axis=(-2, -1))
            return one_sign & (least > tail)

        hi = np.log(np.broadcast_to(r, np.shape(F0)[:-2]).astype(float))
        lo = hi - BAND_DECADES * np.log(10.0)
        cleared = holds(np.exp(lo))
        for _ in range(BAND_BISECTIONS):
            mid = 0.5 * (lo + hi)
            ok = holds(np.exp(mid))
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        return np.where(cleared, np.exp(lo), 0.0)


# -- sources ---------------------------------------------------------------------------------


def _positive_roots(a2: NDArray, a1: NDArray, a0: NDArray) -> list[NDArray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = a1**2 - 4 * a2 * a0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quad = np.abs(a2) > 0
        r1 = np.where(quad, (-a1 - sq) / (2 * a2), -a0 / a1)
        r2 = np.where(quad, (-a1 + sq) / (2 * a2), np.nan)
    return [np.where(np.isfinite(r) & (r > 0), r, np.inf) for r in (r1, r2)]
