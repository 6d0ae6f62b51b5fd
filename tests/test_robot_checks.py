"""Checks made when a robot is linearized: unstable joint loops and singular configurations."""

import dataclasses
import warnings

import numpy as np
import pytest

from compliant.errors import SingularConfigurationWarning, UnstableModelError
from compliant.robots import KUKA_LWR4_POSES, JointControllerGains, kuka_lwr4, kuka_lwr4_trajectory
from compliant.robots.joint_loop import joint_loop_polynomial, unstable_joint_loops


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


def test_the_kuka_poses_are_regular_and_their_joint_loops_stable(robot):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for q in (*KUKA_LWR4_POSES.values(), *kuka_lwr4_trajectory()):
            robot.linearize(q)


def test_a_stretched_arm_warns_with_the_frame_named(robot):
    with pytest.warns(SingularConfigurationWarning) as record:
        robot.linearize(np.zeros(7))
    messages = " ".join(str(r.message) for r in record)
    assert "end-effector frame 'lwr_ee_sensor'" in messages
    assert "wrist-center frame 'lwr_wrist_center'" in messages


def test_an_undamped_joint_loop_is_refused_with_the_joints_named(robot):
    g = robot.gains
    # Joint 3 alone loses all damping: no K_D, K_S, K_T and no spring damper.
    KD, KS, KT = g.KD.copy(), g.KS.copy(), g.KT.copy()
    KD[2] = KS[2] = KT[2] = 0.0
    damping = robot.damping.copy()
    damping[2] = 0.0
    bad = dataclasses.replace(
        robot, damping=damping, gains=JointControllerGains(KP=g.KP, KD=KD, KT=KT, KS=KS)
    )
    with pytest.raises(UnstableModelError, match=r"joint 3 \(lwr_joint_3\)") as info:
        bad.linearize(KUKA_LWR4_POSES["fig_2_13"])
    assert "joint 2" not in str(info.value) and "joint 4" not in str(info.value)


def test_unstable_joint_loops_agrees_with_routh_hurwitz():
    # a(s) = M B s⁴ + a3 s³ + a2 s² + a1 s + a0 is Hurwitz iff all a > 0,
    # a3 a2 > a4 a1 and a3 a2 a1 > a4 a1² + a3² a0 (independent of the root solver).
    rng = np.random.default_rng(7)
    M, B, K = rng.uniform(0.1, 2, 200), rng.uniform(0.1, 2, 200), rng.uniform(1e3, 1e4, 200)
    D1 = rng.uniform(0, 0.5, 200)
    gains = np.stack(
        [rng.uniform(10, 1e3, 200), rng.uniform(0, 2, 200), rng.uniform(-1.5, 1, 200),
         rng.uniform(0, 1e-3, 200)], axis=-1
    )  # fmt: skip
    flagged = {i for i, _ in unstable_joint_loops(M, B, K, D1, gains)}
    for i in range(200):
        a4, a3, a2, a1, a0 = joint_loop_polynomial(M[i], B[i], K[i], D1[i], gains[i])
        hurwitz = (
            min(a4, a3, a2, a1, a0) > 0
            and a3 * a2 > a4 * a1
            and a3 * a2 * a1 > a4 * a1**2 + a3**2 * a0
        )
        assert (i not in flagged) == hurwitz, i
    assert 0 < len(flagged) < 200


def test_the_pinocchio_data_is_reused_and_not_pickled(robot):
    import pickle

    q = KUKA_LWR4_POSES["fig_2_13"]
    first = robot.data
    robot.mass_matrix(q)
    robot.frame_jacobian(q, robot.frames.end_effector)
    assert robot.data is first
    # Results do not depend on the order of queries through the shared Data.
    p1 = robot.frame_position(q, robot.frames.end_effector)
    robot.frame_position(np.zeros(7), robot.frames.end_effector)
    np.testing.assert_array_equal(robot.frame_position(q, robot.frames.end_effector), p1)
    copy = pickle.loads(pickle.dumps(robot))
    assert "_pin_data" not in copy.__dict__
    np.testing.assert_allclose(copy.mass_matrix(q), robot.mass_matrix(q), rtol=0, atol=0)


def test_result_records_hold_read_only_arrays(robot):
    from compliant.robots import design_joint_gains

    design = design_joint_gains(robot, KUKA_LWR4_POSES["fig_2_13"])
    for array in (design.mode_frequency_hz, design.closed_loop_poles, design.active_damping):
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0
