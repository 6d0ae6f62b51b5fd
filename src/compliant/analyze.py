"""One's own robot from a URDF: its two-port's checks, indices and robust margin.

:func:`load_joint_data` reads the joint data a URDF does not hold (stiffness, damping, rotor
inertia, joint-controller gains, the wrist-centre frame) from a TOML file;
:func:`analyze_robot` builds the robot, proposes joint gains by the documented pole-placement
rule where none are given, and evaluates the two-port of one admittance regulator on one
axis: model checks, performance indices (seed 000, eqs. 2.23–2.25), the robust-stability margin
(eq. 2.11) and figures.
"""

from __future__ import annotations

import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.errors import ParameterError

if TYPE_CHECKING:
    from compliant.controllers import Regulator
    from compliant.uncertainty import UncertainImpedance

__all__ = [
    "JointData",
    "RobotAnalysis",
    "analyze_robot",
    "load_joint_data",
    "parse_box",
    "parse_configuration",
    "parse_locks",
]

_VECTORS = ("stiffness", "damping", "rotor_inertia")
_GAINS = ("KP", "KD", "KT", "KS")
#: Parameters of the pole-placement rule (:func:`~compliant.robots.design_joint_gains`) that
#: the joint data file's ``[design]`` table and the command line may set.
DESIGN_OPTIONS = ("slow_pair_hz", "slow_pair_damping", "mode_damping", "active_damping_max_hz")


@dataclass(frozen=True, kw_only=True)
class JointData:
    """Per-joint data of an elastic-joint robot (seed 000, eqs. 2.37–2.40).

    Attributes
    ----------
    stiffness, damping, rotor_inertia : tuple of float
        K (N·m/rad), D₁ (N·m·s/rad), B (kg·m², link side), one per joint.
    gains : dict of str to tuple of float, or None
        K_P, K_D, K_T, K_S per joint; None to design them by pole placement.
    wrist_center : str or None
        Frame whose Jacobian resolves the redundancy (§2.3); None: the tool frame.
    locked : dict of str to float
        Joints fixed at a value (rad or m) and removed from the model (a gripper's fingers);
        the vectors have one entry per remaining joint.
    design : dict of str to float
        Parameters of the pole-placement rule (:data:`DESIGN_OPTIONS`), used without gains.
    """

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    rotor_inertia: tuple[float, ...]
    gains: dict[str, tuple[float, ...]] | None = None
    wrist_center: str | None = None
    locked: dict[str, float] = field(default_factory=dict)
    design: dict[str, float] = field(default_factory=dict)


def load_joint_data(path: str | Path) -> JointData:
    """Read a joint data file.

    The file holds ``stiffness``, ``damping`` and ``rotor_inertia`` (lists, one entry per
    joint), optionally a ``[gains]`` table with ``KP``, ``KD``, ``KT``, ``KS`` lists and a
    ``wrist_center`` frame name.

    Raises
    ------
    ParameterError
        If the file is missing or not TOML, or a field is missing, unknown or not a list of
        numbers (the field is named).
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"joint data file {str(p)!r} not found") from None
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"joint data file {str(p)!r} is not valid TOML: {err}") from None
    unknown = set(data) - {*_VECTORS, "gains", "wrist_center", "lock", "design"}
    if unknown:
        raise ParameterError(f"{p}: unknown fields {sorted(unknown)}")

    def vector(name: str, value: object) -> tuple[float, ...]:
        if not isinstance(value, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            raise ParameterError(f"{p}: {name} must be a list of numbers, got {value!r}")
        return tuple(float(v) for v in value)

    missing = [name for name in _VECTORS if name not in data]
    if missing:
        raise ParameterError(f"{p}: missing fields {missing} (one entry per joint)")
    gains = data.get("gains")
    if gains is not None:
        if not isinstance(gains, dict) or set(gains) != set(_GAINS):
            raise ParameterError(f"{p}: [gains] must hold exactly {list(_GAINS)}")
        gains = {k: vector(f"gains.{k}", gains[k]) for k in _GAINS}
    wrist = data.get("wrist_center")
    if wrist is not None and not isinstance(wrist, str):
        raise ParameterError(f"{p}: wrist_center must be a frame name, got {wrist!r}")
    lock = data.get("lock", {})
    if not isinstance(lock, dict) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in lock.values()
    ):
        raise ParameterError(f"{p}: [lock] must map joint names to values (rad or m), got {lock!r}")
    design = data.get("design", {})
    if not isinstance(design, dict) or set(design) - set(DESIGN_OPTIONS):
        raise ParameterError(
            f"{p}: [design] may hold {list(DESIGN_OPTIONS)} (numbers), got {design!r}"
        )
    for key, value in design.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{p}: design.{key} must be a number, got {value!r}")
    return JointData(
        **{name: vector(name, data[name]) for name in _VECTORS},
        gains=gains,
        wrist_center=wrist,
        locked={k: float(v) for k, v in lock.items()},
        design={k: float(v) for k, v in design.items()},
    )


#: Named impedance boxes of the command line (seed 000, §2.5.2; translational).
BOX_PRESETS = ("human", "stiff_environment")


def parse_box(text: str, axis: str = "z") -> UncertainImpedance:
    """An impedance box given on the command line: a preset name (:data:`BOX_PRESETS`) or
    ``m=LO:HI,c=LO:HI,k=LO:HI`` in the units of the axis's motion (kg, N·s/m, N/m for x, y, z;
    kg·m², N·m·s/rad, N·m/rad for rx, ry, rz).

    Raises
    ------
    ParameterError
        If the text is neither, a preset is asked for a rotational axis, or the ranges do not
        make a valid box.
    """
    from compliant.uncertainty import UncertainImpedance

    rotational = axis in ("rx", "ry", "rz")
    if text in BOX_PRESETS:
        if rotational:
            raise ParameterError(
                f"the {text!r} box is translational; axis {axis!r} needs a rotational one: "
                "give m=LO:HI,c=LO:HI,k=LO:HI in kg·m², N·m·s/rad, N·m/rad"
            )
        return getattr(UncertainImpedance, text)()
    ranges = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        lo, colon, hi = value.partition(":")
        try:
            if not sep or not colon or key.strip() not in ("m", "c", "k"):
                raise ValueError
            ranges[key.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ParameterError(
                f"a box is a preset ({', '.join(BOX_PRESETS)}) or m=LO:HI,c=LO:HI,k=LO:HI, got "
                f"{text!r}"
            ) from None
    if set(ranges) != {"m", "c", "k"}:
        raise ParameterError(f"a box needs the ranges of m, c and k, got {text!r}")
    return UncertainImpedance(**ranges, motion="rotational" if rotational else "translational")


def parse_locks(items: list[str]) -> dict[str, float]:
    """Locked joints given on the command line, ``JOINT=VALUE`` each.

    Raises
    ------
    ParameterError
        If an item is not of that form or its value is not a number.
    """
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise ParameterError(
                f"--lock must be JOINT=VALUE (a joint name and its value in rad or m), got {item!r}"
            ) from None
    return out


@dataclass(frozen=True, kw_only=True)
class RobotAnalysis:
    """What :func:`analyze_robot` computed.

    Attributes
    ----------
    text : str
        The printed report.
    figures : list of Path
        Files written: the figures and ``summary.md``.
    margin : RobustStabilityMargin
        The margin of the regulator on the axis.
    costs : dict of str to float
        C_β, C_T and C_I (eqs. 2.23–2.25).
    """

    text: str
    figures: list[Path]
    margin: object
    costs: dict[str, float]


def analyze_robot(
    urdf: str | Path,
    joints: JointData,
    q: ArrayLike,
    *,
    handle: str,
    tool: str,
    axis: str = "z",
    gain: float = 0.017,
    time_constant: float = 0.005,
    amplification: float = 5.0,
    out: str | Path | None = None,
    regulator: Regulator | None = None,
    operator: UncertainImpedance | None = None,
    environment: UncertainImpedance | None = None,
) -> RobotAnalysis:
    """Build the robot, check it, and evaluate one admittance regulator's two-port.

    Parameters
    ----------
    urdf : str or Path
        URDF file (or XML text).
    joints : JointData
        Joint data; without gains, they are designed at ``q`` (:func:`design_joint_gains`).
    q : array_like, shape (n,)
        Configuration (rad).
    handle, tool : str
        Frames of the operator's and the tool's force sensors.
    axis : str
        Cartesian axis of the two-port.
    gain, time_constant : float
        The admittance regulator β_o/c_v (m/(N·s)) and m_v/c_v (s), without ``regulator``.
    amplification : float
        Force amplification β (eq. 2.23).
    out : str or Path, optional
        Folder for the figures and a ``summary.md`` of the report that ``compliant report``
        includes (none written without it).
    regulator : Regulator, optional
        The operator regulator G_o (eq. 2.29 and the other structures); the admittance of
        ``gain`` and ``time_constant`` by default.
    operator, environment : UncertainImpedance, optional
        The boxes of the margin; the human and stiff-environment presets of §2.5.2 by default
        (translational axes only).

    Returns
    -------
    RobotAnalysis
    """
    from compliant.controllers import Admittance
    from compliant.plotting.frequency import save_figure
    from compliant.plotting.results import plot_margin_curve, plot_nyquist, plot_twoport_entries
    from compliant.robots import (
        ElasticJointRobot,
        InteractionFrames,
        JointControllerGains,
        design_joint_gains,
    )
    from compliant.robust import robust_stability_margin
    from compliant.twoport import DEFAULT_OMEGA, TwoPort
    from compliant.twoport.indices import performance_costs
    from compliant.uncertainty import UncertainImpedance

    qa = np.asarray(q, dtype=float)
    frames = InteractionFrames(
        operator=handle, end_effector=tool, wrist_center=joints.wrist_center or tool
    )
    data = dict(
        stiffness=joints.stiffness, damping=joints.damping, rotor_inertia=joints.rotor_inertia
    )
    lines: list[str] = []
    if joints.gains is None:
        n = len(joints.stiffness)
        draft = ElasticJointRobot.from_urdf(
            urdf,
            gains=JointControllerGains(KP=np.ones(n), KD=np.ones(n), KT=0.0, KS=0.0),
            frames=frames,
            locked=joints.locked,
            **data,
        )
        design = design_joint_gains(draft, qa, **joints.design, negative_gains="passive")
        gains = design.gains
        lines.append("joint gains designed by pole placement (docs: KUKA LWR 4+ model):")
        passive = [draft.joint_names[i] for i in np.flatnonzero(design.passive_fallback)]
        if passive:
            lines.append(
                f"  {', '.join(passive)}: damping the joint mode by torque feedback at the "
                "prescribed poles would need a negative gain; left passive (K_T = K_S = 0, "
                "the fallback of design_joint_gains). Link inertias M_ii there: "
                f"{np.round(design.link_inertia[design.passive_fallback], 4).tolist()} kg·m²; "
                "other rotor inertias or [design] poles choose otherwise"
            )
    else:
        gains = JointControllerGains(**{k: np.asarray(v) for k, v in joints.gains.items()})
        lines.append("joint gains as given:")
    for name in _GAINS:
        values = np.array2string(np.asarray(getattr(gains, name)), precision=4, max_line_width=200)
        lines.append(f"  {name} = {values}")
    robot = ElasticJointRobot.from_urdf(
        urdf, gains=gains, frames=frames, locked=joints.locked, **data
    )
    if joints.locked:
        fixed = ", ".join(f"{k} = {v:g}" for k, v in joints.locked.items())
        lines.append(f"locked joints (fixed and removed from the model): {fixed}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lin = robot.linearize(qa)
    eig_m = np.linalg.eigvalsh(lin.M)
    lines += [
        f"robot: {robot.n} joints, q = {np.round(qa, 4).tolist()} rad",
        f"  mass matrix M(q): symmetric, eigenvalues in [{eig_m.min():.4g}, {eig_m.max():.4g}] "
        f"kg·m² ({'positive definite' if eig_m.min() > 0 else 'NOT positive definite'})",
        "  each joint's own loop is asymptotically stable (checked)",
        *(f"  warning: {w.message}" for w in caught),
    ]
    if regulator is None:
        regulator = Admittance(gain=gain, time_constant=time_constant)
    tp = TwoPort.from_robot(robot, qa, regulator_o=regulator, amplification=amplification)
    Y = tp.axis_response(DEFAULT_OMEGA, axis)
    human = operator if operator is not None else UncertainImpedance.human()
    environment = environment if environment is not None else UncertainImpedance.stiff_environment()
    res = robust_stability_margin(tp, human, environment, axis=axis)
    costs = {k: float(v) for k, v in performance_costs(tp, axis, amplification).items()}
    if not np.isfinite(costs["C_I"]):
        lines.append(
            "  ITAE not defined: Y_eo's step response does not settle (a pole on the "
            "imaginary axis or in the right half-plane)"
        )
    lines += [
        f"two-port, axis {axis}, regulator {_regulator_text(regulator)}, amplification "
        f"{amplification:g}:",
        f"  C_beta = {costs['C_beta']:.4g} (eq. 2.23), C_T = {costs['C_T']:.4g} (eq. 2.24), "
        f"C_I = {costs['C_I']:.4g} (eq. 2.25)",
        f"robust stability against the operator {human} and the environment {environment}:",
        *("  " + line for line in res.summary().splitlines()),
    ]
    figures: list[Path] = []
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        critical = float(res.critical_frequency)
        # The figures' band covers the critical frequency; κ(ω) is drawn densely about it.
        top = max(DEFAULT_OMEGA[-1], 3.0 * critical) if np.isfinite(critical) else DEFAULT_OMEGA[-1]
        w_plot = np.logspace(np.log10(DEFAULT_OMEGA[0]), np.log10(top), 400)
        figures.append(
            save_figure(
                plot_twoport_entries(w_plot, tp.axis_response(w_plot, axis)),
                folder / "twoport.png",
            )
        )
        dense = None
        if np.isfinite(critical) and critical > 0:
            around = np.logspace(np.log10(critical) - 0.5, np.log10(critical) + 0.5, 401)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a grid, for the figure only
                dense = robust_stability_margin(
                    tp,
                    human,
                    environment,
                    omega=np.unique(np.concatenate([res.omega, around, [critical]])),
                    axis=axis,
                    search="grid",
                    extend=False,
                )
        figures.append(save_figure(plot_margin_curve(res, curve=dense), folder / "margin.png"))
        nominal = tuple(human.nominal), tuple(environment.nominal)
        figures.append(
            save_figure(plot_nyquist(DEFAULT_OMEGA, Y, *nominal), folder / "nyquist.png")
        )
        summary = folder / "summary.md"
        name = Path(str(urdf)).name if not str(urdf).lstrip().startswith("<") else "URDF text"
        body = "\n".join(lines)
        summary.write_text(
            f"# Robot analysis: {name}\n\n```text\n{body}\n```\n\n## Figures\n\n"
            + "".join(f"- `{f.name}`\n" for f in figures),
            encoding="utf-8",
        )
        figures.append(summary)
        lines += [f"wrote {f}" for f in figures]
    return RobotAnalysis(text="\n".join(lines), figures=figures, margin=res, costs=costs)


def _regulator_text(regulator: Regulator) -> str:
    """A regulator's structure and parameters, in words."""
    values = ", ".join(
        f"{name} = {float(np.asarray(getattr(regulator, name))):g}"
        for name in regulator.parameter_names
    )
    return f"{type(regulator).__name__} ({values})"


def parse_configuration(text: str) -> NDArray:
    """A configuration given on the command line: comma-separated joint angles (rad).

    Raises
    ------
    ParameterError
        If an entry is not a number.
    """
    try:
        return np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError:
        raise ParameterError(
            f"--q must be comma-separated joint angles in rad, got {text!r}"
        ) from None
