"""The bilateral loop of :mod:`compliant.simulate.bilateral` compiled as one numba function.

The same model and the same method as :func:`~compliant.simulate.integrator.integrate` on the
bilateral plant: the elastic-joint robot of eqs. 2.37–2.42 (seed 000, app. 2.9.1) with its
rigid-body side from :mod:`compliant.simulate.chain`, the operator's hand, a surface below the
tool, the first-order sensor filters and the sampled admittance loop; the exponential Euler
step with a frozen Jacobian, the located contact events (Illinois regula falsi) and the
early stops. A whole run is one call, so a step costs no Python call.

Differences from the reference path, all within its stated accuracy: the link block of the
Jacobian, ∂q̈/∂(q, q̇) at fixed joint torque, is taken by central differences of the
compiled forward dynamics (pinocchio's analytic ABA derivatives in the reference); the
Jacobian is rebalanced at every refresh (:func:`balancing`; the reference keeps the scaling
of the first); the event trials sum the Taylor series of P_τ f (:func:`_action_series`)
instead of forming P_τ; and the sums are evaluated in another order. The two paths agree to
rounding, not to the bit.
Each path gives the same bits on every run.

The compiled path covers the configurations of the impact tests: an
:class:`~compliant.simulate.operator.Operator` or none, a surface with a Kelvin–Voigt or
Hunt–Crossley law or none, filtered sensors, no joint friction and no prescribed forces
(:func:`supports`); :func:`~compliant.simulate.bilateral.simulate_bilateral` uses the
reference path otherwise.

The compiled functions are cached next to the sources (numba ``cache=True``; the first run
after an installation compiles for about a minute). numba checks a cached function against
its own source file only: after editing :mod:`compliant.simulate.chain`, remove the
``__pycache__/*.nbi`` files of this package so that the loop is compiled again.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np
from numpy.typing import NDArray

from compliant.simulate.chain import (
    _cholesky_solve,
    body_frames_into,
    cholesky_solve_into,
    forward_dynamics,
    frame_acceleration,
    frame_jacobian,
    frame_position,
    kinematics,
    mass_matrix,
    mass_matrix_bodies_into,
    rnea,
    rnea_bodies_into,
)
from compliant.simulate.integrator import _TAYLOR, MAX_ITERATIONS, THETA

__all__ = [
    "KernelModel",
    "Workspace",
    "activation",
    "balancing",
    "jacobian",
    "kernel_model",
    "run",
    "supports",
    "workspace",
]

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
#: Helpers that take the model are inlined (a call would copy the whole named tuple).
_INLINE = {**_JIT, "inline": "always"}

#: Everything the compiled run needs, as arrays and numbers (a numba-typed named tuple).
KernelModel = namedtuple(
    "KernelModel",
    [
        # rigid-body chain with the hand appended, and the robot's own for g(q_d)
        "rotation",
        "translation",
        "axis",
        "mass",
        "com",
        "inertia",
        "gravity",
        "mass_g",
        "com_g",
        "inertia_g",
        "gravity_g",
        # joint model and controller (eqs. 2.37–2.42)
        "K",
        "D1",
        "Binv",
        "KP",
        "KD",
        "KT",
        "KS",
        "limit",
        "feedforward",
        # port frames: parent joint (0-based) and offset of operator, end effector, wrist
        "frame_joint",
        "frame_offset",
        # operator
        "hand_mass",
        "hand_damping",
        "hand_stiffness",
        "handle0",
        "weight",
        "environment_mass",
        "environment_weight",
        "profile_times",
        "profile_values",
        "profile_smooth",
        "profile_period",
        # surface: kind 0 none, 1 Kelvin–Voigt, 2 Hunt–Crossley
        "surface_kind",
        "surface_height",
        "surface_stiffness",
        "surface_damping",
        "surface_exponent",
        # sensor filters and the sampled loop
        "wf",
        "reg_A",
        "reg_B",
        "reg_C",
        "reg_D",
        "delay",
        "sample_time",
        # safety
        "safety_force",
        "safety_travel",
        "tool0",
        "q_lo",
        "q_hi",
        # integrator
        "substeps",
        "relinearize_every",
        "event_tolerance",
        "max_events",
    ],
)


#: Scratch arrays of :func:`_derivative`, allocated once per run (:func:`workspace`).
Workspace = namedtuple(
    "Workspace",
    ["c", "Iw", "M", "Jv", "Iz", "forces", "moments", "h", "zero", "rhs", "L", "y", "ddq",
     "tau", "spring", "gravity"],
)  # fmt: skip


@numba.njit(**_JIT)
def workspace(n: int, gravity: NDArray) -> Workspace:
    """Scratch arrays of the derivative for an n-joint chain (``gravity``: m/s², (3,))."""
    return Workspace(
        np.empty((n, 3)),
        np.empty((n, 3, 3)),
        np.empty((n, n)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty(n),
        np.zeros(n),
        np.empty(n),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        -gravity,
    )


# -- the plant --------------------------------------------------------------------------
@numba.njit(**_INLINE)
def _profile(m: KernelModel, t: float) -> NDArray:
    """F*(t) of the operator (:class:`~compliant.simulate.signals.Profile`)."""
    times, values = m.profile_times, m.profile_values
    if m.profile_period > 0:
        t = times[0] + (t - times[0]) % m.profile_period
    out = np.empty(3)
    if times.size == 1 or t <= times[0]:
        out[:] = values[0]
        return out
    if t >= times[-1]:
        out[:] = values[-1]
        return out
    i = 0
    while times[i + 1] <= t:
        i += 1
    s = (t - times[i]) / (times[i + 1] - times[i])
    if m.profile_smooth:
        s = 0.5 * (1.0 - math.cos(math.pi * s))
    for r in range(3):
        out[r] = values[i, r] + (values[i + 1, r] - values[i, r]) * s
    return out


@numba.njit(**_INLINE)
def _law(m: KernelModel, delta: float, rate: float) -> tuple[float, float, float]:
    """Unclipped surface force and its derivatives (∂/∂δ, ∂/∂δ̇)."""
    k, c = m.surface_stiffness, m.surface_damping
    if m.surface_kind == 1:
        return k * delta + c * rate, k, c
    n = m.surface_exponent
    dp = max(delta, 0.0)
    factor = k + c * rate
    slope = n * dp ** (n - 1.0) if n > 1 else (1.0 if delta > 0 else 0.0)
    return dp**n * factor, slope * factor, dp**n * c


@numba.njit(**_INLINE)
def _activation(m: KernelModel, delta: float, rate: float) -> float:
    k, c = m.surface_stiffness, m.surface_damping
    if m.surface_kind == 1:
        return delta + (c / k) * min(rate, 0.0)
    return min(delta, max(delta, 0.0) ** m.surface_exponent * (1.0 + (c / k) * rate))


@numba.njit(**_INLINE)
def _kinematics(m: KernelModel, q: NDArray):
    """(R, p, z, J_o, J_e, p_o, p_e) at q: joint frames, the 6 × n Jacobians and positions
    of the operator and end-effector frames (computed once per state, shared by the
    derivative, the activation and the sampled loop)."""
    R, p, z = kinematics(m.rotation, m.translation, m.axis, q)
    Jo = frame_jacobian(R, p, z, m.frame_joint[0], m.frame_offset[0])
    Je = frame_jacobian(R, p, z, m.frame_joint[1], m.frame_offset[1])
    pos_o = frame_position(R, p, m.frame_joint[0], m.frame_offset[0])
    pos_e = frame_position(R, p, m.frame_joint[1], m.frame_offset[1])
    return R, p, z, Jo, Je, pos_o, pos_e


@numba.njit(**_INLINE)
def _linear_velocity(J: NDArray, v: NDArray) -> NDArray:
    """The first three rows of J times v."""
    out = np.zeros(3)
    for r in range(3):
        for j in range(v.size):
            out[r] += J[r, j] * v[j]
    return out


@numba.njit(**_INLINE)
def _ports(m: KernelModel, t: float, kin, v: NDArray, active: NDArray):
    """Port velocities, the hand force and the surface's push at the kinematics ``kin``."""
    Jo, Je, pos_o, pos_e = kin[3], kin[4], kin[5], kin[6]
    vo, ve = _linear_velocity(Jo, v), _linear_velocity(Je, v)
    hand = _profile(m, t)
    for r in range(3):
        hand[r] -= m.hand_damping * vo[r] + m.hand_stiffness * (pos_o[r] - m.handle0[r])
    contact = np.zeros(3)
    delta, rate, dk, dc = 0.0, 0.0, 0.0, 0.0
    if m.surface_kind:
        delta, rate = m.surface_height - pos_e[2], -ve[2]
        if active[0]:
            F, dk, dc = _law(m, delta, rate)
            contact[2] = F
    return vo, ve, hand, contact, delta, rate, dk, dc


@numba.njit(**_INLINE)
def _external_torque(kin, hand: NDArray, contact: NDArray, m: KernelModel) -> NDArray:
    """τ_ext = J_oᵀ (F_hand + hand weight) + J_eᵀ (F_contact + environment weight)
    (eq. 2.39)."""
    Jo, Je = kin[3], kin[4]
    n = Jo.shape[1]
    tau = np.zeros(n)
    for j in range(n):
        for r in range(3):
            tau[j] += Jo[r, j] * (hand[r] + m.weight[r])
            tau[j] += Je[r, j] * (contact[r] + m.environment_weight[r])
    return tau


@numba.njit(**_INLINE)
def _motor(m: KernelModel, q, v, th, om, theta_d, g_d):
    """τ_m of eq. 2.40 (saturated) and the mask of joints not in saturation."""
    n = q.size
    tm = np.empty(n)
    free = np.empty(n, dtype=np.bool_)
    for i in range(n):
        tau = m.K[i] * (th[i] - q[i])
        value = (
            -m.KP[i] * (th[i] - theta_d[i]) - m.KD[i] * om[i] - m.KS[i] * m.K[i] * (om[i] - v[i])
        )
        if m.feedforward:
            value += -m.KT[i] * (tau - g_d[i]) + g_d[i]
        else:
            value += -m.KT[i] * tau
        free[i] = abs(value) < m.limit[i]
        tm[i] = min(max(value, -m.limit[i]), m.limit[i])
    return tm, free


@numba.njit(**_JIT)
def _derivative(
    m: KernelModel, t: float, x: NDArray, kin, hold: NDArray, active: NDArray, w: Workspace
):
    """ẋ of the plant at x (with its kinematics ``kin``; ``w`` is scratch)."""
    n = m.K.size
    q, v, th, om = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n]
    R, p, z = kin[0], kin[1], kin[2]
    _vo, _ve, hand, contact, _delta, _rate, _dk, _dc = _ports(m, t, kin, v, active)
    Jo, Je = kin[3], kin[4]
    tau, spring = w.tau, w.spring
    for i in range(n):
        spring[i] = m.K[i] * (th[i] - q[i]) + m.D1[i] * (om[i] - v[i])
        value = spring[i]
        for r in range(3):
            value += Jo[r, i] * (hand[r] + m.weight[r])
            value += Je[r, i] * (contact[r] + m.environment_weight[r])
        tau[i] = value
    # q̈ = M⁻¹ (τ − h(q, q̇)): the chain's forward dynamics in the scratch arrays
    body_frames_into(R, p, m.com, m.inertia, w.c, w.Iw)
    mass_matrix_bodies_into(p, z, w.c, w.Iw, m.mass, w.M, w.Jv, w.Iz)
    rnea_bodies_into(p, z, w.c, w.Iw, m.mass, w.gravity, v, w.zero, w.forces, w.moments, w.h)
    for i in range(n):
        w.rhs[i] = tau[i] - w.h[i]
    cholesky_solve_into(w.M, w.rhs, w.L, w.y, w.ddq)
    ddq = w.ddq
    tm, _ = _motor(m, q, v, th, om, hold[:n], hold[n:])
    out = np.empty(x.size)
    for i in range(n):
        out[i] = v[i]
        out[n + i] = ddq[i]
        out[2 * n + i] = om[i]
        out[3 * n + i] = m.Binv[i] * (tm[i] - spring[i])
    F_o = hand
    if m.hand_mass > 0:
        F_o = hand - m.hand_mass * frame_acceleration(
            R, p, z, m.frame_joint[0], m.frame_offset[0], v, ddq
        )
    F_e = -contact
    if m.environment_mass > 0:
        F_e = F_e + m.environment_mass * frame_acceleration(
            R, p, z, m.frame_joint[1], m.frame_offset[1], v, ddq
        )
    for r in range(3):
        out[4 * n + r] = m.wf * (F_o[r] - x[4 * n + r])
        out[4 * n + 3 + r] = m.wf * (F_e[r] - x[4 * n + 3 + r])
    return out


@numba.njit(**_JIT)
def jacobian(m: KernelModel, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
    """A = ∂f/∂x, the reference's terms (the port Jacobians' own variation left out)."""
    n = m.K.size
    N = x.size
    q, v, th, om = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n]
    kin = _kinematics(m, q)
    R, p, z = kin[0], kin[1], kin[2]
    Jo = np.ascontiguousarray(kin[3][:3])
    Je = np.ascontiguousarray(kin[4][:3])
    _vo, _ve, hand, contact, _delta, _rate, dk, dc = _ports(m, t, kin, v, active)
    tau_ext = _external_torque(kin, hand, contact, m)
    spring = m.K * (th - q) + m.D1 * (om - v)
    torque = spring + tau_ext
    M = mass_matrix(R, p, z, m.mass, m.com, m.inertia)
    Minv = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        Minv[:, j] = _cholesky_solve(M, e)
    # ∂q̈/∂q and ∂q̈/∂q̇ at fixed torque by central differences: of the forward dynamics
    # for q, of −M⁻¹ h(q, q̇) for q̇ (M does not depend on q̇)
    dq = np.empty((n, n))
    dv = np.empty((n, n))
    zero = np.zeros(n)
    for j in range(n):
        step = 1e-6 * max(1.0, abs(q[j]))
        plus, minus = q.copy(), q.copy()
        plus[j] += step
        minus[j] -= step
        Rp_, pp_, zp_ = kinematics(m.rotation, m.translation, m.axis, plus)
        fp, _ = forward_dynamics(Rp_, pp_, zp_, m.mass, m.com, m.inertia, m.gravity, v, torque)
        Rm_, pm_, zm_ = kinematics(m.rotation, m.translation, m.axis, minus)
        fm, _ = forward_dynamics(Rm_, pm_, zm_, m.mass, m.com, m.inertia, m.gravity, v, torque)
        dq[:, j] = (fp - fm) / (plus[j] - minus[j])
        step = 1e-6 * max(1.0, abs(v[j]))
        plus, minus = v.copy(), v.copy()
        plus[j] += step
        minus[j] -= step
        hp = rnea(R, p, z, m.mass, m.com, m.inertia, -m.gravity, plus, zero)
        hm = rnea(R, p, z, m.mass, m.com, m.inertia, -m.gravity, minus, zero)
        dv[:, j] = -(Minv @ (hp - hm)) / (plus[j] - minus[j])
    dtau_dq = -m.hand_stiffness * (Jo.T @ Jo)
    dtau_dv = -m.hand_damping * (Jo.T @ Jo)
    if dk != 0.0 or dc != 0.0:
        outer = np.outer(Je[2], Je[2])
        dtau_dq -= dk * outer
        dtau_dv -= dc * outer
    A = np.zeros((N, N))
    for i in range(n):
        A[i, n + i] = 1.0
        A[2 * n + i, 3 * n + i] = 1.0
    link = np.empty((n, 4 * n))
    link[:, :n] = dq + Minv @ (dtau_dq - np.diag(m.K))
    link[:, n : 2 * n] = dv + Minv @ (dtau_dv - np.diag(m.D1))
    for j in range(n):
        link[:, 2 * n + j] = Minv[:, j] * m.K[j]
        link[:, 3 * n + j] = Minv[:, j] * m.D1[j]
    A[n : 2 * n, : 4 * n] = link
    _, free = _motor(m, q, v, th, om, hold[:n], hold[n:])
    for i in range(n):
        f = 1.0 if free[i] else 0.0
        kt, ks = m.KT[i] * m.K[i], m.KS[i] * m.K[i]
        A[3 * n + i, i] = m.Binv[i] * (f * kt + m.K[i])
        A[3 * n + i, n + i] = m.Binv[i] * (f * ks + m.D1[i])
        A[3 * n + i, 2 * n + i] = m.Binv[i] * (-f * (m.KP[i] + kt) - m.K[i])
        A[3 * n + i, 3 * n + i] = m.Binv[i] * (-f * (m.KD[i] + ks) - m.D1[i])
    dFo = np.zeros((3, 4 * n))
    dFo[:, :n] = -m.hand_stiffness * Jo
    dFo[:, n : 2 * n] = -m.hand_damping * Jo
    if m.hand_mass > 0:
        dFo -= m.hand_mass * (Jo @ link)
    A[4 * n : 4 * n + 3, : 4 * n] = m.wf * dFo
    if m.environment_mass > 0:
        A[4 * n + 3 : 4 * n + 6, : 4 * n] = (m.wf * m.environment_mass) * (Je @ link)
    if dk != 0.0 or dc != 0.0:
        for j in range(n):
            A[4 * n + 5, j] += m.wf * dk * Je[2, j]
            A[4 * n + 5, n + j] += m.wf * dc * Je[2, j]
    for i in range(6):
        A[4 * n + i, 4 * n + i] = -m.wf
    return A


@numba.njit(**_INLINE)
def activation(m: KernelModel, x: NDArray, kin) -> float:
    """Activation of the surface contact (the only contact) at x with its kinematics."""
    n = m.K.size
    Je, pos_e = kin[4], kin[6]
    rate = 0.0
    for j in range(n):
        rate -= Je[2, j] * x[n + j]
    return _activation(m, m.surface_height - pos_e[2], rate)


@numba.njit(**_JIT)
def _set_point(m: KernelModel, q_d: NDArray) -> NDArray:
    """(θ_d, g(q_d)) of eq. 2.42, concatenated."""
    n = q_d.size
    R, p, z = kinematics(m.rotation, m.translation, m.axis, q_d)
    zero = np.zeros(n)
    g = rnea(R, p, z, m.mass_g, m.com_g, m.inertia_g, -m.gravity_g, zero, zero)
    out = np.empty(2 * n)
    out[:n] = q_d + g / m.K
    out[n:] = g
    return out


@numba.njit(**_JIT)
def _stop(m: KernelModel, x: NDArray, kin) -> tuple[int, float]:
    """(code, value): 0 none; 1 sensor force (N); 2 tool travel (m); 3 joint limits."""
    n = m.K.size
    force = max(np.abs(x[4 * n :]).max(), 0.0)
    if force > m.safety_force:
        return 1, force
    pos_e = kin[6]
    travel = np.sqrt(((pos_e - m.tool0) ** 2).sum())
    if travel > m.safety_travel:
        return 2, travel
    q = x[:n]
    if np.any(q < m.q_lo) or np.any(q > m.q_hi):
        return 3, 0.0
    return 0, 0.0


# -- the propagator ---------------------------------------------------------------------
@numba.njit(**_JIT)
def _propagator(Bal: NDArray, norm: float, scale: NDArray, h: float) -> NDArray:
    """P_h of :class:`~compliant.simulate.integrator.Propagator` for the balanced A."""
    N = Bal.shape[0]
    nh = norm * h
    s = max(0, math.ceil(math.log2(nh / THETA))) if nh > THETA else 0
    B = Bal * (h * 2.0**-s)
    eye = np.eye(N)
    B2 = B @ B
    B3 = B2 @ B
    B4 = B2 @ B2
    c = _TAYLOR
    R = c[8] * eye + c[9] * B + c[10] * B2 + c[11] * B3 + c[12] * B4
    R = c[4] * eye + c[5] * B + c[6] * B2 + c[7] * B3 + B4 @ R
    R = c[0] * eye + c[1] * B + c[2] * B2 + c[3] * B3 + B4 @ R
    E = eye + B @ R
    for _ in range(s):
        R = 0.5 * (R + E @ R)
        E = E @ E
    out = np.empty((N, N))
    for i in range(N):
        for j in range(N):
            out[i, j] = R[i, j] / scale[j] * scale[i] * h
    return out


#: Terms of the Taylor series of P_τ f at most (:func:`_action_series`).
SERIES_TERMS = 80


@numba.njit(**_JIT)
def _action_series(Bal: NDArray, scale: NDArray, f: NDArray, h: float) -> tuple[NDArray, int]:
    """Vectors v_k = B^k D⁻¹ f of P_τ f = D Σ_k τ^{k+1} v_k / (k + 1)! for τ ≤ h (B = D⁻¹AD).

    The event trials of one step all propagate the same f with the same A, so the series'
    vectors are computed once per located event and each trial costs a sum of vectors
    instead of a matrix exponential. Returns (vectors, count) with the count 0 when the
    terms have not dropped below 2⁻⁶⁰ of the first within :data:`SERIES_TERMS` (the caller
    then uses :func:`_propagator`).
    """
    N = f.size
    V = np.empty((SERIES_TERMS, N))
    for i in range(N):
        V[0, i] = f[i] / scale[i]
    first = np.abs(V[0]).sum() * h
    if first == 0.0:
        return V, 1
    weight = h
    for k in range(1, SERIES_TERMS):
        for i in range(N):
            acc = 0.0
            for j in range(N):
                acc += Bal[i, j] * V[k - 1, j]
            V[k, i] = acc
        weight *= h / (k + 1)
        if k > 4 and np.abs(V[k]).sum() * weight < 2.0**-60 * first:
            return V, k + 1
    return V, 0


@numba.njit(**_JIT)
def _action(V: NDArray, terms: int, scale: NDArray, tau: float) -> NDArray:
    """P_τ f from the vectors of :func:`_action_series`."""
    N = V.shape[1]
    out = np.zeros(N)
    weight = tau
    for k in range(terms):
        for i in range(N):
            out[i] += weight * V[k, i]
        weight *= tau / (k + 2)
    for i in range(N):
        out[i] *= scale[i]
    return out


@numba.njit(**_JIT)
def balancing(A: NDArray) -> NDArray:
    """Diagonal scaling D (powers of 2) that balances the rows and columns of A
    (Parlett–Reinsch, LAPACK gebal without permutation), shape (N,).

    Rebalanced at every Jacobian refresh: a stiff contact turning on changes the rows' scales
    by orders of magnitude (an aluminium surface: ‖h D⁻¹AD‖₁ from 3 to 900 with the scaling
    of the free robot, 11 squarings instead of 3).
    """
    N = A.shape[0]
    B = A.copy()
    scale = np.ones(N)
    for _ in range(100):
        converged = True
        for i in range(N):
            c = 0.0
            r = 0.0
            for j in range(N):
                if j != i:
                    c += abs(B[j, i])
                    r += abs(B[i, j])
            if c == 0.0 or r == 0.0:
                continue
            total = c + r
            f = 1.0
            g = r / 2.0
            while c < g:
                f *= 2.0
                c *= 4.0
            g = r * 2.0
            while c > g:
                f /= 2.0
                c /= 4.0
            if (c + r) / f < 0.95 * total:
                converged = False
                scale[i] *= f
                for j in range(N):
                    B[i, j] /= f
                    B[j, i] *= f
        if converged:
            break
    return scale


@numba.njit(**_JIT)
def _balanced(A: NDArray, scale: NDArray) -> tuple[NDArray, float]:
    N = A.shape[0]
    Bal = np.empty((N, N))
    for i in range(N):
        for j in range(N):
            Bal[i, j] = A[i, j] * scale[j] / scale[i]
    return Bal, np.abs(Bal).sum(axis=0).max()


# -- the run ----------------------------------------------------------------------------
@numba.njit(**_JIT)
def _step(x: NDArray, P: NDArray, f: NDArray) -> NDArray:
    """x + P f."""
    N = x.size
    out = np.empty(N)
    for i in range(N):
        acc = 0.0
        for j in range(N):
            acc += P[i, j] * f[j]
        out[i] = x[i] + acc
    return out


@numba.njit(**_JIT)
def _finite(x: NDArray) -> bool:
    for value in x:
        if not np.isfinite(value):
            return False
    return True


@numba.njit(**_JIT)
def run(m: KernelModel, x0: NDArray, n_samples: int):
    """Simulate ``n_samples`` loop samples from ``x0`` (the loop of
    :func:`~compliant.simulate.integrator.integrate`).

    Returns
    -------
    tuple
        (count of recorded samples, times, states, holds, modes, event times, event
        onsets, stop code, stop value, error code, error time, propagators, derivatives,
        operator velocity, tool velocity, tool height, contact force): error 1 is a
        non-finite state, 2 chattering.
    """
    n = m.K.size
    N = x0.size
    T = m.sample_time
    h0 = T / m.substeps
    rows = n_samples + 1
    times = np.empty(rows)
    states = np.empty((rows, N))
    holds = np.empty((rows, 2 * n))
    modes = np.zeros(rows, dtype=np.bool_)
    out_vo = np.empty((rows, 3))
    out_ve = np.empty((rows, 3))
    out_tool = np.empty(rows)
    out_contact = np.empty(rows)
    ev_time = np.empty(64)
    ev_onset = np.empty(64, dtype=np.bool_)
    n_events = 0
    # controller state
    reg_state = np.zeros(m.reg_A.shape[0])
    d = m.delay
    buffer = np.zeros((d + 1, n))
    head = 0
    q_d = x0[:n].copy()
    pending = np.zeros(n)
    x = x0.copy()
    has_surface = m.surface_kind != 0
    w = workspace(n, m.gravity)
    active = np.zeros(1, dtype=np.bool_)
    kin = _kinematics(m, x[:n])
    hold, q_d, pending, head = _sample(m, x, kin, reg_state, buffer, head, q_d, pending)
    if has_surface:
        active[0] = activation(m, x, kin) > 0
    Bal, norm, scale = np.empty((N, N)), 0.0, np.ones(N)
    used, derivatives, stop, stop_value = 0, 0, 0, 0.0
    since = m.relinearize_every
    have_propagator = False
    P = np.empty((N, N))
    P_step = 0.0
    count = 0
    for k in range(n_samples):
        t = k * T
        if k:
            hold, q_d, pending, head = _sample(m, x, kin, reg_state, buffer, head, q_d, pending)
        _record(
            m,
            t,
            x,
            kin,
            hold,
            active,
            count,
            times,
            states,
            holds,
            modes,
            out_vo,
            out_ve,
            out_tool,
            out_contact,
        )
        count += 1
        stop, stop_value = _stop(m, x, kin)
        if stop:
            break
        t_end, remaining, h, events_here = t + T, m.substeps, h0, 0
        while remaining > 0:
            if since >= m.relinearize_every or not have_propagator:
                A = jacobian(m, t, x, hold, active)
                scale = balancing(A)
                Bal, norm = _balanced(A, scale)
                have_propagator = True
                since, P_step = 0, 0.0
            if h != P_step:
                P = _propagator(Bal, norm, scale, h)
                used += 1
                P_step = h
            f = _derivative(m, t + 0.5 * h, x, kin, hold, active, w)
            derivatives += 1
            x1 = _step(x, P, f)
            kin1 = _kinematics(m, x1[:n])
            tau = h
            if has_surface:
                a1 = activation(m, x1, kin1)
                if (a1 > 0) != active[0]:
                    a0 = activation(m, x, kin)
                    # Illinois regula falsi on a(x + P_τ f) in (0, h]
                    lo, hi, g_lo, g_hi, x_hi = 0.0, h, a0, a1, x1
                    side = 0
                    series, terms = _action_series(Bal, scale, f, h)
                    for _ in range(MAX_ITERATIONS if (a1 > 0) != (a0 > 0) else 0):
                        if hi - lo <= m.event_tolerance * h:
                            break
                        tt = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
                        tt = min(max(tt, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
                        if terms:
                            x_t = x + _action(series, terms, scale, tt)
                        else:
                            x_t = x + _propagator(Bal, norm, scale, tt) @ f
                            used += 1
                        g = activation(m, x_t, _kinematics(m, x_t[:n]))
                        if (g > 0) == (g_lo > 0):
                            lo, g_lo = tt, g
                            if side == -1:
                                g_hi *= 0.5
                            side = -1
                        else:
                            hi, g_hi, x_hi = tt, g, x_t
                            if side == 1:
                                g_lo *= 0.5
                            side = 1
                    tau, x1 = hi, x_hi
                    kin1 = _kinematics(m, x1[:n])
                    new_active = activation(m, x1, kin1) > 0
                    if new_active != active[0]:
                        if n_events == ev_time.size:
                            ev_time = np.concatenate((ev_time, np.empty(ev_time.size)))
                            ev_onset = np.concatenate(
                                (ev_onset, np.empty(ev_onset.size, dtype=np.bool_))
                            )
                        ev_time[n_events] = t + tau
                        ev_onset[n_events] = new_active
                        n_events += 1
                    events_here += 1
                    if events_here > m.max_events:
                        return _result(
                            count,
                            times,
                            states,
                            holds,
                            modes,
                            ev_time,
                            ev_onset,
                            n_events,
                            0,
                            0.0,
                            2,
                            k * T,
                            used,
                            derivatives,
                            out_vo,
                            out_ve,
                            out_tool,
                            out_contact,
                        )
                    active[0] = new_active
                    since = m.relinearize_every
            x, t, kin = x1, t + tau, kin1
            if not _finite(x):
                return _result(
                    count,
                    times,
                    states,
                    holds,
                    modes,
                    ev_time,
                    ev_onset,
                    n_events,
                    0,
                    0.0,
                    1,
                    t,
                    used,
                    derivatives,
                    out_vo,
                    out_ve,
                    out_tool,
                    out_contact,
                )
            if tau < h:
                remaining = max(1, math.ceil((t_end - t) / h0 - 1e-9))
                h = (t_end - t) / remaining
            else:
                remaining -= 1
                since += 1
    if not stop:
        _record(
            m,
            n_samples * T,
            x,
            kin,
            hold,
            active,
            count,
            times,
            states,
            holds,
            modes,
            out_vo,
            out_ve,
            out_tool,
            out_contact,
        )
        count += 1
    return _result(
        count,
        times,
        states,
        holds,
        modes,
        ev_time,
        ev_onset,
        n_events,
        stop,
        stop_value,
        0,
        0.0,
        used,
        derivatives,
        out_vo,
        out_ve,
        out_tool,
        out_contact,
    )


@numba.njit(**_JIT)
def _result(
    count,
    times,
    states,
    holds,
    modes,
    ev_time,
    ev_onset,
    n_events,
    stop,
    stop_value,
    error,
    error_time,
    used,
    derivatives,
    vo,
    ve,
    tool,
    contact,
):
    return (
        count,
        times[:count].copy(),
        states[:count].copy(),
        holds[:count].copy(),
        modes[:count].copy(),
        ev_time[:n_events].copy(),
        ev_onset[:n_events].copy(),
        stop,
        stop_value,
        error,
        error_time,
        used,
        derivatives,
        vo[:count].copy(),
        ve[:count].copy(),
        tool[:count].copy(),
        contact[:count].copy(),
    )


@numba.njit(**_JIT)
def _record(m, t, x, kin, hold, active, k, times, states, holds, modes, vo, ve, tool, contact):
    """Store sample k and the port quantities of the run's dataset."""
    n = m.K.size
    times[k] = t
    states[k] = x
    holds[k] = hold
    modes[k] = active[0]
    v_o, v_e, _hand, _push, delta, rate, _dk, _dc = _ports(m, t, kin, x[n : 2 * n], active)
    vo[k] = v_o
    ve[k] = v_e
    tool[k] = kin[6][2]
    force = 0.0
    if m.surface_kind and _activation(m, delta, rate) > 0:
        force = max(_law(m, delta, rate)[0], 0.0)
    contact[k] = force


@numba.njit(**_JIT)
def _sample(m, x, kin, reg_state, buffer, head, q_d, pending):
    """One sample of the admittance loop (the reference's ``sample``): regulators on the
    filtered forces, q_d advanced by the delayed q̇_d, redundancy resolution, delay line.

    Returns (held θ_d and g(q_d), q_d, the delayed q̇_d, ring-buffer head); ``reg_state``
    and ``buffer`` are advanced in place.
    """
    n = m.K.size
    ns = reg_state.size
    u = np.empty(4)
    u[:3] = x[4 * n : 4 * n + 3]
    u[3] = -x[4 * n + 5]
    twist = np.zeros(6)
    for r in range(3):
        for j in range(ns):
            twist[r] += m.reg_C[r, j] * reg_state[j]
        for j in range(4):
            twist[r] += m.reg_D[r, j] * u[j]
    advanced = np.zeros(ns)
    for r in range(ns):
        for j in range(ns):
            advanced[r] += m.reg_A[r, j] * reg_state[j]
        for j in range(4):
            advanced[r] += m.reg_B[r, j] * u[j]
    reg_state[:] = advanced
    q_d = q_d + m.sample_time * pending
    Jw = frame_jacobian(kin[0], kin[1], kin[2], m.frame_joint[2], m.frame_offset[2])
    JJ = np.zeros((6, 6))
    for r in range(6):
        for c in range(r + 1):
            for j in range(n):
                JJ[r, c] += Jw[r, j] * Jw[c, j]
            JJ[c, r] = JJ[r, c]
    y = _cholesky_solve(JJ, twist)
    qdot_d = np.zeros(n)
    for j in range(n):
        for r in range(6):
            qdot_d[j] += Jw[r, j] * y[r]
    # delay line of m.delay samples: a ring buffer of d + 1 slots
    d = m.delay
    buffer[head] = qdot_d
    delayed = buffer[(head + 1) % (d + 1)].copy()
    head = (head + 1) % (d + 1)
    return _set_point(m, q_d), q_d, delayed, head


# -- Python side ------------------------------------------------------------------------
def supports(plant: object) -> bool:
    """Whether the compiled path covers this bilateral plant (see the module docstring)."""
    from compliant.simulate.contacts import HuntCrossley, KelvinVoigt

    surface = plant.surface
    return (
        plant.filtered
        and plant.prescribed.operator is None
        and plant.prescribed.environment is None
        and plant.dyn.options.friction is None
        and (surface is None or type(surface.law) in (KelvinVoigt, HuntCrossley))
        and plant.loop.sample_time > 0
    )


def kernel_model(plant: object, settings: object) -> KernelModel:
    """The :class:`KernelModel` of a bilateral plant and integrator settings.

    Parameters
    ----------
    plant : compliant.simulate.bilateral._BilateralPlant
        A plant :func:`supports` covers.
    settings : IntegratorSettings
        Steps, relinearization and event settings.
    """
    from compliant.simulate.chain import SerialChain
    from compliant.simulate.contacts import KelvinVoigt

    dyn = plant.dyn
    chain = SerialChain.from_model(dyn.model)
    own = SerialChain.from_model(dyn.gravity_model)
    rot, trans, axis, mass, com, inertia, gravity = chain.arrays()
    _, _, _, mass_g, com_g, inertia_g, gravity_g = own.arrays()
    frames = [dyn.model.frames[dyn.frames[p]] for p in ("operator", "end_effector", "wrist_center")]
    op, surface = plant.operator, plant.surface
    if op is not None:
        profile = op.force
        times = np.ascontiguousarray(profile.times, dtype=float)
        values = np.ascontiguousarray(np.asarray(profile.values, dtype=float).reshape(-1, 3))
        smooth, period = profile.shape == "smooth", float(profile.period or 0.0)
        hand = (op.damping, op.stiffness)
        weight = np.asarray(plant.weight, dtype=float)
    else:
        times, values, smooth, period = np.zeros(1), np.zeros((1, 3)), False, 0.0
        hand, weight = (0.0, 0.0), np.zeros(3)
    if surface is None:
        kind, height, law = 0, 0.0, (1.0, 0.0, 1.0)
    else:
        law_ = surface.law
        kind = 1 if isinstance(law_, KelvinVoigt) else 2
        height = float(surface.height)
        law = (law_.stiffness, law_.damping, float(getattr(law_, "exponent", 1.0)))

    def f64(a: object) -> NDArray:
        return np.ascontiguousarray(a, dtype=float)

    reg = plant.regulators
    lo, hi = dyn.robot.joint_limits
    limit = dyn.limit if dyn.limit is not None else np.full(dyn.n, np.inf)
    return KernelModel(
        rotation=rot,
        translation=trans,
        axis=axis,
        mass=mass,
        com=com,
        inertia=inertia,
        gravity=gravity,
        mass_g=mass_g,
        com_g=com_g,
        inertia_g=inertia_g,
        gravity_g=gravity_g,
        K=f64(dyn.K),
        D1=f64(dyn.D1),
        Binv=f64(dyn.Binv),
        KP=f64(dyn.KP),
        KD=f64(dyn.KD),
        KT=f64(dyn.KT),
        KS=f64(dyn.KS),
        limit=f64(limit),
        feedforward=dyn.options.compensation == "feedforward",
        frame_joint=np.array([f.parentJoint - 1 for f in frames], dtype=np.int64),
        frame_offset=f64([f.placement.translation for f in frames]),
        hand_mass=float(dyn.hand_mass),
        hand_damping=float(hand[0]),
        hand_stiffness=float(hand[1]),
        handle0=f64(plant.handle0),
        weight=f64(weight),
        environment_mass=float(dyn.environment_mass),
        environment_weight=f64(plant.environment_weight),
        profile_times=times,
        profile_values=values,
        profile_smooth=smooth,
        profile_period=period,
        surface_kind=kind,
        surface_height=height,
        surface_stiffness=float(law[0]),
        surface_damping=float(law[1]),
        surface_exponent=float(law[2]),
        wf=float(plant.wf),
        reg_A=f64(reg.A),
        reg_B=f64(reg.B),
        reg_C=f64(reg.C),
        reg_D=f64(reg.D),
        delay=int(plant.loop.delay_samples),
        sample_time=float(settings.sample_time),
        safety_force=float(plant.safety.force),
        safety_travel=float(plant.safety.travel),
        tool0=f64(plant.tool0),
        q_lo=f64(lo),
        q_hi=f64(hi),
        substeps=int(settings.substeps),
        relinearize_every=int(settings.relinearize_every),
        event_tolerance=float(settings.event_tolerance),
        max_events=int(settings.max_events_per_sample),
    )
