"""Linear environment in contact with a controlled manipulator (seed 001, app. A)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from compliant._validation import require_nonsingular, square_matrix
from compliant.errors import ShapeError
from compliant.impedance import (
    TargetImpedance,
    is_symmetric_positive_definite,
    sort_eigenvalues,
    state_matrix,
)

__all__ = ["LinearEnvironment", "ideal_contact_eigenvalues", "satisfies_theorem_2"]


@dataclass(frozen=True, kw_only=True)
class LinearEnvironment:
    """Environment J_e ΔŸ_e + C_e ΔẎ_e + K_e ΔY_e = ΔD_e + ΔD_e° (seed 001, eq. A.6).

    The environment shares the port coordinates of the manipulator (T_y = T_e = I in
    eqs. A.7–A.8): in contact ΔY_e = ΔY and the load on the manipulator is ΔD = −ΔD_e (A.11).

    Parameters
    ----------
    J_e, C_e, K_e : array_like, shape (n, n)
        Inertia (kg), damping (N·s/m) and stiffness (N/m) of the environment.
    """

    J_e: NDArray
    C_e: NDArray
    K_e: NDArray

    def __post_init__(self) -> None:
        J_e = square_matrix("J_e", self.J_e)
        n = J_e.shape[0]
        for name, value in (
            ("J_e", J_e),
            ("C_e", square_matrix("C_e", self.C_e, n)),
            ("K_e", square_matrix("K_e", self.K_e, n)),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of port coordinates."""
        return self.J_e.shape[0]

    def is_symmetric_positive_definite(self) -> bool:
        """Whether J_e, C_e and K_e are all symmetric positive definite (Theorem 2's hypothesis)."""
        return all(is_symmetric_positive_definite(m) for m in (self.J_e, self.C_e, self.K_e))


def ideal_contact_eigenvalues(target: TargetImpedance, environment: LinearEnvironment) -> NDArray:
    """Eigenvalues of the ideal target in contact: (J+J_e) s² + (C+C_e) s + (K+K_e) (eq. A.12).

    Parameters
    ----------
    target : TargetImpedance
        Impedance the manipulator achieves exactly.
    environment : LinearEnvironment
        Environment sharing the port coordinates.

    Returns
    -------
    ndarray, shape (2n,)
        Slowest first; the contact may be unstable (eigenvalues with Re λ ≥ 0).

    Raises
    ------
    ShapeError
        If the environment and the target differ in size.
    SingularMatrixError
        If J + J_e is singular.
    """
    if environment.n != target.n:
        raise ShapeError(f"environment has {environment.n} coordinates, target {target.n}")
    J = target.J + environment.J_e
    require_nonsingular("J + J_e", J)
    lam = np.linalg.eigvals(state_matrix(J, target.C + environment.C_e, target.K + environment.K_e))
    return lam[sort_eigenvalues(lam)]


def satisfies_theorem_2(target: TargetImpedance, environment: LinearEnvironment) -> bool:
    """Theorem 2 (app. A): SPD target and SPD environment give a stable contact.

    The condition is sufficient, and it concerns the ideal target; a controller that
    achieves the target only on a bounded band is checked exactly by
    :meth:`compliant.design.ImpedanceDesign.coupled_eigenvalues`.

    Parameters
    ----------
    target : TargetImpedance
    environment : LinearEnvironment
    """
    return target.satisfies_theorem_1() and environment.is_symmetric_positive_definite()
