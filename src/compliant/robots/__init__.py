"""Elastic-joint robots built on pinocchio; concrete robots are thin data declarations."""

from compliant.robots.elastic_joint import (
    ElasticJointLinearization,
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
)
from compliant.robots.kuka_lwr4 import (
    KUKA_LWR4_POSES,
    kuka_lwr4,
    kuka_lwr4_trajectory,
    kuka_lwr4_urdf,
)

__all__ = [
    "KUKA_LWR4_POSES",
    "ElasticJointLinearization",
    "ElasticJointRobot",
    "InteractionFrames",
    "JointControllerGains",
    "kuka_lwr4",
    "kuka_lwr4_trajectory",
    "kuka_lwr4_urdf",
]
