"""ElasticJointRobot: the pinocchio engine, linearization and validation (seed 000, app. 2.9.1)."""

import numpy as np
import pinocchio as pin
import pytest

from compliant.errors import (
    ConfigurationError,
    FrameNotFoundError,
    ParameterError,
    URDFNotFoundError,
)
from compliant.robots import InteractionFrames
from tests.arm4 import four_dof_robot, four_dof_urdf


def test_linearization_has_the_model_blocks(arm4, arm4_q):
    lin = arm4.linearize(arm4_q)
    assert lin.n == 4
    np.testing.assert_allclose(lin.M, lin.M.T, atol=1e-14)
    assert np.linalg.eigvalsh(lin.M).min() > 0
    np.testing.assert_allclose(lin.K, 2000.0 * np.eye(4))
    np.testing.assert_allclose(lin.D2, 0.0)  # Coriolis vanishes at rest (eq. 2.44)
    for J in (lin.J_operator, lin.J_end_effector, lin.J_wrist_center):
        assert J.shape == (6, 4)
    np.testing.assert_allclose(lin.J_operator[:, 2:], 0.0, atol=1e-14)  # on link 2


def test_jacobian_matches_finite_differences(arm4, arm4_q):
    h = 1e-6
    J = arm4.frame_jacobian(arm4_q, "ee_sensor")
    for i in range(4):
        dq = np.zeros(4)
        dq[i] = h
        fd = (
            arm4.frame_position(arm4_q + dq, "ee_sensor")
            - arm4.frame_position(arm4_q - dq, "ee_sensor")
        ) / (2 * h)
        np.testing.assert_allclose(J[:3, i], fd, atol=1e-8)


def test_gravity_stiffness_is_the_derivative_of_gravity(arm4, arm4_q):
    h = 1e-6
    G = arm4.gravity_stiffness(arm4_q)
    fd = np.column_stack(
        [(arm4.gravity(arm4_q + h * e) - arm4.gravity(arm4_q - h * e)) / (2 * h) for e in np.eye(4)]
    )
    np.testing.assert_allclose(G, fd, atol=1e-6)


def test_cartesian_compliance_is_j_kinv_jt(arm4, arm4_q):
    J = arm4.frame_jacobian(arm4_q, "ee_sensor")
    np.testing.assert_allclose(arm4.cartesian_compliance(arm4_q), J @ J.T)  # K_θ = I (2.36)
    k = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(
        arm4.cartesian_compliance(arm4_q, joint_stiffness=k), J @ np.diag(1 / k) @ J.T
    )


def test_from_urdf_file(tmp_path, arm4_q):
    path = tmp_path / "arm4.urdf"
    path.write_text(four_dof_urdf())
    robot = four_dof_robot()
    from_file = type(robot).from_urdf(
        path,
        stiffness=robot.stiffness,
        damping=robot.damping,
        rotor_inertia=robot.rotor_inertia,
        gains=robot.gains,
        frames=robot.frames,
    )
    np.testing.assert_allclose(from_file.mass_matrix(arm4_q), robot.mass_matrix(arm4_q))
    with pytest.raises(URDFNotFoundError, match=r"missing\.urdf"):
        type(robot).from_urdf(
            tmp_path / "missing.urdf",
            stiffness=1.0,
            damping=0.0,
            rotor_inertia=1.0,
            gains=robot.gains,
            frames=robot.frames,
        )


def test_unknown_frame_in_queries_is_rejected(arm4, arm4_q):
    for query in (arm4.frame_position, arm4.frame_jacobian):
        with pytest.raises(FrameNotFoundError, match="'nowhere'"):
            query(arm4_q, "nowhere")


def test_missing_frame_is_rejected():
    frames = InteractionFrames(operator="nope", end_effector="ee_sensor", wrist_center="wrist")
    with pytest.raises(FrameNotFoundError, match="operator frame 'nope'"):
        four_dof_robot(frames=frames)


@pytest.mark.parametrize("value", [0.0, -5.0, [1.0, 2.0]], ids=["zero", "negative", "length"])
def test_non_positive_stiffness_is_rejected(value):
    with pytest.raises(ParameterError, match="stiffness"):
        four_dof_robot(stiffness=value)


def test_negative_damping_is_rejected():
    with pytest.raises(ParameterError, match="damping"):
        four_dof_robot(damping=-1.0)


@pytest.mark.parametrize(
    "q",
    [[0.0, 0.0, 0.0, 3.0], [0.0, 0.0, 0.0], [0.0, np.nan, 0.0, 0.0]],
    ids=["outside-limits", "wrong-size", "nan"],
)
def test_bad_configuration_is_rejected(arm4, q):
    with pytest.raises(ConfigurationError):
        arm4.linearize(q)


def test_model_without_urdf_must_be_revolute_chain(arm4):
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "free")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    expected = r"joints with more coordinates than velocities: free \(nq = 7, nv = 6\)"
    with pytest.raises(ParameterError, match=expected):
        type(arm4)(
            model=model,
            stiffness=1.0,
            damping=0.0,
            rotor_inertia=1.0,
            gains=arm4.gains,
            frames=arm4.frames,
        )
