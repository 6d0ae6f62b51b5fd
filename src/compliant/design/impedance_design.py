"""Impedance controller synthesis by eigenstructure assignment (seed 001, ch. 5, app. C–D).

The control law ΔU = −G ΔX + G_d ΔD (eq. 5.1) gives the closed loop
ΔẊ = (A − BG) ΔX + (L + B G_d) ΔD, ΔY = Jc C ΔX (eqs. 5.29–5.30). G places the 2n
dominant closed-loop modes at the target eigenvalues with eigenvectors whose manipulator
part is exactly V (eqs. 5.19–5.20) and the n actuator modes at the chosen poles with
decoupled actuator parts, U₂₂ = I (eqs. 5.24–5.25); G = −[m₁ … m_N] U⁻¹ (eq. 5.26; (C.4)
prints no minus sign, but it is needed with m_i from (C.3)). G_d solves the DC condition
Jc C (−A + BG)⁻¹ (L + B G_d) = K⁻¹ (eq. 5.37).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import control
import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from compliant._frequency import state_space_response
from compliant._validation import frequency_grid, require_nonsingular
from compliant.design.robustness import (
    RobustnessCheck,
    check_robustness,
    return_difference_singular_values,
)
from compliant.environment import LinearEnvironment
from compliant.errors import (
    DefectiveImpedanceError,
    EigenvalueAssignmentError,
    NonFiniteError,
    ParameterError,
    PoleCollisionError,
    ShapeError,
    SingularEigenvectorMatrixError,
    SingularMatrixError,
)
from compliant.impedance import TargetImpedance, sort_eigenvalues
from compliant.plant import ManipulatorModel

__all__ = [
    "ASSIGNMENT_RTOL",
    "ImpedanceDesign",
    "design_impedance_controller",
    "force_free_inertia",
    "verify_assignment",
]

#: Relative distance below which two poles are considered equal.
_POLE_RTOL = 1e-9
#: Reciprocal condition number of U below which eq. 5.26 is refused.
_U_RCOND = 1e-12
#: Largest distance, relative to the spectral radius of the assigned set, between an
#: eigenvalue of the computed A − BG and the assigned eigenvalue it is matched to.
ASSIGNMENT_RTOL = 1e-8


def force_free_inertia(plant: ManipulatorModel, gamma: float = 1.0) -> NDArray:
    """Target inertia J = γ Jc⁻ᵀ M Jc⁻¹ (seed 001, eqs. 5.41–5.42).

    With γ = 1 the target inertia is the manipulator's own Cartesian inertia and the
    force feedforward vanishes: G_d = 0 exactly with fast actuators (eq. C.5) and
    G_d → 0 as the actuator poles go to −∞ (eq. D.23).

    Parameters
    ----------
    plant : ManipulatorModel
    gamma : float
        Positive scale of the natural inertia (eq. 5.42).
    """
    if not np.isfinite(gamma) or gamma <= 0:
        raise ParameterError(f"gamma must be positive and finite, got {gamma}")
    Jc_inv = np.linalg.inv(plant.Jc)
    J = gamma * Jc_inv.T @ plant.M @ Jc_inv
    return 0.5 * (J + J.T)


def _close(a: complex, b: complex, scale: float) -> bool:
    return abs(a - b) <= _POLE_RTOL * scale


def _actuator_poles(
    plant: ManipulatorModel,
    target: TargetImpedance,
    alpha: float | None,
    actuator_poles: ArrayLike | None,
) -> NDArray | None:
    if not plant.has_actuators:
        if alpha is not None or actuator_poles is not None:
            raise ParameterError(
                "alpha and actuator_poles apply only to plants with actuator dynamics; this "
                f"plant has none (got alpha={alpha!r}, actuator_poles={actuator_poles!r})"
            )
        return None
    if (alpha is None) == (actuator_poles is None):
        raise ParameterError(
            "give exactly one of alpha or actuator_poles for a plant with actuator dynamics "
            f"(got alpha={alpha!r}, actuator_poles={actuator_poles!r})"
        )
    if alpha is not None:
        if not np.isfinite(alpha) or alpha <= 0:
            raise ParameterError(f"alpha must be positive and finite, got {alpha}")
        poles = -alpha * plant.actuator_bandwidths.astype(complex)
    else:
        poles = np.asarray(actuator_poles, dtype=complex)
        if poles.shape != (plant.n,):
            raise ShapeError(f"actuator_poles must have shape ({plant.n},), got {poles.shape}")
        if not np.all(np.isfinite(poles)):
            raise NonFiniteError(f"actuator_poles must be finite (rad/s), got {poles.tolist()}")
        if not np.allclose(np.sort_complex(poles), np.sort_complex(poles.conj())):
            raise ParameterError(
                "actuator_poles must be a self-conjugate set (G must be real), got "
                f"{poles.tolist()}"
            )
        if np.any(poles.real >= 0):
            raise ParameterError(
                "actuator_poles are the closed-loop actuator poles s_i (rad/s) and must lie in "
                f"the open left half-plane (Re s_i < 0), got {poles.tolist()}: the poles "
                f"{poles[poles.real >= 0].tolist()} would make the closed loop unstable; "
                "write them negative (e.g. [-40, -50]) or use alpha to place them at "
                "−α λ_ai (§5.4)"
            )
    scale = max(1.0, float(np.abs(poles).max()), float(np.abs(target.eigenvalues).max()))
    for p in poles:
        for lam in target.eigenvalues:
            if _close(p, lam, scale):
                raise PoleCollisionError(
                    f"actuator pole {p:.6g} equals target eigenvalue {lam:.6g}"
                )
        for lam in plant.open_loop_eigenvalues:
            if _close(p, lam, scale):
                raise PoleCollisionError(
                    f"actuator pole {p:.6g} equals open-loop eigenvalue {lam:.6g} of the plant"
                )
    return poles


def _eigenstructure(
    plant: ManipulatorModel, target: TargetImpedance, poles: NDArray | None
) -> tuple[NDArray, NDArray, NDArray]:
    """Closed-loop eigenvalues S, eigenvectors U and the vectors m_i = −G u_i."""
    lam = target.eigenvalues.astype(complex)
    P = np.linalg.solve(plant.Jc, target.latent_vectors)  # Jc⁻¹ q_i, eq. 3.12
    # Actuator-side partition of the dominant eigenvectors: Ts⁻¹ (M λ² + GR) Jc⁻¹ q_i.
    W = np.linalg.solve(plant.Ts, plant.M @ P * lam**2 + plant.GR @ P)
    if poles is None:  # fast actuators, eqs. C.2–C.3
        return lam, np.vstack([P, P * lam]), W
    Ba_inv = 1.0 / plant.actuator_bandwidths
    lam_a = -plant.actuator_bandwidths
    U1 = np.vstack([P, P * lam, W])  # eq. 5.19
    M1 = Ba_inv[:, None] * (lam[None, :] - lam_a[:, None]) * W  # eq. 5.20
    n = plant.n
    U2 = np.empty((3 * n, n), dtype=complex)
    for i, s in enumerate(poles):  # eq. 5.24 with g_i = e_i (U₂₂ = I)
        y = np.linalg.solve(plant.M * s**2 + plant.GR, plant.Ts[:, i])
        U2[:, i] = np.concatenate([y, s * y, np.eye(n)[i]])
    M2 = np.diag(Ba_inv * (poles - lam_a))  # eq. 5.25
    return np.concatenate([lam, poles]), np.hstack([U1, U2]), np.hstack([M1, M2])


@dataclass(frozen=True, kw_only=True)
class ImpedanceDesign:
    """State feedback and force feedforward achieving a target impedance (seed 001, ch. 5).

    Attributes
    ----------
    plant : ManipulatorModel
    target : TargetImpedance
    actuator_poles : ndarray or None
        Closed-loop actuator poles (rad/s); ``None`` with fast actuators.
    assigned_eigenvalues : ndarray
        S = Λ ∪ actuator poles, in the column order of U (eq. 5.9).
    U : ndarray, shape (N, N)
        Closed-loop right eigenvectors (eq. 5.10); U₁₁ = V and U₂₂ = I.
    m : ndarray, shape (n, N)
        The vectors m_i = −G u_i (eqs. 5.20, 5.25).
    G : ndarray, shape (n, N)
        State-feedback gain [G₁ G₂ G₃] (eq. 5.26), N = 3n (or 2n without actuators).
    Gd : ndarray, shape (n, n)
        Force-feedforward gain (eq. 5.37).
    """

    plant: ManipulatorModel
    target: TargetImpedance
    actuator_poles: NDArray | None
    assigned_eigenvalues: NDArray
    U: NDArray
    m: NDArray
    G: NDArray
    Gd: NDArray

    def without_feedforward(self) -> ImpedanceDesign:
        """The same state feedback with G_d = 0: no force measurement (§5.3.4, Example 6.1 case 2).

        With the force-free inertia of eq. 5.41 this design approaches the target as the
        actuator poles move to −∞ (eq. D.23); see :meth:`target_deviation`.
        """
        return replace(self, Gd=np.zeros_like(self.Gd))

    @cached_property
    def A_cl(self) -> NDArray:
        """Closed-loop state matrix A − BG (eq. 5.29)."""
        return self.plant.A - self.plant.B @ self.G

    @cached_property
    def L_p(self) -> NDArray:
        """Closed-loop load input matrix L + B G_d (eq. D.1)."""
        return self.plant.L + self.plant.B @ self.Gd

    @cached_property
    def closed_loop_eigenvalues(self) -> NDArray:
        """Eigenvalues of A − BG, slowest first."""
        lam = np.linalg.eigvals(self.A_cl)
        return lam[sort_eigenvalues(lam)]

    @cached_property
    def output_matrix(self) -> NDArray:
        """Jc C: closed-loop state to port position ΔY."""
        return self.plant.Jc @ self.plant.C

    def closed_loop(self) -> control.StateSpace:
        """ΔD → ΔY = Jc ΔΘ of the closed loop, i.e. Jc G_cl(s) (eqs. 5.5–5.6)."""
        n = self.plant.n
        return control.StateSpace(self.A_cl, self.L_p, self.output_matrix, np.zeros((n, n)))

    def compliance_response(self, omega: ArrayLike) -> NDArray:
        """Jc G_cl(jω), the achieved compliance ΔD → ΔY (eq. 5.6).

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Frequencies in rad/s.

        Returns
        -------
        ndarray, shape (n_omega, n, n)
        """
        return state_space_response(self.A_cl, self.L_p, self.output_matrix, omega)

    def target_deviation(self, omega: ArrayLike) -> NDArray:
        """Relative distance ‖Jc G_cl(jω) − G_t(jω)‖₂ / ‖G_t(jω)‖₂ (Theorem 5.3.1).

        Returns
        -------
        ndarray, shape (n_omega,)
        """
        Gt = self.target.frequency_response(omega)
        diff = self.compliance_response(omega) - Gt
        return np.linalg.norm(diff, ord=2, axis=(1, 2)) / np.linalg.norm(Gt, ord=2, axis=(1, 2))

    def loop_transfer(self, omega: ArrayLike) -> NDArray:
        """State-feedback loop transfer G (jωI − A)⁻¹ B, shape (n_omega, n, n) (Fig. 7-2)."""
        return state_space_response(self.plant.A, self.plant.B, self.G, omega)

    def robustness_singular_values(self, omega: ArrayLike) -> NDArray:
        """Singular values of G_o(jω) = I + [G (jωI − A)⁻¹ B]⁻¹, shape (n_omega, n) (eq. 5.43)."""
        return return_difference_singular_values(self.plant.A, self.plant.B, self.G, omega)

    def robustness(self, omega: ArrayLike) -> NDArray:
        """σ_min[G_o(jω)] (seed 001, eq. 5.43, app. E), shape (n_omega,)."""
        return self.robustness_singular_values(omega)[:, -1]

    def check_robustness(self, bound: ArrayLike | object, omega: ArrayLike) -> RobustnessCheck:
        """Test σ_min[G_o(jω)] > e(ω) on ``omega`` (eq. 5.43).

        Parameters
        ----------
        bound : array_like of shape (n_omega,), or callable ω ↦ e(ω)
            Bound on σ_max of the multiplicative input uncertainty (eq. 4.24).
        omega : array_like, shape (n_omega,)
            Frequencies in rad/s, positive.
        """
        w = frequency_grid(omega)
        return check_robustness(self.robustness(w), bound, w)

    def coupled_eigenvalues(self, environment: LinearEnvironment) -> NDArray:
        """Exact eigenvalues of the closed-loop manipulator in contact with ``environment``.

        With ΔY = Jc C x, ΔẎ = Jc C A_cl x (Jc C L_p = 0) and
        ΔŸ = Jc C A_cl² x + Jc C A_cl L_p ΔD, the contact law ΔD = −(J_e ΔŸ + C_e ΔẎ + K_e ΔY)
        (eqs. A.6, A.11) is solved for ΔD and substituted into the closed loop.

        Returns
        -------
        ndarray, shape (N,)
            Slowest first; all in the open left half-plane iff the contact is stable.
        """
        if environment.n != self.plant.n:
            raise ShapeError(f"environment has {environment.n} coordinates, plant {self.plant.n}")
        Cy, A, Lp = self.output_matrix, self.A_cl, self.L_p
        n = self.plant.n
        gain = np.eye(n) + environment.J_e @ Cy @ A @ Lp
        state = environment.J_e @ Cy @ A @ A + environment.C_e @ Cy @ A + environment.K_e @ Cy
        try:
            D = -np.linalg.solve(gain, state)
        except np.linalg.LinAlgError:
            raise SingularMatrixError("I + J_e Jc C A_cl L_p is singular") from None
        lam = np.linalg.eigvals(A + Lp @ D)
        return lam[sort_eigenvalues(lam)]


def design_impedance_controller(
    plant: ManipulatorModel,
    target: TargetImpedance,
    *,
    alpha: float | None = None,
    actuator_poles: ArrayLike | None = None,
) -> ImpedanceDesign:
    """Design G and G_d so the manipulator behaves like the target impedance (seed 001, §5.3.3).

    Parameters
    ----------
    plant : ManipulatorModel
        Linearized manipulator, with or without actuator dynamics.
    target : TargetImpedance
        Simple target impedance of the same dimension.
    alpha : float, optional
        Place the closed-loop actuator poles at −α λ_ai (§5.4). Plants with actuators need
        exactly one of ``alpha`` and ``actuator_poles``; fast-actuator plants neither.
    actuator_poles : array_like, shape (n,), optional
        Explicit closed-loop actuator poles (rad/s), a self-conjugate set.

    Returns
    -------
    ImpedanceDesign

    Raises
    ------
    ShapeError
        On dimension mismatch or invalid pole specifications.
    DefectiveImpedanceError
        If the target is not simple (app. B): V would not be a basis.
    ParameterError
        If both or neither of ``alpha`` and ``actuator_poles`` are given for a plant with
        actuators (or either for one without), ``alpha`` ≤ 0, or the actuator poles are not
        a self-conjugate set in the open left half-plane.
    PoleCollisionError
        If an actuator pole equals a target eigenvalue or an open-loop eigenvalue.
    SingularEigenvectorMatrixError
        If U of eq. 5.26 is singular.
    EigenvalueAssignmentError
        If the eigenvalues of the computed A − BG differ from the assigned ones by more than
        :data:`ASSIGNMENT_RTOL` times their spectral radius, or one has Re λ ≥ 0 (checked
        after the design, see :func:`verify_assignment`).
    SingularMatrixError
        If the DC condition (5.37) cannot be solved for G_d.

    Notes
    -----
    The target is stable by construction (:class:`~compliant.impedance.TargetImpedance`
    refuses a target with an eigenvalue outside the open left half-plane), so with actuator
    poles in the open left half-plane every assigned eigenvalue is there too.
    """
    if target.n != plant.n:
        raise ShapeError(f"target has dimension {target.n}, plant has {plant.n} joints")
    if not target.is_simple():
        raise DefectiveImpedanceError(
            "target impedance is defective (a repeated eigenvalue lacks independent latent "
            "vectors): its eigenvectors V do not span the state space (seed 001, app. B)"
        )
    poles = _actuator_poles(plant, target, alpha, actuator_poles)
    S, U, m = _eigenstructure(plant, target, poles)
    sv = np.linalg.svd(U, compute_uv=False)
    if sv[-1] / sv[0] < _U_RCOND:
        raise SingularEigenvectorMatrixError(
            f"closed-loop eigenvector matrix U is singular (rcond {sv[-1] / sv[0]:.2e}); "
            "move the actuator poles further into the left half-plane (seed 001, §5.2.3)"
        )
    G = -np.linalg.solve(U.T, m.T).T
    if np.abs(G.imag).max() > 1e-8 * max(1.0, np.abs(G).max()):
        raise EigenvalueAssignmentError(
            "assigned eigenstructure is not self-conjugate: G would be complex (largest "
            f"imaginary part {np.abs(G.imag).max():.3g})"
        )
    G = G.real
    A_cl = plant.A - plant.B @ G
    verify_assignment(A_cl, S)
    if not _invertible(A_cl):
        raise SingularMatrixError("A - BG is singular: the closed loop has a pole at s = 0")
    P = np.linalg.solve(-A_cl.T, (plant.Jc @ plant.C).T).T  # Jc C (−A + BG)⁻¹
    PB = P @ plant.B
    require_nonsingular("Jc C (BG - A)^-1 B (eq. 5.37)", PB)
    Gd = np.linalg.solve(PB, np.linalg.inv(target.K) - P @ plant.L)
    for a in (U, m, G, Gd):
        a.setflags(write=False)
    return ImpedanceDesign(
        plant=plant,
        target=target,
        actuator_poles=poles,
        assigned_eigenvalues=S,
        U=U,
        m=m,
        G=G,
        Gd=Gd,
    )


def verify_assignment(A_cl: NDArray, assigned: NDArray, rtol: float = ASSIGNMENT_RTOL) -> None:
    """Check that A − BG has the assigned eigenvalues and that they are stable (eq. 5.9).

    The eigenvalues of ``A_cl`` are matched one to one with ``assigned`` (minimum total
    distance); each matched pair must satisfy |λ_i − s_i| ≤ ``rtol`` · max_j |s_j|, and every
    eigenvalue of ``A_cl`` must have Re λ < 0.

    Parameters
    ----------
    A_cl : ndarray, shape (N, N)
        Closed-loop state matrix A − BG (1/s).
    assigned : ndarray, shape (N,)
        Assigned eigenvalues S (rad/s).
    rtol : float
        Relative tolerance, :data:`ASSIGNMENT_RTOL` by default.

    Raises
    ------
    EigenvalueAssignmentError
        If an eigenvalue is farther than the tolerance from its assigned value, or is not in
        the open left half-plane.
    """
    lam = np.linalg.eigvals(A_cl)
    S = np.asarray(assigned, dtype=complex)
    if lam.shape != S.shape:
        raise EigenvalueAssignmentError(
            f"A - BG has {lam.size} eigenvalues but {S.size} were assigned"
        )
    scale = max(float(np.abs(S).max()), np.finfo(float).tiny)
    distance = np.abs(lam[:, None] - S[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(distance)
    worst = int(np.argmax(distance[rows, cols]))
    error = distance[rows[worst], cols[worst]] / scale
    if error > rtol:
        raise EigenvalueAssignmentError(
            f"the closed loop A - BG has eigenvalue {lam[rows[worst]]:.6g} where "
            f"{S[cols[worst]]:.6g} was assigned (relative distance {error:.3g} > {rtol:g}); "
            "the eigenstructure assignment (eq. 5.26) is numerically unreliable"
        )
    unstable = lam[lam.real >= 0]
    if unstable.size:
        raise EigenvalueAssignmentError(
            "the closed loop A - BG must have every eigenvalue in the open left half-plane, "
            f"but has {np.round(unstable, 6).tolist()}"
        )


def _invertible(a: NDArray) -> bool:
    sv = np.linalg.svd(a, compute_uv=False)
    return bool(sv[-1] > 1e-13 * sv[0])
