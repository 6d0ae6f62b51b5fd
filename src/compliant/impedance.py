"""Target impedance J s² + C s + K and its eigenstructure (seed 001, ch. 2–3, app. A–B)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from compliant._validation import (
    frequency_grid,
    require_nonsingular,
    require_symmetric_positive_definite,
    square_matrix,
)
from compliant.errors import ParameterError, ShapeError, UnstableTargetError

__all__ = ["STABILITY_RTOL", "TargetImpedance", "modal_matrix", "sort_eigenvalues", "state_matrix"]

#: A target is stable when every eigenvalue has Re λ < −STABILITY_RTOL · ρ(A_t), ρ the
#: spectral radius: a margin above rounding that refuses undamped (C = 0) targets, whose
#: computed eigenvalues scatter about the imaginary axis.
STABILITY_RTOL = 1e-10


def sort_eigenvalues(values: ArrayLike) -> NDArray:
    """Indices ordering eigenvalues slowest first: by decreasing real part, then imaginary.

    Conjugate pairs end up adjacent (positive imaginary part first).
    """
    v = np.asarray(values)
    return np.lexsort((-v.imag, -v.real))


def _is_symmetric(a: NDArray) -> bool:
    return bool(np.allclose(a, a.T, rtol=1e-12, atol=1e-14 * max(1.0, np.abs(a).max())))


def is_symmetric_positive_definite(a: NDArray) -> bool:
    """Whether ``a`` is symmetric (to rounding) with all eigenvalues positive."""
    if not _is_symmetric(a):
        return False
    return bool(np.linalg.eigvalsh(0.5 * (a + a.T)).min() > 0.0)


def state_matrix(J: NDArray, C: NDArray, K: NDArray) -> NDArray:
    """A_t = [[0, I], [−J⁻¹K, −J⁻¹C]] of J ÿ + C ẏ + K y = 0 (seed 001, eq. 2.6), unvalidated.

    Used for combinations that need not be stable, such as a target in contact with an
    environment (eq. A.12).

    Parameters
    ----------
    J, C, K : ndarray, shape (n, n)
        Inertia (non-singular), damping and stiffness.

    Returns
    -------
    ndarray, shape (2n, 2n)
    """
    n = J.shape[0]
    Jinv = np.linalg.inv(J)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Jinv @ K, -Jinv @ C]])


def modal_matrix(J: ArrayLike, K: ArrayLike) -> tuple[NDArray, NDArray]:
    """Modal matrix R of the conservative dynamics J ÿ + K y = 0 (seed 001, eqs. B.15–B.19).

    Parameters
    ----------
    J, K : array_like, shape (n, n)
        Symmetric positive-definite target inertia and stiffness.

    Returns
    -------
    R : ndarray, shape (n, n)
        Columns are the latent vectors r'_i, scaled so that Rᵀ J R = I (B.19); columns are
        ordered by increasing natural frequency and defined up to sign.
    omega2 : ndarray, shape (n,)
        Squared natural frequencies ω_i², the diagonal of Rᵀ K R (B.18).

    Raises
    ------
    ShapeError
        If J or K is not square or they differ in size.
    NotPositiveDefiniteError
        If J or K is not symmetric positive definite (symmetric within
        :data:`compliant._validation.SYMMETRY_RTOL` relative to its 2-norm), as eq. B.16
        needs.
    """
    Jm = square_matrix("J", J)
    Km = square_matrix("K", K, Jm.shape[0])
    for name, mat in (("J", Jm), ("K", Km)):
        require_symmetric_positive_definite(name, mat)
    omega2, R = scipy.linalg.eigh(Km, Jm)
    return R, omega2


@dataclass(frozen=True, kw_only=True)
class TargetImpedance:
    """Target impedance ΔD = (J s² + C s + K) ΔY (seed 001, eq. 2.2).

    The matrices need not be symmetric (Example 6.1 case 2 has a non-symmetric C), but the
    target must be asymptotically stable, since the controller reproduces it (ch. 3.3):
    every eigenvalue λ of A_t (eqs. 2.6, 3.3), i.e. every root of
    det(J λ² + C λ + K) = 0, must satisfy Re λ < −τ ρ(A_t) with ρ the spectral radius and
    τ = :data:`STABILITY_RTOL` = 10⁻¹⁰. A negative damping or stiffness (−C, −K) or an
    undamped target (C = 0, eigenvalues on the imaginary axis) is refused. J, C, K
    symmetric positive definite (Theorem 1, app. A) is sufficient.

    Parameters
    ----------
    J : array_like, shape (n, n)
        Target inertia (N·s²/m, or the seed's lbf·s²/ft), non-singular.
    C : array_like, shape (n, n)
        Target damping (N·s/m).
    K : array_like, shape (n, n)
        Target stiffness (N/m), non-singular.

    Raises
    ------
    ShapeError
        If the matrices are not square or do not have the same size.
    NonFiniteError
        If an entry is NaN or infinite.
    SingularMatrixError
        If J or K is singular (J⁻¹ enters A_t, eq. 2.6; K⁻¹ is the static compliance).
    UnstableTargetError
        If an eigenvalue violates the stability condition above.

    Examples
    --------
    >>> import numpy as np
    >>> t = TargetImpedance(J=np.diag([1.0, 2.0]), C=np.diag([3.0, 6.0]), K=np.diag([2.0, 4.0]))
    >>> np.round(np.sort(t.eigenvalues.real), 6)
    array([-2., -2., -1., -1.])
    """

    J: NDArray
    C: NDArray
    K: NDArray

    def __post_init__(self) -> None:
        J = square_matrix("J", self.J)
        n = J.shape[0]
        C = square_matrix("C", self.C, n)
        K = square_matrix("K", self.K, n)
        require_nonsingular("J", J)
        require_nonsingular("K", K)
        lam = np.linalg.eigvals(state_matrix(J, C, K))
        bound = -STABILITY_RTOL * float(np.abs(lam).max())
        bad = lam[lam.real >= bound]
        if bad.size:
            raise UnstableTargetError(
                "the target impedance J s² + C s + K must be asymptotically stable "
                f"(every eigenvalue with Re λ < {bound:.3g}, seed 001 ch. 3.3), but it has "
                f"eigenvalues {np.round(bad, 6).tolist()}; check the signs of C and K"
            )
        for name, value in (("J", J), ("C", C), ("K", K)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def from_damping_ratio(
        cls, *, J: ArrayLike, K: ArrayLike, zeta: ArrayLike | float
    ) -> TargetImpedance:
        """Target whose damping gives each mode of (J, K) the damping ratio ζ_i.

        C = 2 R⁻ᵀ ξ √(Rᵀ K R) R⁻¹ (seed 001, eqs. B.23–B.26) with R from :func:`modal_matrix`.
        ζ_i ≥ 1 gives real (over-damped, hence simple) eigenvalues (app. B, Theorem 5).

        Parameters
        ----------
        J, K : array_like, shape (n, n)
            Symmetric positive-definite inertia and stiffness.
        zeta : float or array_like, shape (n,)
            Damping ratio per mode (ordered by increasing natural frequency), positive.

        Raises
        ------
        ShapeError
            If ``zeta`` has the wrong length.
        ParameterError
            If an entry of ``zeta`` is not finite and positive.
        NotPositiveDefiniteError
            If J or K is not symmetric positive definite.
        """
        R, omega2 = modal_matrix(J, K)
        n = R.shape[0]
        xi = (
            np.broadcast_to(np.asarray(zeta, dtype=float), (n,))
            if np.ndim(zeta) == 0
            else (np.asarray(zeta, dtype=float))
        )
        if xi.shape != (n,):
            raise ShapeError(f"zeta must be a scalar or have length {n}, got shape {xi.shape}")
        if not np.all(np.isfinite(xi)) or np.any(xi <= 0):
            raise ParameterError(f"zeta must be finite and positive (dimensionless), got {zeta!r}")
        Rinv = np.linalg.inv(R)
        C = 2.0 * Rinv.T @ np.diag(xi * np.sqrt(omega2)) @ Rinv
        return cls(J=np.asarray(J, dtype=float), C=0.5 * (C + C.T), K=np.asarray(K, dtype=float))

    @property
    def n(self) -> int:
        """Number of interaction-port coordinates."""
        return self.J.shape[0]

    @cached_property
    def A_t(self) -> NDArray:
        """State matrix of eq. 2.6, shape (2n, 2n)."""
        return state_matrix(self.J, self.C, self.K)

    @cached_property
    def B_t(self) -> NDArray:
        """Input matrix of eq. 2.6, shape (2n, n)."""
        return np.vstack([np.zeros((self.n, self.n)), np.linalg.inv(self.J)])

    @cached_property
    def C_t(self) -> NDArray:
        """Output matrix of eq. 2.7, shape (n, 2n)."""
        return np.hstack([np.eye(self.n), np.zeros((self.n, self.n))])

    def state_space(self) -> control.StateSpace:
        """The target dynamics ΔD → ΔY as a python-control system (eqs. 2.6–2.7)."""
        return control.StateSpace(self.A_t, self.B_t, self.C_t, np.zeros((self.n, self.n)))

    def impedance(self, omega: ArrayLike) -> NDArray:
        """The impedance J (jω)² + C jω + K, shape (n_omega, n, n)."""
        s = 1j * frequency_grid(omega)[:, None, None]
        return self.J * s**2 + self.C * s + self.K

    def frequency_response(self, omega: ArrayLike) -> NDArray:
        """G_t(jω) = (J (jω)² + C jω + K)⁻¹ (seed 001, eq. 2.10).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies in rad/s.

        Returns
        -------
        ndarray, shape (n_omega, n, n)
            Compliance (m/N) at each frequency.
        """
        return np.linalg.inv(self.impedance(omega))

    @cached_property
    def _eigenstructure(self) -> tuple[NDArray, NDArray]:
        lam, Z = np.linalg.eig(self.A_t)
        order = sort_eigenvalues(lam)
        lam, Z = lam[order], Z[:, order]
        Q = Z[: self.n]
        Q = Q / np.linalg.norm(Q, axis=0)
        # Fix the phase so that the largest entry of each latent vector is real positive.
        idx = np.argmax(np.abs(Q), axis=0)
        phase = Q[idx, np.arange(Q.shape[1])]
        Q = Q * (np.abs(phase) / phase)
        if np.all(np.abs(lam.imag) == 0):
            lam, Q = lam.real, Q.real
        return lam, Q

    @property
    def eigenvalues(self) -> NDArray:
        """The 2n eigenvalues Λ of the target dynamics (seed 001, eq. 3.3), slowest first."""
        return self._eigenstructure[0]

    @property
    def latent_vectors(self) -> NDArray:
        """Right latent vectors q_i of D(λ_i) (eq. 3.5) as columns, unit norm, (n, 2n)."""
        return self._eigenstructure[1]

    @property
    def eigenvectors(self) -> NDArray:
        """Right eigenvectors z_i = [q_i; λ_i q_i] of A_t (eqs. 3.2–3.4), shape (2n, 2n)."""
        lam, Q = self._eigenstructure
        return np.vstack([Q, Q * lam])

    def joint_space_eigenvectors(self, Jc: ArrayLike) -> NDArray:
        """Eigenvectors V in joint coordinates, v_i = [Jc⁻¹ q_i; λ_i Jc⁻¹ q_i] (eqs. 3.12–3.13).

        Parameters
        ----------
        Jc : array_like, shape (n, n)
            Jacobian mapping joint to port coordinates (eq. 3.8), non-singular.
        """
        Jcm = square_matrix("Jc", Jc, self.n)
        require_nonsingular("Jc", Jcm)
        lam, Q = self._eigenstructure
        P = np.linalg.solve(Jcm, Q)
        return np.vstack([P, P * lam])

    def is_simple(self, rtol: float = 1e-6) -> bool:
        """Whether every eigenvalue's geometric multiplicity equals its algebraic one (app. B).

        Eigenvalues within ``rtol`` times the spectral radius are treated as one multiple
        eigenvalue λ of multiplicity α; the impedance is simple when the null space of
        D(λ) = J λ² + C λ + K has dimension α for every such λ (definition, app. B).
        """
        lam = np.linalg.eigvals(self.A_t)
        scale = max(1.0, float(np.abs(lam).max()))
        remaining = list(lam)
        while remaining:
            ref = remaining[0]
            group = [x for x in remaining if abs(x - ref) <= rtol * scale]
            remaining = [x for x in remaining if abs(x - ref) > rtol * scale]
            if len(group) == 1:
                continue
            mu = np.mean(group)
            D = self.J * mu**2 + self.C * mu + self.K
            size = max(
                np.abs(self.J).max() * abs(mu) ** 2,
                np.abs(self.C).max() * abs(mu),
                np.abs(self.K).max(),
            )
            sv = np.linalg.svd(D, compute_uv=False)
            nullity = int(np.sum(sv <= np.sqrt(rtol) * size))
            if nullity < len(group):
                return False
        return True

    def is_stable(self) -> bool:
        """Whether all eigenvalues lie in the open left half-plane (ch. 3.3).

        Always true for a constructed target: construction refuses unstable ones.
        """
        return bool(np.all(self.eigenvalues.real < 0))

    def satisfies_theorem_1(self) -> bool:
        """Theorem 1 (app. A), sufficient for stability: J, C, K symmetric positive definite."""
        return all(is_symmetric_positive_definite(m) for m in (self.J, self.C, self.K))

    def operating_range(self, beta: float) -> NDArray:
        """Operating range ω₀ of each entry: |j_ij (jω)² + c_ij jω| < β |k_ij| (eqs. 2.3–2.4).

        For an entry the left side grows monotonically with ω, so ω₀ solves
        j_ij² ω⁴ + c_ij² ω² = β² k_ij² in closed form.

        Parameters
        ----------
        beta : float
            Closeness to the pure stiffness, 0 < β < 1.

        Returns
        -------
        ndarray, shape (n, n)
            ω₀ in rad/s per entry; ``inf`` where j_ij = c_ij = 0 and k_ij ≠ 0, and ``nan``
            where k_ij = 0 (the inequality cannot hold there).

        Raises
        ------
        ParameterError
            If β is not a number in (0, 1).
        """
        if not isinstance(beta, int | float | np.integer | np.floating) or not 0.0 < beta < 1.0:
            raise ParameterError(f"beta must be a number in (0, 1) (dimensionless), got {beta!r}")
        j2, c2, k2 = self.J**2, self.C**2, (beta * self.K) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(
                j2 > 0,
                (-c2 + np.sqrt(c2**2 + 4.0 * j2 * k2)) / (2.0 * j2),
                np.where(c2 > 0, k2 / c2, np.inf),
            )
        w0 = np.sqrt(x)
        return np.where(self.K == 0, np.nan, w0)

    def operating_frequency(self, beta: float) -> float:
        """The smallest ω₀ over the diagonal entries (the impedance's operating range).

        Parameters
        ----------
        beta : float
            Closeness to the pure stiffness, 0 < β < 1 (eq. 2.3).
        """
        return float(np.nanmin(np.diag(self.operating_range(beta))))
