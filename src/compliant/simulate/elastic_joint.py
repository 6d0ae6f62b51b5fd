"""Nonlinear elastic-joint dynamics with the joint controller (seed 000, app. 2.9.1).

Link side (pinocchio's articulated-body algorithm, so M(q), the Coriolis terms and g(q) are
exact):

    M(q) q̈ + D₂(q, q̇) q̇ + g(q) = K (θ − q) + D₁ (θ̇ − q̇) + τ_ext,            (2.37)

motor side, with saturation of the motor torque at the robot's effort limits:

    B θ̈ + K (θ − q) + D₁ (θ̇ − q̇) = τ_m.                                       (2.38)

Joint friction (:class:`~compliant.simulate.friction.Friction`, an option the seed neglects)
acts either in the drives, −τ_f(θ̇) on the motor side, or at the link output, −τ_f(q̇) on the
link side.

The joint controller is eq. 2.40 with the spring torque τ = K (θ − q) (2.41) and the motor
set point θ_d = q_d + K⁻¹ g(q_d) (2.42). The seed's law,

    τ_m = −K_P (θ − θ_d) − K_D θ̇ − K_T τ − K_S τ̇               (``"seed"``),

does not hold the pose under gravity when K_T ≠ 0: at rest τ = g and the motor balance
(1 + K_T) g = −K_P (θ − θ_d) leaves q = q_d − K_P⁻¹ (1 + K_T) g(q), about 10 mrad at the
shoulder of the KUKA model. The default takes the torque feedback relative to the gravity
torque and feeds it forward (the gravity compensation of Albu-Schäffer et al. 2007),

    τ_m = −K_P (θ − θ_d) − K_D θ̇ − K_T (τ − g(q_d)) − K_S τ̇ + g(q_d)   (``"feedforward"``),

which holds q = q_d exactly at rest and has the same linearization as eq. 2.40 when g is
constant (the two-port's assumption). g(q_d) and θ_d are held by the outer loop between its
samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from compliant.errors import InputTypeError, ParameterError
from compliant.robots.elastic_joint import ElasticJointRobot
from compliant.simulate.friction import Friction

__all__ = ["ElasticJointDynamics", "JointOptions"]

#: Frames' Jacobians and velocities are taken in world axes at the frame origin.
_FRAME = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, kw_only=True)
class JointOptions:
    """Options of the joint-level model.

    Parameters
    ----------
    gravity : bool
        Gravity acts on the links (and is compensated by the controller); False removes it
        from the model and the controller alike.
    compensation : {"feedforward", "seed"}
        The gravity-compensated law above, or the seed's literal eq. 2.40.
    friction : Friction, optional
        Joint friction τ_f (N·m, N·m·s/rad), one coordinate or one per joint; none by default
        (the seed neglects it).
    friction_side : {"motor", "link"}
        Where it acts: in the drives, τ_f(θ̇) in eq. 2.38, before the joint-torque sensor (so
        the torque feedback K_T, K_S sees it and rejects it), or at the link, τ_f(q̇) in
        eq. 2.37, after the sensor (output bearings and seals; only the position loop acts
        on it).
    torque_limits : bool
        Saturate τ_m at the model's effort limits (N·m).

    Raises
    ------
    ParameterError
        If ``compensation`` is unknown.
    InputTypeError
        If ``friction`` is not a :class:`~compliant.simulate.friction.Friction`.
    """

    gravity: bool = True
    compensation: Literal["feedforward", "seed"] = "feedforward"
    friction: Friction | None = None
    friction_side: Literal["motor", "link"] = "motor"
    torque_limits: bool = True

    def __post_init__(self) -> None:
        if self.friction_side not in ("motor", "link"):
            raise ParameterError(
                f"friction_side must be 'motor' or 'link', got {self.friction_side!r}"
            )
        if self.compensation not in ("feedforward", "seed"):
            raise ParameterError(
                f"compensation must be 'feedforward' or 'seed', got {self.compensation!r}"
            )
        if self.friction is not None and not isinstance(self.friction, Friction):
            raise InputTypeError(
                f"friction must be a Friction or None, got {type(self.friction).__name__}"
            )


class ElasticJointDynamics:
    """Evaluates eqs. 2.37–2.42 and their Jacobian for one robot (a run-time helper).

    Parameters
    ----------
    robot : ElasticJointRobot
        Rigid-body model, K, D₁, B and the joint-controller gains.
    options : JointOptions
        Gravity, control law, friction and torque limits.
    hand_mass : float
        A point mass (kg) rigidly attached at the operator frame (the operator's hand,
        :class:`~compliant.simulate.operator.Operator`), ≥ 0. It adds inertia only: its
        weight is carried by the operator, so gravity on it is cancelled by an equal upward
        force at the frame (:meth:`hand_weight`).
    environment_mass : float
        A point mass (kg) attached at the end-effector frame, ≥ 0: the body of an
        environment Z_e = m_e s + c_e + k_e/s (§2.4.1) that moves with the tool, its weight
        carried by the environment (:meth:`environment_weight`).

    Attributes
    ----------
    model : pinocchio.Model
        The robot's model with the hand appended (and gravity removed if requested).
    gravity_model : pinocchio.Model
        The robot's own model, for the controller's g(q_d).
    """

    def __init__(
        self,
        robot: ElasticJointRobot,
        options: JointOptions,
        hand_mass: float = 0.0,
        environment_mass: float = 0.0,
    ) -> None:
        for name, value in (("hand_mass", hand_mass), ("environment_mass", environment_mass)):
            if not (np.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} must be non-negative (kg), got {value!r}")
        self.robot, self.options, self.n = robot, options, robot.n
        self.model = pin.Model(robot.model)
        self.gravity_model = pin.Model(robot.model)
        if not options.gravity:
            for m in (self.model, self.gravity_model):
                m.gravity = pin.Motion.Zero()
        self.frames = {
            port: self.model.getFrameId(getattr(robot.frames, port))
            for port in ("operator", "end_effector", "wrist_center")
        }
        self.hand_mass = float(hand_mass)
        self.environment_mass = float(environment_mass)
        for port, mass in (("operator", hand_mass), ("end_effector", environment_mass)):
            if mass > 0:
                frame = self.model.frames[self.frames[port]]
                self.model.appendBodyToJoint(
                    frame.parentJoint,
                    pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))),
                    frame.placement,
                )
        self.data = self.model.createData()
        self.gravity_data = self.gravity_model.createData()
        self._kinematics_q: NDArray | None = None
        g = robot.gains
        self.K, self.D1, self.B = robot.stiffness, robot.damping, robot.rotor_inertia
        self.KP, self.KD, self.KT, self.KS = g.KP, g.KD, g.KT, g.KS
        self.Binv = 1.0 / self.B
        self.limit = np.array(self.model.effortLimit) if options.torque_limits else None
        friction = options.friction
        if friction is not None and friction.size not in (1, self.n):
            raise ParameterError(
                f"friction must have 1 or {self.n} coordinates, got {friction.size}"
            )

    # -- kinematics ---------------------------------------------------------------------
    def kinematics(self, q: NDArray) -> None:
        """Joint Jacobians and frame placements at q (fills the scratch data).

        Skipped when the data already hold them for the same q (the integrator evaluates a
        step's end state for its activations and then again for the next step).
        """
        if self._kinematics_q is not None and np.array_equal(q, self._kinematics_q):
            return
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        self._kinematics_q = np.array(q, dtype=float)

    def frame_jacobian(self, port: str) -> NDArray:
        """6 × n Jacobian of a port frame (after :meth:`kinematics`), world axes."""
        return pin.getFrameJacobian(self.model, self.data, self.frames[port], _FRAME)

    def frame_position(self, port: str) -> NDArray:
        """World position of a port frame (m) (after :meth:`kinematics`)."""
        return self.data.oMf[self.frames[port]].translation

    def frame_acceleration(self, port: str, q: NDArray, v: NDArray, a: NDArray) -> NDArray:
        """Linear (classical) acceleration of a port frame (m/s²) at positions ``q``,
        velocities ``v`` and joint acceleration ``a``."""
        pin.forwardKinematics(self.model, self.data, q, v, a)
        self._kinematics_q = None
        return pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frames[port], _FRAME
        ).linear

    def hand_weight(self) -> NDArray:
        """Upward force at the operator frame that carries the hand's weight (N), (3,)."""
        return -self.hand_mass * np.array(self.model.gravity.linear)

    def environment_weight(self) -> NDArray:
        """Upward force at the end-effector frame that carries the environment mass's
        weight (N), (3,)."""
        return -self.environment_mass * np.array(self.model.gravity.linear)

    # -- control -------------------------------------------------------------------------
    def set_point(self, q_d: NDArray) -> tuple[NDArray, NDArray]:
        """(θ_d, g(q_d)) of eq. 2.42 for the desired link position q_d (rad, N·m)."""
        g = np.array(pin.computeGeneralizedGravity(self.gravity_model, self.gravity_data, q_d))
        return q_d + g / self.K, g

    def equilibrium(self, q: ArrayLike) -> NDArray:
        """Motor position θ = q + K⁻¹ g(q) holding the links at rest at q (rad)."""
        qa = np.asarray(q, dtype=float)
        return qa + self.set_point(qa)[1] / self.K

    def motor_torque(
        self, q: NDArray, v: NDArray, th: NDArray, om: NDArray, theta_d: NDArray, g_d: NDArray
    ) -> tuple[NDArray, NDArray]:
        """τ_m of the joint controller (eq. 2.40) and the mask of joints not in saturation.

        ``q``, ``v`` are the link positions and velocities, ``th``, ``om`` the motor's,
        ``theta_d`` the motor set point and ``g_d`` the gravity torque compensated there.
        """
        tau = self.K * (th - q)
        tau_rate = self.K * (om - v)
        tm = -self.KP * (th - theta_d) - self.KD * om - self.KS * tau_rate
        if self.options.compensation == "feedforward":
            tm += -self.KT * (tau - g_d) + g_d
        else:
            tm += -self.KT * tau
        if self.limit is None:
            return tm, np.ones(self.n, dtype=bool)
        free = np.abs(tm) < self.limit
        return np.clip(tm, -self.limit, self.limit), free

    # -- dynamics ------------------------------------------------------------------------
    def accelerations(
        self,
        q: NDArray,
        v: NDArray,
        th: NDArray,
        om: NDArray,
        tau_ext: NDArray,
        theta_d: NDArray,
        g_d: NDArray,
    ) -> tuple[NDArray, NDArray]:
        """(q̈, θ̈) of eqs. 2.37–2.38 for the external joint torque τ_ext (N·m).

        Parameters
        ----------
        q, v : ndarray, shape (n,)
            Link positions (rad) and velocities (rad/s).
        th, om : ndarray, shape (n,)
            Motor positions θ (rad) and velocities θ̇ (rad/s).
        tau_ext : ndarray, shape (n,)
            External joint torque (N·m), Jᵀ of the port forces.
        theta_d : ndarray, shape (n,)
            Motor set point of the joint controller (rad).
        g_d : ndarray, shape (n,)
            Gravity torque compensated at the set point (N·m, eq. 2.42).
        """
        spring = self.K * (th - q) + self.D1 * (om - v)
        friction, side = self.options.friction, self.options.friction_side
        link = spring + tau_ext
        if friction is not None and side == "link":
            link = link - friction.torque(v)
        ddq = np.array(pin.aba(self.model, self.data, q, v, link))
        self._kinematics_q = None
        tm, _ = self.motor_torque(q, v, th, om, theta_d, g_d)
        motor = tm - spring
        if friction is not None and side == "motor":
            motor = motor - friction.torque(om)
        return ddq, self.Binv * motor

    def jacobian_blocks(
        self,
        q: NDArray,
        v: NDArray,
        th: NDArray,
        om: NDArray,
        tau_ext: NDArray,
        dtau_dq: NDArray,
        dtau_dv: NDArray,
        theta_d: NDArray,
        g_d: NDArray,
    ) -> tuple[NDArray, NDArray]:
        """∂(q̈, θ̈)/∂(q, v, θ, θ̇), shapes (n, 4n) each.

        Parameters
        ----------
        q, v, th, om : ndarray, shape (n,)
            Link and motor positions and velocities.
        tau_ext : ndarray, shape (n,)
            External joint torque (N·m).
        dtau_dq, dtau_dv : ndarray, shape (n, n)
            Its derivatives (the ports' stiffness and damping mapped to the joints; the
            derivatives of the Jacobians themselves are left out).
        theta_d, g_d : ndarray, shape (n,)
            Held set point and gravity torque.
        """
        n = self.n
        K, D1 = np.diag(self.K), np.diag(self.D1)
        spring = self.K * (th - q) + self.D1 * (om - v)
        friction, side = self.options.friction, self.options.friction_side
        torque, link_slope = spring + tau_ext, np.zeros(n)
        if friction is not None and side == "link":
            f_link, link_slope = friction.torque_and_slope(v)
            torque = torque - f_link
        dq, dv, Minv = pin.computeABADerivatives(self.model, self.data, q, v, torque)
        self._kinematics_q = None
        link = np.empty((n, 4 * n))
        link[:, :n] = dq + Minv @ (dtau_dq - K)
        link[:, n : 2 * n] = dv + Minv @ (dtau_dv - D1 - np.diag(link_slope))
        link[:, 2 * n : 3 * n] = Minv * self.K[None, :]
        link[:, 3 * n :] = Minv * self.D1[None, :]
        _, free = self.motor_torque(q, v, th, om, theta_d, g_d)
        f = free.astype(float)
        motor = np.zeros((n, 4 * n))
        kt = self.KT * self.K
        ks = self.KS * self.K
        diag = np.arange(n)
        motor[diag, diag] = self.Binv * (f * kt + self.K)
        motor[diag, n + diag] = self.Binv * (f * ks + self.D1)
        motor[diag, 2 * n + diag] = self.Binv * (-f * (self.KP + kt) - self.K)
        slope = 0.0
        if friction is not None and side == "motor":
            slope = friction.torque_and_slope(om)[1]
        motor[diag, 3 * n + diag] = self.Binv * (-f * (self.KD + ks) - self.D1 - slope)
        return link, motor
