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


@numba.njit(**_JIT)
def _cross_into(a: NDArray, b: NDArray, out: NDArray) -> None:
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    out[0], out[1] = x, y


@numba.njit(**_JIT)
def _matvec_into(A: NDArray, b: NDArray, out: NDArray) -> None:
    for r in range(3):
        out[r] = A[r, 0] * b[0] + A[r, 1] * b[1] + A[r, 2] * b[2]


@numba.njit(**_JIT)
def _point_acceleration(acc: NDArray, w: NDArray, dw: NDArray, r: NDArray, out: NDArray) -> None:
    """out = acc + ẇ × r + w × (w × r) (out may alias acc)."""
    wr0 = w[1] * r[2] - w[2] * r[1]
    wr1 = w[2] * r[0] - w[0] * r[2]
    wr2 = w[0] * r[1] - w[1] * r[0]
    o0 = acc[0] + dw[1] * r[2] - dw[2] * r[1] + w[1] * wr2 - w[2] * wr1
    o1 = acc[1] + dw[2] * r[0] - dw[0] * r[2] + w[2] * wr0 - w[0] * wr2
    o2 = acc[2] + dw[0] * r[1] - dw[1] * r[0] + w[0] * wr1 - w[1] * wr0
    out[0], out[1], out[2] = o0, o1, o2


@numba.njit(**_JIT)
def kinematics(
    rotation: NDArray, translation: NDArray, axis: NDArray, q: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """World rotations R_i, origins p_i and axes z_i of the joints at q, shapes (n, 3, 3),
    (n, 3), (n, 3)."""
    n = q.size
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    z = np.empty((n, 3))
    Rprev = np.eye(3)
    pprev = np.zeros(3)
    Rj = np.empty((3, 3))
    for i in range(n):
        for r in range(3):
            p[i, r] = pprev[r]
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
        Rprev = R[i]
        pprev = p[i]
    return R, p, z


@numba.njit(**_JIT)
def _world_inertia(R: NDArray, inertia: NDArray, out: NDArray) -> None:
    """out = R I Rᵀ."""
    for r in range(3):
        t0 = R[r, 0] * inertia[0, 0] + R[r, 1] * inertia[1, 0] + R[r, 2] * inertia[2, 0]
        t1 = R[r, 0] * inertia[0, 1] + R[r, 1] * inertia[1, 1] + R[r, 2] * inertia[2, 1]
        t2 = R[r, 0] * inertia[0, 2] + R[r, 1] * inertia[1, 2] + R[r, 2] * inertia[2, 2]
        for c in range(3):
            out[r, c] = t0 * R[c, 0] + t1 * R[c, 1] + t2 * R[c, 2]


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
    n = v.size
    w = np.zeros(3)
    dw = np.zeros(3)
    acc = base_acceleration.copy()  # linear acceleration of the current joint origin
    forces = np.empty((n, 3))
    moments = np.empty((n, 3))
    r = np.empty(3)
    rc = np.empty(3)
    ac = np.empty(3)
    t1 = np.empty(3)
    t2 = np.empty(3)
    Iw = np.empty((3, 3))
    for i in range(n):
        if i > 0:
            for k in range(3):
                r[k] = p[i, k] - p[i - 1, k]
            _point_acceleration(acc, w, dw, r, acc)
        _cross_into(w, z[i], t1)
        for k in range(3):
            dw[k] += z[i, k] * a[i] + t1[k] * v[i]
            w[k] += z[i, k] * v[i]
        _matvec_into(R[i], com[i], rc)
        _point_acceleration(acc, w, dw, rc, ac)
        _world_inertia(R[i], inertia[i], Iw)
        for k in range(3):
            forces[i, k] = mass[i] * ac[k]
        _matvec_into(Iw, w, t1)
        _cross_into(w, t1, t2)
        _matvec_into(Iw, dw, t1)
        for k in range(3):
            moments[i, k] = t1[k] + t2[k]
        _cross_into(rc, forces[i], t1)
        for k in range(3):
            moments[i, k] += t1[k]
    tau = np.empty(n)
    f = np.zeros(3)
    m = np.zeros(3)
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            for k in range(3):
                r[k] = p[i + 1, k] - p[i, k]
            _cross_into(r, f, t1)
            for k in range(3):
                m[k] += t1[k]
        for k in range(3):
            f[k] += forces[i, k]
            m[k] += moments[i, k]
        tau[i] = z[i, 0] * m[0] + z[i, 1] * m[1] + z[i, 2] * m[2]
    return tau


@numba.njit(**_JIT)
def mass_matrix(
    R: NDArray, p: NDArray, z: NDArray, mass: NDArray, com: NDArray, inertia: NDArray
) -> NDArray:
    """M(q) = Σ_b m_b J_b,vᵀ J_b,v + J_b,ωᵀ I_b J_b,ω, shape (n, n), with J_b,v and J_b,ω the
    Jacobians of body b's centre of mass (columns z_k × (c_b − p_k) and z_k, k ≤ b)."""
    n = mass.size
    M = np.zeros((n, n))
    c = np.empty(3)
    Jv = np.empty((n, 3))
    Iw = np.empty((3, 3))
    Iz = np.empty((n, 3))
    r = np.empty(3)
    for b in range(n):
        _matvec_into(R[b], com[b], c)
        for k in range(3):
            c[k] += p[b, k]
        _world_inertia(R[b], inertia[b], Iw)
        for j in range(b + 1):
            for k in range(3):
                r[k] = c[k] - p[j, k]
            _cross_into(z[j], r, Jv[j])
            _matvec_into(Iw, z[j], Iz[j])
        for j in range(b + 1):
            for k in range(j + 1):
                value = mass[b] * (Jv[j, 0] * Jv[k, 0] + Jv[j, 1] * Jv[k, 1] + Jv[j, 2] * Jv[k, 2])
                value += z[j, 0] * Iz[k, 0] + z[j, 1] * Iz[k, 1] + z[j, 2] * Iz[k, 2]
                M[j, k] += value
    for j in range(n):
        for k in range(j + 1, n):
            M[j, k] = M[k, j]
    return M


@numba.njit(**_JIT)
def _cholesky_solve(M: NDArray, b: NDArray) -> NDArray:
    """x with M x = b for a symmetric positive definite M (Cholesky, in fixed order)."""
    n = b.size
    L = np.zeros((n, n))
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
    y = np.empty(n)
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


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
    M = mass_matrix(R, p, z, mass, com, inertia)
    h = rnea(R, p, z, mass, com, inertia, -gravity, v, np.zeros(v.size))
    return _cholesky_solve(M, tau - h), M


@numba.njit(**_JIT)
def frame_position(R: NDArray, p: NDArray, joint: int, offset: NDArray) -> NDArray:
    """World position of a point fixed at ``offset`` in the frame of ``joint`` (m)."""
    out = np.empty(3)
    _matvec_into(R[joint], offset, out)
    for k in range(3):
        out[k] += p[joint, k]
    return out


@numba.njit(**_JIT)
def frame_jacobian(R: NDArray, p: NDArray, z: NDArray, joint: int, offset: NDArray) -> NDArray:
    """6 × n Jacobian (linear; angular) of that point, world axes at the point."""
    n = z.shape[0]
    J = np.zeros((6, n))
    point = frame_position(R, p, joint, offset)
    r = np.empty(3)
    lin = np.empty(3)
    for k in range(joint + 1):
        for c in range(3):
            r[c] = point[c] - p[k, c]
        _cross_into(z[k], r, lin)
        for c in range(3):
            J[c, k] = lin[c]
            J[3 + c, k] = z[k, c]
    return J


@numba.njit(**_JIT)
def frame_acceleration(
    R: NDArray, p: NDArray, z: NDArray, joint: int, offset: NDArray, v: NDArray, a: NDArray
) -> NDArray:
    """Classical linear acceleration d²x/dt² of that point (m/s²) for velocities v and
    accelerations a."""
    w = np.zeros(3)
    dw = np.zeros(3)
    acc = np.zeros(3)
    r = np.empty(3)
    t1 = np.empty(3)
    for i in range(joint + 1):
        if i > 0:
            for k in range(3):
                r[k] = p[i, k] - p[i - 1, k]
            _point_acceleration(acc, w, dw, r, acc)
        _cross_into(w, z[i], t1)
        for k in range(3):
            dw[k] += z[i, k] * a[i] + t1[k] * v[i]
            w[k] += z[i, k] * v[i]
    _matvec_into(R[joint], offset, r)
    _point_acceleration(acc, w, dw, r, acc)
    return acc
