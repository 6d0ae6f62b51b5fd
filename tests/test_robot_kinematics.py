"""Inverse kinematics at the wrist centre and the compliance search (seed 000, §2.3, eq. 2.36)."""

import numpy as np
import pinocchio as pin
import pytest

from compliant.errors import ConfigurationError, ParameterError, UnreachableTargetError
from compliant.robots import (
    KUKA_LWR4_POSES,
    find_compliance_configuration,
    kuka_lwr4,
    solve_ik,
    solve_ik_path,
    straight_line,
    wrist_center_step,
)

SEEDS = [0, 1, 2]


@pytest.fixture(scope="module")
def kuka():
    return kuka_lwr4()


def placement(robot, q, frame):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return data.oMf[robot.model.getFrameId(frame)]


def random_inner_q(robot, rng, shrink=0.6):
    lo, hi = robot.joint_limits
    return rng.uniform(shrink * lo, shrink * hi)


@pytest.mark.parametrize("seed", SEEDS)
def test_full_pose_step_is_the_wrist_center_pseudo_inverse(kuka, seed):
    """(X J_w)⁺ e = J_w⁺ X⁻¹ e: the two-port's R applied to the wrist-centre twist (§2.3)."""
    rng = np.random.default_rng(seed)
    q = random_inner_q(kuka, rng)
    e = rng.normal(size=6)
    dq = wrist_center_step(kuka, q, e)
    J_w = kuka.frame_jacobian(q, "lwr_wrist_center")
    r = kuka.frame_position(q, "lwr_ee_sensor") - kuka.frame_position(q, "lwr_wrist_center")
    X_inv = np.eye(6)
    X_inv[:3, 3:] = pin.skew(r)  # [v_w; ω] = [v_f + r × ω; ω]
    np.testing.assert_allclose(dq, np.linalg.pinv(J_w) @ X_inv @ e, atol=1e-10)
    # it moves the end effector by e to first order and is the minimal-norm such step
    J_e = kuka.frame_jacobian(q, "lwr_ee_sensor")
    np.testing.assert_allclose(J_e @ dq, e, atol=1e-10)
    np.testing.assert_allclose(dq, np.linalg.pinv(J_e) @ e, atol=1e-10)


def test_position_step_on_a_four_joint_arm(arm4, arm4_q):
    e = np.array([0.01, -0.02, 0.005])
    dq = wrist_center_step(arm4, arm4_q, e, orientation=False)
    J = arm4.frame_jacobian(arm4_q, "ee_sensor")[:3]
    np.testing.assert_allclose(dq, np.linalg.pinv(J) @ e, atol=1e-12)
    damped = wrist_center_step(arm4, arm4_q, e, orientation=False, damping=0.1)
    np.testing.assert_allclose(
        damped, J.T @ np.linalg.solve(J @ J.T + 0.01 * np.eye(3), e), rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_solve_ik_reaches_a_reachable_pose(kuka, seed):
    rng = np.random.default_rng(seed)
    q_true = random_inner_q(kuka, rng)
    T = placement(kuka, q_true, "lwr_ee_sensor")
    q0 = q_true + rng.normal(scale=0.1, size=7)
    sol = solve_ik(kuka, T.translation, q0, rotation=T.rotation)
    T_sol = placement(kuka, sol.q, "lwr_ee_sensor")
    np.testing.assert_allclose(T_sol.translation, T.translation, atol=1e-12)
    assert np.linalg.norm(pin.log3(T.rotation @ T_sol.rotation.T)) < 1e-12
    assert sol.position_error <= 1e-12 and sol.orientation_error <= 1e-12
    assert sol.iterations < 15  # Newton converges quadratically near the solution
    assert np.linalg.norm(sol.q - q0) <= np.linalg.norm(q_true - q0) + 1e-9  # minimal motion


@pytest.mark.parametrize("seed", SEEDS)
def test_solve_ik_position_only_on_a_four_joint_arm(arm4, seed):
    rng = np.random.default_rng(seed)
    q_true = random_inner_q(arm4, rng)
    target = arm4.frame_position(q_true, "ee_sensor")
    sol = solve_ik(arm4, target, q_true + rng.normal(scale=0.1, size=4))
    np.testing.assert_allclose(arm4.frame_position(sol.q, "ee_sensor"), target, atol=1e-12)
    assert sol.orientation_error == 0.0


def test_path_follows_a_straight_line(arm4, arm4_q):
    p0 = arm4.frame_position(arm4_q, "ee_sensor")
    line = straight_line(p0, p0 + np.array([0.05, 0.03, -0.04]), 11)
    np.testing.assert_allclose(
        np.diff(line, axis=0), np.tile([0.005, 0.003, -0.004], (10, 1)), atol=1e-15
    )
    path = solve_ik_path(arm4, line, arm4_q)
    assert path.start_index == 0 and path.q.shape == (11, 4)
    reached = np.array([arm4.frame_position(q, "ee_sensor") for q in path.q])
    np.testing.assert_allclose(reached, line, atol=1e-12)
    assert np.abs(np.diff(path.q, axis=0)).max() < 0.05  # continuation keeps one branch
    # started in the middle, the same configurations come out
    middle = solve_ik_path(arm4, line, path.q[5], start_index=5)
    np.testing.assert_allclose(middle.q, path.q, atol=1e-9)


def test_unreachable_target_is_reported(arm4, arm4_q):
    with pytest.raises(
        UnreachableTargetError, match=r"did not reach position \[2\.0, 0\.0, 0\.5\]"
    ):
        solve_ik(arm4, [2.0, 0.0, 0.5], arm4_q, max_iter=30)
    line = straight_line([0.3, 0.0, 0.6], [2.0, 0.0, 0.6], 5)
    with pytest.raises(UnreachableTargetError, match="path point"):
        solve_ik_path(arm4, line, arm4_q, max_iter=30)


def test_solution_outside_the_limits_is_refused(arm4):
    """The arm reaches this point only by bending joint 3 beyond its 2.5 rad limit."""
    q_out = np.array([0.0, 0.2, 2.8, 0.0])
    outside = placement(arm4, q_out, "ee_sensor").translation
    with pytest.raises(UnreachableTargetError, match="joint 3"):
        solve_ik(arm4, outside, [0.0, 0.2, 2.4, 0.0])
    inside = placement(arm4, [0.0, 0.2, 2.45, 0.0], "ee_sensor").translation
    solve_ik(arm4, inside, [0.0, 0.2, 2.4, 0.0])  # just inside: fine


def test_task_frame_must_be_on_the_wrist_link(kuka):
    q = KUKA_LWR4_POSES["home"]
    with pytest.raises(ParameterError, match="lwr_operator_sensor"):
        solve_ik(kuka, [0.4, 0.0, 0.6], q, frame="lwr_operator_sensor")


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"position": [0.1, 0.2]}, ParameterError),
        ({"rotation": 2 * np.eye(3)}, ParameterError),
        ({"q0": np.zeros(3)}, ConfigurationError),
        ({"tol": 0.0}, ParameterError),
    ],
    ids=["position-size", "not-a-rotation", "q0-size", "zero-tol"],
)
def test_solve_ik_rejects_bad_input(arm4, arm4_q, kwargs, error):
    args = {"position": [0.3, 0.0, 0.6], "q0": arm4_q} | kwargs
    with pytest.raises(error):
        solve_ik(arm4, **args)


# ----------------------------------------------------------------------------- compliance search


def constraint_null_step(residual, q, h=1e-7):
    A = np.column_stack(
        [(residual(q + h * e) - residual(q - h * e)) / (2 * h) for e in np.eye(q.size)]
    )
    return np.linalg.svd(A)[2][A.shape[0] :]


@pytest.mark.parametrize(
    ("axis", "factor"),
    [("z", 1.2), ("x", 0.8), ([1.0, 1.0, 0.0], 0.8), ([1.0, 1.0, 0.0], 1.2)],
    ids=["z-softer", "x-stiffer", "diagonal-stiffer", "diagonal-softer"],
)
def test_compliance_search_on_a_four_joint_arm(arm4, arm4_q, axis, factor):
    u = np.array([1.0, 0, 0] if axis == "x" else [0, 0, 1.0] if axis == "z" else axis)
    u /= np.linalg.norm(u)
    target = factor * (u @ arm4.cartesian_compliance(arm4_q)[:3, :3] @ u)
    height = arm4.frame_position(arm4_q, "ee_sensor")[2]
    res = find_compliance_configuration(arm4, target, arm4_q, axis=axis, position={"z": height})
    C = arm4.cartesian_compliance(res.q)[:3, :3]  # J K⁻¹ Jᵀ with K = I (eq. 2.36)
    np.testing.assert_allclose(u @ C @ u, target, rtol=1e-9)
    np.testing.assert_allclose(res.compliance, target, rtol=1e-9)
    np.testing.assert_allclose(res.position[2], height, atol=1e-10)
    np.testing.assert_allclose(arm4.frame_position(res.q, "ee_sensor"), res.position, atol=1e-14)
    lo, hi = arm4.joint_limits
    np.testing.assert_allclose(res.limit_margin, np.min(np.minimum(res.q - lo, hi - res.q)))
    np.testing.assert_allclose(res.objective, np.sum((res.q / hi) ** 8))


def test_compliance_search_with_joint_stiffness(arm4, arm4_q):
    k = np.array([1.0, 2.0, 3.0, 4.0])
    C_ref = arm4.cartesian_compliance(arm4_q, joint_stiffness=k)[2, 2]
    res = find_compliance_configuration(arm4, 1.1 * C_ref, arm4_q, joint_stiffness=k)
    C = arm4.cartesian_compliance(res.q, joint_stiffness=k)[2, 2]
    np.testing.assert_allclose(C, 1.1 * C_ref, rtol=1e-9)


def test_compliance_search_finds_a_constrained_minimum(kuka):
    """At the solution the limit objective does not decrease along the constraint set."""
    R = np.diag([-1.0, 1.0, -1.0])
    q0 = KUKA_LWR4_POSES["home"] + np.array([0.5, 0, -0.5, 0, 0.5, 0, -0.5])
    res = find_compliance_configuration(
        kuka, 0.25, q0, axis="z", position={"y": 0.0, "z": 0.2}, rotation=R
    )
    assert res.orientation_error < 1e-10
    np.testing.assert_allclose(res.position[1:], [0.0, 0.2], atol=1e-10)
    np.testing.assert_allclose(kuka.cartesian_compliance(res.q)[2, 2], 0.25, rtol=1e-9)
    hi = kuka.joint_limits[1]

    def residual(q):
        T = placement(kuka, q, "lwr_ee_sensor")
        c = kuka.cartesian_compliance(q)[2, 2]
        return np.concatenate(
            [[c - 0.25], T.translation[1:] - [0, 0.2], pin.log3(T.rotation @ R.T)]
        )

    def objective(q):
        return np.sum((q / hi) ** 8)

    tangent = constraint_null_step(residual, res.q)
    assert tangent.shape == (1, 7)  # 6 equality constraints on 7 joints
    for step in (1e-3, -1e-3):
        q = res.q + step * tangent[0]
        for _ in range(5):  # back onto the constraint set
            A = np.column_stack(
                [(residual(q + 1e-7 * e) - residual(q - 1e-7 * e)) / 2e-7 for e in np.eye(7)]
            )
            q = q - np.linalg.pinv(A) @ residual(q)
        assert np.abs(residual(q)).max() < 1e-10
        assert objective(q) > res.objective


def test_unreachable_compliance_is_reported(arm4, arm4_q):
    with pytest.raises(UnreachableTargetError, match="compliance 100"):
        find_compliance_configuration(arm4, 100.0, arm4_q, position={"z": 1.0})


@pytest.mark.parametrize(
    "kwargs",
    [
        {"compliance": -0.1},
        {"axis": "w"},
        {"axis": [0.0, 0.0, 0.0]},
        {"position": {"q": 0.1}},
        {"limit_exponent": 3},
    ],
    ids=["negative", "unknown-axis", "zero-axis", "unknown-coordinate", "odd-exponent"],
)
def test_compliance_search_rejects_bad_input(arm4, arm4_q, kwargs):
    args = {"compliance": 0.1, "q0": arm4_q} | kwargs
    with pytest.raises(ParameterError):
        find_compliance_configuration(arm4, **args)
