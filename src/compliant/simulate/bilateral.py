"""The bilateral force-amplification loop of seed 000 in time (Fig. 2.3, app. 2.9.1).

Continuous part: the elastic-joint robot with its joint controller
(:mod:`compliant.simulate.elastic_joint`), the operator's hand at the link-4 handle
(:class:`~compliant.simulate.operator.Operator`) or prescribed port forces, a surface below
the end-effector sensor (a unilateral penalty contact along the world z axis, frictionless)
and first-order low-pass filters on the two force sensors.

Sampled part, every T = 1 ms (:class:`AdmittanceLoop`), exactly as
:class:`~compliant.twoport.OuterLoop` describes the robot's loop: the filtered sensor forces are
sampled; the regulators, Tustin-discretized, give the desired wrist-centre velocity
v_d = G_o F_o + G_e (−F_e) per translation axis (rotations held); the redundancy resolution
q̇_d = J_w⁺(q) v_d with the pseudo-inverse of the wrist-centre Jacobian at the measured q
(§2.3); after ``delay_samples`` samples of computation delay, q̇_d is integrated by forward
Euler and held; the joint controller receives θ_d = q_d + K⁻¹ g(q_d) and g(q_d) (eq. 2.42).

Sign conventions (docs/sources.md, eq. 2.6): F_o is the force the operator applies to the
robot, F_e the force the robot applies to the environment, so the environment's force on the
robot is −F_e and τ_ext = J_oᵀ F_o − J_eᵀ F_e (eq. 2.39).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from compliant.controllers import Admittance, Regulator, as_regulator
from compliant.errors import InputTypeError, ParameterError, SimulationError
from compliant.robots.elastic_joint import ElasticJointRobot
from compliant.simulate import bilateral_kernel
from compliant.simulate.contacts import ContactLaw, contact_force
from compliant.simulate.discrete import DelayLine, DiscreteSystem
from compliant.simulate.elastic_joint import ElasticJointDynamics, JointOptions
from compliant.simulate.integrator import (
    EventRecord,
    IntegratorSettings,
    Trajectory,
    integrate,
)
from compliant.simulate.operator import Operator
from compliant.simulate.results import time_series
from compliant.simulate.signals import Profile

__all__ = [
    "AdmittanceLoop",
    "BilateralRun",
    "PrescribedForces",
    "SafetyLimits",
    "Surface",
    "simulate_bilateral",
]

_AXES = ("x", "y", "z")


def _positive_or_none(name: str, value: float | None, unit: str) -> float | None:
    if value is None:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (np.isfinite(value) and value > 0)
    ):
        raise ParameterError(f"{name} must be positive ({unit}) or None, got {value!r}")
    return float(value)


@dataclass(frozen=True, kw_only=True)
class AdmittanceLoop:
    """The sampled outer loop: regulators, sensor filters, redundancy resolution.

    Parameters
    ----------
    regulator_o : Regulator
        G_o of the bilateral (z) axis, operator force (N) to velocity (m/s).
    regulator_e : Regulator
        G_e of the z axis, applied to −F_e.
    lateral : Regulator
        Operator regulator of the x and y axes ("unilateral motions in the other Cartesian
        directions", §2.6.2); those axes have no environment regulator (the surface is
        frictionless, F_e has no x, y part).
    sample_time : float
        T (s), > 0; 1 ms (the FRI rate) by default.
    delay_samples : int
        Computation delay in samples, ≥ 0.
    force_filter_bandwidth : float or None
        Bandwidth of the first-order sensor filters (rad/s), > 0; ``None`` samples the raw
        forces.

    Raises
    ------
    InputTypeError
        If a regulator is not a :class:`~compliant.controllers.Regulator` or python-control
        system.
    ParameterError
        If a number is out of range or a regulator holds a parameter grid.
    """

    regulator_o: Regulator
    regulator_e: Regulator
    lateral: Regulator = field(default_factory=lambda: Admittance(gain=0.005, time_constant=0.02))
    sample_time: float = 1e-3
    delay_samples: int = 1
    force_filter_bandwidth: float | None = 2.0 * np.pi * 100.0

    def __post_init__(self) -> None:
        for name in ("regulator_o", "regulator_e", "lateral"):
            reg = as_regulator(getattr(self, name), name)
            if reg.batch_shape != ():
                raise ParameterError(f"{name} holds a parameter grid {reg.batch_shape}")
            object.__setattr__(self, name, reg)
        if _positive_or_none("sample_time", self.sample_time, "s") is None:
            raise ParameterError("sample_time must be positive (s), got None")
        d = self.delay_samples
        if isinstance(d, bool) or not isinstance(d, int) or d < 0:
            raise ParameterError(f"delay_samples must be an integer >= 0, got {d!r}")
        object.__setattr__(
            self,
            "force_filter_bandwidth",
            _positive_or_none("force_filter_bandwidth", self.force_filter_bandwidth, "rad/s"),
        )

    @classmethod
    def amplification(
        cls, gain: float, time_constant: float, amplification: float = 5.0, **kwargs: object
    ) -> AdmittanceLoop:
        """The seed's admittance pair: G_o = β_o/c_v / (m_v/c_v s + 1), G_e = G_o / amplification.

        Parameters
        ----------
        gain : float
            β_o/c_v (m/(N·s)), ≥ 0.
        time_constant : float
            m_v/c_v (s), ≥ 0.
        amplification : float
            β_o/β_e, > 0 (5 in §2.6.2).
        **kwargs
            Other :class:`AdmittanceLoop` parameters.
        """
        if not (np.isfinite(amplification) and amplification > 0):
            raise ParameterError(f"amplification must be positive, got {amplification!r}")
        g_o = Admittance(gain=gain, time_constant=time_constant)
        return cls(regulator_o=g_o, regulator_e=g_o.scaled(1.0 / amplification), **kwargs)

    def regulators(self) -> DiscreteSystem:
        """Tustin discretization; inputs (F_o,x, F_o,y, F_o,z, −F_e,z), outputs v_d,x,y,z."""
        lateral = self.lateral.state_space()  # the same system on x and y
        systems = [lateral, lateral, self.regulator_o.state_space(), self.regulator_e.state_space()]
        bank = DiscreteSystem(systems, self.sample_time)
        S = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 1.0]])
        bank.C, bank.D = S @ bank.C, S @ bank.D
        return bank


@dataclass(frozen=True, kw_only=True)
class Surface:
    """A horizontal surface below the end-effector sensor (a unilateral contact along z).

    Parameters
    ----------
    law : ContactLaw
        Penalty law of the surface (the end-effector sensor's penetration below it).
    height : float
        World z of the surface (m).
    mass : float
        Mass m_e of the environment's body (kg), ≥ 0: a point mass that moves with the
        end-effector sensor, beyond it (the sensor measures F_e = m_e a_e − (surface push)),
        its weight carried by the environment. With the law's k_e and c_e the environment
        in contact is Z_e = m_e s + c_e + k_e/s, the impedance of the seed's boxes
        (§2.4.1); before the first contact the mass rides with the tool. 0 by default (a
        massless surface).

    Raises
    ------
    InputTypeError
        If ``law`` is not a :class:`~compliant.simulate.contacts.ContactLaw`.
    """

    law: ContactLaw
    height: float
    mass: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.law, ContactLaw):
            raise InputTypeError(f"law must be a ContactLaw, got {type(self.law).__name__}")
        if not np.isfinite(self.height):
            raise ParameterError(f"height must be finite (m), got {self.height!r}")
        m = self.mass
        if isinstance(m, bool) or not isinstance(m, int | float) or not (np.isfinite(m) and m >= 0):
            raise ParameterError(f"mass must be non-negative and finite (kg), got {m!r}")


@dataclass(frozen=True, kw_only=True)
class PrescribedForces:
    """Port forces given as functions of time (massless sensors, no hand, no surface).

    Parameters
    ----------
    operator : Profile, optional
        F_o(t), the force on the handle in world axes (N), three channels.
    environment : Profile, optional
        F_e(t), the force the robot applies to the environment (N), three channels; the
        robot feels −F_e.
    """

    operator: Profile | None = None
    environment: Profile | None = None

    def __post_init__(self) -> None:
        for name in ("operator", "environment"):
            p = getattr(self, name)
            if p is not None and (not isinstance(p, Profile) or p.values.shape[1:] != (3,)):
                raise InputTypeError(f"{name} must be a three-channel Profile (N) or None")


@dataclass(frozen=True, kw_only=True)
class SafetyLimits:
    """Bounds beyond which a run is stopped and reported as divergent.

    Parameters
    ----------
    force : float
        Largest |F_o| or |F_e| (N), > 0.
    travel : float
        Largest distance of the end-effector sensor from its start (m), > 0.
    """

    force: float = 2000.0
    travel: float = 0.3

    def __post_init__(self) -> None:
        for name in ("force", "travel"):
            if _positive_or_none(name, getattr(self, name), "N or m") is None:
                raise ParameterError(f"{name} must be positive, got None")


class _BilateralPlant:
    """Robot, ports, sensors and the sampled admittance loop as a HybridSystem."""

    def __init__(
        self,
        robot: ElasticJointRobot,
        q0: NDArray,
        loop: AdmittanceLoop,
        joint: JointOptions,
        operator: Operator | None,
        surface: Surface | None,
        prescribed: PrescribedForces | None,
        safety: SafetyLimits,
    ) -> None:
        self.dyn = ElasticJointDynamics(
            robot,
            joint,
            operator.mass if operator else 0.0,
            surface.mass if surface is not None else 0.0,
        )
        self.n = robot.n
        self.loop, self.operator, self.surface = loop, operator, surface
        self.prescribed = prescribed or PrescribedForces()
        self.safety = safety
        self.n_contacts = 1 if surface is not None else 0
        self.filtered = loop.force_filter_bandwidth is not None
        self.wf = loop.force_filter_bandwidth or 0.0
        self.n_states = 4 * self.n + (6 if self.filtered else 0)
        self.dyn.kinematics(q0)
        self.handle0 = self.dyn.frame_position("operator").copy()
        self.tool0 = self.dyn.frame_position("end_effector").copy()
        self.weight = self.dyn.hand_weight()
        self.environment_weight = self.dyn.environment_weight()
        self.regulators = loop.regulators()
        self.delay = DelayLine(loop.delay_samples, self.n)
        self.q_d = q0.copy()
        self.pending = np.zeros(self.n)

    # -- ports ----------------------------------------------------------------------------
    def ports(self, t: float, q: NDArray, v: NDArray, active: NDArray) -> dict[str, NDArray]:
        """Frame Jacobians, velocities and the port forces at (t, q, v) with ``active``."""
        dyn = self.dyn
        dyn.kinematics(q)
        Jo = dyn.frame_jacobian("operator")[:3]
        Je = dyn.frame_jacobian("end_effector")[:3]
        vo, ve = Jo @ v, Je @ v
        out = {"Jo": Jo, "Je": Je, "vo": vo, "ve": ve}
        if self.operator is not None:
            op = self.operator
            hand = (
                op.force(t)
                - op.damping * vo
                - op.stiffness * (dyn.frame_position("operator") - self.handle0)
            )
        elif self.prescribed.operator is not None:
            hand = self.prescribed.operator(t)
        else:
            hand = np.zeros(3)
        contact = np.zeros(3)  # the environment's force on the robot, −F_e
        out["dF"] = (0.0, 0.0)
        if self.surface is not None:
            delta = float(self.surface.height - dyn.frame_position("end_effector")[2])
            rate = float(-ve[2])
            if active[0]:
                F, dk, dc = self.surface.law.force(delta, rate)
                contact[2], out["dF"] = F, (dk, dc)
            out["delta"] = np.array([delta, rate])
        elif self.prescribed.environment is not None:
            contact = -self.prescribed.environment(t)
        out["hand"], out["contact"] = hand, contact
        return out

    def _split(self, x: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        n = self.n
        return x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n]

    def _measured(
        self, ports: dict[str, NDArray], ddq: NDArray, q: NDArray, v: NDArray
    ) -> tuple[NDArray, NDArray]:
        """Sensor readings: F_o (the hand's push, inertia included) and F_e (N)."""
        F_o, F_e = ports["hand"], -ports["contact"]
        if self.operator is not None and self.dyn.hand_mass > 0:
            F_o = F_o - self.dyn.hand_mass * self.dyn.frame_acceleration("operator", q, v, ddq)
        if self.dyn.environment_mass > 0:
            a_e = self.dyn.frame_acceleration("end_effector", q, v, ddq)
            F_e = F_e + self.dyn.environment_mass * a_e
        return F_o, F_e

    # -- HybridSystem ---------------------------------------------------------------------
    def activations(self, t: float, x: NDArray, hold: NDArray) -> NDArray:
        if self.surface is None:
            return np.zeros(0)
        q, v = x[: self.n], x[self.n : 2 * self.n]
        self.dyn.kinematics(q)
        delta = float(self.surface.height - self.dyn.frame_position("end_effector")[2])
        rate = float(-(self.dyn.frame_jacobian("end_effector")[2] @ v))
        return np.array([self.surface.law.activation(delta, rate)])

    def derivative(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        q, v, th, om = self._split(x)
        n = self.n
        ports = self.ports(t, q, v, active)
        hand = ports["hand"] + (self.weight if self.operator is not None else 0.0)
        tau_ext = ports["Jo"].T @ hand + ports["Je"].T @ (
            ports["contact"] + self.environment_weight
        )
        ddq, ddth = self.dyn.accelerations(q, v, th, om, tau_ext, hold[:n], hold[n:])
        out = np.empty(self.n_states)
        out[:n], out[n : 2 * n], out[2 * n : 3 * n], out[3 * n : 4 * n] = v, ddq, om, ddth
        if self.filtered:
            F_o, F_e = self._measured(ports, ddq, q, v)
            out[4 * n : 4 * n + 3] = self.wf * (F_o - x[4 * n : 4 * n + 3])
            out[4 * n + 3 :] = self.wf * (F_e - x[4 * n + 3 :])
        return out

    def jacobian(self, t: float, x: NDArray, hold: NDArray, active: NDArray) -> NDArray:
        q, v, th, om = self._split(x)
        n = self.n
        ports = self.ports(t, q, v, active)
        Jo, Je = ports["Jo"], ports["Je"]
        hand = ports["hand"] + (self.weight if self.operator is not None else 0.0)
        tau_ext = Jo.T @ hand + Je.T @ (ports["contact"] + self.environment_weight)
        dtau_dq, dtau_dv = np.zeros((n, n)), np.zeros((n, n))
        dFo = np.zeros((3, 4 * n))  # ∂(hand force)/∂(q, v, θ, θ̇), Jacobians' own variation left out
        if self.operator is not None:
            op = self.operator
            dtau_dq -= op.stiffness * Jo.T @ Jo
            dtau_dv -= op.damping * Jo.T @ Jo
            dFo[:, :n], dFo[:, n : 2 * n] = -op.stiffness * Jo, -op.damping * Jo
        dk, dc = ports["dF"]
        dFe = np.zeros((3, 4 * n))  # ∂F_e/∂(q, v, θ, θ̇): F_e = −F_n e_z, F_n(δ = h − z, δ̇ = −ż)
        if dk or dc:
            dtau_dq -= dk * np.outer(Je[2], Je[2])
            dtau_dv -= dc * np.outer(Je[2], Je[2])
            dFe[2, :n], dFe[2, n : 2 * n] = dk * Je[2], dc * Je[2]
        link, motor = self.dyn.jacobian_blocks(
            q, v, th, om, tau_ext, dtau_dq, dtau_dv, hold[:n], hold[n:]
        )
        A = np.zeros((self.n_states, self.n_states))
        A[:n, n : 2 * n] = np.eye(n)
        A[n : 2 * n, : 4 * n] = link
        A[2 * n : 3 * n, 3 * n : 4 * n] = np.eye(n)
        A[3 * n : 4 * n, : 4 * n] = motor
        if self.filtered:
            if self.operator is not None and self.dyn.hand_mass > 0:
                dFo = dFo - self.dyn.hand_mass * (Jo @ link)
            if self.dyn.environment_mass > 0:
                dFe = dFe + self.dyn.environment_mass * (Je @ link)
            A[4 * n : 4 * n + 3, : 4 * n] = self.wf * dFo
            A[4 * n + 3 :, : 4 * n] = self.wf * dFe
            A[4 * n :, 4 * n :] = -self.wf * np.eye(6)
        return A

    def sample(self, k: int, t: float, x: NDArray) -> NDArray:
        q, v = x[: self.n], x[self.n : 2 * self.n]
        n = self.n
        if self.filtered:
            F_o, F_e = x[4 * n : 4 * n + 3], x[4 * n + 3 :]
        else:
            active = self.activations(t, x, np.zeros(2 * n)) > 0
            ports = self.ports(t, q, v, active)
            hand = ports["hand"] + (self.weight if self.operator is not None else 0.0)
            tau_ext = ports["Jo"].T @ hand + ports["Je"].T @ (
                ports["contact"] + self.environment_weight
            )
            theta_d, g_d = self.dyn.set_point(self.q_d)
            ddq, _ = self.dyn.accelerations(
                q, v, x[2 * n : 3 * n], x[3 * n :], tau_ext, theta_d, g_d
            )
            F_o, F_e = self._measured(ports, ddq, q, v)
        velocity = self.regulators.step(np.concatenate([F_o, [-F_e[2]]]))
        self.q_d = self.q_d + self.loop.sample_time * self.pending
        self.dyn.kinematics(q)
        Jw = self.dyn.frame_jacobian("wrist_center")
        twist = np.concatenate([velocity, np.zeros(3)])
        qdot_d = Jw.T @ np.linalg.solve(Jw @ Jw.T, twist)
        self.pending = self.delay.push(qdot_d)
        theta_d, g_d = self.dyn.set_point(self.q_d)
        return np.concatenate([theta_d, g_d])

    def stop_reason(self, t: float, x: NDArray) -> str:
        n = self.n
        if self.filtered:
            force = max(float(np.abs(x[4 * n :]).max()), 0.0)
        else:
            force = 0.0
        if force > self.safety.force:
            return f"sensor force {force:.0f} N above the safety limit {self.safety.force:g} N"
        self.dyn.kinematics(x[:n])
        travel = float(np.linalg.norm(self.dyn.frame_position("end_effector") - self.tool0))
        if travel > self.safety.travel:
            return f"tool {travel:.3f} m from its start, beyond {self.safety.travel:g} m"
        lo, hi = self.dyn.robot.joint_limits
        if np.any(x[:n] < lo) or np.any(x[:n] > hi):
            return "a joint left its limits"
        return ""


@dataclass(frozen=True, kw_only=True)
class BilateralRun:
    """A simulated run of the bilateral loop.

    Attributes
    ----------
    data : xarray.Dataset
        Time series: ``q``, ``theta``, ``q_d`` (rad, dim joint); ``operator_force``,
        ``environment_force`` (the sensors' F_o and F_e, filtered as the loop sees them if
        filters are used, N, dim axis); ``contact_force`` (the surface's push, N);
        ``operator_velocity``, ``environment_velocity`` (m/s, dim axis); ``tool_height`` (m).
    events : tuple of EventRecord
        Contact onsets and releases.
    stop_reason : str
        Why the run stopped early ("" if it ran its duration).
    cost : dict of str to int
        ``propagators`` and ``derivatives`` of the integrator.
    """

    data: xr.Dataset
    events: tuple[EventRecord, ...]
    stop_reason: str
    cost: dict[str, int]


def simulate_bilateral(
    robot: ElasticJointRobot,
    q0: ArrayLike,
    loop: AdmittanceLoop,
    *,
    duration: float,
    operator: Operator | None = None,
    surface: Surface | None = None,
    prescribed: PrescribedForces | None = None,
    joint: JointOptions | None = None,
    safety: SafetyLimits | None = None,
    substeps: int = 4,
    relinearize_every: int = 0,
) -> BilateralRun:
    """Simulate the robot at rest at ``q0`` under the bilateral admittance loop.

    Parameters
    ----------
    robot : ElasticJointRobot
    q0 : array_like, shape (n,)
        Initial link configuration (rad), within the limits; the motors start at the
        equilibrium θ = q0 + K⁻¹ g(q0), q_d = q0.
    loop : AdmittanceLoop
    duration : float
        Simulated time (s), > 0.
    operator : Operator, optional
        The hand on the handle (its posture p₀ is the handle's initial position).
    surface : Surface, optional
        The environment below the tool.
    prescribed : PrescribedForces, optional
        Port forces as functions of time, for the ports without an operator or surface.
    joint : JointOptions, optional
        Gravity, control law, friction, torque limits; the defaults of
        :class:`~compliant.simulate.elastic_joint.JointOptions`.
    safety : SafetyLimits, optional
        Early-stop bounds; :class:`SafetyLimits` defaults.
    substeps : int
        Integration steps per loop sample, ≥ 1.
    relinearize_every : int
        Steps between Jacobian updates; 0 for once per sample.

    Returns
    -------
    BilateralRun

    Raises
    ------
    InputTypeError
        If an argument is of the wrong kind, or a prescribed force duplicates a port that
        has an operator or a surface.
    ConfigurationError
        If ``q0`` is outside the joint limits or malformed.
    """
    qa = robot.check_configuration(q0)
    if not isinstance(loop, AdmittanceLoop):
        raise InputTypeError(f"loop must be an AdmittanceLoop, got {type(loop).__name__}")
    if operator is not None and not isinstance(operator, Operator):
        raise InputTypeError(f"operator must be an Operator, got {type(operator).__name__}")
    if surface is not None and not isinstance(surface, Surface):
        raise InputTypeError(f"surface must be a Surface, got {type(surface).__name__}")
    if prescribed is not None:
        if not isinstance(prescribed, PrescribedForces):
            raise InputTypeError("prescribed must be PrescribedForces")
        if (prescribed.operator is not None and operator is not None) or (
            prescribed.environment is not None and surface is not None
        ):
            raise InputTypeError("a port has both a prescribed force and an operator or surface")
    plant = _BilateralPlant(
        robot,
        qa,
        loop,
        joint or JointOptions(),
        operator,
        surface,
        prescribed,
        safety or SafetyLimits(),
    )
    n = robot.n
    x0 = np.zeros(plant.n_states)
    x0[:n], x0[2 * n : 3 * n] = qa, plant.dyn.equilibrium(qa)
    settings = IntegratorSettings(
        sample_time=loop.sample_time, substeps=substeps, relinearize_every=relinearize_every
    )
    if bilateral_kernel.supports(plant):
        return _compiled_run(plant, x0, duration, settings)
    traj = integrate(plant, x0, duration, settings)
    return _run_dataset(plant, traj, loop)


def _compiled_run(
    plant: _BilateralPlant, x0: NDArray, duration: float, settings: IntegratorSettings
) -> BilateralRun:
    """The run by :func:`compliant.simulate.bilateral_kernel.run` (the same method as
    :func:`~compliant.simulate.integrator.integrate`, compiled)."""
    if not (isinstance(duration, int | float) and np.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be positive (s), got {duration!r}")
    n = plant.n
    model = bilateral_kernel.kernel_model(plant, settings)
    n_samples = max(1, round(duration / settings.sample_time))
    out = bilateral_kernel.run(model, x0, n_samples)
    t, X, hold, _, ev_time, ev_onset, stop, stop_value, error, error_time = out[1:11]
    propagators, derivatives, vo, ve, tool, contact = out[11:]
    if error == 1:
        raise SimulationError(
            f"the state became non-finite at t = {error_time:.6g} s: the plant or its "
            "controller diverged beyond floating-point range"
        )
    if error == 2:
        raise SimulationError(
            f"contact 0 switched more than {settings.max_events_per_sample} times in the "
            f"sample starting at t = {error_time:.6g} s (chattering): add contact "
            "damping or shorten the step"
        )
    reason = {
        0: "",
        1: f"sensor force {stop_value:.0f} N above the safety limit {plant.safety.force:g} N",
        2: f"tool {stop_value:.3f} m from its start, beyond {plant.safety.travel:g} m",
        3: "a joint left its limits",
    }[int(stop)]
    n = plant.n
    events = tuple(
        EventRecord(float(te), 0, bool(on)) for te, on in zip(ev_time, ev_onset, strict=True)
    )
    return _dataset(
        plant,
        t,
        X,
        hold,
        (vo, ve, tool, contact, X[:, 4 * n : 4 * n + 3], X[:, 4 * n + 3 :]),
        events,
        reason,
        {"propagators": int(propagators), "derivatives": int(derivatives)},
    )


def _run_dataset(plant: _BilateralPlant, traj: Trajectory, loop: AdmittanceLoop) -> BilateralRun:
    """Post-process a trajectory into a :class:`BilateralRun` (one kinematics pass per sample)."""
    n = plant.n
    X, t = traj.state, traj.time
    vo, ve, tool, contact, Fo, Fe = [], [], [], [], [], []
    for k, x in enumerate(X):
        q, v = x[:n], x[n : 2 * n]
        active = traj.active[k]
        ports = plant.ports(float(t[k]), q, v, active)
        vo.append(ports["vo"])
        ve.append(ports["ve"])
        tool.append(plant.dyn.frame_position("end_effector")[2])
        if plant.surface is not None:
            d, r = ports["delta"]
            contact.append(float(contact_force(plant.surface.law, float(d), float(r))))
        else:
            contact.append(float(-ports["contact"][2]) if plant.prescribed.environment else 0.0)
        if plant.filtered:
            Fo.append(x[4 * n : 4 * n + 3])
            Fe.append(x[4 * n + 3 :])
        else:
            Fo.append(ports["hand"])
            Fe.append(-ports["contact"])
    return _dataset(
        plant,
        t,
        X,
        traj.hold,
        tuple(np.array(a) for a in (vo, ve, tool, contact, Fo, Fe)),
        traj.events,
        traj.stop_reason,
        {"propagators": traj.propagators, "derivatives": traj.derivatives},
    )


def _dataset(
    plant: _BilateralPlant,
    t: NDArray,
    X: NDArray,
    hold: NDArray,
    ports: tuple[NDArray, ...],
    events: tuple[EventRecord, ...],
    stop_reason: str,
    cost: dict[str, int],
) -> BilateralRun:
    """The :class:`BilateralRun` of sampled states, held values and port quantities
    (vo, ve, tool height, contact force, F_o, F_e)."""
    n, loop = plant.n, plant.loop
    vo, ve, tool, contact, Fo, Fe = ports
    theta_d = hold[:, :n]
    g_d = hold[:, n:]
    data = time_series(
        t,
        {
            "q": (("joint",), X[:, :n], "rad", "link positions"),
            "theta": (("joint",), X[:, 2 * n : 3 * n], "rad", "motor positions"),
            "q_d": (("joint",), theta_d - g_d / plant.dyn.K, "rad", "desired link positions"),
            "operator_force": (("axis",), Fo, "N", "operator force F_o (sensor)"),
            "environment_force": (("axis",), Fe, "N", "environment force F_e (sensor)"),
            "contact_force": ((), contact, "N", "surface push on the tool"),
            "operator_velocity": (("axis",), vo, "m/s", "handle velocity V_o"),
            "environment_velocity": (("axis",), ve, "m/s", "tool velocity V_e"),
            "tool_height": ((), tool, "m", "z of the end-effector sensor"),
        },
        coords={"axis": list(_AXES), "joint": [f"joint {i + 1}" for i in range(n)]},
        attrs={
            "sample_time_s": loop.sample_time,
            "delay_samples": loop.delay_samples,
            "filtered_sensors": int(plant.filtered),
            "stop_reason": stop_reason,
        },
    )
    return BilateralRun(data=data, events=events, stop_reason=stop_reason, cost=cost)
