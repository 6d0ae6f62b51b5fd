"""The specification of an optimization study (seed 000, §2.5.2, §2.6, app. 2.9.2).

A :class:`StudySpec` says which robot, which configurations, which Cartesian axes and which
regulator structures with which parameter grids are evaluated, against which operator and
environment boxes, and how the costs (eqs. 2.23–2.25) are normalized and weighted into the
global cost (eqs. 2.26–2.31). It is read from a TOML file with :meth:`StudySpec.from_toml`
(``docs/study.md`` describes the format) or built in Python. Every field is validated when the
object is built; a bad field raises :class:`~compliant.errors.StudySpecError` naming it (and,
for a file, its line).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.controllers import PI, Admittance, LeadLag, Regulator
from compliant.errors import FrameNotFoundError, ParameterError, StudySpecError, URDFParseError
from compliant.robots import (
    KUKA_LWR4_POSES,
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
    design_joint_gains,
    kuka_lwr4,
    kuka_lwr4_trajectory,
    solve_ik_path,
    straight_line,
)
from compliant.uncertainty import UncertainImpedance

__all__ = [
    "CPU_SECONDS_PER_SET",
    "PARAMETER_SET_LIMIT",
    "STRUCTURE_TYPES",
    "TRANSLATIONAL_AXES",
    "ConfigurationsSpec",
    "CostSpec",
    "FrequencyGrid",
    "MarginSpec",
    "ParameterGrid",
    "PathSpec",
    "RefinementSpec",
    "RobotSpec",
    "StructureSpec",
    "StructureType",
    "StudySpec",
]

#: The Cartesian axes a study evaluates, each on its own (pseudo-decoupling, §2.4).
TRANSLATIONAL_AXES = ("x", "y", "z")
#: Default of :attr:`StudySpec.parameter_set_limit`.
PARAMETER_SET_LIMIT = 10_000_000
#: One core's time per parameter set (s), for the estimate of a refused study: the full study
#: (``studies/full.toml``, 1.56 M sets) took 5,146 s on two cores.
CPU_SECONDS_PER_SET = 6.6e-3
#: Names usable in file names (structures and configurations become parts of unit keys).
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


@dataclass(frozen=True)
class StructureType:
    """A regulator structure a study can optimize.

    Attributes
    ----------
    regulator : type
        The :class:`~compliant.controllers.Regulator` subclass.
    parameters : tuple of str
        Its parameters, in the order of the grids' dimensions.
    symbols : dict of str to str
        The seed's symbol of each parameter.
    units : dict of str to str
        SI unit of each parameter.
    equation : str
        Where the seed defines the structure.
    """

    regulator: type[Regulator]
    parameters: tuple[str, ...]
    symbols: dict[str, str]
    units: dict[str, str]
    equation: str


#: The structures of seed 000, §2.5.2: admittance (eq. 2.29), PI and lead/lag (eq. 2.32).
STRUCTURE_TYPES: dict[str, StructureType] = {
    "admittance": StructureType(
        regulator=Admittance,
        parameters=("gain", "time_constant"),
        symbols={"gain": "β_o/c_v", "time_constant": "m_v/c_v"},
        units={"gain": "m/(N·s)", "time_constant": "s"},
        equation="eq. 2.29, G = (β_o/c_v)/((m_v/c_v) s + 1)",
    ),
    "pi": StructureType(
        regulator=PI,
        parameters=("kp", "ki"),
        symbols={"kp": "k_p", "ki": "k_i"},
        units={"kp": "m/(N·s)", "ki": "m/(N·s²)"},
        equation="§2.5.2, G = k_p + k_i/s",
    ),
    "lead_lag": StructureType(
        regulator=LeadLag,
        parameters=("gain", "zero", "pole"),
        symbols={"gain": "K_u", "zero": "z", "pole": "p"},
        units={"gain": "m/(N·s)", "zero": "rad/s", "pole": "rad/s"},
        equation="eq. 2.32, G = K_u (s + z)/(s + p)",
    ),
}


# -- field checks ---------------------------------------------------------------------------


def _fail(field_name: str, message: str) -> StudySpecError:
    return StudySpecError(message, field=field_name)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def _real(
    name: str, value: object, *, positive: bool = False, nonnegative: bool = False, unit: str = ""
) -> float:
    """``value`` as a finite float (bools refused)."""
    unit_text = f" ({unit})" if unit else ""
    if not _is_number(value) or not math.isfinite(float(value)):
        raise _fail(name, f"must be a finite number{unit_text}, got {value!r}")
    x = float(value)
    if positive and x <= 0:
        raise _fail(name, f"must be > 0{unit_text}, got {value!r}")
    if nonnegative and x < 0:
        raise _fail(name, f"must be >= 0{unit_text}, got {value!r}")
    return x


def _integer(name: str, value: object, minimum: int) -> int:
    """``value`` as an int ≥ ``minimum`` (floats and bools refused)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise _fail(name, f"must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise _fail(name, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise _fail(name, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value


def _vector(name: str, value: object, size: int | None = None, unit: str = "") -> tuple[float, ...]:
    """``value`` as a tuple of finite floats, of length ``size`` if given."""
    if isinstance(value, str | bytes) or not hasattr(value, "__iter__"):
        raise _fail(name, f"must be an array of numbers, got {value!r}")
    items = list(value)  # type: ignore[call-overload]
    if size is not None and len(items) != size:
        raise _fail(name, f"must have {size} entries, got {len(items)}")
    if not items:
        raise _fail(name, "must not be empty")
    return tuple(_real(f"{name}[{i}]", v, unit=unit) for i, v in enumerate(items))


def _signed(name: str, value: object, positive: bool, unit: str) -> tuple[float, ...]:
    """A vector of finite floats, all > 0 (``positive``) or all ≥ 0."""
    v = _vector(name, value, unit=unit)
    bad = [i for i, x in enumerate(v) if (x <= 0 if positive else x < 0)]
    if bad:
        bound = "> 0" if positive else ">= 0"
        raise _fail(f"{name}[{bad[0]}]", f"must be {bound}, got {v[bad[0]]!r}")
    return v


def _name(field_name: str, value: object) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise _fail(
            field_name,
            "must be a name of letters, digits, '_' and '-' (not starting with '-'), "
            f"got {value!r}",
        )
    return value


def _set(obj: object, **values: object) -> None:
    for key, value in values.items():
        object.__setattr__(obj, key, value)


# -- grids ----------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class FrequencyGrid:
    """Log-spaced frequencies, ``points`` of them in [``min``, ``max``] (rad/s).

    Parameters
    ----------
    min, max : float
        Band ends (rad/s), 0 < min < max.
    points : int
        Number of frequencies, ≥ 2.

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range.
    """

    min: float
    max: float
    points: int

    def __post_init__(self) -> None:
        lo = _real("min", self.min, positive=True, unit="rad/s")
        hi = _real("max", self.max, positive=True, unit="rad/s")
        if hi <= lo:
            raise _fail("max", f"must be > min = {lo!r} (rad/s), got {hi!r}")
        _set(self, min=lo, max=hi, points=_integer("points", self.points, 2))

    def values(self) -> NDArray:
        """The frequencies (rad/s), shape (points,)."""
        return np.logspace(np.log10(self.min), np.log10(self.max), self.points)

    def to_dict(self) -> dict[str, Any]:
        """The grid as it is written in a study file."""
        return {"min": self.min, "max": self.max, "points": self.points}


@dataclass(frozen=True, kw_only=True)
class ParameterGrid:
    """The values of one regulator parameter: ``points`` of them from ``min`` to ``max``.

    Parameters
    ----------
    min, max : float
        Range ends, min ≤ max, in the parameter's unit (:data:`STRUCTURE_TYPES`); min > 0 on a
        log scale.
    points : int
        Number of values, ≥ 1; one value needs min = max (a fixed parameter).
    scale : {"log", "linear"}
        Spacing of the values.

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range.
    """

    min: float
    max: float
    points: int
    scale: Literal["log", "linear"] = "log"

    def __post_init__(self) -> None:
        scale = _choice("scale", self.scale, ("log", "linear"))
        lo = _real("min", self.min)
        hi = _real("max", self.max)
        points = _integer("points", self.points, 1)
        if hi < lo:
            raise _fail("max", f"must be >= min = {lo!r}, got {hi!r}")
        if scale == "log" and lo <= 0:
            raise _fail("min", f"must be > 0 on a log scale, got {lo!r} (use scale = 'linear')")
        if points == 1 and hi != lo:
            raise _fail("points", f"one value needs min = max, got min = {lo!r}, max = {hi!r}")
        if points > 1 and hi == lo:
            raise _fail("points", f"min = max = {lo!r} holds one value, got points = {points}")
        _set(self, min=lo, max=hi, points=points, scale=scale)

    def forward(self, x: ArrayLike) -> NDArray:
        """Values in the grid's scale: log₁₀ on a log grid, as they are on a linear one.

        Parameters
        ----------
        x : array_like
            Parameter values, in the parameter's unit.
        """
        return np.log10(x) if self.scale == "log" else np.asarray(x, dtype=float)

    def _inverse(self, u: NDArray) -> NDArray:
        return 10.0**u if self.scale == "log" else u

    def values(self) -> NDArray:
        """The parameter values, shape (points,), increasing."""
        if self.points == 1:
            return np.array([self.min])
        u = np.linspace(self.forward(self.min), self.forward(self.max), self.points)
        out = self._inverse(u)
        out[0], out[-1] = self.min, self.max
        return out

    def zoomed(self, center: float, factor: float) -> NDArray:
        """Values of a window ``factor`` times narrower, about ``center`` (app. 2.9.2).

        The window's width, in the grid's scale (log₁₀ or linear), is the full range's divided
        by ``factor``; it is centred on ``center`` and shifted to lie inside [min, max].

        Parameters
        ----------
        center : float
            Centre of the window, in [min, max] (the parameter's unit).
        factor : float
            Zoom factor ≥ 1 (dimensionless).

        Returns
        -------
        ndarray, shape (points,)
        """
        if self.points == 1:
            return self.values()
        lo, hi = float(self.forward(self.min)), float(self.forward(self.max))
        half = 0.5 * (hi - lo) / factor
        c = float(np.clip(self.forward(center), lo + half, hi - half))
        out = self._inverse(np.linspace(c - half, c + half, self.points))
        return np.clip(out, self.min, self.max)

    def to_dict(self) -> dict[str, Any]:
        """The grid as it is written in a study file."""
        return {"min": self.min, "max": self.max, "points": self.points, "scale": self.scale}


@dataclass(frozen=True, kw_only=True)
class StructureSpec:
    """One regulator structure and its parameter grid (seed 000, §2.5.2).

    Parameters
    ----------
    type : {"admittance", "pi", "lead_lag"}
        The structure (:data:`STRUCTURE_TYPES`).
    grids : mapping of str to ParameterGrid
        One grid per parameter of the structure: admittance ``gain`` (β_o/c_v, m/(N·s)) and
        ``time_constant`` (m_v/c_v, s); PI ``kp`` (m/(N·s)) and ``ki`` (m/(N·s²)); lead/lag
        ``gain`` (K_u, m/(N·s)), ``zero`` and ``pole`` (rad/s). The full grid is their
        Cartesian product.
    name : str, optional
        Label of the structure in the results (letters, digits, ``_``, ``-``); the
        type by default.

    Raises
    ------
    StudySpecError
        On an unknown type, a missing or unknown parameter, or values the regulator does not
        admit (negative values; PI with kp = ki = 0 in the grid).
    """

    type: str
    grids: Mapping[str, ParameterGrid]
    name: str = ""

    def __post_init__(self) -> None:
        kind = _choice("type", self.type, tuple(STRUCTURE_TYPES))
        wanted = STRUCTURE_TYPES[kind].parameters
        if not isinstance(self.grids, Mapping):
            raise _fail("grids", f"must map parameter names to ParameterGrid, got {self.grids!r}")
        for key in self.grids:
            if key not in wanted:
                raise _fail(str(key), f"is not a parameter of {kind}; expected {', '.join(wanted)}")
        for key in wanted:
            if key not in self.grids:
                raise _fail(key, f"is required: the {kind} grid needs {', '.join(wanted)}")
            if not isinstance(self.grids[key], ParameterGrid):
                raise _fail(key, f"must be a ParameterGrid, got {self.grids[key]!r}")
            if self.grids[key].min < 0:
                raise _fail(f"{key}.min", f"must be >= 0 for {kind}, got {self.grids[key].min!r}")
        if kind == "pi" and self.grids["kp"].min == 0 and self.grids["ki"].min == 0:
            raise _fail("ki.min", "kp and ki both reach 0: the regulator would be zero there")
        _set(
            self,
            type=kind,
            grids={key: self.grids[key] for key in wanted},
            name=_name("name", self.name or kind),
        )

    @property
    def kind(self) -> StructureType:
        """The :class:`StructureType` of this structure."""
        return STRUCTURE_TYPES[self.type]

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape, one entry per parameter."""
        return tuple(g.points for g in self.grids.values())

    def regulator(self, values: Mapping[str, NDArray]) -> Regulator:
        """The operator regulator G_o holding the parameter sets ``values`` (β_o = 1).

        Parameters
        ----------
        values : mapping of str to ndarray
            Parameter name → values of equal shape (the parameter sets).
        """
        return self.kind.regulator(**{key: np.asarray(values[key]) for key in self.grids})

    def to_dict(self) -> dict[str, Any]:
        """The structure as it is written in a study file."""
        return {
            "type": self.type,
            "name": self.name,
            **{key: grid.to_dict() for key, grid in self.grids.items()},
        }


# -- robot and configurations ---------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class RobotSpec:
    """The robot: the KUKA LWR 4+ of seed 000, or any elastic-joint robot from a URDF.

    Parameters
    ----------
    model : {"kuka_lwr4", "urdf"}
        "kuka_lwr4": :func:`compliant.robots.kuka_lwr4` (joint data may be overridden).
        "urdf": ``urdf`` with all joint data and frames given.
    urdf : str, optional
        The URDF document (XML text); required for "urdf". A study file gives a path,
        relative to the file, and the document is read from it.
    stiffness, damping, rotor_inertia : tuple of float, optional
        Joint stiffness K (N·m/rad), damping D₁ (N·m·s/rad) and rotor inertia B (kg·m²), one
        entry per joint (eqs. 2.37–2.38); required for "urdf".
    gains : tuple of four tuples of float, optional
        Joint-controller gains (K_P in N·m/rad, K_D in N·m·s/rad, K_T dimensionless, K_S in s)
        of eq. 2.40. Without them a "urdf" robot's gains are designed at each configuration by
        the pole-placement rule, as ``compliant analyze`` designs them
        (:func:`~compliant.robots.design_joint_gains` with its passive fallback;
        :meth:`build_at`).
    frames : tuple of three str, optional
        Frames (operator sensor, end-effector sensor, wrist centre) of the ports (§2.3);
        required for "urdf".

    Raises
    ------
    StudySpecError
        If a field is missing for the model, given where it does not apply, or malformed.
    """

    model: Literal["kuka_lwr4", "urdf"] = "kuka_lwr4"
    urdf: str | None = None
    stiffness: tuple[float, ...] | None = None
    damping: tuple[float, ...] | None = None
    rotor_inertia: tuple[float, ...] | None = None
    gains: tuple[tuple[float, ...], ...] | None = None
    frames: tuple[str, str, str] | None = None

    GAIN_NAMES: ClassVar[tuple[str, ...]] = ("KP", "KD", "KT", "KS")
    FRAME_NAMES: ClassVar[tuple[str, ...]] = ("operator", "end_effector", "wrist_center")

    def __post_init__(self) -> None:
        model = _choice("model", self.model, ("kuka_lwr4", "urdf"))
        if model == "urdf":
            for name in ("urdf", "stiffness", "damping", "rotor_inertia", "frames"):
                if getattr(self, name) is None:
                    raise _fail(name, "is required for model = 'urdf'")
        elif self.urdf is not None or self.frames is not None:
            raise _fail(
                "urdf" if self.urdf is not None else "frames",
                "applies to model = 'urdf' only (the KUKA LWR 4+ has its own)",
            )
        if self.urdf is not None and not (isinstance(self.urdf, str) and self.urdf.strip()):
            raise _fail("urdf", "must be the URDF document (XML text)")
        for name, positive, unit in (
            ("stiffness", True, "N·m/rad"),
            ("damping", False, "N·m·s/rad"),
            ("rotor_inertia", True, "kg·m²"),
        ):
            if getattr(self, name) is not None:
                _set(self, **{name: _signed(name, getattr(self, name), positive, unit)})
        if self.gains is not None:
            if len(self.gains) != 4:
                raise _fail("gains", f"must hold {', '.join(self.GAIN_NAMES)}")
            _set(
                self,
                gains=tuple(
                    _signed(f"gains.{n}", g, n == "KP", "")
                    for n, g in zip(self.GAIN_NAMES, self.gains, strict=True)
                ),
            )
        if self.frames is not None:
            if len(self.frames) != 3 or not all(isinstance(f, str) and f for f in self.frames):
                raise _fail("frames", f"must name {', '.join(self.FRAME_NAMES)}")
            _set(self, frames=tuple(self.frames))
        _set(self, model=model)

    def build(self) -> ElasticJointRobot:
        """The robot (seed 000, app. 2.9.1).

        A "urdf" robot without ``gains`` carries unit gains here (K_P = K_D = 1, K_T = K_S =
        0): enough for its kinematics and compliance (eq. 2.36), not for its dynamics, which
        :meth:`build_at` gives.

        Raises
        ------
        ParameterError, URDFParseError, FrameNotFoundError
            As :class:`~compliant.robots.ElasticJointRobot` raises them.
        """
        if self.gains is not None:
            gains = JointControllerGains(**dict(zip(self.GAIN_NAMES, self.gains, strict=True)))
        elif self.model == "urdf":
            n = len(self.stiffness or ())
            gains = JointControllerGains(KP=np.ones(n), KD=np.ones(n), KT=0.0, KS=0.0)
        else:
            gains = None
        if self.model == "kuka_lwr4":
            return kuka_lwr4(
                stiffness=self.stiffness,
                damping=self.damping,
                rotor_inertia=self.rotor_inertia,
                gains=gains,
            )
        operator, end_effector, wrist_center = self.frames or ("", "", "")
        return ElasticJointRobot.from_urdf(
            self.urdf or "",
            stiffness=self.stiffness,
            damping=self.damping,
            rotor_inertia=self.rotor_inertia,
            gains=gains,
            frames=InteractionFrames(
                operator=operator, end_effector=end_effector, wrist_center=wrist_center
            ),
        )

    def build_at(self, q: ArrayLike) -> ElasticJointRobot:
        """The robot whose dynamics a configuration's units use: :meth:`build`, with the joint
        gains designed at ``q`` by the pole-placement rule when a "urdf" robot gives none.

        Parameters
        ----------
        q : array_like, shape (n,)
            The configuration (rad).
        """
        robot = self.build()
        if self.gains is not None or self.model != "urdf":
            return robot
        design = design_joint_gains(robot, q, negative_gains="passive")
        return dataclasses.replace(robot, gains=design.gains)

    def checked_build(self) -> ElasticJointRobot:
        """:meth:`build`, with the robot's errors reported as the field they come from.

        Raises
        ------
        StudySpecError
            If the URDF cannot be parsed, a frame is not in the model, or joint data do not
            fit the model (e.g. the wrong number of entries).
        """
        try:
            return self.build()
        except URDFParseError as err:
            raise _fail("urdf", str(err)) from None
        except FrameNotFoundError as err:
            raise _fail("frames", str(err)) from None
        except ParameterError as err:
            first = str(err).split(" ", 1)[0]
            fields = {n: f"gains.{n}" for n in self.GAIN_NAMES}
            fields.update({n: n for n in ("stiffness", "damping", "rotor_inertia")})
            raise _fail(fields.get(first, ""), str(err)) from None

    def to_dict(self) -> dict[str, Any]:
        """The robot as it is written in a study file (the URDF inline)."""
        out: dict[str, Any] = {"model": self.model}
        if self.urdf is not None:
            out["urdf"] = self.urdf
        for name in ("stiffness", "damping", "rotor_inertia"):
            if getattr(self, name) is not None:
                out[name] = list(getattr(self, name))
        if self.gains is not None:
            out["gains"] = {n: list(g) for n, g in zip(self.GAIN_NAMES, self.gains, strict=True)}
        if self.frames is not None:
            out["frames"] = dict(zip(self.FRAME_NAMES, self.frames, strict=True))
        return out


@dataclass(frozen=True, kw_only=True)
class PathSpec:
    """An end-effector straight-line path whose configurations are solved by inverse kinematics.

    :func:`~compliant.robots.solve_ik_path` with the wrist-centre pseudo-inverse (§2.3), like the
    20 configurations of Fig. 2.13.

    Parameters
    ----------
    start, end : tuple of float
        End points of the path of ``frame`` (m), three entries each.
    points : int
        Number of configurations, ≥ 2.
    initial_guess : str or tuple of float
        A named pose of the robot or a joint vector (rad) to start the inverse kinematics.
    rotation : tuple of tuples of float, optional
        Orientation of ``frame`` along the path (3×3 rotation matrix); free if omitted.
    frame : str, optional
        Task frame; the end-effector port by default.

    Raises
    ------
    StudySpecError
        If a field is malformed (a rotation that is not orthonormal with determinant 1).
    """

    start: tuple[float, ...]
    end: tuple[float, ...]
    points: int
    initial_guess: str | tuple[float, ...]
    rotation: tuple[tuple[float, ...], ...] | None = None
    frame: str | None = None

    def __post_init__(self) -> None:
        _set(
            self,
            start=_vector("start", self.start, 3, "m"),
            end=_vector("end", self.end, 3, "m"),
            points=_integer("points", self.points, 2),
        )
        if not isinstance(self.initial_guess, str):
            _set(self, initial_guess=_vector("initial_guess", self.initial_guess, unit="rad"))
        if self.rotation is not None:
            if len(self.rotation) != 3:
                raise _fail("rotation", "must be a 3x3 rotation matrix")
            R = np.array([_vector(f"rotation[{i}]", r, 3) for i, r in enumerate(self.rotation)])
            if not (np.allclose(R.T @ R, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0):
                raise _fail("rotation", "must be orthonormal with determinant +1")
            _set(self, rotation=tuple(tuple(float(x) for x in r) for r in R))
        if self.frame is not None and not (isinstance(self.frame, str) and self.frame):
            raise _fail("frame", f"must be a frame name, got {self.frame!r}")

    def to_dict(self) -> dict[str, Any]:
        """The path as it is written in a study file."""
        out: dict[str, Any] = {
            "start": list(self.start),
            "end": list(self.end),
            "points": self.points,
            "initial_guess": (
                self.initial_guess
                if isinstance(self.initial_guess, str)
                else list(self.initial_guess)
            ),
        }
        if self.rotation is not None:
            out["rotation"] = [list(r) for r in self.rotation]
        if self.frame is not None:
            out["frame"] = self.frame
        return out


@dataclass(frozen=True, kw_only=True)
class ConfigurationsSpec:
    """The robot configurations of a study (§2.6.1), in this order: named poses, joint
    vectors, the Fig. 2.13 path, an inverse-kinematics path.

    Parameters
    ----------
    poses : tuple of str
        Named poses of the KUKA LWR 4+ (:data:`compliant.robots.KUKA_LWR4_POSES`).
    joints : mapping of str to tuple of float
        Name → joint vector (rad).
    trajectory : str, optional
        "fig_2_13": the 20 configurations of Fig. 2.13
        (:func:`compliant.robots.kuka_lwr4_trajectory`), named ``fig_2_13/00`` … ``/19``.
    path : PathSpec, optional
        Configurations named ``path/00``, ``path/01``, ….

    Raises
    ------
    StudySpecError
        If no configuration is given, or a field is malformed.
    """

    poses: tuple[str, ...] = ()
    joints: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    trajectory: str | None = None
    path: PathSpec | None = None

    TRAJECTORIES: ClassVar[tuple[str, ...]] = ("fig_2_13",)

    def __post_init__(self) -> None:
        if isinstance(self.poses, str):
            raise _fail("poses", f"must be an array of pose names, got {self.poses!r}")
        poses = tuple(_name(f"poses[{i}]", p) for i, p in enumerate(self.poses))
        if len(set(poses)) != len(poses):
            raise _fail("poses", f"names a pose twice: {list(poses)}")
        joints = {
            _name(f"joints.{k}", k): _vector(f"joints.{k}", v, unit="rad")
            for k, v in dict(self.joints).items()
        }
        if self.trajectory is not None:
            _choice("trajectory", self.trajectory, self.TRAJECTORIES)
        if self.path is not None and not isinstance(self.path, PathSpec):
            raise _fail("path", f"must be a PathSpec, got {self.path!r}")
        if not (poses or joints or self.trajectory or self.path):
            raise _fail("", "need at least one of poses, joints, trajectory, path")
        clash = set(poses) & set(joints)
        if clash:
            raise _fail(f"joints.{sorted(clash)[0]}", "is also a named pose")
        _set(self, poses=poses, joints=joints)

    def check(self, robot: ElasticJointRobot, model: str) -> None:
        """Check the configurations against the robot, before any work.

        Parameters
        ----------
        robot : ElasticJointRobot
            The study's robot.
        model : str
            ``RobotSpec.model``: named poses and the Fig. 2.13 path exist for "kuka_lwr4".

        Raises
        ------
        StudySpecError
            On a pose or path the robot does not have, a joint vector of the wrong size or
            outside the joint limits, a frame not in the model.
        """
        kuka = model == "kuka_lwr4"
        for i, pose in enumerate(self.poses):
            if not kuka:
                raise _fail(f"poses[{i}]", "named poses exist for model = 'kuka_lwr4' only")
            if pose not in KUKA_LWR4_POSES:
                raise _fail(
                    f"poses[{i}]", f"unknown pose {pose!r}; known: {sorted(KUKA_LWR4_POSES)}"
                )
        if self.trajectory is not None and not kuka:
            raise _fail("trajectory", "the Fig. 2.13 path exists for model = 'kuka_lwr4' only")
        vectors = {f"joints.{k}": v for k, v in self.joints.items()}
        if self.path is not None:
            guess = self.path.initial_guess
            if isinstance(guess, str):
                if not kuka or guess not in KUKA_LWR4_POSES:
                    raise _fail(
                        "path.initial_guess", f"is not a named pose of the robot: {guess!r}"
                    )
            else:
                vectors["path.initial_guess"] = guess
            if self.path.frame is not None and not robot.model.existFrame(self.path.frame):
                raise _fail("path.frame", f"frame {self.path.frame!r} is not in the robot model")
        lo, hi = robot.joint_limits
        for name, q in vectors.items():
            if len(q) != robot.n:
                raise _fail(name, f"must have {robot.n} joint angles (rad), got {len(q)}")
            out = [i for i in range(robot.n) if not lo[i] <= q[i] <= hi[i]]
            if out:
                raise _fail(
                    name,
                    f"joint {out[0] + 1} = {q[out[0]]!r} rad is outside its limits "
                    f"[{lo[out[0]]:.6g}, {hi[out[0]]:.6g}]",
                )

    @property
    def count(self) -> int:
        """Number of configurations (known before they are resolved)."""
        trajectory = len(kuka_lwr4_trajectory()) if self.trajectory == "fig_2_13" else 0
        path = self.path.points if self.path is not None else 0
        return len(self.poses) + len(self.joints) + trajectory + path

    def resolve(self, robot: ElasticJointRobot) -> list[tuple[str, NDArray]]:
        """The configurations (name, q in rad), solving the inverse kinematics of ``path``.

        Parameters
        ----------
        robot : ElasticJointRobot
            The study's robot.

        Raises
        ------
        UnreachableTargetError
            If a point of ``path`` cannot be reached.
        """
        out = [(p, np.array(KUKA_LWR4_POSES[p])) for p in self.poses]
        out += [(k, np.array(v)) for k, v in self.joints.items()]
        if self.trajectory == "fig_2_13":
            out += [(f"fig_2_13/{i:02d}", q) for i, q in enumerate(kuka_lwr4_trajectory())]
        if self.path is not None:
            p = self.path
            guess = p.initial_guess
            q0 = KUKA_LWR4_POSES[guess] if isinstance(guess, str) else np.array(guess)
            solved = solve_ik_path(
                robot,
                straight_line(p.start, p.end, p.points),
                q0,
                rotation=None if p.rotation is None else np.array(p.rotation),
                frame=p.frame,
            )
            out += [(f"path/{i:02d}", q) for i, q in enumerate(solved.q)]
        return out

    def to_dict(self) -> dict[str, Any]:
        """The configurations as they are written in a study file."""
        out: dict[str, Any] = {}
        if self.poses:
            out["poses"] = list(self.poses)
        if self.trajectory is not None:
            out["trajectory"] = self.trajectory
        if self.joints:
            out["joints"] = {k: list(v) for k, v in self.joints.items()}
        if self.path is not None:
            out["path"] = self.path.to_dict()
        return out


# -- procedure ------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class RefinementSpec:
    """The coarse-to-fine procedure of app. 2.9.2.

    Level 0 is the structure's grid. Level k ≥ 1 has as many points per parameter, on a
    window ``zoom``ᵏ times narrower (in the grid's scale) centred on the optimum of the global
    cost over the results of levels 0 … k − 1 at the same configuration and axis (normalized
    as the study states), kept inside the level-0 range. A structure with no admissible point
    there is not refined.

    Parameters
    ----------
    levels : int
        Refinement levels after level 0, ≥ 0.
    zoom : float
        Narrowing per level, > 1.

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range.
    """

    levels: int = 0
    zoom: float = 5.0

    def __post_init__(self) -> None:
        zoom = _real("zoom", self.zoom)
        if zoom <= 1:
            raise _fail("zoom", f"must be > 1, got {self.zoom!r}")
        _set(self, levels=_integer("levels", self.levels, 0), zoom=zoom)

    def to_dict(self) -> dict[str, Any]:
        """The procedure as it is written in a study file."""
        return {"levels": self.levels, "zoom": self.zoom}


#: The seed's C_β, C_T band: 200 frequencies in [10⁻², 10²] rad/s (§2.5.1).
SEED_FREQUENCIES = FrequencyGrid(min=1e-2, max=1e2, points=200)


@dataclass(frozen=True, kw_only=True)
class CostSpec:
    """Costs and their combination (seed 000, eqs. 2.23–2.31).

    Parameters
    ----------
    weights : tuple of float
        w = [w_β, w_T, w_I] of the global cost (eq. 2.26), ≥ 0 and not all 0.
    normalization : {"structure", "across"}
        Where C_min, C_max of the unity-based normalization are taken, at each configuration
        and axis over the admissible sets of all levels: "structure", over each structure's
        own sets (eqs. 2.27–2.28); "across", over all structures together (eqs. 2.30–2.31).
    frequency : FrequencyGrid
        The band and grid of C_β and C_T (eqs. 2.23–2.24); the seed's 200 points in
        [10⁻², 10²] rad/s by default.
    itae_horizon : float
        τ of the ITAE C_I (eq. 2.25), in s, > 0.
    itae_samples : int
        Time samples of the step response on [0, τ], ≥ 2.
    itae_reference : {"asymptote", "dc"}
        What the ITAE error is measured against (``reference`` of
        :meth:`~compliant.twoport.TwoPort.step_response_eo`): the steady-state response —
        the ramp asymptote of a regulator with integral action — or, literally, the constant
        steady state, which a regulator with integral action does not have (its C_I is then
        undefined and its sets are not ranked).

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range.
    """

    weights: tuple[float, ...] = (1.0, 1.0, 1.0)
    normalization: Literal["structure", "across"] = "structure"
    frequency: FrequencyGrid = SEED_FREQUENCIES
    itae_horizon: float = 1.0
    itae_samples: int = 1001
    itae_reference: Literal["asymptote", "dc"] = "asymptote"

    def __post_init__(self) -> None:
        w = _vector("weights", self.weights, 3)
        if any(x < 0 for x in w):
            raise _fail("weights", f"must be >= 0, got {list(w)}")
        if not any(x > 0 for x in w):
            raise _fail("weights", "must not all be 0")
        if not isinstance(self.frequency, FrequencyGrid):
            raise _fail("frequency", f"must be a FrequencyGrid, got {self.frequency!r}")
        _set(
            self,
            weights=w,
            normalization=_choice("normalization", self.normalization, ("structure", "across")),
            itae_horizon=_real("itae_horizon", self.itae_horizon, positive=True, unit="s"),
            itae_samples=_integer("itae_samples", self.itae_samples, 2),
            itae_reference=_choice("itae_reference", self.itae_reference, ("asymptote", "dc")),
        )

    def to_dict(self) -> dict[str, Any]:
        """The costs as they are written in a study file."""
        return {
            "weights": list(self.weights),
            "normalization": self.normalization,
            "frequency": self.frequency.to_dict(),
            "itae_horizon": self.itae_horizon,
            "itae_samples": self.itae_samples,
            "itae_reference": self.itae_reference,
        }


@dataclass(frozen=True, kw_only=True)
class MarginSpec:
    """How the robust stability margin is searched (seed 000, §2.4, app. 2.9.2).

    Parameters
    ----------
    search : {"certified", "refined", "grid"}
        ``search`` of :func:`~compliant.robust.robust_stability_margin`: "certified" decides
        the margin over all frequencies; "refined" and "grid" only on the grid (the seed's
        procedure), and their verdicts are labelled grid-limited in the results.
    extend : bool
        Extend the grid 2 decades below and 3 above before the search.
    frequency : FrequencyGrid, optional
        Where the search starts; the cost grid (:attr:`CostSpec.frequency`) by default.
    evaluation : {"pruned", "exhaustive"}
        Which sets get a margin. "exhaustive": every set. "pruned": the sets the optimum
        depends on — in cost order, until the least and largest admissible cost of each
        index and then each structure's least global cost are verified (docs/study.md,
        "Pruned evaluation"), plus every set of the maps' blocks; the others are "not
        evaluated". Both give the same optimum table, Table 2.1 and gain schedule.

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range.
    """

    search: Literal["certified", "refined", "grid"] = "certified"
    extend: bool = True
    frequency: FrequencyGrid | None = None
    evaluation: Literal["pruned", "exhaustive"] = "pruned"

    def __post_init__(self) -> None:
        _choice("search", self.search, ("certified", "refined", "grid"))
        _choice("evaluation", self.evaluation, ("pruned", "exhaustive"))
        if not isinstance(self.extend, bool):
            raise _fail("extend", f"must be true or false, got {self.extend!r}")
        if self.frequency is not None and not isinstance(self.frequency, FrequencyGrid):
            raise _fail("frequency", f"must be a FrequencyGrid, got {self.frequency!r}")

    def to_dict(self) -> dict[str, Any]:
        """The margin search as it is written in a study file."""
        out: dict[str, Any] = {
            "search": self.search,
            "extend": self.extend,
            "evaluation": self.evaluation,
        }
        if self.frequency is not None:
            out["frequency"] = self.frequency.to_dict()
        return out


def _box(imp: UncertainImpedance) -> dict[str, list[float]]:
    return {"m": list(imp.m), "c": list(imp.c), "k": list(imp.k)}


@dataclass(frozen=True, kw_only=True)
class StudySpec:
    """An optimization study: configurations × axes × structures × parameter grids.

    Seed 000, §2.5.2 and §2.6: at every configuration and translational axis, every parameter
    set of every structure is evaluated for nominal stability, the robust stability margin
    against the operator and environment boxes (eq. 2.11) and the costs C_β, C_T, C_I
    (eqs. 2.23–2.25); the costs of the complementary-stable sets are normalized and weighted
    into the global cost (eqs. 2.26–2.31), and its optimum is refined (app. 2.9.2).

    Parameters
    ----------
    robot : RobotSpec
        The robot.
    configurations : ConfigurationsSpec
        The configurations.
    structures : tuple of StructureSpec
        The regulator structures and their grids, at least one, names distinct.
    name : str
        Label of the study.
    description : str
        Free text (not part of :attr:`digest`).
    amplification : float
        Force amplification β = β_o/β_e (dimensionless), > 0: G_e = G_o/β and the β of C_β
        (§2.5.2: 5).
    axes : tuple of str
        Translational axes evaluated, a non-empty subset of ("x", "y", "z").
    refinement : RefinementSpec
        Coarse-to-fine levels and zoom.
    operator, environment : UncertainImpedance
        Translational uncertainty boxes (eqs. 2.7–2.8); the seed's human operator and stiff
        environment by default.
    cost : CostSpec
        Weights, normalization scope, frequency band, ITAE horizon.
    margin : MarginSpec
        Margin search.
    min_time_constant : float
        The hardware limit on a regulator time constant (s), > 0 (§2.6.2: 0.005 s): an
        admittance's m_v/c_v and a lead/lag's 1/p may not lie below it.
    chunk_size : int
        Parameter sets per unit of work, ≥ 1.
    parameter_set_limit : int
        The most parameter sets a study may evaluate (:attr:`parameter_sets`, all levels), ≥ 1;
        :data:`PARAMETER_SET_LIMIT` by default. A study above it is refused with its count
        and an estimate of its time; raise the limit to say the size is intended. Not part
        of :attr:`digest` (it does not change the results).
    source : str, optional
        The TOML text the study was read from (kept for the results; not compared).

    Raises
    ------
    StudySpecError
        If a field is of the wrong type or out of range, a grid reaches below the hardware
        limit, or the study has more parameter sets than ``parameter_set_limit``.
    """

    robot: RobotSpec
    configurations: ConfigurationsSpec
    structures: tuple[StructureSpec, ...]
    name: str = "study"
    description: str = ""
    amplification: float = 5.0
    axes: tuple[str, ...] = TRANSLATIONAL_AXES
    refinement: RefinementSpec = field(default_factory=RefinementSpec)
    operator: UncertainImpedance = field(default_factory=UncertainImpedance.human)
    environment: UncertainImpedance = field(default_factory=UncertainImpedance.stiff_environment)
    cost: CostSpec = field(default_factory=CostSpec)
    margin: MarginSpec = field(default_factory=MarginSpec)
    min_time_constant: float = 0.005
    chunk_size: int = 250
    parameter_set_limit: int = PARAMETER_SET_LIMIT
    source: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name, kind in (
            ("robot", RobotSpec),
            ("configurations", ConfigurationsSpec),
            ("refinement", RefinementSpec),
            ("cost", CostSpec),
            ("margin", MarginSpec),
        ):
            if not isinstance(getattr(self, name), kind):
                raise _fail(name, f"must be a {kind.__name__}, got {getattr(self, name)!r}")
        for name in ("operator", "environment"):
            box = getattr(self, name)
            if not isinstance(box, UncertainImpedance) or box.motion != "translational":
                raise _fail(f"uncertainty.{name}", "must be a translational UncertainImpedance")
        structures = tuple(self.structures) if isinstance(self.structures, list | tuple) else ()
        if not structures:
            raise _fail("structures", "must hold at least one structure")
        for i, s in enumerate(structures):
            if not isinstance(s, StructureSpec):
                raise _fail(f"structures[{i}]", f"must be a StructureSpec, got {s!r}")
        names = [s.name for s in structures]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise _fail(f"structures[{i}].name", f"{n!r} names two structures")
        if isinstance(self.axes, str) or not self.axes:
            raise _fail("study.axes", f"must be a non-empty array of axes, got {self.axes!r}")
        axes = tuple(
            _choice(f"study.axes[{i}]", a, TRANSLATIONAL_AXES) for i, a in enumerate(self.axes)
        )
        if len(set(axes)) != len(axes):
            raise _fail("study.axes", f"names an axis twice: {list(axes)}")
        limit = _real("hardware.min_time_constant", self.min_time_constant, positive=True, unit="s")
        for i, s in enumerate(structures):
            if s.type == "admittance" and s.grids["time_constant"].min < limit:
                raise _fail(
                    f"structures[{i}].time_constant.min",
                    f"m_v/c_v = {s.grids['time_constant'].min!r} s lies below the hardware limit "
                    f"hardware.min_time_constant = {limit!r} s",
                )
            if s.type == "lead_lag" and s.grids["pole"].max * limit > 1:
                raise _fail(
                    f"structures[{i}].pole.max",
                    f"p = {s.grids['pole'].max!r} rad/s is a time constant 1/p below the "
                    f"hardware limit hardware.min_time_constant = {limit!r} s "
                    f"(p <= {1 / limit:.6g} rad/s)",
                )
        if not isinstance(self.name, str):
            raise _fail("study.name", f"must be a string, got {self.name!r}")
        if not isinstance(self.description, str):
            raise _fail("study.description", f"must be a string, got {self.description!r}")
        _set(
            self,
            structures=structures,
            axes=axes,
            amplification=_real("study.amplification", self.amplification, positive=True),
            min_time_constant=limit,
            chunk_size=_integer("execution.chunk_size", self.chunk_size, 1),
            parameter_set_limit=_integer(
                "execution.parameter_set_limit", self.parameter_set_limit, 1
            ),
        )
        n = self.parameter_sets
        if n > self.parameter_set_limit:
            hours = n * CPU_SECONDS_PER_SET / (os.cpu_count() or 1) / 3600.0
            raise _fail(
                "execution.parameter_set_limit",
                f"the study has {n:,} parameter sets ({self.configurations.count} "
                f"configurations × {len(axes)} axes × {self._sets_per_grid:,} sets of the "
                f"structures' grids × {self.refinement.levels + 1} levels), above the limit of "
                f"{self.parameter_set_limit:,}: about {hours:.3g} h on the {os.cpu_count()} "
                f"cores of this machine at {1e3 * CPU_SECONDS_PER_SET:.3g} ms of one core per "
                f"set; set [execution] parameter_set_limit = {n} if that is intended",
            )

    # -- reading and writing --------------------------------------------------------------

    @classmethod
    def from_toml(cls, path: str | Path) -> StudySpec:
        """Read a study file (format: ``docs/study.md``).

        Parameters
        ----------
        path : str or Path
            The TOML file. A URDF named in it is read relative to the file's folder.

        Returns
        -------
        StudySpec

        Raises
        ------
        StudySpecError
            On a file that cannot be read, a TOML syntax error, an unknown or missing field, a
            value of the wrong type or out of range, a robot or configuration that cannot be
            built. The message names the field and its line.
        """
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise StudySpecError(f"cannot read the study file: {err}", source=str(p)) from None
        return cls.from_text(text, source=str(p), base=p.parent)

    @classmethod
    def from_text(
        cls, text: str, *, source: str | None = None, base: str | Path | None = None
    ) -> StudySpec:
        """Read a study from TOML text.

        Parameters
        ----------
        text : str
            The TOML document.
        source : str, optional
            Name of the file, for messages.
        base : str or Path, optional
            Folder relative to which a URDF path is read; the working directory by default.

        Returns
        -------
        StudySpec

        Raises
        ------
        StudySpecError
            As for :meth:`from_toml`.

        Examples
        --------
        >>> text = '''
        ... [robot]
        ... model = "kuka_lwr4"
        ... [configurations]
        ... poses = ["stiff"]
        ... [[structures]]
        ... type = "admittance"
        ... gain = {min = 0.01, max = 0.02, points = 2}
        ... time_constant = {min = 0.005, max = 0.005, points = 1}
        ... '''
        >>> spec = StudySpec.from_text(text)
        >>> spec.structures[0].shape, spec.axes
        ((2, 1), ('x', 'y', 'z'))
        >>> StudySpec.from_text(text.replace("points = 2", "points = 0"))
        Traceback (most recent call last):
        ...
        compliant.errors.StudySpecError: line 8: structures[0].gain.points: must be an integer ...
        """
        from compliant.study._reader import read_spec

        return read_spec(text, source=source, base=Path(base) if base is not None else Path())

    def to_dict(self) -> dict[str, Any]:
        """The study as nested tables, as it is written in a study file.

        Returns
        -------
        dict
            Tables ``study``, ``robot``, ``configurations``, ``structures`` (a list),
            ``refinement``, ``uncertainty``, ``cost``, ``margin``, ``hardware``, ``execution``.
        """
        return {
            "study": {
                "name": self.name,
                "description": self.description,
                "amplification": self.amplification,
                "axes": list(self.axes),
            },
            "robot": self.robot.to_dict(),
            "configurations": self.configurations.to_dict(),
            "structures": [s.to_dict() for s in self.structures],
            "refinement": self.refinement.to_dict(),
            "uncertainty": {"operator": _box(self.operator), "environment": _box(self.environment)},
            "cost": self.cost.to_dict(),
            "margin": self.margin.to_dict(),
            "hardware": {"min_time_constant": self.min_time_constant},
            "execution": {
                "chunk_size": self.chunk_size,
                "parameter_set_limit": self.parameter_set_limit,
            },
        }

    def to_toml(self) -> str:
        """The study as a TOML document that :meth:`from_text` reads back to an equal spec."""
        from compliant.study._reader import dump_toml

        return dump_toml(self.to_dict())

    @property
    def toml_text(self) -> str:
        """The TOML text the study was read from, or :meth:`to_toml` for one built in Python."""
        return self.source if self.source is not None else self.to_toml()

    @property
    def digest(self) -> str:
        """SHA-256 of the canonical form of every field but ``description`` (hex).

        Two specifications with the same digest define the same units and results, whatever
        their formatting, comments or presets.
        """
        data = self.to_dict()
        data["study"].pop("description")
        data["execution"].pop("parameter_set_limit")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
        return hashlib.sha256(text.encode("ascii")).hexdigest()

    # -- derived --------------------------------------------------------------------------

    @property
    def _sets_per_grid(self) -> int:
        return sum(math.prod(s.shape) for s in self.structures)

    @property
    def parameter_sets(self) -> int:
        """The most parameter sets the study evaluates: configurations × axes × the sets of
        every structure's grid × levels (a refinement level has as many points as level 0 and
        is skipped where nothing is admissible)."""
        return (
            self.configurations.count
            * len(self.axes)
            * self._sets_per_grid
            * (self.refinement.levels + 1)
        )

    @property
    def cost_omega(self) -> NDArray:
        """Frequencies of C_β and C_T (rad/s)."""
        return self.cost.frequency.values()

    @property
    def margin_omega(self) -> NDArray:
        """Frequencies where the margin search starts (rad/s)."""
        grid = self.margin.frequency or self.cost.frequency
        return grid.values()

    @property
    def map_axis(self) -> str:
        """The axis of the maps and of Table 2.1: z (the seed's), or the first studied."""
        return "z" if "z" in self.axes else self.axes[0]

    @property
    def mapped(self) -> tuple[tuple[str, int, str], ...]:
        """(structure, configuration index, axis) of the level-0 blocks the summary maps:
        every two-parameter structure at the first configuration on :attr:`map_axis`. A
        pruned evaluation computes their margins in full."""
        return tuple((s.name, 0, self.map_axis) for s in self.structures if len(s.grids) == 2)

    def structure(self, name: str) -> StructureSpec:
        """The structure named ``name``.

        Parameters
        ----------
        name : str
            A structure's :attr:`StructureSpec.name`.

        Raises
        ------
        StudySpecError
            If no structure has that name.
        """
        for s in self.structures:
            if s.name == name:
                return s
        raise _fail(
            "structures",
            f"no structure is named {name!r}; names: {[s.name for s in self.structures]}",
        )
