"""KUKA LWR 4+ with two six-axis force/torque sensors (seed 000, §2.5.2, Fig. 2.6, app. 2.9.1).

A thin declaration: every number lives in ``data/kuka_lwr4.json`` with its source (public
papers and repositories, cited there by name and commit) or with the reasoning behind it
when it is an assumption. This module turns that file into a URDF document and into an
:class:`~compliant.robots.ElasticJointRobot`.

Frames (all z axes along the local link axis; the world frame is the robot base):

* ``lwr_operator_sensor`` — operator F/T sensor on link 4, just upstream of the wrist;
* ``lwr_ee_sensor`` — environment F/T sensor on the flange (link 7);
* ``lwr_wrist_center`` — on link 7 at the intersection of axes 5, 6 and 7, where the
  pseudo-inverse of the Jacobian resolves the redundancy (seed 000, §2.3).

See ``docs/kuka_lwr4.md`` for the assumptions and their reasoning.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from compliant.robots.elastic_joint import (
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
)

__all__ = [
    "KUKA_LWR4_POSES",
    "kuka_lwr4",
    "kuka_lwr4_trajectory",
    "kuka_lwr4_urdf",
    "load_kuka_lwr4_data",
]

_DATA_FILE = "kuka_lwr4.json"


@cache
def _data_text() -> str:
    return resources.files("compliant.robots").joinpath("data", _DATA_FILE).read_text("utf-8")


def load_kuka_lwr4_data() -> dict[str, Any]:
    """The KUKA LWR 4+ parameter file, as a fresh dictionary.

    Returns
    -------
    dict
        The parsed ``data/kuka_lwr4.json``: SI units (m, rad, kg, kg·m², N·m, N·m/rad,
        N·m·s/rad, s). Each group holds a ``value`` (or named values) and a ``source``
        (paper or repository at a commit) or an ``assumption`` with its reasoning.
        Mutating the result does not affect later calls.
    """
    return json.loads(_data_text())


def _fmt(values: ArrayLike) -> str:
    return " ".join(f"{float(v):.10g}" for v in np.atleast_1d(values))


def _inertial(mass: float, com: ArrayLike, inertia: ArrayLike) -> str:
    ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in inertia)
    return (
        f'    <inertial>\n      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{mass:.10g}"/>\n'
        f'      <inertia ixx="{ixx:.10g}" ixy="{ixy:.10g}" ixz="{ixz:.10g}" '
        f'iyy="{iyy:.10g}" iyz="{iyz:.10g}" izz="{izz:.10g}"/>\n    </inertial>\n'
    )


def kuka_lwr4_urdf() -> str:
    """URDF document of the KUKA LWR 4+ with the three interaction frames.

    Seven revolute joints ``lwr_joint_1`` … ``lwr_joint_7`` (axes z, −y, z, y, z, −y, z of
    the common public URDFs; all offsets along the local z axis, so q = 0 is the arm
    stretched upwards), links ``lwr_base_link``, ``lwr_link_1`` … ``lwr_link_7`` with
    their inertial properties (m, kg, kg·m²), and three massless links on fixed joints:
    ``lwr_operator_sensor`` (on link 4), ``lwr_ee_sensor`` and ``lwr_wrist_center`` (on
    link 7). No meshes.

    Returns
    -------
    str
        The URDF XML text, accepted by ``pinocchio.buildModelFromXML``.
    """
    data = load_kuka_lwr4_data()
    kin = data["kinematics"]
    links = data["links"]
    names = kin["joint_names"]["value"]
    offsets = kin["joint_origin_z"]["value"]
    axes = kin["joint_axes"]["value"]
    lower = kin["position_limits"]["lower"]
    upper = kin["position_limits"]["upper"]
    velocity = kin["velocity_limits"]["value"]
    effort = kin["torque_limits"]["value"]
    base = data["base"]

    parts = ['<?xml version="1.0"?>\n<robot name="kuka_lwr4">\n']
    parts.append('  <link name="lwr_base_link">\n')
    parts.append(_inertial(base["mass"]["value"], base["com"]["value"], base["inertia"]["value"]))
    parts.append("  </link>\n")
    parent = "lwr_base_link"
    for i, name in enumerate(names):
        child = f"lwr_link_{i + 1}"
        parts.append(
            f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="0 0 {offsets[i]:.10g}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{_fmt(axes[i])}"/>\n'
            f'    <limit lower="{lower[i]:.10g}" upper="{upper[i]:.10g}" '
            f'effort="{effort[i]:.10g}" velocity="{velocity[i]:.10g}"/>\n'
            "  </joint>\n"
        )
        parts.append(f'  <link name="{child}">\n')
        parts.append(
            _inertial(
                links["mass"]["value"][i], links["com"]["value"][i], links["inertia"]["value"][i]
            )
        )
        parts.append("  </link>\n")
        parent = child
    for frame in data["frames"].values():
        parts.append(
            f'  <joint name="{frame["name"]}_joint" type="fixed">\n'
            f'    <parent link="{frame["parent_link"]}"/>\n'
            f'    <child link="{frame["name"]}"/>\n'
            f'    <origin xyz="{_fmt(frame["xyz"])}" rpy="0 0 0"/>\n'
            "  </joint>\n"
            f'  <link name="{frame["name"]}"/>\n'
        )
    parts.append("</robot>\n")
    return "".join(parts)


def _default_gains(data: dict[str, Any]) -> JointControllerGains:
    ctrl = data["joint_controller"]
    return JointControllerGains(
        KP=ctrl["KP"]["value"],
        KD=ctrl["KD"]["value"],
        KT=ctrl["KT"]["value"],
        KS=ctrl["KS"]["value"],
    )


def kuka_lwr4(
    *,
    stiffness: ArrayLike | None = None,
    damping: ArrayLike | None = None,
    rotor_inertia: ArrayLike | None = None,
    gains: JointControllerGains | None = None,
    name: str = "KUKA LWR 4+",
) -> ElasticJointRobot:
    """The KUKA LWR 4+ as an elastic-joint robot (seed 000, eqs. 2.37–2.42).

    Every keyword left as ``None`` takes the value of ``data/kuka_lwr4.json``; the others
    replace it, for sensitivity studies. Overriding one parameter does not re-derive the
    others (e.g. the damping ``D1`` designed for the default stiffness is kept).

    Parameters
    ----------
    stiffness : array_like, shape (7,) or scalar, optional
        Joint stiffness K (N·m/rad), positive. Default: the documented assumption.
    damping : array_like, shape (7,) or scalar, optional
        Joint damping D₁ (N·m·s/rad), non-negative. Default: the documented assumption.
    rotor_inertia : array_like, shape (7,) or scalar, optional
        Rotor inertia B reflected to the link side (kg·m²), positive. Default: Jubien et al.
        (2014) for joints 3–7, inferred for joints 1–2.
    gains : JointControllerGains, optional
        Joint state-feedback gains K_P (N·m/rad), K_D (N·m·s/rad), K_T (–), K_S (s) of
        eq. 2.40. Default: the documented pole-placement design.
    name : str
        Label of the robot.

    Returns
    -------
    ElasticJointRobot
        With interaction frames ``lwr_operator_sensor``, ``lwr_ee_sensor`` and
        ``lwr_wrist_center``.

    Raises
    ------
    compliant.errors.ParameterError
        On a non-positive stiffness or rotor inertia, negative damping or gains, or a
        wrong number of entries.

    Examples
    --------
    >>> robot = kuka_lwr4()
    >>> robot.n
    7
    >>> soft = kuka_lwr4(stiffness=0.5 * robot.stiffness)
    """
    data = load_kuka_lwr4_data()
    ej = data["elastic_joint"]
    frames = data["frames"]
    return ElasticJointRobot.from_urdf(
        kuka_lwr4_urdf(),
        stiffness=ej["stiffness"]["value"] if stiffness is None else stiffness,
        damping=ej["damping"]["value"] if damping is None else damping,
        rotor_inertia=ej["rotor_inertia"]["value"] if rotor_inertia is None else rotor_inertia,
        gains=_default_gains(data) if gains is None else gains,
        frames=InteractionFrames(
            operator=frames["operator_sensor"]["name"],
            end_effector=frames["ee_sensor"]["name"],
            wrist_center=frames["wrist_center"]["name"],
        ),
        name=name,
    )


def _poses() -> dict[str, NDArray]:
    out = {}
    for key, pose in load_kuka_lwr4_data()["poses"].items():
        q = np.array(pose["value"], dtype=float)
        q.setflags(write=False)
        out[key] = q
    return out


def kuka_lwr4_trajectory() -> NDArray:
    """The configuration set of seed 000, Fig. 2.13: 20 joint vectors (rad), shape (20, 7).

    The end-effector sensor frame moves along the world x axis in equal steps at constant
    height and constant, tool-down orientation; the joint vectors come from damped
    least-squares inverse kinematics started at ``KUKA_LWR4_POSES["fig_2_13"]``, the middle
    of the path (tolerances in the data file).

    Returns
    -------
    ndarray, shape (20, 7)
        Joint angles (rad), ordered by increasing x of the end effector. A new array.
    """
    return np.array(load_kuka_lwr4_data()["fig_2_13_trajectory"]["q"], dtype=float)


KUKA_LWR4_POSES: dict[str, NDArray] = _poses()
"""Named configurations (rad, read-only arrays): ``home``, ``fig_2_13``, ``stiff``."""
