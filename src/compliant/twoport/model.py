"""Bilateral two-port of one elastic-joint robot with operator and environment ports.

Derivation (``docs/twoport.md``, seed 000, app. 2.9.1 with the corrections argued there): with the
Laplace-domain link and motor equations (2.44–2.45) and the joint controller (2.46–2.49),

    A₁ θ = A₄ q + K_P θ_d,   A₂ q = A₃ θ + τ_ext,   τ_ext = J_oᵀ F_o − J_eᵀ F_e,

A₁ = B s² + (D₁ + K_D + K_S K) s + K + K_P + K_T K, A₂ = M s² + D₁ s + K (+ ∂g/∂q),
A₃ = D₁ s + K, A₄ = (D₁ + K_S K) s + K + K_T K. The outer loop commands
θ_d = (1/s) J_w⁺ v_d with v_d = G_o F_o + G_e (−F_e) (Fig. 2.3). With P = A₂ − A₃ A₁⁻¹ A₄ and
the stacked Jacobian J = [J_o; J_e], the port velocities V = J s q give

    Y(s) = s J P⁻¹ Jᵀ + J P⁻¹ A₃ A₁⁻¹ K_P J_w⁺ [G_o I, G_e I] = Y₀(s) + N(s) [G_o I, G_e I],

affine in the regulators. Per Cartesian axis, the 2×2 two-port is Y₀ₓ + nₓ [g_o, g_e] with nₓ
one column of N: a rank-one update that is evaluated for whole parameter grids at once.
"""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import DEFAULT_OMEGA
from compliant._validation import (
    freeze_arrays,
    frequency_grid,
    nonnegative_integer,
    positive_frequencies,
)
from compliant.controllers import Regulator, as_regulator
from compliant.errors import (
    InputTypeError,
    NonFiniteError,
    NoSetPointError,
    ParameterError,
    ShapeError,
    UnstableModelError,
    UnsupportedModelError,
)
from compliant.robots.elastic_joint import ElasticJointLinearization, ElasticJointRobot

if TYPE_CHECKING:
    import control

__all__ = ["AXES", "OuterLoop", "ReducedModel", "TwoPort", "TwoPortBasis", "ZeroExpansion"]

#: Cartesian axes of a port: translations then rotations.
AXES = ("x", "y", "z", "rx", "ry", "rz")

#: An eigenvalue λ of a realization's A is a pole at s = 0 when |λ| ≤ ZERO_POLE_RTOL · max|λ|.
ZERO_POLE_RTOL = 1e-12
#: Fewest samples on the circle from which the Laurent coefficients at s = 0 are computed.
LAURENT_POINTS = 64
#: A Laurent coefficient is zero when it is below LAURENT_RTOL times its rounding scale.
LAURENT_RTOL = 1e-9
#: Complex entries solved at once on the circle (bounds the memory of the batched solves).
LAURENT_BLOCK = 4_000_000


def _zero_poles_and_radius(lam: NDArray) -> tuple[NDArray, NDArray]:
    """Eigenvalues at s = 0 and the expansion circle's radius from eigenvalue moduli (P, N).

    Raises
    ------
    UnsupportedModelError
        If a non-zero eigenvalue is within 10³ times the spread of those at s = 0.
    """
    top = lam.max(axis=-1, initial=0.0)
    at_zero = lam <= ZERO_POLE_RTOL * top[:, None]
    n_zero = at_zero.sum(axis=-1)
    rho = np.where(at_zero, np.inf, lam).min(axis=-1, initial=np.inf)
    spread = np.where(at_zero, lam, 0.0).max(axis=-1, initial=0.0)
    if np.any(rho <= 1e3 * spread):
        i = int(np.argmax(rho <= 1e3 * spread))
        raise UnsupportedModelError(
            f"a pole of modulus {rho[i]:.3g} rad/s is too close to the {n_zero[i]} poles at "
            f"s = 0 (spread {spread[i]:.3g} rad/s) to separate them"
        )
    # r: the largest power of 2 not above ρ/2, so that two-ports whose nearest poles differ
    # little (a grid of regulators on one robot) share their circle and its samples.
    radius = np.exp2(np.floor(np.log2(np.where(np.isfinite(rho), rho / 2.0, 1.0))))
    return n_zero, radius


#: Circles of H = C (sI − A)⁻¹ B kept per process (:func:`_circle_samples`).
CIRCLE_CACHE = 512
_CIRCLES: OrderedDict[tuple, NDArray] = OrderedDict()


def _circle_samples(A: NDArray, B: NDArray, C: NDArray, radii: NDArray, theta: NDArray) -> NDArray:
    """H = C (s I − A)⁻¹ B at s = r e^{iθ} for each radius r, shape (n_r, n_θ, 2, 3).

    The regulator grids of one robot ask for the same few circles (radii are powers of 2) in
    every chunk, so each circle is solved once per process (one batched solve per circle:
    the same values as in a batch of circles) and kept, the last :data:`CIRCLE_CACHE` of them.
    """
    system = (A.tobytes(), B.tobytes(), C.tobytes(), theta.tobytes())
    out = np.empty((radii.size, theta.size, *C.shape[:-1], B.shape[-1]), dtype=complex)
    N = A.shape[0]
    for i, r in enumerate(radii):
        key = (*system, float(r))
        found = _CIRCLES.get(key)
        if found is None:
            pencil = (r * np.exp(1j * theta))[:, None, None] * np.eye(N) - A
            found = C @ np.linalg.solve(pencil, np.broadcast_to(B, (theta.size, N, B.shape[-1])))
            _CIRCLES[key] = found
            if len(_CIRCLES) > CIRCLE_CACHE:
                _CIRCLES.popitem(last=False)
        else:
            _CIRCLES.move_to_end(key)
        out[i] = found
    return out


def _circle_points(n_zero: NDArray) -> int:
    """Number M of points on the circle (even): enough for the pole order at s = 0."""
    return 2 * max(LAURENT_POINTS // 2, 4 * (int(n_zero.max(initial=0)) + 4))


@dataclass(frozen=True)
class ZeroExpansion:
    """Batched realizations sampled on a circle about s = 0, for their Laurent series there.

    Y(s) = C (sI − A)⁻¹ B equals Σ_j Y_j s^j on 0 < |s| < ρ, ρ the smallest modulus of A's
    non-zero eigenvalues; the eigenvalues at s = 0 (integrators, hidden or not) give the terms
    j < 0. On the circle s_m = r e^{iθ_m}, r the largest power of 2 ≤ ρ/2,
    θ_m = 2π(m + ½)/M, the trapezoid rule of Cauchy's integral,
    Y_j = (1/2πi)∮ Y(s) s^{−j−1} ds ≈ (1/M) Σ_m Y(s_m) s_m^{−j}, is exact up to the aliased
    terms Y_{j±kM} r^{±kM}: at most (r/ρ)^M ≤ 2^{−M} relative for the Taylor part and none
    from the pole part while its order stays below M − |j|. The same rule gives the Laurent
    coefficients of any function of Y analytic on the punctured disc (e.g. det Y).

    Attributes
    ----------
    n_zero : ndarray of int, shape (P,)
        Eigenvalues of A at s = 0 (:data:`ZERO_POLE_RTOL`).
    radius : ndarray, shape (P,)
        r (rad/s).
    s : ndarray, shape (P, M), complex
        The circle's points.
    Y : ndarray, shape (P, M, p, m), complex
        C (s_m I − A)⁻¹ B.
    """

    n_zero: NDArray
    radius: NDArray
    s: NDArray
    Y: NDArray

    @classmethod
    def from_realization(cls, A: NDArray, B: NDArray, C: NDArray) -> ZeroExpansion:
        """Sample the realizations (A, B, C), shapes (P, N, N), (P, N, m), (P, p, N).

        Raises
        ------
        UnsupportedModelError
            If a non-zero eigenvalue is too close to s = 0 to be told apart from the
            eigenvalues at s = 0 (within 10³ times their spread).
        """
        A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
        P, N = A.shape[0], A.shape[-1]
        lam = np.abs(np.linalg.eigvals(A)) if N else np.zeros((P, 0))
        n_zero, radius = _zero_poles_and_radius(lam)
        M = _circle_points(n_zero)
        theta = 2.0 * np.pi * (np.arange(M) + 0.5) / M
        s = radius[:, None] * np.exp(1j * theta)
        # Real systems: Y(s̄) = conj Y(s), and θ_{M−1−m} = 2π − θ_m, so half the points suffice.
        half = M // 2
        Y = np.zeros((P, M, C.shape[-2], B.shape[-1]), dtype=complex)
        block = max(1, LAURENT_BLOCK // max(1, half * N * N))
        for start in range(0, P if N else 0, block):
            sl = slice(start, start + block)
            pencil = s[sl, :half, None, None] * np.eye(N) - A[sl, None]
            rhs = np.broadcast_to(B[sl, None], (*pencil.shape[:2], N, B.shape[-1]))
            Y[sl, :half] = C[sl, None] @ np.linalg.solve(pencil, rhs)
        Y[:, half:] = np.conj(Y[:, half - 1 :: -1])
        return cls(n_zero=n_zero, radius=radius, s=s, Y=Y)

    @classmethod
    def from_factors(
        cls,
        A: NDArray,
        B: NDArray,
        C: NDArray,
        regulators: tuple[tuple[NDArray, ...], tuple[NDArray, ...]],
    ) -> ZeroExpansion:
        """As :meth:`from_realization` for Y = Y₀ + n [g_o, g_e] (:class:`AxisFactors`).

        The full realization is block triangular (the regulators do not see the robot's
        states), so its eigenvalues are those of H's A and of the regulators'. H = [Y₀ | n] is
        sampled once per distinct circle radius, the regulators on every two-port's own circle.

        Parameters
        ----------
        A, B, C : ndarray, shapes (N, N), (N, 3), (2, N)
            The shared H.
        regulators : pair of (A_g, B_g, C_g, D_g)
            Flat batched realizations of g_o and g_e, shapes (P, r, r), (P, r, 1), (P, 1, r),
            (P, 1, 1).

        Raises
        ------
        UnsupportedModelError
            As :meth:`from_realization`.
        """
        A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
        P = regulators[0][0].shape[0]
        shared = np.abs(np.linalg.eigvals(A)) if A.shape[0] else np.zeros(0)
        own = [
            np.abs(np.linalg.eigvals(Ag)) if Ag.shape[-1] else np.zeros((P, 0))
            for Ag, *_ in regulators
        ]
        lam = np.concatenate([np.broadcast_to(shared, (P, shared.size)), *own], axis=-1)
        n_zero, radius = _zero_poles_and_radius(lam)
        M = _circle_points(n_zero)
        half = M // 2
        theta = 2.0 * np.pi * (np.arange(M) + 0.5) / M
        s = radius[:, None] * np.exp(1j * theta)
        unique, inverse = np.unique(radius, return_inverse=True)
        H = _circle_samples(A, B, C, unique, theta[:half])[inverse.reshape(-1)]  # (P, half, 2, 3)
        g = []
        for Ag, Bg, Cg, Dg in regulators:
            r = Ag.shape[-1]
            value = np.broadcast_to(Dg[:, None, 0, 0], (P, half)).astype(complex)
            if r == 1:  # one state: the solve is a division
                x = Bg[:, None, 0, 0] / (s[:, :half] - Ag[:, None, 0, 0])
                value = value + Cg[:, None, 0, 0] * x
            elif r:
                pen = s[:, :half, None, None] * np.eye(r) - Ag[:, None]
                rhs = np.broadcast_to(Bg[:, None], (P, half, r, 1))
                value = value + (Cg[:, None] @ np.linalg.solve(pen, rhs))[..., 0, 0]
            g.append(value)
        g = np.stack(g, axis=-1)  # (P, half, 2)
        Y = np.zeros((P, M, 2, 2), dtype=complex)
        Y[:, :half] = H[..., :2] + H[..., 2, None] * g[..., None, :]
        Y[:, half:] = np.conj(Y[:, half - 1 :: -1])
        return cls(n_zero=n_zero, radius=radius, s=s, Y=Y)

    def coefficients(
        self, values: NDArray, orders: NDArray, scale: NDArray | None = None
    ) -> NDArray:
        """Real Laurent coefficients F_j at s = 0 of F sampled on the circle.

        Parameters
        ----------
        values : ndarray, shape (P, M, ...)
            F(s_m), F real on the real axis (a real system).
        orders : ndarray of int, shape (J,)
            The orders j.
        scale : ndarray, shape (P, M, ...), optional
            Size F would have without cancellation (e.g. |Y₁₁ Y₂₂| + |Y₁₂ Y₂₁| for det Y);
            |F| by default. A coefficient below LAURENT_RTOL · max_m |scale| · r^{−j}, the
            rounding level of the rule, is returned as exactly 0.

        Returns
        -------
        ndarray, shape (P, J, ...)

        Raises
        ------
        UnsupportedModelError
            If r^{−j} overflows (a circle too small for the orders asked: a pole very close
            to, but not at, s = 0).
        """
        orders = np.asarray(orders)
        extra = values.ndim - 2
        M = self.s.shape[1]
        # Σ_m F(s_m) e^{−ijθ_m}, θ_m = 2π(m + ½)/M, is e^{−iπj/M} times the DFT at j mod M.
        spectrum = np.fft.fft(values, axis=1)[:, orders % M]  # (P, J, ...)
        shift = np.exp(-1j * np.pi * orders / M).reshape(-1, *(1,) * extra)
        with np.errstate(over="ignore"):
            r_power = self.radius[:, None] ** (-orders.astype(float))  # (P, J)
        if not np.all(np.isfinite(r_power)):
            raise UnsupportedModelError(
                f"the expansion circle |s| = {self.radius.min():.3g} rad/s is too small for "
                f"Laurent orders {orders.min()} … {orders.max()}: a pole very close to s = 0"
            )
        r_power = r_power.reshape(*r_power.shape, *(1,) * extra)
        coef = (spectrum * shift).real / M * r_power
        size = np.abs(values if scale is None else scale).max(axis=1)[:, None]
        floor = LAURENT_RTOL * size * r_power
        return np.where(np.abs(coef) > floor, coef, 0.0)


def _step_states(A: NDArray, B: NDArray, t: NDArray) -> NDArray:
    """States of ẋ = A x + B (a unit step), x(0) = 0, at uniform times t.

    Exact discretization: [[Φ, Γ], [0, 1]] = exp([[A, B], [0, 0]] Δt), x_{k+1} = Φ x_k + Γ
    (python-control's ``forced_response`` for a constant input), batched over realizations.

    Parameters
    ----------
    A : ndarray, shape (U, N, N)
    B : ndarray, shape (U, N)
    t : ndarray, shape (n_t,)
        Uniform times from 0 (s).

    Returns
    -------
    ndarray, shape (U, n_t, N)
    """
    U, N = B.shape
    x = np.zeros((U, t.size, N))
    if t.size < 2 or N == 0:
        return x
    M = np.zeros((U, N + 1, N + 1))
    M[:, :N, :N] = A * (t[1] - t[0])
    M[:, :N, N] = B * (t[1] - t[0])
    import scipy.linalg  # imported here, not with the two-port (a fifth of its import time)

    E = scipy.linalg.expm(M)
    Phi, Gamma = E[:, :N, :N], E[:, :N, N]
    for i in range(1, t.size):
        x[:, i] = np.einsum("uij,uj->ui", Phi, x[:, i - 1]) + Gamma
    return x


#: Largest condition number of the eigenvectors of H₂'s state matrix for the modal step
#: response (:class:`_ModalPath`); above it, the exact discretization is used.
MODAL_CONDITION_LIMIT = 1e8
#: A regulator pole within this relative distance of a pole of H₂ is integrated by the exact
#: discretization (the modal form divides by their difference).
MODAL_SEPARATION = 1e-4


def _read_only(modal: _ModalPath | None) -> _ModalPath | None:
    """``modal`` with its arrays read-only (it is shared between two-ports)."""
    for value in vars(modal).values() if modal is not None else ():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return modal


@dataclass(frozen=True)
class _AxisBlocks:
    """The robot blocks of one axis's realizations (:meth:`TwoPort._axis_blocks`)."""

    Am: NDArray
    Cm: NDArray
    Bt: NDArray
    Bv: NDArray
    Ap: NDArray
    Bp: NDArray
    Cp: NDArray
    Dp: NDArray


@dataclass(frozen=True)
class _EoShared:
    """What :meth:`TwoPort._eo_response` computes once per robot, axis and time grid."""

    Ah: NDArray
    Bh: NDArray
    Ch: NDArray
    y1: NDArray  # the mechanical path's step response
    h1: NDArray  # its Laurent coefficients at s = 0, of ``orders``
    orders: NDArray
    settles: bool  # H₂'s poles settle
    modal: _ModalPath | None


@dataclass(frozen=True)
class _ModalPath:
    """H₂(s) = C_h (sI − A_h)⁻¹ B_h = Σ_i ρ_i/(s − λ_i) in modal form, for the step responses
    of H₂ filtered by first-order regulators without a matrix exponential per regulator.

    With w(t) = Σ_i ρ_i (e^{λ_i t} − 1)/λ_i the step response of H₂, a regulator
    g(s) = D + C/(s − λ_g) adds D w(t) + C x(t), x(t) = ∫₀ᵗ e^{λ_g (t−s)} w(s) ds
    = Σ_i (ρ_i/λ_i) [(e^{λ_i t} − e^{λ_g t})/(λ_i − λ_g) − (e^{λ_g t} − 1)/λ_g]
    ((e^{λ_g t} − 1)/λ_g = t for λ_g = 0). One eigendecomposition of A_h serves every
    regulator pole of a grid; w itself comes from the exact discretization.
    """

    lam: NDArray  # λ_i
    rho: NDArray  # ρ_i
    E: NDArray  # e^{λ_i t}, shape (n_t, n_h)
    w: NDArray  # step response of H₂ (exact discretization), shape (n_t,)
    t: NDArray

    @classmethod
    def build(cls, A: NDArray, B: NDArray, C: NDArray, t: NDArray) -> _ModalPath | None:
        """The modal form of (A, B, C), or None where it is not accurate enough (defective
        or ill-conditioned eigenvectors, or a pole at s = 0)."""
        lam, V = np.linalg.eig(A)
        top = np.abs(lam).max(initial=0.0)
        if lam.size == 0 or np.any(np.abs(lam) <= 1e-9 * top):
            return None
        if np.linalg.cond(V) > MODAL_CONDITION_LIMIT:
            return None
        rho = (C @ V) * np.linalg.solve(V, B.astype(complex))
        w = _step_states(A[None], B[None], t)[0] @ C
        return cls(lam=lam, rho=rho, E=np.exp(np.outer(t, lam)), w=w, t=t)

    @property
    def dc(self) -> float:
        """H₂(0) = −Σ ρ_i/λ_i."""
        return float(-np.sum(self.rho / self.lam).real)

    @property
    def slope(self) -> float:
        """H₂'(0) = −Σ ρ_i/λ_i²."""
        return float(-np.sum(self.rho / self.lam**2).real)

    def filtered(self, poles: NDArray) -> NDArray | None:
        """x(t) for each regulator pole λ_g (real), shape (U, n_t); None if a pole lies
        within :data:`MODAL_SEPARATION` of a pole of H₂."""
        lam = self.lam[:, None]
        gap = np.abs(lam - poles[None, :])
        scale = np.maximum(np.maximum(np.abs(lam), np.abs(poles)[None, :]), 1.0)
        if np.any(gap <= MODAL_SEPARATION * scale):
            return None
        r = (self.rho / self.lam)[:, None]
        first = self.E @ (r / (lam - poles[None, :]))  # Σ (ρ/λ) e^{λ t}/(λ − λ_g)
        second = np.sum(r / (lam - poles[None, :]), axis=0)  # Σ (ρ/λ)/(λ − λ_g)
        tg = np.outer(self.t, poles)
        with np.errstate(divide="ignore", invalid="ignore"):
            phi = np.where(poles == 0, self.t[:, None], np.expm1(tg) / poles)
        x = first - np.exp(tg) * second - phi * np.sum(r)
        return x.real.T


@dataclass(frozen=True)
class _ModalPiece:
    """Sets of one realization group on the modal path: y = y₁ + D w + C x[inverse]."""

    rows: NDArray
    x: NDArray  # (U, n_t): the filtered responses of the group's distinct poles
    inverse: NDArray
    D: NDArray
    C: NDArray


@dataclass(frozen=True)
class _EoResponse:
    """Y_eo's step response per set (:meth:`TwoPort._eo_response`)."""

    y: NDArray | None  # (P, n_t) for the sets in ``materialized``
    materialized: NDArray
    laurent: NDArray
    settles: NDArray
    y1: NDArray
    w: NDArray
    pieces: list[_ModalPiece]


def laurent_coefficients(
    A: NDArray, B: NDArray, C: NDArray, orders: NDArray, inverse: NDArray | None = None
) -> NDArray:
    """Laurent coefficients at s = 0 of y_p = C_p (sI − A_{u(p)})⁻¹ B_{u(p)} (SISO).

    Parameters
    ----------
    A, B : ndarray, shapes (U, N, N), (U, N)
    C : ndarray, shape (P, N)
    orders : ndarray of int, shape (J,)
    inverse : ndarray of int, shape (P,), optional
        Realization u(p) of each output row; p itself by default.

    Returns
    -------
    ndarray, shape (P, J)
        Coefficients below their rounding floor are 0 (:meth:`ZeroExpansion.coefficients`),
        and so are those of orders below −n_0, n_0 the eigenvalues of A at s = 0.
    """
    U, N = B.shape
    inv = np.arange(U) if inverse is None else inverse
    ex = ZeroExpansion.from_realization(A, B[..., None], np.broadcast_to(np.eye(N), (U, N, N)))
    X = ex.Y[..., 0]  # (U, M, N) = (sI − A)⁻¹ B on the circle
    values = np.zeros((inv.size, X.shape[1]), dtype=complex)
    for i in range(N):
        values += C[:, i, None] * X[inv, :, i]
    rows = ZeroExpansion(n_zero=ex.n_zero[inv], radius=ex.radius[inv], s=ex.s[inv], Y=values)
    # A pole at s = 0 has at most the order n_0 (the eigenvalues there); below it the rule
    # would only return aliases of the Taylor part.
    below = orders[None, :] < -rows.n_zero[:, None]
    return np.where(below, 0.0, rows.coefficients(values, np.maximum(orders, -rows.n_zero.max())))


def settling_poles(poles: NDArray) -> NDArray:
    """Whether each pole lets a step response settle: Re λ < 0, or λ at s = 0."""
    top = np.abs(poles).max(axis=-1, keepdims=True, initial=0.0)
    at_zero = np.abs(poles) <= ZERO_POLE_RTOL * top
    return at_zero | (poles.real < -ZERO_POLE_RTOL * top)


def steady_state_response(laurent: NDArray, t: NDArray) -> NDArray:
    """Steady-state unit-step response y_ss(t) = a₀ + Σ_{k≥1} a₋ₖ tᵏ/k!.

    For Y(s) = Σ_k a_k s^k at s = 0 the step response's transform Y(s)/s has the principal
    part Σ_{k≥0} a₋ₖ s^{−k−1} (inverse transform tᵏ/k!); the rest decays where Y's other poles
    lie in the open left half-plane.

    Parameters
    ----------
    laurent : ndarray, shape (P, q + 1)
        Coefficients of orders −q … 0 of each response's transfer function.
    t : ndarray, shape (n_t,)
        Times (s).

    Returns
    -------
    ndarray, shape (P, n_t)
    """
    q = laurent.shape[-1] - 1
    k = np.arange(q, -1, -1)  # the column of order −k
    factorial = np.array([math.factorial(int(j)) for j in k], dtype=float)
    powers = t[None, :] ** k[:, None] / factorial[:, None]
    return laurent @ powers


def require_set_point(
    pole: NDArray, settles: NDArray, shape: tuple[int, ...], subject: str, remedy: str
) -> None:
    """Raise NoSetPointError where a step response has no finite steady state.

    Parameters
    ----------
    pole : ndarray, shape (P, q)
        Laurent coefficients of orders −q … −1 at s = 0 of each response's transfer function.
    settles : ndarray of bool, shape (P,)
        No pole off s = 0 on the imaginary axis or in the right half-plane.
    shape : tuple of int
        Batch shape of the P responses.
    subject, remedy : str
        What the transfer function is (e.g. "Y_eo") and what the caller can do instead.
    """
    grows = np.any(pole != 0, axis=-1)
    if np.any(grows):
        i = int(np.argmax(grows))
        j = int(np.argmax(pole[i] != 0))
        order = pole.shape[-1] - j
        where = tuple(int(x) for x in np.unravel_index(i, shape)) if shape else ()
        growth = (
            f"ramps with slope {pole[i, j]:.6g} (its units per second)"
            if order == 1
            else f"grows like t^{order - 1} (coefficient {pole[i, j]:.6g} of s^-{order})"
        )
        raise NoSetPointError(
            f"{subject} has a pole of order {order} at s = 0 for {int(grows.sum())} of "
            f"{grows.size} responses (first at index {where}): its unit-step response {growth} "
            "(integral action), so the ITAE of eq. 2.25 has no set point to measure the error "
            f"against; {remedy}"
        )
    if not np.all(settles):
        i = int(np.argmin(settles))
        where = tuple(int(x) for x in np.unravel_index(i, shape)) if shape else ()
        raise NoSetPointError(
            f"{subject} has a pole on the imaginary axis (off s = 0) or in the right half-plane "
            f"for {int((~settles).sum())} of {settles.size} responses (first at index {where}): "
            "its step response does not settle, so the ITAE of eq. 2.25 has no set point; "
            f"{remedy}"
        )


def _axis_index(axis: int | str) -> int:
    """Index 0..5 of a Cartesian axis given by name or index (bools are refused)."""
    if isinstance(axis, str):
        if axis not in AXES:
            raise ParameterError(f"axis must be one of {AXES} or 0..5, got {axis!r}")
        return AXES.index(axis)
    if isinstance(axis, bool | np.bool_) or not isinstance(axis, int | np.integer):
        raise ParameterError(f"axis must be one of {AXES} or 0..5, got {axis!r}")
    if axis not in range(6):
        raise ParameterError(f"axis must be one of {AXES} or 0..5, got {axis!r}")
    return int(axis)


def _positive_or_none(name: str, value: object, unit: str) -> float | None:
    """``None``, or ``value`` as a finite positive float (bools refused)."""
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, int | float | np.integer | np.floating
    ):
        raise ParameterError(f"{name} must be a positive number ({unit}) or None, got {value!r}")
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be positive and finite ({unit}), got {value!r}")
    return float(value)


#: Entries of each kind (bases of :meth:`TwoPort.basis`, step responses' shared parts) kept
#: per linearization.
BASIS_CACHE = 8
#: id(linearization) → (weak reference to it, {key: regulator-independent part}): the bases
#: ((variant, gravity, outer loop, grid) → :class:`TwoPortBasis`) and the step responses'
#: parts (:class:`_EoShared`).
_BASES: dict[int, tuple[weakref.ref, dict[tuple, Any]]] = {}


def _forget_bases(ident: int, _: object) -> None:
    """Drop the bases of a linearization that no longer exists."""
    _BASES.pop(ident, None)


@dataclass(frozen=True, kw_only=True)
class OuterLoop:
    """How the force loop runs: continuous (the seed) or sampled as on the real robot.

    Sampled: the regulators run at ``sample_time`` (Tustin discretization), the desired
    joint velocity is integrated by forward Euler and held (zero-order hold) — together exactly
    one sample of delay on the integrated path, s·T/(e^{sT} − 1) · (1 − e^{−sT})/(sT) = e^{−sT}
    — plus ``delay_samples`` samples of computation delay. The force sensors have first-order
    low-pass filters of bandwidth ``force_filter_bandwidth``. The frequency response carries the
    delay exactly (aliasing of the sampled loop is neglected: ω ≪ π/T); the state space uses a
    Padé approximation of order ``pade_order`` and the continuous regulators, so it (and the
    nominal stability decided on it) approximates the sampled loop.

    Parameters
    ----------
    sample_time : float or None
        Outer-loop period (s), > 0; ``None`` for the continuous loop of the seed.
    delay_samples : int
        Computation delay in samples (sampled loop only), an integer ≥ 0 (a float such as
        1.5 or a bool is refused: the delay is a whole number of periods).
    force_filter_bandwidth : float or None
        Bandwidth of the sensors' low-pass filters (rad/s), > 0; ``None`` for no filter.
    pade_order : int
        Order of the Padé approximation of the delay in :meth:`TwoPort.state_space`, an
        integer ≥ 1.

    Raises
    ------
    ParameterError
        If a parameter is out of the ranges above or of the wrong kind.
    """

    sample_time: float | None = None
    delay_samples: int = 1
    force_filter_bandwidth: float | None = None
    pade_order: int = 3

    def __post_init__(self) -> None:
        for name, value in (
            ("sample_time", _positive_or_none("sample_time", self.sample_time, "s")),
            ("delay_samples", nonnegative_integer("delay_samples", self.delay_samples)),
            (
                "force_filter_bandwidth",
                _positive_or_none("force_filter_bandwidth", self.force_filter_bandwidth, "rad/s"),
            ),
            ("pade_order", nonnegative_integer("pade_order", self.pade_order, minimum=1)),
        ):
            object.__setattr__(self, name, value)

    @property
    def delay(self) -> float:
        """Total pure delay of the regulator path (s)."""
        if self.sample_time is None:
            return 0.0
        return (self.delay_samples + 1) * self.sample_time

    def path_response(self, omega: ArrayLike) -> NDArray:
        """Delay and filter factor of the regulator path at s = jω, shape (n_omega,).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Non-negative frequencies (rad/s).
        """
        s = 1j * frequency_grid(omega)
        out = np.exp(-s * self.delay)
        if self.force_filter_bandwidth is not None:
            out = out * self.force_filter_bandwidth / (s + self.force_filter_bandwidth)
        return out

    def regulator_response(self, regulator: Regulator, omega: ArrayLike) -> NDArray:
        """The regulator's response as run by this loop, shape (*batch, n_omega).

        Parameters
        ----------
        regulator : Regulator
            Continuous regulator (Tustin-discretized here for a sampled loop).
        omega : array_like, shape (n_omega,)
            Non-negative frequencies (rad/s).
        """
        if self.sample_time is None:
            return regulator.frequency_response(omega)
        return regulator.discrete_frequency_response(omega, self.sample_time)

    def path_state_space(self) -> control.StateSpace:
        """SISO realization of the path factor (Padé delay and filter)."""
        import control

        sys = control.ss([], [], [], [[1.0]])
        if self.delay > 0:
            num, den = control.pade(self.delay, self.pade_order)
            sys = control.ss(control.tf(num, den))
        if self.force_filter_bandwidth is not None:
            w = self.force_filter_bandwidth
            sys = control.ss(control.tf([w], [1.0, w])) * sys
        return sys


@dataclass(frozen=True, kw_only=True)
class TwoPortBasis:
    """The regulator-independent part of a two-port on a frequency grid.

    Y(jω) = Y₀(jω) + N(jω) p(jω) [G_o(jω) I, G_e(jω) I], p the outer loop's path factor.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Frequencies (rad/s).
    Y0 : ndarray, shape (n_omega, 12, 12)
        Two-port with the regulators off (m/(N·s)).
    N : ndarray, shape (n_omega, 12, 6)
        Velocity response to the desired wrist-centre velocity v_d.
    path : ndarray, shape (n_omega,)
        Delay and filter factor of the regulator path.
    """

    omega: NDArray
    Y0: NDArray
    N: NDArray
    path: NDArray

    def axis_factor(self, axis: int | str) -> NDArray:
        """H = [Y₀ | n] of one axis: the 2×2 two-port with the regulators off and the port
        velocities' response to the regulator path, shape (n_omega, 2, 3).

        Parameters
        ----------
        axis : int or str
            "x", "y", "z" (translations) or "rx", "ry", "rz".
        """
        k = _axis_index(axis)
        idx = [k, 6 + k]
        return np.concatenate(
            [self.Y0[:, idx][:, :, idx], (self.N[:, idx, k] * self.path[:, None])[:, :, None]],
            axis=-1,
        )

    def axis_response(self, g_o: ArrayLike, g_e: ArrayLike, axis: int | str) -> NDArray:
        """Per-axis 2×2 two-port for regulator responses ``g_o``, ``g_e`` (§2.4).

        Parameters
        ----------
        g_o, g_e : array_like, shape (..., n_omega)
            Operator and environment regulator responses on :attr:`omega`, broadcastable.
        axis : int or str
            "x", "y", "z" (translations) or "rx", "ry", "rz".

        Returns
        -------
        ndarray, shape (..., n_omega, 2, 2)
            [[Y_oo, Y_oe], [Y_eo, Y_ee]] of that axis.
        """
        k = _axis_index(axis)
        idx = [k, 6 + k]
        Y0 = self.Y0[:, idx][:, :, idx]
        n = self.N[:, idx, k] * self.path[:, None]
        go, ge = np.broadcast_arrays(np.asarray(g_o), np.asarray(g_e))
        if go.shape[-1] != self.omega.size:
            raise ShapeError(f"regulator responses must end with n_omega = {self.omega.size}")
        # Column by column into one array: Y[..., :, j] = Y₀[:, :, j] + n g_j.
        out = np.empty((*go.shape, 2, 2), dtype=np.result_type(Y0, n, go, complex))
        for j, g in enumerate((go, ge)):
            out[..., :, j] = n * g[..., None]
            out[..., :, j] += Y0[:, :, j]
        return out


@dataclass(frozen=True, kw_only=True)
class AxisFactors:
    """Per-axis two-port as Y(s) = Y₀(s) + n(s) [G_o(s), G_e(s)] (:meth:`TwoPort.axis_factors`).

    Attributes
    ----------
    A, B, C : ndarray, shapes (N, N), (N, 3), (2, N)
        Strictly proper realization of H = [Y₀ | n]: inputs F_o, −F_e and the desired
        velocity of the regulator path, outputs V_o, V_e.
    regulator_o, regulator_e : tuple of ndarray
        Batched realizations (A_g, B_g, C_g, D_g) of the regulators, shapes (*batch, r, r),
        (*batch, r, 1), (*batch, 1, r), (*batch, 1, 1).
    """

    A: NDArray
    B: NDArray
    C: NDArray
    regulator_o: tuple[NDArray, NDArray, NDArray, NDArray]
    regulator_e: tuple[NDArray, NDArray, NDArray, NDArray]

    def __post_init__(self) -> None:
        freeze_arrays(self)


@dataclass(frozen=True, kw_only=True)
class ReducedModel:
    """A balanced-truncation reduction of a two-port model (seed 000, app. 2.9.2).

    Attributes
    ----------
    system, full : control.StateSpace
        Reduced and full (minimal) models.
    hankel_singular_values : ndarray
        Of the full minimal model.
    n_removed : int
        States removed (Hankel singular values below the threshold).
    stable : bool
        Whether the reduced model is asymptotically stable.
    max_relative_error : float
        max over ω of ‖Y_red − Y‖₂ / ‖Y‖₂ on the check grid.
    """

    system: control.StateSpace
    full: control.StateSpace
    hankel_singular_values: NDArray
    n_removed: int
    stable: bool
    max_relative_error: float

    def __post_init__(self) -> None:
        freeze_arrays(self)


@runtime_checkable
class AxisTwoPort(Protocol):
    """What the robust-stability margin needs of a multi-axis two-port (implemented by
    :class:`TwoPort`): per-axis responses, a realization, and its factored form.

    Any object with these members can be analysed by
    :func:`~compliant.robust.robust_stability_margin` with ``axis=``.
    """

    @property
    def delay(self) -> float:
        """Pure delay of the regulator path (s); a delayed loop is not rational."""
        ...

    def axis_response(
        self, omega: ArrayLike, axis: int | str, rows: NDArray | None = None
    ) -> NDArray:
        """The 2×2 two-port of ``axis`` on the grid ``omega``, shape (*batch, n_ω, 2, 2); with
        ``rows`` (flat batch indices) those two-ports only."""
        ...

    def axis_response_at(self, omega: ArrayLike, axis: int | str) -> NDArray:
        """The 2×2 two-port of ``axis`` at frequencies ``omega`` of their own per batch point."""
        ...

    def axis_realization(self, axis: int | str) -> tuple[NDArray, NDArray, NDArray]:
        """Batched strictly proper realization (A, B, C) of the two-port of ``axis``."""
        ...

    def axis_factors(self, axis: int | str) -> AxisFactors:
        """The two-port of ``axis`` as Y₀ + n gᵀ (:class:`AxisFactors`)."""
        ...

    def axis_factor_response(
        self, omega: ArrayLike, axis: int | str
    ) -> tuple[NDArray, NDArray, NDArray]:
        """H = [Y₀ | n] and the regulators g_o, g_e of ``axis`` on the grid ``omega``."""
        ...


@dataclass(frozen=True, kw_only=True, eq=False)
class TwoPort:
    """The 12×12 force-to-velocity two-port of one robot (seed 000, eq. 2.3, app. 2.9.1).

    Parameters
    ----------
    linearization : ElasticJointLinearization
        The robot at the configuration.
    regulator_o, regulator_e : Regulator, control.TransferFunction or control.StateSpace
        Operator and environment regulators G_o, G_e (force in N, velocity out in m/s),
        applied to each Cartesian axis; a regulator's parameters may be arrays (a whole grid
        at once). A continuous-time SISO python-control system is wrapped as a
        :class:`~compliant.controllers.RationalRegulator` and stored as such.
    outer_loop : OuterLoop
        Continuous (seed) or sampled outer loop.
    variant : {"physical", "seed"}
        "physical": the single-robot derivation above. "seed": the printed (2.58)–(2.65),
        q_tot = q_o + q_e and V = J q_tot, kept for comparison (docs/twoport.md).
    include_gravity_stiffness : bool
        Add ∂g/∂q to A₂ (the seed assumes it compensated).

    Raises
    ------
    InputTypeError
        If a regulator is neither a :class:`~compliant.controllers.Regulator` nor a
        python-control system (e.g. a bare float), ``linearization`` or ``outer_loop`` is
        of the wrong type, or ``include_gravity_stiffness`` is not a bool.
    ParameterError
        If ``variant`` is not "physical" or "seed".
    ShapeError
        If the regulators' parameter grids do not broadcast together.
    """

    linearization: ElasticJointLinearization
    regulator_o: Regulator
    regulator_e: Regulator
    outer_loop: OuterLoop = field(default_factory=OuterLoop)
    variant: Literal["physical", "seed"] = "physical"
    include_gravity_stiffness: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.linearization, ElasticJointLinearization):
            raise InputTypeError(
                "linearization must be an ElasticJointLinearization (robot.linearize(q)), got "
                f"{type(self.linearization).__name__}"
            )
        for name in ("regulator_o", "regulator_e"):
            object.__setattr__(self, name, as_regulator(getattr(self, name), name))
        if not isinstance(self.outer_loop, OuterLoop):
            raise InputTypeError(
                f"outer_loop must be an OuterLoop, got {type(self.outer_loop).__name__} "
                f"{self.outer_loop!r}"
            )
        if not isinstance(self.variant, str) or self.variant not in ("physical", "seed"):
            raise ParameterError(f"variant must be 'physical' or 'seed', got {self.variant!r}")
        gravity = self.include_gravity_stiffness
        if not isinstance(gravity, bool | np.bool_):
            raise InputTypeError(
                f"include_gravity_stiffness must be a bool, got {type(gravity).__name__} "
                f"{gravity!r}"
            )
        try:
            np.broadcast_shapes(self.regulator_o.batch_shape, self.regulator_e.batch_shape)
        except ValueError:
            raise ShapeError(
                f"regulator parameter grids do not broadcast: {self.regulator_o.batch_shape} "
                f"and {self.regulator_e.batch_shape}"
            ) from None

    @property
    def delay(self) -> float:
        """Pure delay of the regulator path (s), from the outer loop."""
        return self.outer_loop.delay

    @classmethod
    def from_robot(
        cls,
        robot: ElasticJointRobot,
        q: ArrayLike,
        *,
        regulator_o: Regulator | control.TransferFunction | control.StateSpace,
        regulator_e: Regulator | control.TransferFunction | control.StateSpace | None = None,
        amplification: float = 5.0,
        outer_loop: OuterLoop | None = None,
        variant: Literal["physical", "seed"] = "physical",
        include_gravity_stiffness: bool = False,
    ) -> TwoPort:
        """Linearize ``robot`` at ``q`` and form its two-port.

        Parameters
        ----------
        robot : ElasticJointRobot
        q : array_like, shape (n,)
            Configuration within the joint limits (rad).
        regulator_o : Regulator, control.TransferFunction or control.StateSpace
            Operator regulator G_o (β_o = 1 in its gain); a python-control system is wrapped
            as for the class.
        regulator_e : Regulator, control.TransferFunction or control.StateSpace, optional
            Environment regulator; by default ``regulator_o.scaled(1 / amplification)``
            (β_e = β_o / amplification, §2.5.2).
        amplification : float
            Force amplification β_o/β_e (dimensionless), > 0, used for the default
            ``regulator_e``.
        outer_loop : OuterLoop, optional
            Continuous by default.
        variant, include_gravity_stiffness
            As for the class.

        Raises
        ------
        InputTypeError
            If a regulator is neither a Regulator nor a python-control system.
        ParameterError
            If ``amplification`` is not a finite positive number.
        """
        regulator_o = as_regulator(regulator_o, "regulator_o")
        if regulator_e is None:
            if isinstance(amplification, bool) or not isinstance(
                amplification, int | float | np.integer | np.floating
            ):
                raise ParameterError(
                    f"amplification must be a positive number, got {amplification!r}"
                )
            if not (np.isfinite(amplification) and amplification > 0):
                raise ParameterError(
                    f"amplification must be positive and finite, got {amplification!r}"
                )
            regulator_e = regulator_o.scaled(1.0 / amplification)
        else:
            regulator_e = as_regulator(regulator_e, "regulator_e")
        return cls(
            linearization=robot.linearize(q),
            regulator_o=regulator_o,
            regulator_e=regulator_e,
            outer_loop=outer_loop or OuterLoop(),
            variant=variant,
            include_gravity_stiffness=include_gravity_stiffness,
        )

    # -- joint-space building blocks --------------------------------------------------------

    @cached_property
    def _stacked_jacobian(self) -> NDArray:
        lin = self.linearization
        return np.vstack([lin.J_operator, lin.J_end_effector])

    @cached_property
    def _redundancy_resolution(self) -> NDArray:
        """J_w⁺, the pseudo-inverse of the wrist-centre Jacobian (§2.3), shape (n, 6)."""
        return np.linalg.pinv(self.linearization.J_wrist_center)

    def _polynomial_blocks(self, s: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        lin = self.linearization
        s = s[:, None, None]
        K, D1 = lin.K, lin.D1
        A1 = lin.B * s**2 + (D1 + lin.KD + lin.KS @ K) * s + K + lin.KP + lin.KT @ K
        A2 = lin.M * s**2 + (D1 + lin.D2) * s + K
        if self.include_gravity_stiffness:
            A2 = A2 + lin.gravity_stiffness
        A3 = D1 * s + K
        A4 = (D1 + lin.KS @ K) * s + K + lin.KT @ K
        return A1, A2, A3, A4

    def basis(self, omega: ArrayLike) -> TwoPortBasis:
        """Precompute the regulator-independent part on ``omega`` (one batched solve per ω).

        Two-ports on the same linearization share it: it is computed once per linearization,
        variant, outer loop and grid (:data:`BASIS_CACHE` grids per linearization, read-only
        arrays), so the many regulator batches of a study pay for it once.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s), positive.
        """
        w = positive_frequencies(omega, "the seed variant has a pole at s = 0")
        key = (self.variant, self.include_gravity_stiffness, self.outer_loop, w.tobytes())
        return self._shared(key, lambda: self._basis(w))

    def _shared(self, key: tuple, compute: Callable[[], Any]) -> Any:
        """A regulator-independent part of this linearization, variant and outer loop, computed
        once (:data:`BASIS_CACHE` per kind and linearization) with read-only arrays."""
        lin = self.linearization
        ident = id(lin)
        entry = _BASES.get(ident)
        if entry is None or entry[0]() is not lin:
            entry = (weakref.ref(lin, partial(_forget_bases, ident)), {})
            _BASES[ident] = entry
        found = entry[1].get(key)
        if found is None:
            found = compute()
            for value in vars(found).values():
                if isinstance(value, np.ndarray):
                    value.setflags(write=False)
            same_kind = [k for k in entry[1] if type(entry[1][k]) is type(found)]
            if len(same_kind) >= BASIS_CACHE:
                entry[1].pop(same_kind[0])
            entry[1][key] = found
        return found

    def _basis(self, w: NDArray) -> TwoPortBasis:
        """:meth:`basis` on positive frequencies, computed."""
        s = 1j * w
        A1, A2, A3, A4 = self._polynomial_blocks(s)
        J = self._stacked_jacobian
        KP_R = self.linearization.KP @ self._redundancy_resolution
        A1inv_A4 = np.linalg.solve(A1, A4)
        if self.variant == "physical":
            P = A2 - A3 @ A1inv_A4
            rhs = np.concatenate(
                [
                    np.broadcast_to(J.T, (w.size, *J.T.shape)),
                    A3 @ np.linalg.solve(A1, np.broadcast_to(KP_R, (w.size, *KP_R.shape))),
                ],
                axis=-1,
            )
            X = np.linalg.solve(P, rhs)
            Y0 = s[:, None, None] * (J @ X[..., : J.shape[0]])
            N = J @ X[..., J.shape[0] :]
        else:  # the printed (2.60)–(2.65)
            A1_A3inv = np.swapaxes(
                np.linalg.solve(np.swapaxes(A3, 1, 2), np.swapaxes(A1, 1, 2)), 1, 2
            )
            Pp = A1_A3inv @ A2 - A4
            rhs = np.concatenate(
                [
                    -2.0 * A1_A3inv @ J.T,
                    np.broadcast_to(KP_R, (w.size, *KP_R.shape)) / s[:, None, None],
                ],
                axis=-1,
            )
            X = np.linalg.solve(Pp, rhs)
            Y0 = J @ X[..., : J.shape[0]]
            N = J @ X[..., J.shape[0] :]
        return TwoPortBasis(omega=w, Y0=Y0, N=N, path=self.outer_loop.path_response(w))

    # -- frequency responses ----------------------------------------------------------------

    def _regulator_responses(self, w: NDArray) -> tuple[NDArray, NDArray]:
        """G_o and G_e as run by the outer loop on ``w``; the last grid's are kept (read-only),
        since the margin asks for them on one grid several times."""
        key = w.tobytes()
        memo = self.__dict__.get("_regulator_memo")
        if memo is None or memo[0] != key:
            responses = (
                self.outer_loop.regulator_response(self.regulator_o, w),
                self.outer_loop.regulator_response(self.regulator_e, w),
            )
            for r in responses:
                r.setflags(write=False)
            memo = (key, responses)
            self.__dict__["_regulator_memo"] = memo
        return memo[1]

    def frequency_response(self, omega: ArrayLike) -> NDArray:
        """Full two-port Y(jω), shape (*batch, n_omega, 12, 12) (eq. 2.3).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s), positive.
        """
        b = self.basis(omega)
        go, ge = np.broadcast_arrays(*self._regulator_responses(b.omega))
        Npath = b.N * b.path[:, None, None]
        eye = np.eye(6)
        G = np.concatenate([go[..., None, None] * eye, ge[..., None, None] * eye], axis=-1)
        return b.Y0 + Npath @ G

    def axis_response(
        self, omega: ArrayLike, axis: int | str, rows: NDArray | None = None
    ) -> NDArray:
        """Per-axis 2×2 two-port (pseudo-decoupling, §2.4), shape (*batch, n_omega, 2, 2).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s), positive.
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".
        rows : ndarray of int, optional
            Flat batch indices: the response of those two-ports only, shape
            (rows.size, n_omega, 2, 2) (the same values as those rows of the whole batch's).
        """
        b = self.basis(omega)
        go, ge = self._regulator_responses(b.omega)
        if rows is not None:
            go, ge = (x.reshape(-1, b.omega.size)[rows] for x in np.broadcast_arrays(go, ge))
        return b.axis_response(go, ge, axis)

    def axis_response_at(self, omega: ArrayLike, axis: int | str) -> NDArray:
        """Per-axis two-port at frequencies of its own for every regulator parameter set.

        Parameters
        ----------
        omega : array_like, shape (*batch, k)
            Positive frequencies (rad/s), one row per parameter set.
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".

        Returns
        -------
        ndarray, shape (*batch, k, 2, 2)
        """
        w = np.asarray(omega, dtype=float)
        if not np.all(np.isfinite(w)):
            raise NonFiniteError("omega has non-finite entries")
        if np.any(w <= 0):
            raise ParameterError(f"omega must be positive (rad/s), got minimum {w.min()!r}")
        unique, inverse = np.unique(w, return_inverse=True)
        b = self.basis(unique)
        k = _axis_index(axis)
        idx = [k, 6 + k]
        Y0 = b.Y0[:, idx][:, :, idx][inverse.reshape(w.shape)]
        n = (b.N[:, idx, k] * b.path[:, None])[inverse.reshape(w.shape)]
        if self.outer_loop.sample_time is None:
            go = self.regulator_o.frequency_response_at(w)
            ge = self.regulator_e.frequency_response_at(w)
        else:
            T = self.outer_loop.sample_time
            warped = (2.0 / T) * np.tan(w * T / 2.0)
            go = self.regulator_o.frequency_response_at(warped)
            ge = self.regulator_e.frequency_response_at(warped)
        go, ge = np.broadcast_arrays(go, ge)
        g = np.stack([go, ge], axis=-1)
        return Y0 + n[..., :, None] * g[..., None, :]

    # -- state space --------------------------------------------------------------------------

    def _mechanical_state_space(self) -> control.StateSpace:
        """Robot + joint controller: inputs [τ_ext; θ̇_d], outputs V = J q̇ (physical variant).

        States δ = θ − q, ε = θ − θ_d, q̇, θ̇: without gravity stiffness the dynamics depend on
        positions only through these differences, so the realization has no pole at s = 0
        (the integrator of the redundancy resolution is absorbed in ε). With gravity stiffness
        θ_d is kept as a state and q = θ_d + ε − δ.
        """
        lin = self.linearization
        n = lin.n
        K, D1 = lin.K, lin.D1
        Minv, Binv = np.linalg.inv(lin.M), np.linalg.inv(lin.B)
        Z, eye = np.zeros((n, n)), np.eye(n)
        # τ_m = −K_P ε − K_D θ̇ − K_T K δ − K_S K (θ̇ − q̇)
        mot_delta = -K - lin.KT @ K
        mot_dq, mot_dth = D1 + lin.KS @ K, -D1 - lin.KD - lin.KS @ K
        A = np.block(
            [
                [Z, Z, -eye, eye],
                [Z, Z, Z, eye],
                [Minv @ K, Z, -Minv @ (D1 + lin.D2), Minv @ D1],
                [Binv @ mot_delta, -Binv @ lin.KP, Binv @ mot_dq, Binv @ mot_dth],
            ]
        )
        B = np.block([[Z, Z], [Z, -eye], [Minv, Z], [Z, Z]])
        if self.include_gravity_stiffness:
            Gq = Minv @ lin.gravity_stiffness  # q = θ_d + ε − δ
            A = np.block([[A, np.zeros((4 * n, n))], [np.zeros((n, 5 * n))]])
            A[2 * n : 3 * n, :n] += Gq
            A[2 * n : 3 * n, n : 2 * n] -= Gq
            A[2 * n : 3 * n, 4 * n :] -= Gq
            B = np.vstack([B, np.hstack([Z, eye])])
        J = self._stacked_jacobian
        C = np.zeros((12, A.shape[0]))
        C[:, 2 * n : 3 * n] = J
        import control

        return control.ss(A, B, C, np.zeros((12, 2 * n)))

    def _state_space(self, ports: list[int]) -> control.StateSpace:
        """Y(s) restricted to the port channels ``ports`` (indices into the 12 channels)."""
        if self.variant != "physical":
            raise UnsupportedModelError(
                f"state_space is available for the physical variant only, got {self.variant!r}"
            )
        for name, reg in (("regulator_o", self.regulator_o), ("regulator_e", self.regulator_e)):
            if reg.batch_shape != ():
                raise ShapeError(
                    f"{name} holds a parameter grid {reg.batch_shape}; pick one set with .at(index)"
                )
        n = self.linearization.n
        mech = self._mechanical_state_space()[ports, :]
        torque_path = mech[:, :n] * self._stacked_jacobian[ports].T
        path = self.outer_loop.path_state_space()
        g = {"o": self.regulator_o.state_space() * path, "e": self.regulator_e.state_space() * path}
        import control

        regulators = control.append(*[g["o"] if p < 6 else g["e"] for p in ports])
        # v_d = G_o F_o + G_e (−F_e): channel p drives wrist-centre axis p mod 6.
        select = np.zeros((6, len(ports)))
        select[[p % 6 for p in ports], range(len(ports))] = 1.0
        command = mech[:, n:] * (self._redundancy_resolution @ select) * regulators
        sys = torque_path + command
        axes = ("x", "y", "z", "rx", "ry", "rz")
        inputs = [f"F_o[{axes[p]}]" if p < 6 else f"-F_e[{axes[p - 6]}]" for p in ports]
        outputs = [f"V_o[{axes[p]}]" if p < 6 else f"V_e[{axes[p - 6]}]" for p in ports]
        return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs, outputs=outputs)

    def state_space(self) -> control.StateSpace:
        """Y(s) as a python-control system, 12 inputs [F_o; −F_e], 12 outputs [V_o; V_e].

        The signals are named ``F_o[x]`` … ``F_o[rz]``, ``-F_e[x]`` … and ``V_o[x]`` …,
        ``V_e[x]`` … (the axis in brackets).

        Physical variant only; regulators must be scalar (one parameter set). The sampled
        loop's delay is a Padé approximation (:class:`OuterLoop`).
        """
        return self._state_space(list(range(12)))

    def axis_state_space(self, axis: int | str) -> control.StateSpace:
        """The per-axis 2×2 two-port as a python-control system (only its own regulators).

        Parameters
        ----------
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".
        """
        k = _axis_index(axis)
        return self._state_space([k, 6 + k])

    def _axis_blocks(
        self, axis: int | str
    ) -> tuple[NDArray, NDArray, NDArray, NDArray, tuple[NDArray, ...]]:
        """Robot blocks of the per-axis realizations: A_m, C_m (the two ports), the torque
        input B_t of the port forces, the desired-velocity input B_v, and the outer loop's
        path realization (A_p, B_p, C_p, D_p)."""
        if self.variant != "physical":
            raise UnsupportedModelError(
                f"realizations are available for the physical variant only, got {self.variant!r}"
            )
        k = _axis_index(axis)
        key = ("axis blocks", k, self.include_gravity_stiffness, self.outer_loop)
        b = self._shared(key, partial(self._compute_axis_blocks, k))
        return b.Am, b.Cm, b.Bt, b.Bv, (b.Ap, b.Bp, b.Cp, b.Dp)

    def _compute_axis_blocks(self, k: int) -> _AxisBlocks:
        """:meth:`_axis_blocks` of axis index ``k``, computed (regulator-independent, so every
        regulator chunk on this linearization shares it)."""
        ports = [k, 6 + k]
        n = self.linearization.n
        mech = self._mechanical_state_space()
        Am, Bm, Cm = (np.asarray(x, dtype=float) for x in (mech.A, mech.B, mech.C[ports]))
        Bt = Bm[:, :n] @ self._stacked_jacobian[ports].T
        Bv = Bm[:, n:] @ self._redundancy_resolution[:, [k]]
        p = self.outer_loop.path_state_space()
        Ap, Bp, Cp, Dp = (np.array(x, dtype=float) for x in (p.A, p.B, p.C, p.D))
        # Am is the realization's own array (made read-only in the cache): a copy; Cm is one.
        return _AxisBlocks(Am=Am.copy(), Cm=Cm, Bt=Bt, Bv=Bv, Ap=Ap, Bp=Bp, Cp=Cp, Dp=Dp)

    def axis_factors(self, axis: int | str) -> AxisFactors:
        """The per-axis two-port factored as Y(s) = Y₀(s) + n(s) [G_o(s), G_e(s)].

        H = [Y₀ | n] is regulator-independent: Y₀ the two-port with the regulators off, n the
        port velocities' response to the desired velocity of the regulator path (outer-loop
        path factor included). A whole regulator grid shares one H; only the SISO regulators
        differ.

        Parameters
        ----------
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".

        Returns
        -------
        AxisFactors
        """
        Am, Cm, Bt, Bv, (Ap, Bp, Cp, Dp) = self._axis_blocks(axis)
        nm, npth = Am.shape[0], Ap.shape[0]
        A = np.zeros((nm + npth, nm + npth))
        A[:nm, :nm], A[:nm, nm:], A[nm:, nm:] = Am, Bv @ Cp, Ap
        B = np.zeros((nm + npth, 3))
        B[:nm, :2], B[:nm, 2:], B[nm:, 2:] = Bt, Bv @ Dp, Bp
        C = np.zeros((2, nm + npth))
        C[:, :nm] = Cm
        shape = np.broadcast_shapes(self.regulator_o.batch_shape, self.regulator_e.batch_shape)
        regulators = tuple(
            tuple(np.broadcast_to(x, (*shape, *x.shape[-2:])) for x in reg.realization())
            for reg in (self.regulator_o, self.regulator_e)
        )
        return AxisFactors(A=A, B=B, C=C, regulator_o=regulators[0], regulator_e=regulators[1])

    def axis_factor_response(
        self, omega: ArrayLike, axis: int | str
    ) -> tuple[NDArray, NDArray, NDArray]:
        """H = [Y₀ | n] and the regulators of :meth:`axis_factors` on a frequency grid.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s), positive.
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".

        Returns
        -------
        H : ndarray, shape (n_omega, 2, 3)
        g_o, g_e : ndarray, shape (*batch, n_omega)
            The regulators as run by the outer loop, broadcast to the two-port's batch shape.
        """
        b = self.basis(omega)
        H = b.axis_factor(axis)
        go, ge = self._regulator_responses(b.omega)
        shape = np.broadcast_shapes(go.shape, ge.shape)
        return H, np.broadcast_to(go, shape), np.broadcast_to(ge, shape)

    def axis_realization(self, axis: int | str) -> tuple[NDArray, NDArray, NDArray]:
        """Batched state-space realization of the per-axis two-port over the regulator grid.

        The same system as :meth:`axis_state_space`, assembled with numpy for every parameter
        set at once (states: robot and joint controller, then per port the outer-loop path and
        the regulator). D = 0: the two-port is strictly proper.

        Parameters
        ----------
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".

        Returns
        -------
        A : ndarray, shape (*batch, N, N)
        B : ndarray, shape (*batch, N, 2)
        C : ndarray, shape (*batch, 2, N)
        """
        Am, Cm, Bt, Bv, (Ap, Bp, Cp, Dp) = self._axis_blocks(axis)
        go = self.regulator_o.realization()
        ge = self.regulator_e.realization()
        shape = np.broadcast_shapes(go[0].shape[:-2], ge[0].shape[:-2])
        nm, npth = Am.shape[0], Ap.shape[0]
        ro, re = go[0].shape[-1], ge[0].shape[-1]
        i_po, i_go = nm, nm + npth
        i_pe, i_ge = i_go + ro, i_go + ro + npth
        N = i_ge + re
        A = np.zeros((*shape, N, N))
        B = np.zeros((*shape, N, 2))
        A[..., :nm, :nm] = Am
        for (Ag, Bg, Cg, Dg), ip, ig, r, col in ((go, i_po, i_go, ro, 0), (ge, i_pe, i_ge, re, 1)):
            A[..., :nm, ip : ip + npth] = Bv @ Dg @ Cp
            A[..., :nm, ig : ig + r] = Bv @ Cg
            A[..., ip : ip + npth, ip : ip + npth] = Ap
            A[..., ig : ig + r, ip : ip + npth] = Bg @ Cp
            A[..., ig : ig + r, ig : ig + r] = Ag
            B[..., :nm, col] = Bt[:, col] + (Bv @ Dg @ Dp)[..., 0]
            B[..., ip : ip + npth, col] = Bp[:, 0]
            B[..., ig : ig + r, col] = (Bg @ Dp)[..., 0]
        C = np.zeros((*shape, 2, N))
        C[..., :nm] = Cm
        return A, B, C

    def step_response_eo(
        self,
        axis: int | str,
        tau: float = 1.0,
        n_samples: int = 1001,
        *,
        reference: Literal["dc", "asymptote"] = "dc",
        missing: Literal["raise", "nan"] = "raise",
        method: Literal["modal", "exact"] = "modal",
    ) -> tuple[NDArray, NDArray, NDArray]:
        """Step response of Y_eo (operator force → environment-port velocity) per parameter set.

        Y_eo = H₁ + H₂ g_o with H₁ the mechanical path and H₂ the regulator path of the axis
        (outer-loop path factor included). The regulator is applied to H₂'s output: with w the
        step response of H₂ and x_g the states of g_o's canonical realization driven by w,
        y = y₁ + C_g x_g + D_g w. The states depend on g_o's denominator only, so one batched
        exact discretization (x_{k+1} = e^{AΔt} x_k + ∫₀^Δt e^{Aτ} dτ B, from the matrix
        exponential of [[A, B], [0, 0]] Δt, as python-control's ``step_response`` for a step)
        per distinct denominator serves every numerator of the grid
        (:meth:`~compliant.controllers.Regulator.realization_groups`).

        The set point is the steady state of the response (eqs. 2.22, 2.25), from Y_eo's
        Laurent series Σ_k a_k s^k at s = 0 (:class:`ZeroExpansion`). With integral action
        (a pole of g_o at s = 0) Y_eo has the pole n_e(0) a/s, a the residue of g_o and
        n_e(0) = (J_e J_w⁺)_kk (1 for the translation axes of the physical two-port): the
        environment-port velocity ramps under a constant operator force. ``reference`` says
        what the error is measured against (docs/twoport.md, "Decision: the ITAE of an
        integrating loop"):

        - ``"dc"``, the literal reading of eq. 2.22: the constant a₀ (Y_eo(0) without a pole
          at 0); a response that ramps has none (:class:`~compliant.errors.NoSetPointError`);
        - ``"asymptote"``: the steady-state response to the step,
          y_ss(t) = a₀ + Σ_{k≥1} a₋ₖ tᵏ/k!, which is a₀ without integral action and the ramp
          a₋₁ t + a₀ the response settles onto with it; the ITAE then measures the
          transient, as it does for a regulator without integral action.

        Parameters
        ----------
        axis : int or str
            Cartesian axis, "x", "y", "z", "rx", "ry" or "rz" (no default: the 12-port is
            reduced to the axis named).
        tau : float
            Time horizon (s), > 0, the seed's τ = 1 s (eq. 2.25).
        n_samples : int
            Uniform time samples on [0, τ], an integer ≥ 2.
        reference : {"dc", "asymptote"}
            The set point: the constant steady state, or the steady-state response y_ss(t).
        missing : {"raise", "nan"}
            For a parameter set without a set point: raise, or give it NaN set points.
        method : {"modal", "exact"}
            "exact": the exact discretization above for every distinct denominator. "modal"
            (default): for regulators of order ≤ 1, H₂'s modal form filtered by the regulator
            pole in closed form (:class:`_ModalPath`, one eigendecomposition per call, no
            matrix exponential per pole), falling back to "exact" where H₂'s eigenvectors are
            ill-conditioned or a regulator pole is close to one of H₂'s; it agrees with
            "exact" to 1e-9 of the response's largest value (``tests/test_twoport_itae.py``).

        Returns
        -------
        t : ndarray, shape (n_samples,)
        y : ndarray, shape (*batch, n_samples)
            Velocity response to a unit force step (m/s per N).
        set_point : ndarray, shape (*batch,) for "dc", (*batch, n_samples) for "asymptote"
            The steady state of y (m/s per N) the ITAE error is measured against.

        Raises
        ------
        NoSetPointError
            With ``missing="raise"``, if Y_eo has a pole on the imaginary axis off s = 0 or in
            the right half-plane, or (``reference="dc"``) a pole at s = 0 (the response ramps:
            integral action), for some parameter set; the message names how many sets, the
            first one and the slope or the poles.
        UnsupportedModelError
            For the seed variant.
        ParameterError
            If ``tau`` or ``n_samples`` is out of range.
        """
        k, t = self._time_grid(axis, tau, n_samples, reference)
        if missing not in ("raise", "nan"):
            raise ParameterError(f"missing must be 'raise' or 'nan', got {missing!r}")
        if method not in ("modal", "exact"):
            raise ParameterError(f"method must be 'modal' or 'exact', got {method!r}")
        response = self._eo_response(k, t, method, materialize=True)
        y, laurent, settles = response.y, response.laurent, response.settles
        shape = self.regulator_o.batch_shape
        pole = laurent[:, :-1] if reference == "dc" else np.zeros_like(laurent[:, :-1])
        if missing == "raise":
            require_set_point(
                pole,
                settles,
                shape,
                f"Y_eo of the {AXES[k]} axis",
                "the environment-port velocity of an open two-port integrates a constant "
                "operator force; measure it against its ramp asymptote (reference="
                "'asymptote'), or use a regulator without a pole at s = 0",
            )
        absent = np.any(pole != 0, axis=-1) | ~settles
        if reference == "dc":
            set_point = np.where(absent, np.nan, laurent[:, -1])
            return t, y.reshape(*shape, t.size), set_point.reshape(shape)
        set_point = steady_state_response(laurent, t)
        set_point[absent] = np.nan
        return t, y.reshape(*shape, t.size), set_point.reshape(*shape, t.size)

    def _time_grid(
        self, axis: int | str, tau: float, n_samples: int, reference: str
    ) -> tuple[int, NDArray]:
        """The axis index and the uniform samples of [0, τ] of a step response of Y_eo, after
        checking the variant (the physical one only), τ, the sample count and the reference."""
        if self.variant != "physical":
            raise UnsupportedModelError(
                f"time responses are available for the physical variant only, got {self.variant!r}"
            )
        k = _axis_index(axis)
        if _positive_or_none("tau", tau, "s") is None:
            raise ParameterError("tau must be a positive time (s), got None")
        n_samples = nonnegative_integer("n_samples", n_samples, minimum=2)
        if reference not in ("dc", "asymptote"):
            raise ParameterError(f"reference must be 'dc' or 'asymptote', got {reference!r}")
        return k, np.linspace(0.0, tau, n_samples)

    def itae_eo(
        self,
        axis: int | str,
        tau: float = 1.0,
        n_samples: int = 1001,
        *,
        reference: Literal["dc", "asymptote"] = "asymptote",
    ) -> NDArray:
        """C_I of eq. 2.25 per parameter set: the ITAE of :meth:`step_response_eo` against
        its set point, by the trapezoid rule on the same samples.

        Regulators of order ≤ 1 are integrated by a compiled kernel over the modal parts of
        the response (one pass per set, no (sets × samples) array:
        :func:`compliant.twoport.kernels.first_order_itae`); others from the response of
        :meth:`step_response_eo` by :func:`~compliant.twoport.itae`.

        Parameters
        ----------
        axis, tau, n_samples, reference
            As for :meth:`step_response_eo`.

        Returns
        -------
        ndarray, shape (*batch,)
            m·s/N; NaN where the response has no set point, ∞ where it overflows.

        Raises
        ------
        UnsupportedModelError
            For the seed variant.
        ParameterError
            If ``tau``, ``n_samples`` or ``reference`` is out of range.
        """
        from compliant.twoport.indices import itae
        from compliant.twoport.kernels import first_order_itae

        k, t = self._time_grid(axis, tau, n_samples, reference)
        shape = self.regulator_o.batch_shape
        response = self._eo_response(k, t, "modal", materialize=False)
        laurent, settles = response.laurent, response.settles
        pole = laurent[:, :-1]
        if reference == "dc":
            absent = np.any(pole != 0, axis=-1) | ~settles
            a0, a1 = laurent[:, -1], np.zeros(laurent.shape[0])
        else:
            absent = np.any(pole[:, :-1] != 0, axis=-1) | ~settles  # no t² or higher terms
            a0, a1 = laurent[:, -1], laurent[:, -2]
        a0 = np.where(absent, np.nan, a0)
        out = np.empty(laurent.shape[0])
        for piece in response.pieces:
            out[piece.rows] = first_order_itae(
                t, response.y1, response.w, piece.x, piece.inverse, piece.D, piece.C,
                a0[piece.rows], a1[piece.rows],
            )  # fmt: skip
        if response.y is not None:
            rows = np.flatnonzero(response.materialized)
            y = response.y[rows]
            finite = np.all(np.isfinite(y), axis=-1)
            values = np.where(absent[rows], np.nan, np.inf)
            ok = finite & ~absent[rows]
            if np.any(ok):
                sp = a0[rows][ok, None] + a1[rows][ok, None] * t
                values[ok] = itae(t, y[ok], sp)
            out[rows] = values
        return out.reshape(shape)

    def _eo_shared(
        self, k: int, t: NDArray, method: Literal["modal", "exact"], q_g: int
    ) -> _EoShared:
        """The regulator-independent part of :meth:`_eo_response` on ``t``: H₂ (the mechanical
        response to v_d after the path factor), the mechanical path's step response and
        Laurent coefficients, and H₂'s modal form; ``q_g`` bounds the regulators' order."""
        n = self.linearization.n
        mech = self._mechanical_state_space()
        Am, Bm, Ce = mech.A, mech.B, mech.C[6 + k]
        Bt = Bm[:, :n] @ self._stacked_jacobian[k]
        Bv = Bm[:, n:] @ self._redundancy_resolution[:, k]
        p = self.outer_loop.path_state_space()
        Ap, Bp, Cp, Dp = (np.asarray(x, dtype=float) for x in (p.A, p.B, p.C, p.D))
        nm, npth = Am.shape[0], Ap.shape[0]
        nh = nm + npth  # H₂ = mechanical response to v_d, after the path factor
        Ah = np.zeros((nh, nh))
        Ah[:nm, :nm], Ah[:nm, nm:], Ah[nm:, nm:] = Am, np.outer(Bv, Cp[0]), Ap
        Bh = np.concatenate([Bv * Dp[0, 0], Bp[:, 0]])
        Ch = np.concatenate([Ce, np.zeros(npth)])
        orders = np.arange(-(nh + q_g), 1)  # q bounds the pole order
        return _EoShared(
            Ah=Ah,
            Bh=Bh,
            Ch=Ch,
            y1=_step_states(Am[None], Bt[None], t)[0] @ Ce,
            h1=laurent_coefficients(Am[None], Bt[None], Ce[None], orders)[0],
            orders=orders,
            settles=bool(np.all(settling_poles(np.linalg.eigvals(Ah)))),
            modal=_read_only(_ModalPath.build(Ah, Bh, Ch, t)) if method == "modal" else None,
        )

    def _eo_response(
        self, k: int, t: NDArray, method: Literal["modal", "exact"], *, materialize: bool
    ) -> _EoResponse:
        """The step response of Y_eo on ``t`` (:meth:`step_response_eo`), with its Laurent
        coefficients at s = 0 and whether it settles; unless ``materialize``, the sets of
        first-order regulators on the modal path are left as their modal parts."""
        reg = self.regulator_o
        q_g = max(int(np.shape(reg.polynomials()[1])[-1]) - 1, 0)
        key = ("eo", self.variant, self.include_gravity_stiffness, self.outer_loop, k, method)
        shared = self._shared((*key, q_g, t.tobytes()), partial(self._eo_shared, k, t, method, q_g))
        Ah, Bh, Ch, nh = shared.Ah, shared.Bh, shared.Ch, shared.Ah.shape[0]
        y1, h1, mech_settles, modal = shared.y1, shared.h1, shared.settles, shared.modal
        orders = shared.orders
        size = int(np.prod(reg.batch_shape))
        y = np.empty((size, t.size)) if materialize else None
        materialized = np.zeros(size, dtype=bool)
        pieces: list[_ModalPiece] = []
        laurent = np.empty((size, orders.size))
        settles = np.empty(size, dtype=bool)
        for group in reg.realization_groups():
            U, r = group.A.shape[0], group.A.shape[-1]
            rows, inv = group.index, group.inverse
            regulator_poles = np.linalg.eigvals(group.A) if r else np.zeros((U, 0))
            settles[rows] = mech_settles & np.all(settling_poles(regulator_poles), axis=-1)[inv]
            x_g = modal.filtered(group.A[:, 0, 0]) if modal is not None and r == 1 else None
            if modal is not None and (r == 0 or x_g is not None):
                # g = D + C/(s − λ_g): y₂ = D w + C x (docs/twoport.md, "Modal ITAE").
                x = x_g if r == 1 else np.zeros((1, t.size))
                c = group.C[:, 0] if r == 1 else np.zeros(rows.size)
                if materialize:
                    y[rows] = y1 + group.D[:, None] * modal.w + c[:, None] * x[inv]
                else:
                    pieces.append(_ModalPiece(rows, x, inv if r == 1 else 0 * inv, group.D, c))
                lau = np.zeros((rows.size, orders.size))
                lau[:, -1] = group.D * modal.dc
                if r == 1:
                    pole = group.A[inv, 0, 0]
                    integrating = pole == 0
                    with np.errstate(divide="ignore"):
                        lau[:, -1] += np.where(
                            integrating,
                            group.C[:, 0] * modal.slope,
                            -group.C[:, 0] / pole * modal.dc,
                        )
                    lau[:, -2] = np.where(integrating, group.C[:, 0] * modal.dc, 0.0)
                laurent[rows] = h1 + lau
                continue
            if y is None:
                y = np.empty((size, t.size))
            materialized[rows] = True
            A = np.zeros((U, nh + r, nh + r))
            A[:, :nh, :nh] = Ah
            if r:
                A[:, nh, :nh] = Ch  # the regulator filters H₂'s output w = C_h x_h
            A[:, nh:, nh:] = group.A
            B = np.zeros((U, nh + r))
            B[:, :nh] = Bh
            x = _step_states(A, B, t)
            y[rows] = y1 + group.D[:, None] * (x[..., :nh] @ Ch)[inv]
            for c in range(r):
                y[rows] += group.C[:, c, None] * x[inv, :, nh + c]
            out = np.concatenate([group.D[:, None] * Ch, group.C], axis=-1)  # y₂ = out · x
            laurent[rows] = h1 + laurent_coefficients(A, B, out, orders, inv)
        return _EoResponse(
            y=y,
            materialized=materialized if not materialize else np.ones(size, dtype=bool),
            laurent=laurent,
            settles=settles,
            y1=y1,
            w=modal.w if modal is not None else np.zeros(t.size),
            pieces=pieces,
        )

    def reduced_axis_model(
        self, axis: int | str, threshold: float = 1e-7, omega: ArrayLike | None = None
    ) -> ReducedModel:
        """Balanced truncation with DC matching of one axis (seed 000, app. 2.9.2).

        States with Hankel singular values below ``threshold`` are removed
        (python-control ``balred`` with ``method="matchdc"``, slycot).

        Parameters
        ----------
        axis : int or str
            "x", "y", "z", "rx", "ry" or "rz".
        threshold : float
            Absolute Hankel-singular-value threshold (the seed's 1e-7), > 0.
        omega : array_like, optional
            Grid for the error check (rad/s), non-negative; the seed's 200 points by default.

        Raises
        ------
        UnstableModelError
            If the axis model has a pole with Re s ≥ 0 (balanced truncation needs an
            asymptotically stable model; e.g. ``include_gravity_stiffness=True`` keeps θ_d
            as a state, a pole at s = 0).
        ParameterError
            If ``threshold`` is not positive or ``omega`` has a negative entry.
        """
        if _positive_or_none("threshold", threshold, "m/(N·s)") is None:
            raise ParameterError("threshold must be a positive number, got None")
        w = DEFAULT_OMEGA if omega is None else frequency_grid(omega)
        full = self.axis_state_space(axis)
        poles = full.poles()
        if np.any(poles.real >= 0):
            bad = poles[poles.real >= 0]
            raise UnstableModelError(
                f"balanced reduction needs an asymptotically stable model, but the {axis!r} "
                f"axis model has {bad.size} poles with Re s >= 0: {np.round(bad, 6).tolist()}"
            )
        import control

        hsv = np.asarray(control.hsvd(full))
        keep = int(np.sum(hsv >= threshold))
        reduced = full if keep == full.nstates else control.balred(full, keep, method="matchdc")
        fr_full = np.moveaxis(full.frequency_response(w).complex, -1, 0)
        fr_red = np.moveaxis(reduced.frequency_response(w).complex, -1, 0)
        err = np.linalg.norm(fr_red - fr_full, ord=2, axis=(1, 2)) / np.linalg.norm(
            fr_full, ord=2, axis=(1, 2)
        )
        return ReducedModel(
            system=reduced,
            full=full,
            hankel_singular_values=hsv,
            n_removed=full.nstates - keep,
            stable=bool(np.all(reduced.poles().real < 0)),
            max_relative_error=float(err.max()),
        )
