"""Elastic-joint robots: a pinocchio rigid-body model plus joint elasticity and control.

The link side follows M(q) q̈ + D₂(q, q̇) q̇ + g(q) = K (θ − q) + D₁ (θ̇ − q̇) + τ_ext and the
motor side B θ̈ + K (θ − q) + D₁ (θ̇ − q̇) = τ_m (seed 000, eqs. 2.37–2.38, Spong's model),
with the joint state-feedback controller
τ_m = −K_P (θ − θ_d) − K_D θ̇ − K_T τ − K_S τ̇, τ = K (θ − q) (eqs. 2.40–2.41) and gravity
compensation through the motor set point θ_d = q_d + K⁻¹ g(q_d) (eq. 2.42).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from compliant.errors import (
    ConfigurationError,
    FrameNotFoundError,
    ParameterError,
    SingularConfigurationWarning,
    UnstableModelError,
    URDFNotFoundError,
    URDFParseError,
)
from compliant.robots.joint_loop import unstable_joint_loops

__all__ = [
    "ElasticJointLinearization",
    "ElasticJointRobot",
    "InteractionFrames",
    "JointControllerGains",
]


_T = TypeVar("_T")

#: A port Jacobian whose smallest singular value is below this fraction of its largest marks
#: a singular configuration (the Cartesian ports lose a direction of motion).
SINGULARITY_RTOL = 1e-3


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Redirect the process's file descriptor 2 (C and C++ diagnostics) into a list.

    The list is filled when the block exits. Where fd 2 cannot be redirected, nothing is
    captured and the block runs unchanged.
    """
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, AttributeError, ValueError):
        yield lines
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            with contextlib.suppress(OSError, AttributeError, TypeError):
                ctypes.CDLL(None).fflush(None)
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines.extend(sink.read().decode("utf-8", errors="replace").splitlines())


def _parse_urdf(build: Callable[[], _T], text: str, origin: str) -> _T:
    """Check ``text`` as URDF XML, then run the pinocchio ``build`` with its stderr captured.

    Raises
    ------
    URDFParseError
        On malformed XML (line and column given), a root element other than ``<robot>``,
        or a document the URDF parser rejects (its diagnostics in the message).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        line, column = err.position
        raise URDFParseError(
            f"{origin} is not well-formed XML (line {line}, column {column + 1}): {err}; "
            "expected a URDF document"
        ) from None
    if root.tag != "robot":
        raise URDFParseError(f"{origin} has root element <{root.tag}>, expected <robot>")
    with _captured_stderr() as diagnostics:
        try:
            model = build()
        except (ValueError, RuntimeError) as err:
            failure: Exception | None = err
        else:
            failure = None
    if failure is not None:
        messages = [
            line.removeprefix("Error:").strip()
            for line in diagnostics
            if line.strip() and not line.lstrip().startswith("at line")
        ]
        detail = "; ".join(messages) if messages else str(failure)
        raise URDFParseError(
            f"{origin} is not a valid URDF model: {detail}; expected every joint with a "
            "parent, a child and (revolute or prismatic) limits, and every link named once"
        ) from None
    return model


def _as_revolute(text: str, origin: str) -> tuple[str, list[str], dict[str, str]]:
    """The URDF with its continuous joints written as revolute ones (placeholder limits, set to
    ±∞ after parsing), their names, and the mimic joints (name → the joint it mimics)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return text, [], {}  # _parse_urdf reports it
    continuous, mimic = [], {}
    for joint in root.iter("joint"):
        name = joint.get("name", "")
        if joint.find("mimic") is not None:
            mimic[name] = joint.find("mimic").get("joint", "")
        if joint.get("type") == "continuous":
            continuous.append(name)
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit")
            limit.set("lower", "-3.14159")
            limit.set("upper", "3.14159")
            limit.set("effort", limit.get("effort", "0"))
            limit.set("velocity", limit.get("velocity", "0"))
    if not continuous:
        return text, [], mimic
    return ET.tostring(root, encoding="unicode"), continuous, mimic


def _locked(model: pin.Model, locked: dict[str, float], mimic: dict[str, str]) -> pin.Model:
    """``model`` with the ``locked`` joints fixed at their values (a reduced model)."""
    names = [model.names[i] for i in range(1, model.njoints)]
    free_mimic = [f"{j} (mimics {mimic[j]})" for j in mimic if j in names and j not in locked]
    if free_mimic:
        raise ParameterError(
            f"mimic joints are not part of the elastic-joint model: {', '.join(free_mimic)}; "
            "lock them (and the joints they mimic) at a value, e.g. a gripper's fingers"
        )
    if not locked:
        return model
    unknown = sorted(set(locked) - set(names))
    if unknown:
        raise ParameterError(
            f"locked joints {unknown} are not in the model; its joints are {names}"
        )
    q = pin.neutral(model)
    ids = []
    for joint, value in locked.items():
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise ParameterError(f"locked joint {joint!r} needs a finite value, got {value!r}")
        j = model.getJointId(joint)
        i = model.joints[j].idx_q
        lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
        if not lo <= value <= hi:
            raise ParameterError(
                f"locked joint {joint!r} = {value!r} lies outside its limits [{lo:.6g}, {hi:.6g}]"
            )
        q[i] = value
        ids.append(j)
    return pin.buildReducedModel(model, sorted(ids), q)


def joint_vector(
    name: str,
    value: ArrayLike,
    n: int,
    *,
    positive: bool,
    allow_zero: bool = False,
    joints: Sequence[str] | None = None,
) -> NDArray:
    """``value`` as a read-only length-``n`` vector (a scalar is repeated), checked.

    Raises :class:`ParameterError` naming ``name`` (and the ``joints`` when given) on a wrong
    length, non-finite entries or an entry that is not positive (non-negative with
    ``allow_zero``) when ``positive``.
    """
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        which = f": {', '.join(joints)}" if joints else ""
        raise ParameterError(
            f"{name} must have {n} entries, one per joint{which}; got shape {v.shape}"
        )
    if not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} has non-finite entries")
    if positive and (np.any(v < 0) if allow_zero else np.any(v <= 0)):
        bound = "non-negative" if allow_zero else "positive"
        raise ParameterError(f"{name} must be {bound}, got {v}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, kw_only=True)
class JointControllerGains:
    """Diagonal gains of the joint state-feedback controller (seed 000, eq. 2.40).

    Parameters
    ----------
    KP : array_like, shape (n,)
        Motor-position gain (N·m/rad), positive.
    KD : array_like, shape (n,)
        Motor-velocity gain (N·m·s/rad), non-negative.
    KT : array_like, shape (n,)
        Joint-torque gain (dimensionless), non-negative.
    KS : array_like, shape (n,)
        Joint-torque-rate gain (s), non-negative.
    """

    KP: NDArray
    KD: NDArray
    KT: NDArray
    KS: NDArray

    def validated(self, n: int, joints: Sequence[str] | None = None) -> JointControllerGains:
        """These gains as length-``n`` arrays, checked (raises :class:`ParameterError`, naming
        the ``joints`` on a wrong length)."""
        return JointControllerGains(
            KP=joint_vector("KP", self.KP, n, positive=True, joints=joints),
            KD=joint_vector("KD", self.KD, n, positive=True, allow_zero=True, joints=joints),
            KT=joint_vector("KT", self.KT, n, positive=True, allow_zero=True, joints=joints),
            KS=joint_vector("KS", self.KS, n, positive=True, allow_zero=True, joints=joints),
        )


@dataclass(frozen=True, kw_only=True)
class InteractionFrames:
    """Names of the model frames where the ports are (seed 000, §2.3, Fig. 2.6).

    Parameters
    ----------
    operator : str
        Frame of the operator's force/torque sensor (on link 4 for the KUKA LWR).
    end_effector : str
        Frame of the environment's force/torque sensor at the end effector.
    wrist_center : str
        Frame at the spherical-wrist centre, attached to the last link; its Jacobian's
        pseudo-inverse resolves the redundancy.
    """

    operator: str
    end_effector: str
    wrist_center: str


@dataclass(frozen=True, kw_only=True)
class ElasticJointLinearization:
    """Zero-velocity linearization of an elastic-joint robot at q (seed 000, eqs. 2.44–2.46).

    All matrices are n x n (joint space) except the Jacobians, 6 x n with the linear
    velocity first, expressed in the world frame at the frame's origin.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Configuration (rad).
    M : ndarray
        Link inertia M(q) (kg·m²).
    D1, D2 : ndarray
        Joint damping (N·m·s/rad) and the Coriolis matrix, zero at rest.
    K, B : ndarray
        Joint stiffness (N·m/rad) and rotor inertia (kg·m²), diagonal.
    KP, KD, KT, KS : ndarray
        Joint-controller gains, diagonal (eq. 2.40).
    gravity_stiffness : ndarray
        ∂g/∂q at q (N·m/rad); the seed's linearization omits it (gravity compensated).
    J_operator, J_end_effector, J_wrist_center : ndarray, shape (6, n)
        Frame Jacobians of the three ports.
    """

    q: NDArray
    M: NDArray
    D1: NDArray
    D2: NDArray
    K: NDArray
    B: NDArray
    KP: NDArray
    KD: NDArray
    KT: NDArray
    KS: NDArray
    gravity_stiffness: NDArray
    J_operator: NDArray
    J_end_effector: NDArray
    J_wrist_center: NDArray

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.M.shape[0]


@dataclass(frozen=True, kw_only=True, eq=False)
class ElasticJointRobot:
    """Serial robot with elastic joints and a KUKA-style joint controller (seed 000, app. 2.9.1).

    Parameters
    ----------
    model : pinocchio.Model
        Rigid-body model with n revolute joints (nq = nv = n).
    stiffness : array_like, shape (n,)
        Joint stiffness K (N·m/rad), positive.
    damping : array_like, shape (n,)
        Joint damping D₁ (N·m·s/rad), non-negative.
    rotor_inertia : array_like, shape (n,)
        Motor inertia B reflected to the link side (kg·m²), positive.
    gains : JointControllerGains
        Joint state-feedback gains (eq. 2.40).
    frames : InteractionFrames
        Frames of the operator port, the environment port and the wrist centre.
    name : str
        Label for reports.

    Raises
    ------
    ParameterError
        On a non-positive stiffness or rotor inertia, negative damping or gains, wrong lengths.
    FrameNotFoundError
        If a named frame is not in the model.
    """

    model: pin.Model
    stiffness: NDArray
    damping: NDArray
    rotor_inertia: NDArray
    gains: JointControllerGains
    frames: InteractionFrames
    name: str = ""

    def __post_init__(self) -> None:
        n = self.model.nv
        names = self.joint_names
        odd = [
            f"{names[i - 1]} (nq = {self.model.joints[i].nq}, nv = {self.model.joints[i].nv})"
            for i in range(1, self.model.njoints)
            if self.model.joints[i].nq != self.model.joints[i].nv
        ]
        if odd:
            raise ParameterError(
                f"joints with more coordinates than velocities: {', '.join(odd)}; only "
                "revolute, continuous (read as revolute by from_urdf) and prismatic joints"
            )
        for name, allow_zero in (("stiffness", False), ("damping", True), ("rotor_inertia", False)):
            value = joint_vector(
                name, getattr(self, name), n, positive=True, allow_zero=allow_zero, joints=names
            )
            object.__setattr__(self, name, value)
        object.__setattr__(self, "gains", self.gains.validated(n, names))
        for port in ("operator", "end_effector", "wrist_center"):
            frame = getattr(self.frames, port)
            if not self.model.existFrame(frame):
                known = [f.name for f in self.model.frames]
                raise FrameNotFoundError(
                    f"{port} frame {frame!r} is not in the model; frames are {known}"
                )
            if self.model.frames[self.model.getFrameId(frame)].parentJoint == 0:
                raise ParameterError(
                    f"{port} frame {frame!r} is fixed to the base: no joint moves it, so a "
                    "force there does not act on the robot; name a frame on the moving links"
                )

    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        *,
        stiffness: ArrayLike,
        damping: ArrayLike,
        rotor_inertia: ArrayLike,
        gains: JointControllerGains,
        frames: InteractionFrames,
        name: str = "",
        locked: Mapping[str, float] | None = None,
    ) -> ElasticJointRobot:
        """Build the rigid-body part from a URDF file path or URDF XML text, as published.

        A ``continuous`` joint (an unbounded revolute joint, which pinocchio represents by
        cos q and sin q: nq = 2, nv = 1) is read as a revolute joint with limits ±∞. The
        ``locked`` joints (a gripper's fingers, an unused axis) are fixed at their values and
        removed (``pinocchio.buildReducedModel``), so the per-joint vectors have one entry per
        remaining joint. A ``mimic`` joint that is not locked is refused by name: its
        coupling to the joint it mimics is not part of the elastic-joint model.

        Parameters
        ----------
        urdf : str or Path
            Path of a URDF file, or the URDF document itself (a string starting with "<").
        stiffness, damping, rotor_inertia, gains, frames, name
            As for the class, one entry per joint that is not locked.
        locked : mapping of str to float, optional
            Joint name → its fixed value (rad or m), inside the joint's limits.

        Raises
        ------
        URDFNotFoundError
            If ``urdf`` is neither XML text nor the path of an existing file (also a
            :class:`FileNotFoundError`).
        URDFParseError
            If the document is not well-formed XML or not a valid URDF model. The URDF
            parser's own diagnostics (written by its C++ code to the process's standard
            error) are captured and put into the message instead.
        ParameterError
            If a locked joint is not in the model, its value is outside its limits or not a
            number, or a mimic joint is not locked.
        """
        text = str(urdf)
        if text.lstrip().startswith("<"):
            origin = "the URDF text"
        else:
            path = Path(text)
            if not path.is_file():
                raise URDFNotFoundError(
                    f"URDF file not found: {text!r} (resolved to {str(path.resolve())!r}); "
                    "expected the path of an existing URDF file or URDF XML text "
                    "starting with '<'"
                )
            origin = f"URDF file {text!r}"
            text = path.read_text(encoding="utf-8", errors="replace")
        document, continuous, mimic = _as_revolute(text, origin)
        model = _parse_urdf(lambda: pin.buildModelFromXML(document), text, origin)
        for joint in continuous:
            i = model.joints[model.getJointId(joint)].idx_q
            model.lowerPositionLimit[i] = -np.inf
            model.upperPositionLimit[i] = np.inf
        model = _locked(model, dict(locked or {}), mimic)
        return cls(
            model=model,
            stiffness=stiffness,
            damping=damping,
            rotor_inertia=rotor_inertia,
            gains=gains,
            frames=frames,
            name=name,
        )

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """The joints' names in the model's order (that of every per-joint vector)."""
        return [self.model.names[i] for i in range(1, self.model.njoints)]

    @property
    def data(self) -> pin.Data:
        """The pinocchio ``Data`` of the model, created once and reused by every query.

        Each query recomputes what it reads from the configuration it is given, so no result
        depends on an earlier query. It is not pickled (a copy of the robot builds its own).
        """
        data = self.__dict__.get("_pin_data")
        if data is None:
            data = self.model.createData()
            object.__setattr__(self, "_pin_data", data)
        return data

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_pin_data", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    @property
    def joint_limits(self) -> tuple[NDArray, NDArray]:
        """Lower and upper joint position limits (rad)."""
        return np.array(self.model.lowerPositionLimit), np.array(self.model.upperPositionLimit)

    def check_configuration(self, q: ArrayLike) -> NDArray:
        """Return ``q`` as a float array after checking size, finiteness and joint limits.

        Raises
        ------
        ConfigurationError
            If q has the wrong size, non-finite entries or lies outside the joint limits.
        """
        qa = np.asarray(q, dtype=float)
        if qa.shape != (self.n,):
            raise ConfigurationError(f"q must have shape ({self.n},), got {qa.shape}")
        if not np.all(np.isfinite(qa)):
            raise ConfigurationError("q has non-finite entries")
        lo, hi = self.joint_limits
        out = np.flatnonzero((qa < lo - 1e-12) | (qa > hi + 1e-12))
        if out.size:
            joints = ", ".join(
                f"joint {i + 1}: {qa[i]:.4f} not in [{lo[i]:.4f}, {hi[i]:.4f}]" for i in out
            )
            raise ConfigurationError(f"configuration outside the joint limits ({joints})")
        return qa

    def mass_matrix(self, q: ArrayLike) -> NDArray:
        """Link inertia matrix M(q) (kg·m²), symmetric, shape (n, n)."""
        qa = self.check_configuration(q)
        M = pin.crba(self.model, self.data, qa)
        return np.triu(M) + np.triu(M, 1).T

    def gravity(self, q: ArrayLike) -> NDArray:
        """Gravity torque g(q) (N·m), shape (n,)."""
        qa = self.check_configuration(q)
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, qa))

    def gravity_stiffness(self, q: ArrayLike) -> NDArray:
        """∂g/∂q at q (N·m/rad), shape (n, n)."""
        qa = self.check_configuration(q)
        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, qa))

    def frame_id(self, frame: str) -> int:
        """Index of ``frame`` in the model (raises :class:`FrameNotFoundError` if absent)."""
        if not self.model.existFrame(frame):
            raise FrameNotFoundError(f"frame {frame!r} is not in the model")
        return self.model.getFrameId(frame)

    def frame_jacobian(self, q: ArrayLike, frame: str) -> NDArray:
        """Geometric Jacobian of ``frame``, [v; ω] = J q̇ in world axes at its origin, (6, n)."""
        qa = self.check_configuration(q)
        fid = self.frame_id(frame)
        data = self.data
        return np.array(
            pin.computeFrameJacobian(self.model, data, qa, fid, pin.LOCAL_WORLD_ALIGNED)
        )

    def frame_position(self, q: ArrayLike, frame: str) -> NDArray:
        """Position of ``frame``'s origin in the world (m), shape (3,), at configuration ``q``."""
        qa = self.check_configuration(q)
        data = self.data
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self.model, data, qa)
        return np.array(data.oMf[fid].translation)

    def joint_positions(self, q: ArrayLike) -> NDArray:
        """World positions of the base and every joint origin (m) at ``q``, shape (n + 1, 3)."""
        qa = self.check_configuration(q)
        data = self.data
        pin.forwardKinematics(self.model, data, qa)
        return np.array([data.oMi[i].translation for i in range(self.model.njoints)])

    def cartesian_compliance(
        self, q: ArrayLike, frame: str | None = None, joint_stiffness: ArrayLike | None = None
    ) -> NDArray:
        """Cartesian compliance J K_θ⁻¹ Jᵀ (seed 000, eq. 2.36), shape (6, 6).

        Parameters
        ----------
        q : array_like, shape (n,)
            Configuration (rad).
        frame : str, optional
            Frame of J; the end-effector port by default.
        joint_stiffness : array_like, shape (n,), optional
            Diagonal of K_θ (N·m/rad); the identity by default, as the seed's K_θ
            (printed with six entries for seven joints).
        """
        J = self.frame_jacobian(q, frame or self.frames.end_effector)
        k = (
            np.ones(self.n)
            if joint_stiffness is None
            else joint_vector("joint_stiffness", joint_stiffness, self.n, positive=True)
        )
        return (J / k) @ J.T

    def linearize(self, q: ArrayLike) -> ElasticJointLinearization:
        """Zero-velocity linearization at ``q`` (seed 000, eqs. 2.44–2.46).

        Parameters
        ----------
        q : array_like, shape (n,)
            Configuration within the joint limits (rad).

        Raises
        ------
        ConfigurationError
            If q is outside the joint limits or malformed.
        """
        qa = self.check_configuration(q)
        g = self.gains
        M = self.mass_matrix(qa)
        self._check_joint_loops(np.diag(M))
        jacobians = {
            port: self.frame_jacobian(qa, getattr(self.frames, port))
            for port in ("operator", "end_effector", "wrist_center")
        }
        for port in ("end_effector", "wrist_center"):
            self._warn_if_singular(jacobians[port], port, qa)
        return ElasticJointLinearization(
            q=qa,
            M=M,
            D1=np.diag(self.damping),
            D2=np.zeros((self.n, self.n)),
            K=np.diag(self.stiffness),
            B=np.diag(self.rotor_inertia),
            KP=np.diag(g.KP),
            KD=np.diag(g.KD),
            KT=np.diag(g.KT),
            KS=np.diag(g.KS),
            gravity_stiffness=self.gravity_stiffness(qa),
            J_operator=jacobians["operator"],
            J_end_effector=jacobians["end_effector"],
            J_wrist_center=jacobians["wrist_center"],
        )

    def _check_joint_loops(self, link_inertia: NDArray) -> None:
        """Refuse joint loops that are unstable on their own (a(s) of each joint)."""
        g = self.gains
        gains = np.stack([g.KP, g.KD, g.KT, g.KS], axis=-1)
        bad = unstable_joint_loops(
            link_inertia, self.rotor_inertia, self.stiffness, self.damping, gains
        )
        if bad:
            listed = "; ".join(
                f"joint {i + 1} ({self.model.names[i + 1]}): rightmost pole "
                f"{roots[np.argmax(roots.real)]:.4g}"
                for i, roots in bad
            )
            raise UnstableModelError(
                f"the joint controller leaves joint loops unstable on their own ({listed}); "
                "each joint's loop (link inertia M_ii(q), rotor inertia, spring, damper and "
                "the gains K_P, K_D, K_T, K_S, seed 000 eqs. 2.37–2.41) must be asymptotically "
                "stable: raise K_D or K_S, or design the gains with design_joint_gains"
            )

    def _warn_if_singular(self, J: NDArray, port: str, q: NDArray) -> None:
        """Warn when the Jacobian of ``port`` loses a direction at ``q``."""
        sigma = np.linalg.svd(J, compute_uv=False)
        ratio = sigma[-1] / sigma[0] if sigma[0] > 0 else 0.0
        if ratio < SINGULARITY_RTOL:
            frame = getattr(self.frames, port)
            warnings.warn(
                SingularConfigurationWarning(
                    f"the configuration q = {np.round(q, 4).tolist()} is singular for the "
                    f"{port.replace('_', '-')} frame {frame!r}: its Jacobian's smallest "
                    f"singular value is {ratio:.2g} of its largest (below {SINGULARITY_RTOL:g}), "
                    "so the two-port's response along that direction is unreliable"
                ),
                stacklevel=3,
            )
