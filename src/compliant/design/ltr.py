"""Loop transfer recovery by eigenstructure assignment of the observer (seed 001, ch. 7).

The compensator ``K(s) = G (sI - A + BG + HC)^-1 H`` (eq. 7.4) recovers the state-feedback
loop ``G (sI - A)^-1 B`` when the observer ``A - HC`` has j eigenvalues at the finite
transmission zeros ``s_i`` of the plant with left eigenvectors equal to the zero directions
``z_i`` (theorem of §7.3), and its other n - j eigenvalues far in the left half-plane
(§7.5). ``H`` then follows from the n assigned left eigenvectors (eq. 7.45).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import state_space_response
from compliant._validation import RCOND_SINGULAR, freeze_arrays, real_matrix, square_matrix
from compliant.errors import (
    DependentEigenvectorsError,
    NonFiniteError,
    ParameterError,
    PoleCollisionError,
    RecoveryNotGuaranteedWarning,
    ShapeError,
    SingularMatrixError,
    UncontrollableError,
    UnobservableError,
)

__all__ = [
    "LTRObserver",
    "TransmissionZeros",
    "design_ltr_observer",
    "loop_transfer_function",
    "transmission_zeros",
]

_EPS = np.finfo(float).eps
#: Distance, relative to the system matrix's norm, below which zeros are one multiple zero.
_SAME_ZERO = 1e-6
#: Relative imaginary part of H (and of a pole) below which it is treated as real.
_REAL = 1e-8


@dataclass(frozen=True, kw_only=True)
class TransmissionZeros:
    """Finite transmission zeros of a square plant and their left directions (eq. 7.12).

    Attributes
    ----------
    zeros : ndarray, shape (j,), complex
        Finite zeros s_i (rad/s), sorted by real part, conjugate pairs adjacent.
    state_directions : ndarray, shape (j, n), complex
        Left zero directions z_iᵀ.
    input_directions : ndarray, shape (j, m), complex
        Input directions w_iᵀ, with ``[z_iᵀ, -w_iᵀ] [[s_i I - A, B], [C, 0]] = 0``; scaled to
        unit norm with the entry of largest modulus real positive (z_i is scaled instead
        when w_i = 0, an input-decoupling zero).
    """

    zeros: NDArray
    state_directions: NDArray
    input_directions: NDArray

    def __post_init__(self) -> None:
        freeze_arrays(self)


def _square_plant(A: ArrayLike, B: ArrayLike, C: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    A = square_matrix("A", A)
    B = real_matrix("B", B)
    n, m = A.shape[0], B.shape[1]
    if B.shape[0] != n:
        raise ShapeError(f"B must have {n} rows to match A, got shape {B.shape}")
    C = real_matrix("C", C, (m, n))
    return A, B, C


def _system_matrix(A: NDArray, B: NDArray, C: NDArray, s: complex) -> NDArray:
    n, m = B.shape
    return np.block([[s * np.eye(n) - A, B], [C, np.zeros((m, m))]])


def _finite_zeros(A: NDArray, B: NDArray, C: NDArray, tol: float) -> NDArray:
    """Finite zeros of (A, B, C, 0): deflate the infinite zeros, then solve a QZ problem.

    Each step keeps the constrained states x = T1 ξ with C2 x = 0, C2 the outputs without
    feedthrough; their derivative T2ᵀ(A x + B u) becomes an output. The order drops until D
    is invertible; the remaining n zeros are the finite eigenvalues of the pencil.
    """
    m = B.shape[1]
    D = np.zeros((m, m))
    while True:
        n = A.shape[0]
        U, sd, _ = np.linalg.svd(D)
        r = int(np.sum(sd > tol))
        if r == m:
            break
        q = m - r
        C1, C2, D1 = (U.T @ C)[:r], (U.T @ C)[r:], (U.T @ D)[:r]
        if n < q or np.linalg.svd(C2, compute_uv=False)[q - 1] <= tol:
            raise SingularMatrixError(
                "the system matrix [[sI - A, B], [C, 0]] is singular for every s: the plant "
                "needs rank B = rank C = m and an invertible transfer matrix (eq. 7.11)"
            )
        Vh = np.linalg.svd(C2)[2]
        T1, T2 = Vh[q:].T, Vh[:q].T
        A, B, C, D = (
            T1.T @ A @ T1,
            T1.T @ B,
            np.vstack([C1 @ T1, T2.T @ A @ T1]),
            np.vstack([D1, T2.T @ B]),
        )
    N = np.zeros((n + m, n + m))
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eig(
        np.block([[A, B], [C, D]]), N, right=False, homogeneous_eigvals=True
    )
    keep = np.argsort(-np.abs(beta) / np.hypot(np.abs(alpha), np.abs(beta)))[:n]
    return alpha[keep] / beta[keep]


def transmission_zeros(A: ArrayLike, B: ArrayLike, C: ArrayLike) -> TransmissionZeros:
    """Finite transmission zeros of the square plant (A, B, C) (seed 001, eqs. 7.10-7.12).

    The zeros are the finite eigenvalues of the Rosenbrock pencil after its infinite zeros
    are deflated (so zeros at infinity of any order are removed exactly, not by a threshold
    on the QZ output); each left null vector ``[z_iᵀ, -w_iᵀ]`` of the system matrix at s_i is
    its singular vector of smallest singular value. A multiple zero gets as many
    independent directions as the system matrix has null vectors there.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n, m)
        Input matrix.
    C : array_like, shape (m, n)
        Output matrix.

    Returns
    -------
    TransmissionZeros
        Zeros (rad/s), state directions (j, n) and input directions (j, m).

    Raises
    ------
    ShapeError
        If A is not square, or B, C do not match A and each other (m inputs, m outputs).
    NonFiniteError
        If an entry is NaN or infinite.
    SingularMatrixError
        If the system matrix is singular for every s (rank B < m, rank C < m, or
        det C (sI - A)^-1 B = 0 identically).
    """
    A, B, C = _square_plant(A, B, C)
    n, m = B.shape
    scale = max(np.linalg.norm(_system_matrix(A, B, C, 0.0)), np.finfo(float).tiny)
    tol = 10 * (n + m) * _EPS * scale
    found = _finite_zeros(A, B, C, tol)
    # A multiple zero comes out of QZ split by up to eps^(1/k): merge each cluster to its mean.
    near = _SAME_ZERO * np.maximum(scale, np.abs(found))
    label = np.full(found.size, -1)
    for i in range(found.size):
        if label[i] < 0:
            label[(label < 0) & (np.abs(found - found[i]) <= near[i])] = i
    merged = np.array([found[label == k].mean() for k in label], dtype=complex)
    merged = np.where(np.abs(merged.imag) <= near, merged.real, merged)
    upper = np.sort_complex(merged[merged.imag >= 0])
    Y = np.empty((upper.size, n + m), dtype=complex)
    for i, s in enumerate(upper):
        k = 1 + int(np.sum(upper[:i] == s))  # rank of s among the copies of a multiple zero
        _, sv, vh = np.linalg.svd(_system_matrix(A, B, C, s).T)
        y = vh[-k].conj() if sv[-k] <= np.sqrt(_EPS) * sv[0] else vh[-1].conj()
        w = -y[n:]
        ref = w if np.linalg.norm(w) > np.sqrt(_EPS) * np.linalg.norm(y) else y[:n]
        big = ref[np.argmax(np.abs(ref))]
        Y[i] = y * np.conj(big) / abs(big) / np.linalg.norm(ref)
    pairs = upper.imag > 0
    zeros = np.concatenate([upper, upper[pairs].conj()])
    Y = np.concatenate([Y, Y[pairs].conj()])
    order = np.lexsort((-zeros.imag, np.abs(zeros.imag), zeros.real))
    return TransmissionZeros(
        zeros=zeros[order], state_directions=Y[order, :n], input_directions=-Y[order, n:]
    )


def loop_transfer_function(A: ArrayLike, B: ArrayLike, G: ArrayLike, omega: ArrayLike) -> NDArray:
    """Frequency response ``G (jωI - A)^-1 B`` on a grid (seed 001, fig. 7-2 and eq. 7.8).

    With the state-feedback gain G this is the target loop of LTR; with G = C it is the
    plant ``G_p(jω)``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n, k)
        Input matrix.
    G : array_like, shape (p, n)
        Output (or state-feedback gain) matrix.
    omega : array_like, shape (n_omega,)
        Frequencies (rad/s), non-negative.

    Returns
    -------
    ndarray, shape (n_omega, p, k), complex
        The response at each frequency.

    Raises
    ------
    ShapeError
        If the matrices do not match or omega is not 1-D and non-negative.
    NonFiniteError
        If an entry is NaN or infinite.
    """
    A = square_matrix("A", A)
    n = A.shape[0]
    B = real_matrix("B", B)
    G = real_matrix("G", G)
    if B.shape[0] != n or G.shape[1] != n:
        raise ShapeError(f"B must have {n} rows and G {n} columns, got {B.shape} and {G.shape}")
    return state_space_response(A, B, G, omega)


@dataclass(frozen=True, kw_only=True)
class LTRObserver:
    """Observer gain designed for loop transfer recovery, with its eigenstructure (§7.5).

    Attributes
    ----------
    A, B, C : ndarray, shapes (n, n), (n, m), (m, n)
        The plant (eqs. 7.1-7.2).
    G : ndarray, shape (m, n)
        State-feedback gain (eq. 7.3).
    H : ndarray, shape (n, m)
        Observer gain (eq. 7.45).
    observer_poles : ndarray, shape (n,), complex
        Eigenvalues μ_i of A - HC (rad/s): the j finite transmission zeros (or their mirror
        images) first, then the requested poles in the order given.
    left_eigenvectors : ndarray, shape (n, n), complex
        Row i is v_iᵀ, with v_iᵀ (μ_i I - A + HC) = 0 (eq. 7.5).
    input_directions : ndarray, shape (n, m), complex
        Row i is w_iᵀ = -v_iᵀ H (eq. 7.43).
    mirrored : bool
        True if some zeros had Re ≥ 0 and the poles were placed at their mirror images.
    """

    A: NDArray
    B: NDArray
    C: NDArray
    G: NDArray
    H: NDArray
    observer_poles: NDArray
    left_eigenvectors: NDArray
    input_directions: NDArray
    mirrored: bool

    @property
    def _compensator_a(self) -> NDArray:
        return self.A - self.B @ self.G - self.H @ self.C

    def compensator(self) -> control.StateSpace:
        """The compensator ``K(s) = G (sI - A + BG + HC)^-1 H`` (eq. 7.4), m x m."""
        m = self.H.shape[1]
        return control.StateSpace(self._compensator_a, self.H, self.G, np.zeros((m, m)))

    def compensator_poles(self) -> NDArray:
        """Eigenvalues of A - BG - HC (rad/s), shape (n,); they tend to the plant zeros."""
        return np.linalg.eigvals(self._compensator_a)

    def compensator_zeros(self) -> NDArray:
        """Finite transmission zeros of K(s) (rad/s); they tend to those of G (sI - A)^-1 B."""
        return transmission_zeros(self._compensator_a, self.H, self.G).zeros

    def loop_transfer(self, omega: ArrayLike) -> tuple[NDArray, NDArray]:
        """Recovered loop ``K G_p`` and target loop ``G (sI - A)^-1 B`` at s = jω (eqs. 7.7-7.8).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s).

        Returns
        -------
        recovered, target : ndarray, shape (n_omega, m, m), complex
        """
        plant = loop_transfer_function(self.A, self.B, self.C, omega)
        compensator = loop_transfer_function(self._compensator_a, self.H, self.G, omega)
        return compensator @ plant, loop_transfer_function(self.A, self.B, self.G, omega)

    def loop_singular_values(self, omega: ArrayLike) -> tuple[NDArray, NDArray]:
        """Singular values of the recovered and target loops (fig. 7-6).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies (rad/s).

        Returns
        -------
        recovered, target : ndarray, shape (n_omega, m)
            Singular values in descending order.
        """
        recovered, target = self.loop_transfer(omega)
        return np.linalg.svd(recovered, compute_uv=False), np.linalg.svd(target, compute_uv=False)


def _require_full_rank(matrix: NDArray, n: int, error: type[Exception], message: str) -> None:
    sv = np.linalg.svd(matrix, compute_uv=False)
    if sv[0] == 0.0 or sv[n - 1] <= max(matrix.shape) * _EPS * sv[0]:
        raise error(message)


def _conjugate_partners(poles: NDArray) -> NDArray:
    """Index of each pole's complex conjugate in ``poles`` (itself if real); made exact."""
    partner = np.full(poles.size, -1)
    for i, p in enumerate(poles):
        if abs(p.imag) <= _REAL * abs(p):
            poles[i], partner[i] = p.real, i
        elif p.imag > 0:
            free = (partner < 0) & (np.abs(poles - p.conjugate()) <= _REAL * abs(p))
            if free.any():
                k = int(np.argmax(free))
                poles[k], partner[i], partner[k] = p.conjugate(), k, i
    if np.any(partner < 0):
        raise ParameterError(f"poles must be a self-conjugate set, got {poles.tolist()}")
    return partner


def _left_eigenvectors(A: NDArray, C: NDArray, poles: NDArray, W: NDArray) -> NDArray:
    """Rows v_iᵀ = w_iᵀ C (μ_i I - A)^-1 (eq. 7.41)."""
    resolvent = poles[:, None, None] * np.eye(A.shape[0]) - A
    collide = np.linalg.cond(resolvent) > 1 / RCOND_SINGULAR
    if collide.any():
        raise PoleCollisionError(
            f"observer poles {poles[collide]} are eigenvalues of A: eq. 7.41 needs μI - A "
            "invertible"
        )
    return np.linalg.solve(np.swapaxes(resolvent, 1, 2), (W @ C)[..., None])[..., 0]


def design_ltr_observer(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    G: ArrayLike,
    poles: ArrayLike,
    input_directions: ArrayLike | None = None,
) -> LTRObserver:
    """Observer gain H for loop transfer recovery by eigenstructure assignment (§7.5).

    The j finite eigenvalues of A - HC are placed at the finite transmission zeros s_i with
    left eigenvectors v_i = z_i (eqs. 7.17-7.19); the other n - j at ``poles`` with
    v_iᵀ = w_iᵀ C (μ_i I - A)^-1 (eq. 7.41); then H = -[v]^-1 [w] (eq. 7.45). A zero with
    Re s_i ≥ 0 is replaced by its mirror image -conj(s_i), with v_i from eq. 7.41 and w_i its
    input direction: the observer stays stable but recovery is not guaranteed (§7.4); a zero
    on the imaginary axis is its own mirror image, so the observer is then marginally stable.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n, m)
        Input matrix; (A, B) controllable.
    C : array_like, shape (m, n)
        Output matrix; (A, C) observable.
    G : array_like, shape (m, n)
        State-feedback gain (eq. 7.3), kept for the compensator.
    poles : array_like, shape (n - j,)
        Remaining observer poles (rad/s), a self-conjugate set with Re μ_i < 0, far in the
        left half-plane:
        the farther, the closer K G_p is to G (sI - A)^-1 B.
    input_directions : array_like, shape (n - j, m), optional
        w_iᵀ of the remaining poles; the row of a pole's conjugate must be the conjugate
        of its row. Default: rows of the m x m identity in turn, a conjugate pole taking
        its partner's row (the seed's example uses [1 0], [0 1]).

    Returns
    -------
    LTRObserver
        The gain H with its eigenstructure and the loops it gives.

    Raises
    ------
    ShapeError
        If the shapes do not match or the number of poles is not n - j.
    ParameterError
        If the poles are not a self-conjugate set in the open left half-plane, or the input
        directions would make H complex.
    NonFiniteError
        If an entry is NaN or infinite.
    UncontrollableError, UnobservableError
        If (A, B) is not controllable or (A, C) not observable.
    SingularMatrixError
        If the plant's system matrix is singular for every s.
    PoleCollisionError
        If a pole placed through eq. 7.41 is an eigenvalue of A.
    DependentEigenvectorsError
        If the left eigenvectors are linearly dependent (§7.5: the method then fails).

    Warns
    -----
    RecoveryNotGuaranteedWarning
        If the plant is non-minimum phase and zeros were mirrored.
    """
    A, B, C = _square_plant(A, B, C)
    n, m = B.shape
    G = real_matrix("G", G, (m, n))
    _require_full_rank(control.ctrb(A, B), n, UncontrollableError, "(A, B) is not controllable")
    _require_full_rank(control.obsv(A, C), n, UnobservableError, "(A, C) is not observable")
    tz = transmission_zeros(A, B, C)
    j = tz.zeros.size
    poles = np.atleast_1d(np.array(poles, dtype=complex))
    if poles.ndim != 1 or poles.size != n - j:
        raise ShapeError(
            f"the plant has {j} finite zeros: give n - j = {n - j} poles, got {poles.size}"
        )
    if not np.all(np.isfinite(poles)):
        raise NonFiniteError(f"poles must be finite (rad/s), got {poles.tolist()}")
    if np.any(poles.real >= 0):
        raise ParameterError(
            "observer poles must lie in the open left half-plane (Re μ_i < 0, rad/s), got "
            f"{poles.tolist()}: an observer with the poles {poles[poles.real >= 0].tolist()} "
            "would be unstable"
        )
    partner = _conjugate_partners(poles)
    if input_directions is None:
        W = np.zeros((n - j, m), dtype=complex)
        upper = np.flatnonzero(poles.imag >= 0)
        W[upper] = np.eye(m)[np.arange(upper.size) % m]
        W[poles.imag < 0] = W[partner[poles.imag < 0]].conj()
    else:
        W = np.array(input_directions, dtype=complex)
        if W.shape != (n - j, m):
            raise ShapeError(f"input_directions must have shape {(n - j, m)}, got {W.shape}")
        if not np.all(np.isfinite(W)):
            raise NonFiniteError("input_directions have non-finite entries")

    unstable = tz.zeros.real >= 0
    mu = np.concatenate([np.where(unstable, -tz.zeros.conj(), tz.zeros), poles])
    W = np.concatenate([tz.input_directions, W])
    by_eq_7_41 = np.concatenate([unstable, np.ones(n - j, dtype=bool)])
    V = np.empty((n, n), dtype=complex)
    V[~by_eq_7_41] = tz.state_directions[~unstable]
    V[by_eq_7_41] = _left_eigenvectors(A, C, mu[by_eq_7_41], W[by_eq_7_41])
    if unstable.any():
        warnings.warn(
            f"non-minimum-phase plant: zeros {tz.zeros[unstable]} were mirrored to "
            f"{mu[:j][unstable]}; loop transfer recovery is not guaranteed (seed 001, §7.4)",
            RecoveryNotGuaranteedWarning,
            stacklevel=2,
        )

    row_norms = np.maximum(np.linalg.norm(V, axis=1, keepdims=True), np.finfo(float).tiny)
    U, sv, _ = np.linalg.svd(V / row_norms)
    if sv[-1] < RCOND_SINGULAR * sv[0]:
        involved = mu[np.abs(U[:, -1]) > 1e-6]
        raise DependentEigenvectorsError(
            f"the left eigenvectors of the poles {involved} are linearly dependent "
            f"(reciprocal condition {sv[-1] / sv[0]:.3g}); choose other poles or input "
            "directions (seed 001, §7.5)"
        )
    H = np.linalg.solve(V, -W)
    if np.max(np.abs(H.imag)) > _REAL * max(np.max(np.abs(H)), np.finfo(float).tiny):
        raise ParameterError(
            "H is not real: the input direction of each complex pole's conjugate must be the "
            f"conjugate of its own (largest imaginary part of H {np.max(np.abs(H.imag)):.3g})"
        )
    return LTRObserver(
        A=A,
        B=B,
        C=C,
        G=G,
        H=H.real,
        observer_poles=mu,
        left_eigenvectors=V,
        input_directions=W,
        mirrored=bool(unstable.any()),
    )
