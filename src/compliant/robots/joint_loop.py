"""The closed loop of one elastic joint with its joint controller.

For joint i the model takes the link inertia M = M_ii(q), the rotor inertia B, the spring
K and the damper D₁ of Spong's model (seed 000, eqs. 2.37–2.38) with the joint controller
τ_m = −K_P (θ − θ_d) − K_D θ̇ − K_T τ − K_S τ̇, τ = K (θ − q) (eqs. 2.40–2.41). Its
closed-loop characteristic polynomial

a(s) = M B s⁴ + [M(K_D + D₁ + K K_S) + D₁ B] s³ + [M(K_P + K(1 + K_T)) + D₁ K_D + K B] s²
       + (D₁ K_P + K K_D) s + K K_P

is linear in the four gains (:func:`coefficient_map`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["coefficient_map", "joint_loop_polynomial", "unstable_joint_loops"]

#: A root with Re s ≥ −STABILITY_RTOL·|s| counts as not asymptotically stable (an undamped
#: loop's imaginary roots come out of the polynomial solver with rounding of either sign).
STABILITY_RTOL = 1e-9


def coefficient_map(M: float, B: float, K: float, D1: float) -> tuple[NDArray, NDArray]:
    """a(s) coefficients (s⁴ … s⁰) as c0 + A g with g = (K_P, K_D, K_T, K_S)."""
    c0 = np.array([M * B, M * D1 + D1 * B, M * K + K * B, 0.0, 0.0])
    A = np.array(
        [
            [0.0, 0.0, 0.0, 0.0],
            [0.0, M, 0.0, M * K],
            [M, D1, M * K, 0.0],
            [D1, K, 0.0, 0.0],
            [K, 0.0, 0.0, 0.0],
        ]
    )
    return c0, A


def joint_loop_polynomial(
    link_inertia: float,
    rotor_inertia: float,
    stiffness: float,
    damping: float,
    gains: ArrayLike,
) -> NDArray:
    """Closed-loop characteristic polynomial of one elastic joint (eqs. 2.37–2.41).

    Parameters
    ----------
    link_inertia : float
        Link-side inertia M_ii (kg·m²).
    rotor_inertia : float
        Rotor inertia B reflected to the link side (kg·m²).
    stiffness : float
        Joint stiffness K (N·m/rad).
    damping : float
        Joint damping D₁ (N·m·s/rad).
    gains : array_like, shape (4,)
        (K_P (N·m/rad), K_D (N·m·s/rad), K_T (–), K_S (s)).

    Returns
    -------
    ndarray, shape (5,)
        Coefficients of a(s), highest power first (numpy.roots order).
    """
    c0, A = coefficient_map(link_inertia, rotor_inertia, stiffness, damping)
    return c0 + A @ np.asarray(gains, dtype=float)


def unstable_joint_loops(
    link_inertia: ArrayLike,
    rotor_inertia: ArrayLike,
    stiffness: ArrayLike,
    damping: ArrayLike,
    gains: ArrayLike,
) -> list[tuple[int, NDArray]]:
    """Joints whose own closed loop a(s) has a root with Re s ≥ 0 (within rounding).

    Parameters
    ----------
    link_inertia, rotor_inertia, stiffness, damping : array_like, shape (n,)
        M_ii, B, K, D₁ per joint.
    gains : array_like, shape (n, 4)
        (K_P, K_D, K_T, K_S) per joint.

    Returns
    -------
    list of (int, ndarray)
        Zero-based joint index and the roots of its a(s), for every joint that is not
        asymptotically stable on its own.
    """
    out = []
    rows = zip(
        *(np.asarray(x, dtype=float) for x in (link_inertia, rotor_inertia, stiffness, damping)),
        np.asarray(gains, dtype=float),
        strict=True,
    )
    for i, (M, B, K, D1, g) in enumerate(rows):
        roots = np.roots(joint_loop_polynomial(M, B, K, D1, g))
        if np.any(roots.real >= -STABILITY_RTOL * np.abs(roots)):
            out.append((i, roots))
    return out
