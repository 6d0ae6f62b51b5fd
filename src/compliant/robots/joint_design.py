"""Joint-controller gains by pole placement on the single-joint elastic model.

The closed-loop characteristic polynomial a(s) of one joint (:mod:`compliant.robots.joint_loop`,
seed 000, eqs. 2.37–2.41) is linear in the four gains, so prescribed poles give a linear
system for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant._validation import freeze_arrays
from compliant.errors import ParameterError
from compliant.robots.elastic_joint import ElasticJointRobot, JointControllerGains
from compliant.robots.joint_loop import coefficient_map, joint_loop_polynomial

__all__ = [
    "JointGainDesign",
    "design_joint_gains",
    "joint_loop_poles",
    "joint_loop_polynomial",
]


@dataclass(frozen=True, kw_only=True)
class JointGainDesign:
    """Result of :func:`design_joint_gains`.

    Attributes
    ----------
    gains : JointControllerGains
        K_P (N·m/rad), K_D (N·m·s/rad), K_T (–), K_S (s), one entry per joint (eq. 2.40).
    q : ndarray, shape (n,)
        Configuration of the design (rad).
    link_inertia : ndarray, shape (n,)
        Diagonal M_ii(q) of the link inertia used (kg·m²).
    mode_frequency_hz : ndarray, shape (n,)
        Open-loop two-mass joint mode f_r = √(K (1/B + 1/M_ii)) / 2π (Hz).
    active_damping : ndarray of bool, shape (n,)
        Joints whose mode was damped by torque feedback (rule 2 of the design).
    passive_fallback : ndarray of bool, shape (n,)
        Joints whose mode rule 2 would damp with a negative gain and that were left passive
        instead (rule 3), with ``negative_gains="passive"``.
    closed_loop_poles : ndarray of complex, shape (n, 4)
        Roots of each joint's closed-loop polynomial, sorted by modulus (1/s).
    """

    gains: JointControllerGains
    q: NDArray
    link_inertia: NDArray
    mode_frequency_hz: NDArray
    active_damping: NDArray
    closed_loop_poles: NDArray
    passive_fallback: NDArray

    def __post_init__(self) -> None:
        freeze_arrays(self)


def joint_loop_poles(
    robot: ElasticJointRobot, q: ArrayLike, gains: JointControllerGains | None = None
) -> NDArray:
    """Poles of every single-joint closed loop at ``q`` (M_ii(q), B, K, D₁, eq. 2.40).

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot.
    q : array_like, shape (n,)
        Configuration (rad).
    gains : JointControllerGains, optional
        Gains to evaluate; the robot's by default.

    Returns
    -------
    ndarray of complex, shape (n, 4)
        Roots of a(s) per joint, sorted by modulus (1/s).
    """
    g = (robot.gains if gains is None else gains).validated(robot.n)
    M = np.diag(robot.mass_matrix(q))
    poles = []
    for i in range(robot.n):
        a = joint_loop_polynomial(
            M[i],
            robot.rotor_inertia[i],
            robot.stiffness[i],
            robot.damping[i],
            [g.KP[i], g.KD[i], g.KT[i], g.KS[i]],
        )
        r = np.roots(a)
        poles.append(r[np.lexsort((r.imag, np.abs(r)))])
    return np.array(poles)


def _quadratic_remainder_map(w: float, zeta: float) -> NDArray:
    """Linear map from a quartic's coefficients to its remainder modulo s² + 2ζω s + ω²."""
    b1, b0 = 2 * zeta * w, w**2
    columns = []
    for e in np.eye(5):
        r = list(e)  # long division by the monic s² + b1 s + b0, highest power first
        for k in range(3):
            lead = r[k]
            r[k + 1] -= lead * b1
            r[k + 2] -= lead * b0
        columns.append(r[3:])
    return np.array(columns).T


def design_joint_gains(
    robot: ElasticJointRobot,
    q: ArrayLike,
    *,
    slow_pair_hz: float = 8.0,
    slow_pair_damping: float = 0.7,
    mode_damping: float = 0.5,
    active_damping_max_hz: float = 100.0,
    negative_gains: Literal["raise", "passive"] = "raise",
) -> JointGainDesign:
    """Joint-controller gains by the pole-placement rule of ``docs/kuka_lwr4.md``.

    For each joint, on the single-joint model at ``q`` (see the module docstring):

    1. a slow pole pair at ω_s = 2π ``slow_pair_hz`` with damping ratio
       ``slow_pair_damping`` (the motor-position loop bandwidth);
    2. if the open-loop mode f_r = √(K (1/B + 1/M_ii)) / 2π is at most
       ``active_damping_max_hz``, the mode's pair is kept at ω_r = 2π f_r and damped to
       ``mode_damping``: a(s) = M B (s² + 2ζ_s ω_s s + ω_s²)(s² + 2ζ_r ω_r s + ω_r²),
       four linear equations (coefficients of s³ … s⁰) for K_P, K_D, K_T, K_S;
    3. otherwise K_T = K_S = 0 and K_P, K_D make a(s) divisible by
       s² + 2ζ_s ω_s s + ω_s² (two linear equations: a zero remainder); the mode keeps
       about its passive damping.

    Parameters
    ----------
    robot : ElasticJointRobot
        The robot; its K, B and D₁ are used (its own gains are ignored).
    q : array_like, shape (n,)
        Configuration whose M_ii(q) is used (rad).
    slow_pair_hz : float
        Frequency of the slow pair (Hz), positive.
    slow_pair_damping : float
        Damping ratio of the slow pair, in (0, 1].
    mode_damping : float
        Damping ratio given to the joint modes of rule 2, in (0, 1].
    active_damping_max_hz : float
        Joint modes at or below this frequency (Hz) are damped actively (1/10 of the
        1 kHz loop rate for the KUKA LWR 4+); 0 for none, ``inf`` for all.
    negative_gains : {"raise", "passive"}
        Where rule 2 gives a negative gain (a mode that torque feedback could damp only by
        feeding energy in: typically a rotor inertia B below the link inertia M_ii):
        raise, or leave that joint's mode passive (rule 3, K_T = K_S = 0; recorded in
        ``passive_fallback``). A negative gain of rule 3 always raises.

    Returns
    -------
    JointGainDesign
        The gains and the placed poles.

    Raises
    ------
    ParameterError
        On a non-positive frequency, a damping ratio outside (0, 1], or if the rule gives a
        negative gain for a joint (joint and gain named).

    Examples
    --------
    >>> from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
    >>> design = design_joint_gains(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"])
    >>> round(float(design.gains.KP[0]))
    11546
    """
    for name, value, upper in (
        ("slow_pair_hz", slow_pair_hz, np.inf),
        ("slow_pair_damping", slow_pair_damping, 1.0),
        ("mode_damping", mode_damping, 1.0),
    ):
        if not (np.isfinite(value) and 0 < value <= upper):
            bound = "positive" if upper == np.inf else "in (0, 1]"
            raise ParameterError(f"{name} must be {bound}, got {value!r}")
    if not active_damping_max_hz >= 0:  # also refuses NaN; inf damps every mode
        raise ParameterError(
            f"active_damping_max_hz must be non-negative (Hz), got {active_damping_max_hz!r}"
        )
    qa = robot.check_configuration(q)
    M = np.diag(robot.mass_matrix(qa))
    K, B, D1 = robot.stiffness, robot.rotor_inertia, robot.damping
    w_s = 2 * np.pi * slow_pair_hz
    slow = np.array([1.0, 2 * slow_pair_damping * w_s, w_s**2])
    f_r = np.sqrt(K * (1 / B + 1 / M)) / (2 * np.pi)
    active = f_r <= active_damping_max_hz
    remainder = _quadratic_remainder_map(w_s, slow_pair_damping)
    if negative_gains not in ("raise", "passive"):
        raise ParameterError(f"negative_gains must be 'raise' or 'passive', got {negative_gains!r}")
    G = np.zeros((robot.n, 4))
    fallback = np.zeros(robot.n, dtype=bool)
    for i in range(robot.n):
        c0, A = coefficient_map(M[i], B[i], K[i], D1[i])
        if active[i]:
            w_r = 2 * np.pi * f_r[i]
            target = M[i] * B[i] * np.polymul(slow, [1.0, 2 * mode_damping * w_r, w_r**2])
            G[i] = np.linalg.solve(A[1:], target[1:] - c0[1:])
            if negative_gains == "passive" and np.any(G[i] < 0):
                fallback[i] = True
        if not active[i] or fallback[i]:
            G[i] = 0.0
            G[i, :2] = np.linalg.solve(remainder @ A[:, :2], -remainder @ c0)
    names = ("K_P", "K_D", "K_T", "K_S")
    negative = [(i, j) for i in range(robot.n) for j in range(4) if G[i, j] < 0]
    if negative:
        listed = ", ".join(f"joint {i + 1}: {names[j]} = {G[i, j]:.4g}" for i, j in negative)
        raise ParameterError(
            f"the pole-placement rule gives negative gains ({listed}); expected all >= 0. "
            "Prescribe other poles (slow_pair_hz, slow_pair_damping, mode_damping), leave "
            "these modes passive (active_damping_max_hz below their mode frequency, or "
            "negative_gains='passive'), or give rotor inertias B above the link inertias "
            f"M_ii = {np.round(M, 4).tolist()} kg·m²"
        )
    gains = JointControllerGains(KP=G[:, 0], KD=G[:, 1], KT=G[:, 2], KS=G[:, 3]).validated(robot.n)
    M.setflags(write=False)
    return JointGainDesign(
        gains=gains,
        q=qa,
        link_inertia=M,
        mode_frequency_hz=f_r,
        active_damping=active & ~fallback,
        closed_loop_poles=joint_loop_poles(robot, qa, gains),
        passive_fallback=fallback,
    )
