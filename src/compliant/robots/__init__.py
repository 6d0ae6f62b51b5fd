"""Elastic-joint robots built on pinocchio; concrete robots are thin data declarations.

Generic tools for any :class:`ElasticJointRobot`: joint-controller gains by pole placement
(:func:`design_joint_gains`), inverse kinematics with the wrist-centre redundancy
resolution (:func:`solve_ik`, :func:`solve_ik_path`) and a configuration search for a
target Cartesian compliance (:func:`find_compliance_configuration`).
"""

from compliant.robots.elastic_joint import (
    ElasticJointLinearization,
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
)
from compliant.robots.joint_design import (
    JointGainDesign,
    design_joint_gains,
    joint_loop_poles,
    joint_loop_polynomial,
)
from compliant.robots.kinematics import (
    ComplianceConfiguration,
    InverseKinematicsPath,
    InverseKinematicsSolution,
    find_compliance_configuration,
    solve_ik,
    solve_ik_path,
    straight_line,
    wrist_center_step,
)
from compliant.robots.kuka_lwr4 import (
    KUKA_LWR4_POSES,
    design_kuka_lwr4_gains,
    find_kuka_lwr4_stiff_pose,
    kuka_lwr4,
    kuka_lwr4_trajectory,
    kuka_lwr4_urdf,
    solve_kuka_lwr4_trajectory,
)
from compliant.robots.poses import NamedPoses

__all__ = [
    "KUKA_LWR4_POSES",
    "ComplianceConfiguration",
    "ElasticJointLinearization",
    "ElasticJointRobot",
    "InteractionFrames",
    "InverseKinematicsPath",
    "InverseKinematicsSolution",
    "JointControllerGains",
    "JointGainDesign",
    "NamedPoses",
    "design_joint_gains",
    "design_kuka_lwr4_gains",
    "find_compliance_configuration",
    "find_kuka_lwr4_stiff_pose",
    "joint_loop_poles",
    "joint_loop_polynomial",
    "kuka_lwr4",
    "kuka_lwr4_trajectory",
    "kuka_lwr4_urdf",
    "solve_ik",
    "solve_ik_path",
    "solve_kuka_lwr4_trajectory",
    "straight_line",
    "wrist_center_step",
]
