"""Compiled rigid-body dynamics of a serial chain of revolute joints (seed 000, eq. 2.37).

The link side of the elastic-joint model, M(q) q̈ + D₂(q, q̇) q̇ + g(q) = τ, evaluated by
the recursive Newton–Euler algorithm in world coordinates (Luh, Walker and Paul 1980) and
compiled with numba, so that a simulation step costs no Python call. Joint i turns about
its axis a_i (in its own frame) and sits at the fixed placement (R_i⁰, p_i⁰) in the frame of
joint i − 1:

    R_i = R_{i−1} R_i⁰ Rot(a_i, q_i),   p_i = p_{i−1} + R_{i−1} p_i⁰,   z_i = R_i a_i;

the forward pass carries the angular velocity and acceleration of each body and the linear
acceleration of its joint origin (the base accelerating at −g takes gravity into account),
the backward pass sums the bodies' Newton and Euler equations from the tip, and
τ_i = z_i · n_i. The mass matrix's columns are the torques of unit accelerations
(M e_j = RNEA(q, 0, e_j) without gravity), the nonlinear effects h(q, q̇) = D₂ q̇ + g are
RNEA(q, q̇, 0), and the forward dynamics solve M q̈ = τ − h. :class:`SerialChain` takes the
chain from a pinocchio model (the reference the tests compare it with, to 1e-10).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from compliant.errors import ParameterError

__all__ = [
    "SerialChain",
    "forward_dynamics",
    "frame_acceleration",
    "frame_jacobian",
    "frame_position",
    "kinematics",
    "mass_matrix",
    "rnea",
]

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
#: The per-step building blocks are inlined into their callers.
_INLINE = {**_JIT, "inline": "always"}


@dataclass(frozen=True, eq=False)
class SerialChain:
    """The arrays of a revolute serial chain, as the compiled functions take them.

    Attributes
    ----------
    rotation, translation : ndarray, shapes (n, 3, 3), (n, 3)
        Placement (R_i⁰, p_i⁰) of joint i in the frame of joint i − 1 (m).
    axis : ndarray, shape (n, 3)
        Unit rotation axis a_i of joint i in its own frame.
    mass : ndarray, shape (n,)
        Mass of body i (kg).
    com : ndarray, shape (n, 3)
        Its centre of mass in the frame of joint i (m).
    inertia : ndarray, shape (n, 3, 3)
        Its rotational inertia about the centre of mass, in the frame of joint i (kg·m²).
    gravity : ndarray, shape (3,)
        Gravity acceleration in world axes (m/s²).
    """

    rotation: NDArray
    translation: NDArray
    axis: NDArray
    mass: NDArray
    com: NDArray
    inertia: NDArray
    gravity: NDArray

    @classmethod
    def from_model(cls, model: pin.Model) -> SerialChain:
        """The chain of a pinocchio model with one revolute joint per body, each the child of
        the previous one.

        Parameters
        ----------
        model : pinocchio.Model
            Joints 1 … n, joint i the child of joint i − 1, each one-dimensional and revolute.

        Raises
        ------
        ParameterError
            If the model is not such a chain.
        """
        n = model.njoints - 1
        if model.nq != n or model.nv != n or n < 1:
            raise ParameterError(
                f"model must be a chain of one-dimensional joints, got nq={model.nq}, "
                f"nv={model.nv} for {n} joints"
            )
        data = model.createData()
        pin.computeJointJacobians(model, data, np.zeros(n))
        axis = np.empty((n, 3))
        for i in range(1, n + 1):
            if model.parents[i] != i - 1:
                raise ParameterError(
                    f"model must be a serial chain: joint {i} has parent {model.parents[i]}"
                )
            local = pin.getJointJacobian(model, data, i, pin.LOCAL)[:, i - 1]
            if np.abs(local[:3]).max() > 1e-12 or abs(np.linalg.norm(local[3:]) - 1) > 1e-12:
                raise ParameterError(f"model joint {i} ({model.names[i]}) is not revolute")
            axis[i - 1] = local[3:]
        placements = [model.jointPlacements[i] for i in range(1, n + 1)]
        inertias = [model.inertias[i] for i in range(1, n + 1)]
        return cls(
            rotation=np.array([p.rotation for p in placements]),
            translation=np.array([p.translation for p in placements]),
            axis=axis,
            mass=np.array([b.mass for b in inertias]),
            com=np.array([b.lever for b in inertias]),
            inertia=np.array([b.inertia for b in inertias]),
            gravity=np.array(model.gravity.linear, dtype=float),
        )

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.mass.size

    def arrays(self) -> tuple[NDArray, ...]:
        """(rotation, translation, axis, mass, com, inertia, gravity), C-contiguous."""
        return tuple(
            np.ascontiguousarray(a, dtype=float)
            for a in (
                self.rotation,
                self.translation,
                self.axis,
                self.mass,
                self.com,
                self.inertia,
                self.gravity,
            )
        )


@numba.njit(**_INLINE)
def kinematics(
    rotation: NDArray, translation: NDArray, axis: NDArray, q: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """World rotations R_i, origins p_i and axes z_i of the joints at q, shapes (n, 3, 3),
    (n, 3), (n, 3)."""
    n = q.size
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    z = np.empty((n, 3))
    Rj = np.empty((3, 3))
    for i in range(n):
        if i == 0:
            for r in range(3):
                p[0, r] = translation[0, r]
                for c in range(3):
                    Rj[r, c] = rotation[0, r, c]
        else:
            Rprev = R[i - 1]
            for r in range(3):
                p[i, r] = p[i - 1, r]
                for c in range(3):
                    p[i, r] += Rprev[r, c] * translation[i, c]
                    Rj[r, c] = (
                        Rprev[r, 0] * rotation[i, 0, c]
                        + Rprev[r, 1] * rotation[i, 1, c]
                        + Rprev[r, 2] * rotation[i, 2, c]
                    )
        # Rot(a, φ) by Rodrigues' formula
        cs, sn = np.cos(q[i]), np.sin(q[i])
        x, y, w = axis[i, 0], axis[i, 1], axis[i, 2]
        t = 1.0 - cs
        E00, E01, E02 = cs + x * x * t, x * y * t - w * sn, x * w * t + y * sn
        E10, E11, E12 = y * x * t + w * sn, cs + y * y * t, y * w * t - x * sn
        E20, E21, E22 = w * x * t - y * sn, w * y * t + x * sn, cs + w * w * t
        for r in range(3):
            R[i, r, 0] = Rj[r, 0] * E00 + Rj[r, 1] * E10 + Rj[r, 2] * E20
            R[i, r, 1] = Rj[r, 0] * E01 + Rj[r, 1] * E11 + Rj[r, 2] * E21
            R[i, r, 2] = Rj[r, 0] * E02 + Rj[r, 1] * E12 + Rj[r, 2] * E22
            z[i, r] = Rj[r, 0] * axis[i, 0] + Rj[r, 1] * axis[i, 1] + Rj[r, 2] * axis[i, 2]
    return R, p, z


@numba.njit(**_JIT)
def body_frames(R: NDArray, p: NDArray, com: NDArray, inertia: NDArray) -> tuple[NDArray, NDArray]:
    """World centres of mass c_b = p_b + R_b com_b (m) and inertias R_b I_b R_bᵀ (kg·m²)."""
    n = R.shape[0]
    c = np.empty((n, 3))
    Iw = np.empty((n, 3, 3))
    body_frames_into(R, p, com, inertia, c, Iw)
    return c, Iw


@numba.njit(**_INLINE)
def body_frames_into(
    R: NDArray, p: NDArray, com: NDArray, inertia: NDArray, c: NDArray, Iw: NDArray
) -> None:
    """:func:`body_frames` into given arrays."""
    n = R.shape[0]
    for b in range(n):
        for r in range(3):
            c[b, r] = (
                p[b, r] + R[b, r, 0] * com[b, 0] + R[b, r, 1] * com[b, 1] + R[b, r, 2] * com[b, 2]
            )
            t0 = (
                R[b, r, 0] * inertia[b, 0, 0]
                + R[b, r, 1] * inertia[b, 1, 0]
                + R[b, r, 2] * inertia[b, 2, 0]
            )
            t1 = (
                R[b, r, 0] * inertia[b, 0, 1]
                + R[b, r, 1] * inertia[b, 1, 1]
                + R[b, r, 2] * inertia[b, 2, 1]
            )
            t2 = (
                R[b, r, 0] * inertia[b, 0, 2]
                + R[b, r, 1] * inertia[b, 1, 2]
                + R[b, r, 2] * inertia[b, 2, 2]
            )
            for k in range(3):
                Iw[b, r, k] = t0 * R[b, k, 0] + t1 * R[b, k, 1] + t2 * R[b, k, 2]


@numba.njit(**_JIT)
def rnea_bodies(
    p: NDArray,
    z: NDArray,
    c: NDArray,
    Iw: NDArray,
    mass: NDArray,
    base_acceleration: NDArray,
    v: NDArray,
    a: NDArray,
) -> NDArray:
    """Newton–Euler torques from the world body quantities of :func:`body_frames`."""
    n = v.size
    tau = np.empty(n)
    rnea_bodies_into(
        p, z, c, Iw, mass, base_acceleration, v, a, np.empty((n, 3)), np.empty((n, 3)), tau
    )
    return tau


@numba.njit(**_INLINE)
def rnea_bodies_into(
    p: NDArray,
    z: NDArray,
    c: NDArray,
    Iw: NDArray,
    mass: NDArray,
    base_acceleration: NDArray,
    v: NDArray,
    a: NDArray,
    forces: NDArray,
    moments: NDArray,
    tau: NDArray,
) -> None:
    """:func:`rnea_bodies` into ``tau`` with scratch arrays ``forces``, ``moments`` (n, 3)."""
    n = v.size
    w0 = w1 = w2 = 0.0
    d0 = d1 = d2 = 0.0
    a0, a1, a2 = base_acceleration[0], base_acceleration[1], base_acceleration[2]
    for i in range(n):
        if i > 0:  # acceleration of joint origin i, fixed in body i − 1
            r0, r1, r2 = p[i, 0] - p[i - 1, 0], p[i, 1] - p[i - 1, 1], p[i, 2] - p[i - 1, 2]
            x0, x1, x2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
            a0 += d1 * r2 - d2 * r1 + w1 * x2 - w2 * x1
            a1 += d2 * r0 - d0 * r2 + w2 * x0 - w0 * x2
            a2 += d0 * r1 - d1 * r0 + w0 * x1 - w1 * x0
        z0, z1, z2 = z[i, 0], z[i, 1], z[i, 2]
        d0 += z0 * a[i] + (w1 * z2 - w2 * z1) * v[i]
        d1 += z1 * a[i] + (w2 * z0 - w0 * z2) * v[i]
        d2 += z2 * a[i] + (w0 * z1 - w1 * z0) * v[i]
        w0 += z0 * v[i]
        w1 += z1 * v[i]
        w2 += z2 * v[i]
        r0, r1, r2 = c[i, 0] - p[i, 0], c[i, 1] - p[i, 1], c[i, 2] - p[i, 2]
        x0, x1, x2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
        F0 = mass[i] * (a0 + d1 * r2 - d2 * r1 + w1 * x2 - w2 * x1)
        F1 = mass[i] * (a1 + d2 * r0 - d0 * r2 + w2 * x0 - w0 * x2)
        F2 = mass[i] * (a2 + d0 * r1 - d1 * r0 + w0 * x1 - w1 * x0)
        Ib = Iw[i]
        h0 = Ib[0, 0] * w0 + Ib[0, 1] * w1 + Ib[0, 2] * w2
        h1 = Ib[1, 0] * w0 + Ib[1, 1] * w1 + Ib[1, 2] * w2
        h2 = Ib[2, 0] * w0 + Ib[2, 1] * w1 + Ib[2, 2] * w2
        forces[i, 0], forces[i, 1], forces[i, 2] = F0, F1, F2
        moments[i, 0] = Ib[0, 0] * d0 + Ib[0, 1] * d1 + Ib[0, 2] * d2 + w1 * h2 - w2 * h1
        moments[i, 1] = Ib[1, 0] * d0 + Ib[1, 1] * d1 + Ib[1, 2] * d2 + w2 * h0 - w0 * h2
        moments[i, 2] = Ib[2, 0] * d0 + Ib[2, 1] * d1 + Ib[2, 2] * d2 + w0 * h1 - w1 * h0
        moments[i, 0] += r1 * F2 - r2 * F1
        moments[i, 1] += r2 * F0 - r0 * F2
        moments[i, 2] += r0 * F1 - r1 * F0
    f0 = f1 = f2 = 0.0
    m0 = m1 = m2 = 0.0
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            r0, r1, r2 = p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1], p[i + 1, 2] - p[i, 2]
            m0 += r1 * f2 - r2 * f1
            m1 += r2 * f0 - r0 * f2
            m2 += r0 * f1 - r1 * f0
        f0 += forces[i, 0]
        f1 += forces[i, 1]
        f2 += forces[i, 2]
        m0 += moments[i, 0]
        m1 += moments[i, 1]
        m2 += moments[i, 2]
        tau[i] = z[i, 0] * m0 + z[i, 1] * m1 + z[i, 2] * m2


@numba.njit(**_JIT)
def rnea(
    R: NDArray,
    p: NDArray,
    z: NDArray,
    mass: NDArray,
    com: NDArray,
    inertia: NDArray,
    base_acceleration: NDArray,
    v: NDArray,
    a: NDArray,
) -> NDArray:
    """Joint torques τ = M(q) a + D₂(q, v) v + (gravity) by Newton–Euler, at the kinematics
    (R, p, z) of :func:`kinematics`; ``base_acceleration`` is −g (zeros without gravity)."""
    c, Iw = body_frames(R, p, com, inertia)
    return rnea_bodies(p, z, c, Iw, mass, base_acceleration, v, a)


@numba.njit(**_JIT)
def mass_matrix_bodies(p: NDArray, z: NDArray, c: NDArray, Iw: NDArray, mass: NDArray) -> NDArray:
    """M(q) = Σ_b m_b J_b,vᵀ J_b,v + J_b,ωᵀ I_b J_b,ω, shape (n, n), with J_b,v and J_b,ω the
    Jacobians of body b's centre of mass (columns z_k × (c_b − p_k) and z_k, k ≤ b)."""
    n = mass.size
    M = np.empty((n, n))
    mass_matrix_bodies_into(p, z, c, Iw, mass, M, np.empty((n, 3)), np.empty((n, 3)))
    return M


@numba.njit(**_INLINE)
def mass_matrix_bodies_into(
    p: NDArray,
    z: NDArray,
    c: NDArray,
    Iw: NDArray,
    mass: NDArray,
    M: NDArray,
    Jv: NDArray,
    Iz: NDArray,
) -> None:
    """:func:`mass_matrix_bodies` into ``M`` with scratch arrays ``Jv``, ``Iz`` (n, 3)."""
    n = mass.size
    M[:] = 0.0
    for b in range(n):
        Ib = Iw[b]
        for j in range(b + 1):
            r0, r1, r2 = c[b, 0] - p[j, 0], c[b, 1] - p[j, 1], c[b, 2] - p[j, 2]
            z0, z1, z2 = z[j, 0], z[j, 1], z[j, 2]
            Jv[j, 0], Jv[j, 1], Jv[j, 2] = z1 * r2 - z2 * r1, z2 * r0 - z0 * r2, z0 * r1 - z1 * r0
            Iz[j, 0] = Ib[0, 0] * z0 + Ib[0, 1] * z1 + Ib[0, 2] * z2
            Iz[j, 1] = Ib[1, 0] * z0 + Ib[1, 1] * z1 + Ib[1, 2] * z2
            Iz[j, 2] = Ib[2, 0] * z0 + Ib[2, 1] * z1 + Ib[2, 2] * z2
        for j in range(b + 1):
            for k in range(j + 1):
                value = mass[b] * (Jv[j, 0] * Jv[k, 0] + Jv[j, 1] * Jv[k, 1] + Jv[j, 2] * Jv[k, 2])
                value += z[j, 0] * Iz[k, 0] + z[j, 1] * Iz[k, 1] + z[j, 2] * Iz[k, 2]
                M[j, k] += value
    for j in range(n):
        for k in range(j + 1, n):
            M[j, k] = M[k, j]


@numba.njit(**_JIT)
def mass_matrix(
    R: NDArray, p: NDArray, z: NDArray, mass: NDArray, com: NDArray, inertia: NDArray
) -> NDArray:
    """M(q), shape (n, n), at the kinematics of :func:`kinematics`."""
    c, Iw = body_frames(R, p, com, inertia)
    return mass_matrix_bodies(p, z, c, Iw, mass)


@numba.njit(**_JIT)
def _cholesky_solve(M: NDArray, b: NDArray) -> NDArray:
    """x with M x = b for a symmetric positive definite M (Cholesky, in fixed order)."""
    n = b.size
    x = np.empty(n)
    cholesky_solve_into(M, b, np.empty((n, n)), np.empty(n), x)
    return x


@numba.njit(**_INLINE)
def cholesky_solve_into(M: NDArray, b: NDArray, L: NDArray, y: NDArray, x: NDArray) -> None:
    """:func:`_cholesky_solve` into ``x`` with scratch arrays ``L`` (n, n) and ``y`` (n,)."""
    n = b.size
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@numba.njit(**_JIT)
def forward_dynamics(
    R: NDArray,
    p: NDArray,
    z: NDArray,
    mass: NDArray,
    com: NDArray,
    inertia: NDArray,
    gravity: NDArray,
    v: NDArray,
    tau: NDArray,
) -> tuple[NDArray, NDArray]:
    """(q̈, M) with M q̈ = τ − D₂(q, v) v − g(q)."""
    c, Iw = body_frames(R, p, com, inertia)
    M = mass_matrix_bodies(p, z, c, Iw, mass)
    h = rnea_bodies(p, z, c, Iw, mass, -gravity, v, np.zeros(v.size))
    return _cholesky_solve(M, tau - h), M


@numba.njit(**_INLINE)
def frame_position(R: NDArray, p: NDArray, joint: int, offset: NDArray) -> NDArray:
    """World position of a point fixed at ``offset`` in the frame of ``joint`` (m)."""
    out = np.empty(3)
    for r in range(3):
        out[r] = p[joint, r] + R[joint, r, 0] * offset[0] + R[joint, r, 1] * offset[1]
        out[r] += R[joint, r, 2] * offset[2]
    return out


@numba.njit(**_INLINE)
def frame_jacobian(R: NDArray, p: NDArray, z: NDArray, joint: int, offset: NDArray) -> NDArray:
    """6 × n Jacobian (linear; angular) of that point, world axes at the point."""
    n = z.shape[0]
    J = np.zeros((6, n))
    Rf = R[joint]
    x0 = p[joint, 0] + Rf[0, 0] * offset[0] + Rf[0, 1] * offset[1] + Rf[0, 2] * offset[2]
    x1 = p[joint, 1] + Rf[1, 0] * offset[0] + Rf[1, 1] * offset[1] + Rf[1, 2] * offset[2]
    x2 = p[joint, 2] + Rf[2, 0] * offset[0] + Rf[2, 1] * offset[1] + Rf[2, 2] * offset[2]
    for k in range(joint + 1):
        r0, r1, r2 = x0 - p[k, 0], x1 - p[k, 1], x2 - p[k, 2]
        z0, z1, z2 = z[k, 0], z[k, 1], z[k, 2]
        J[0, k], J[1, k], J[2, k] = z1 * r2 - z2 * r1, z2 * r0 - z0 * r2, z0 * r1 - z1 * r0
        J[3, k], J[4, k], J[5, k] = z0, z1, z2
    return J


@numba.njit(**_INLINE)
def frame_acceleration(
    R: NDArray, p: NDArray, z: NDArray, joint: int, offset: NDArray, v: NDArray, a: NDArray
) -> NDArray:
    """Classical linear acceleration d²x/dt² of that point (m/s²) for velocities v and
    accelerations a."""
    w0 = w1 = w2 = 0.0
    d0 = d1 = d2 = 0.0
    a0 = a1 = a2 = 0.0
    for i in range(joint + 2):
        if i <= joint and i == 0:
            pass
        elif i <= joint:
            r0, r1, r2 = p[i, 0] - p[i - 1, 0], p[i, 1] - p[i - 1, 1], p[i, 2] - p[i - 1, 2]
        else:  # the point itself, fixed in body ``joint``
            Rf = R[joint]
            r0 = Rf[0, 0] * offset[0] + Rf[0, 1] * offset[1] + Rf[0, 2] * offset[2]
            r1 = Rf[1, 0] * offset[0] + Rf[1, 1] * offset[1] + Rf[1, 2] * offset[2]
            r2 = Rf[2, 0] * offset[0] + Rf[2, 1] * offset[1] + Rf[2, 2] * offset[2]
        if i > 0:
            x0, x1, x2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
            a0 += d1 * r2 - d2 * r1 + w1 * x2 - w2 * x1
            a1 += d2 * r0 - d0 * r2 + w2 * x0 - w0 * x2
            a2 += d0 * r1 - d1 * r0 + w0 * x1 - w1 * x0
        if i <= joint:
            z0, z1, z2 = z[i, 0], z[i, 1], z[i, 2]
            d0 += z0 * a[i] + (w1 * z2 - w2 * z1) * v[i]
            d1 += z1 * a[i] + (w2 * z0 - w0 * z2) * v[i]
            d2 += z2 * a[i] + (w0 * z1 - w1 * z0) * v[i]
            w0 += z0 * v[i]
            w1 += z1 * v[i]
            w2 += z2 * v[i]
    out = np.empty(3)
    out[0], out[1], out[2] = a0, a1, a2
    return out
