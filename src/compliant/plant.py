"""Linearized manipulator with first-order actuators (seed 001, ch. 4, app. C)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import control
import numpy as np
from numpy.typing import NDArray

from compliant._validation import (
    SYMMETRY_RTOL,
    require_nonsingular,
    require_symmetric_positive_definite,
    square_matrix,
)
from compliant.errors import NonFiniteError, ParameterError, ShapeError

__all__ = ["ManipulatorModel"]


@dataclass(frozen=True, kw_only=True)
class ManipulatorModel:
    """Manipulator linearized at a zero-velocity configuration Θ₀ (seed 001, eqs. 4.11–4.22).

    M ΔΘ̈ + GR ΔΘ = Ts ΔT + Jcᵀ ΔD (4.14), with actuators ΔṪ = A_a ΔT + B_a ΔU (4.17),
    A_a = −diag(λ_a), B_a = diag(λ_a). Without actuator bandwidths the actuators are taken
    as ideal (ΔT = ΔU), giving the 2n-state model of eq. C.1.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Inertia matrix M(Θ₀) (kg·m², or the seed's lbf·ft·s²), symmetric positive definite:
        ‖M − Mᵀ‖₂ ≤ 10⁻⁹ ‖M‖₂ (:data:`compliant._validation.SYMMETRY_RTOL`) and every
        eigenvalue of ½(M + Mᵀ) > 0, since ½ ΔΘ̇ᵀ M ΔΘ̇ is the kinetic energy (eq. 4.11).
    Jc : array_like, shape (n, n)
        Jacobian ΔY = Jc ΔΘ (eq. 3.8), non-singular.
    GR : array_like, shape (n, n), optional
        Gravity stiffness ∂F_g/∂Θ at Θ₀ (eq. 4.12), N·m/rad; zero if omitted.
    Ts : array_like, shape (n, n), optional
        Actuator-to-joint torque map of eq. 4.13, non-singular; identity if omitted.
    actuator_bandwidths : array_like, shape (n,), optional
        Actuator bandwidths λ_ai in rad/s, positive (eq. 4.16). ``None`` for fast actuators.

    Raises
    ------
    ShapeError, NonFiniteError, SingularMatrixError
        On mismatched shapes, non-finite entries, or singular M, Jc or Ts.
    NotPositiveDefiniteError
        If M is not symmetric positive definite within the tolerance above.
    ParameterError
        If an actuator bandwidth is not positive.
    """

    M: NDArray
    Jc: NDArray
    GR: NDArray | None = None
    Ts: NDArray | None = None
    actuator_bandwidths: NDArray | None = None

    def __post_init__(self) -> None:
        M = square_matrix("M", self.M)
        n = M.shape[0]
        Jc = square_matrix("Jc", self.Jc, n)
        GR = np.zeros((n, n)) if self.GR is None else square_matrix("GR", self.GR, n)
        Ts = np.eye(n) if self.Ts is None else square_matrix("Ts", self.Ts, n)
        require_nonsingular("M", M)
        require_symmetric_positive_definite("M", M, SYMMETRY_RTOL)
        require_nonsingular("Jc", Jc)
        require_nonsingular("Ts", Ts)
        bw = None
        if self.actuator_bandwidths is not None:
            bw = np.asarray(self.actuator_bandwidths, dtype=float)
            if bw.shape != (n,):
                raise ShapeError(f"actuator_bandwidths must have shape ({n},), got {bw.shape}")
            if not np.all(np.isfinite(bw)):
                raise NonFiniteError(
                    f"actuator_bandwidths must be finite (rad/s), got {bw.tolist()}"
                )
            if np.any(bw <= 0):
                raise ParameterError(
                    f"actuator_bandwidths must be positive (rad/s), got {bw.tolist()}"
                )
        for name, value in (
            ("M", M),
            ("Jc", Jc),
            ("GR", GR),
            ("Ts", Ts),
            ("actuator_bandwidths", bw),
        ):
            if value is not None:
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.M.shape[0]

    @property
    def has_actuators(self) -> bool:
        """Whether actuator dynamics are modelled (eq. 4.18) or neglected (eq. C.1)."""
        return self.actuator_bandwidths is not None

    @property
    def n_states(self) -> int:
        """3n with actuators, 2n without."""
        return 3 * self.n if self.has_actuators else 2 * self.n

    @cached_property
    def A_a(self) -> NDArray:
        """Actuator state matrix −diag(λ_a) (eq. 4.17)."""
        if self.actuator_bandwidths is None:
            raise AttributeError("fast-actuator model has no actuator dynamics")
        return -np.diag(self.actuator_bandwidths)

    @cached_property
    def B_a(self) -> NDArray:
        """Actuator input matrix diag(λ_a) (eq. 4.17)."""
        return -self.A_a

    @cached_property
    def open_loop_stiffness(self) -> NDArray:
        """M⁻¹ GR, whose negative is the position block of A (eq. 4.15)."""
        return np.linalg.solve(self.M, self.GR)

    @cached_property
    def A(self) -> NDArray:
        """State matrix of eq. 4.18 (3n x 3n) or eq. C.1 (2n x 2n)."""
        n = self.n
        Z, eye = np.zeros((n, n)), np.eye(n)
        mech = [[Z, eye], [-self.open_loop_stiffness, Z]]
        if not self.has_actuators:
            return np.block(mech)
        MinvTs = np.linalg.solve(self.M, self.Ts)
        return np.block([[Z, eye, Z], [-self.open_loop_stiffness, Z, MinvTs], [Z, Z, self.A_a]])

    @cached_property
    def B(self) -> NDArray:
        """Control input matrix (ΔU), shape (n_states, n)."""
        n = self.n
        if not self.has_actuators:
            return np.vstack([np.zeros((n, n)), np.linalg.solve(self.M, self.Ts)])
        return np.vstack([np.zeros((2 * n, n)), self.B_a])

    @cached_property
    def L(self) -> NDArray:
        """Interaction-load input matrix (ΔD), shape (n_states, n) (eq. 4.18)."""
        n = self.n
        rows = [np.zeros((n, n)), np.linalg.solve(self.M, self.Jc.T)]
        if self.has_actuators:
            rows.append(np.zeros((n, n)))
        return np.vstack(rows)

    @cached_property
    def C(self) -> NDArray:
        """Joint-angle output matrix [I 0 (0)] (eq. 4.20)."""
        C = np.zeros((self.n, self.n_states))
        C[:, : self.n] = np.eye(self.n)
        return C

    @cached_property
    def open_loop_eigenvalues(self) -> NDArray:
        """Eigenvalues of A: ±√eig(−M⁻¹GR) and, with actuators, −λ_ai."""
        return np.linalg.eigvals(self.A)

    def plant(self) -> control.StateSpace:
        """G_p(s) = C (sI − A)⁻¹ B, ΔU → ΔΘ (eq. 4.21)."""
        return control.StateSpace(self.A, self.B, self.C, np.zeros((self.n, self.n)))

    def load_plant(self) -> control.StateSpace:
        """G_p°(s) = C (sI − A)⁻¹ L, ΔD → ΔΘ (eq. 4.22), as its 2n-state realization.

        The actuator states are not excited by ΔD (the pair (A, L) is uncontrollable,
        seed 001 p. 41), so they are dropped exactly.
        """
        k = 2 * self.n
        return control.StateSpace(
            self.A[:k, :k], self.L[:k], self.C[:, :k], np.zeros((self.n, self.n))
        )
