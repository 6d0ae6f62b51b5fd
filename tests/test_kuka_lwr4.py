"""KUKA LWR 4+ model: data file, URDF, kinematics, dynamics, poses and joint-controller design."""

import numpy as np
import pinocchio as pin
import pytest
import scipy.signal as ss

from compliant.errors import (
    CompliantError,
    ConfigurationError,
    FrameNotFoundError,
    ParameterError,
    UnknownPoseError,
)
from compliant.robots import (
    KUKA_LWR4_POSES,
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
    design_kuka_lwr4_gains,
    find_kuka_lwr4_stiff_pose,
    kuka_lwr4,
    kuka_lwr4_trajectory,
    kuka_lwr4_urdf,
    solve_ik,
    solve_kuka_lwr4_trajectory,
    straight_line,
)
from compliant.robots.kuka_lwr4 import load_kuka_lwr4_data

DATA = load_kuka_lwr4_data()
FRAMES = ["lwr_operator_sensor", "lwr_ee_sensor", "lwr_wrist_center"]
SEEDS = [0, 1, 2]


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


@pytest.fixture(scope="module")
def model():
    return pin.buildModelFromXML(kuka_lwr4_urdf())


def random_q(rng, n=1):
    lo = np.array(DATA["kinematics"]["position_limits"]["lower"])
    hi = np.array(DATA["kinematics"]["position_limits"]["upper"])
    return rng.uniform(lo, hi, size=(n, 7))


def frame_placement(model, q, frame):
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)]


# ----------------------------------------------------------------------------- data file


def test_every_number_has_a_source_or_an_assumption():
    def walk(node, covered, path):
        if isinstance(node, dict):
            covered = covered or "source" in node or "assumption" in node
            for key, value in node.items():
                yield from walk(value, covered, f"{path}.{key}")
        elif isinstance(node, list):
            for i, value in enumerate(node):
                yield from walk(value, covered, f"{path}[{i}]")
        elif isinstance(node, int | float) and not isinstance(node, bool) and not covered:
            yield path

    assert list(walk(DATA, False, "")) == []


def test_load_returns_a_fresh_copy():
    d = load_kuka_lwr4_data()
    d["links"]["mass"]["value"][0] = -1.0
    assert load_kuka_lwr4_data()["links"]["mass"]["value"][0] > 0


# ----------------------------------------------------------------------------- URDF / model


def test_urdf_has_seven_revolute_joints_with_the_data_limits(model):
    assert model.nq == model.nv == 7
    assert all(j.shortname().startswith("JointModelR") for j in model.joints[1:])
    kin = DATA["kinematics"]
    np.testing.assert_allclose(model.lowerPositionLimit, kin["position_limits"]["lower"])
    np.testing.assert_allclose(model.upperPositionLimit, kin["position_limits"]["upper"])
    np.testing.assert_allclose(model.upperPositionLimit, np.radians(kin["position_limits"]["deg"]))
    np.testing.assert_allclose(model.velocityLimit, kin["velocity_limits"]["value"])
    np.testing.assert_allclose(model.effortLimit, kin["torque_limits"]["value"])
    for frame in FRAMES:
        assert model.existFrame(frame)


def test_total_mass(model):
    links = sum(DATA["links"]["mass"]["value"])
    np.testing.assert_allclose(links, 17.29, atol=0.01)  # Gaz et al. (2016)
    np.testing.assert_allclose(pin.computeTotalMass(model), links, rtol=1e-9)
    base = model.inertias[0].mass
    np.testing.assert_allclose(base, DATA["base"]["mass"]["value"])


def test_dh_lengths_at_zero_configuration(model):
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(7))
    z = [data.oMi[i].translation[2] for i in range(1, 8)]
    np.testing.assert_allclose(z[1], 0.3105)  # shoulder (axis 2)
    np.testing.assert_allclose(z[3] - z[1], 0.40)  # shoulder to elbow
    np.testing.assert_allclose(z[5] - z[3], 0.39)  # elbow to wrist
    np.testing.assert_allclose(
        frame_placement(model, np.zeros(7), "lwr_link_7").translation[2], 1.1785
    )


@pytest.mark.parametrize("link", range(1, 8), ids=lambda i: f"link{i}")
def test_link_inertia_is_physically_consistent(model, link):
    inertia = model.inertias[link]
    assert inertia.mass > 0
    principal = np.linalg.eigvalsh(inertia.inertia)
    assert principal.min() > 0
    a, b, c = np.sort(principal)
    assert a + b >= c * (1 - 1e-12)  # the other two inequalities hold for sorted values


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_is_symmetric_positive_definite(robot, seed):
    rng = np.random.default_rng(seed)
    for q in random_q(rng, 50):
        M = robot.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 1e-5


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("seed", SEEDS)
def test_frame_jacobian_matches_finite_differences(robot, model, frame, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.joint_limits
    q = np.clip(random_q(rng)[0], lo + 1e-3, hi - 1e-3)
    J = robot.frame_jacobian(q, frame)
    h = 1e-6
    J_fd = np.zeros((6, 7))
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        plus, minus = frame_placement(model, q + dq, frame), frame_placement(model, q - dq, frame)
        J_fd[:3, i] = (plus.translation - minus.translation) / (2 * h)
        J_fd[3:, i] = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
    np.testing.assert_allclose(J[:3], J_fd[:3], atol=1e-6)
    np.testing.assert_allclose(J[3:], J_fd[3:], atol=1e-6)


@pytest.mark.parametrize("seed", SEEDS)
def test_wrist_center_is_the_spherical_wrist_centre(robot, seed):
    rng = np.random.default_rng(seed)
    q = random_q(rng)[0]
    p = robot.frame_position(q, "lwr_wrist_center")
    for q_wrist in random_q(rng, 5)[:, 4:]:
        q2 = q.copy()
        q2[4:] = q_wrist
        np.testing.assert_allclose(robot.frame_position(q2, "lwr_wrist_center"), p, atol=1e-12)
    J = robot.frame_jacobian(q, "lwr_wrist_center")
    np.testing.assert_allclose(J[:3, 4:], 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(J, tol=1e-6) == 6


@pytest.mark.parametrize("seed", SEEDS)
def test_operator_frame_is_on_link_4(robot, seed):
    q = random_q(np.random.default_rng(seed))[0]
    J = robot.frame_jacobian(q, "lwr_operator_sensor")
    np.testing.assert_array_equal(J[:, 4:], 0.0)
    assert np.abs(J[:, :4]).max() > 0.1


# ----------------------------------------------------------------------------- poses


@pytest.mark.parametrize("name", ["home", "fig_2_13", "stiff"])
def test_named_poses_are_within_limits_and_regular(robot, name):
    q = KUKA_LWR4_POSES[name]
    robot.check_configuration(q)
    assert not q.flags.writeable
    for frame in ("lwr_ee_sensor", "lwr_wrist_center"):
        assert np.linalg.svd(robot.frame_jacobian(q, frame), compute_uv=False).min() > 0.1


def test_trajectory_is_a_horizontal_line_along_x_with_the_tool_down(robot, model):
    traj = DATA["fig_2_13_trajectory"]
    Q = kuka_lwr4_trajectory()
    assert Q.shape == (20, 7)
    for q in Q:
        robot.check_configuration(q)
    placements = [frame_placement(model, q, "lwr_ee_sensor") for q in Q]
    p = np.array([T.translation for T in placements])
    tol = traj["ik"]["tolerance_m"]
    assert np.all(np.diff(p[:, 0]) > 0)
    np.testing.assert_allclose(p[:, 0], traj["ee_position_x"], atol=tol)
    np.testing.assert_allclose(np.diff(p[:, 0]), np.diff(p[:, 0]).mean(), atol=tol)
    np.testing.assert_allclose(p[:, 1], traj["ee_position_y"], atol=tol)
    np.testing.assert_allclose(p[:, 2], traj["ee_position_z"], atol=tol)
    R = np.array(traj["ee_rotation"])
    np.testing.assert_allclose(R[:, 2], [0, 0, -1])  # tool down
    for T in placements:
        assert np.linalg.norm(pin.log3(R @ T.rotation.T)) < tol
    # elbow up and one redundancy branch: the arm stays in the x-z plane
    np.testing.assert_allclose(Q[:, [0, 2, 4, 6]], 0.0, atol=1e-12)
    assert np.all(np.abs(np.diff(Q, axis=0)).max(axis=0) < 0.15)


def test_fig_2_13_pose_is_the_middle_of_the_trajectory(model):
    x = DATA["fig_2_13_trajectory"]["ee_position_x"]
    T = frame_placement(model, KUKA_LWR4_POSES["fig_2_13"], "lwr_ee_sensor")
    np.testing.assert_allclose(T.translation, [0.5 * (x[0] + x[-1]), 0.0, 0.2], atol=1e-12)


def test_stiff_pose_z_compliance(robot):
    C = robot.cartesian_compliance(KUKA_LWR4_POSES["stiff"])
    documented = DATA["poses"]["stiff"]["z_compliance"]
    np.testing.assert_allclose(C[2, 2], documented, rtol=1e-6)
    np.testing.assert_allclose(C[2, 2], 0.2, rtol=0.05)  # seed 000, section 2.6.2
    C_traj = [robot.cartesian_compliance(q)[2, 2] for q in kuka_lwr4_trajectory()]
    assert np.all(np.diff(C_traj) > 0)  # moving out along x softens z


def test_unknown_pose_names_the_known_ones():
    with pytest.raises(UnknownPoseError, match=r"'stif'.*\['fig_2_13', 'home', 'stiff'\]"):
        KUKA_LWR4_POSES["stif"]
    with pytest.raises(KeyError):  # still a KeyError for mapping code
        KUKA_LWR4_POSES["Home"]
    assert issubclass(UnknownPoseError, CompliantError)
    assert sorted(KUKA_LWR4_POSES) == ["fig_2_13", "home", "stiff"]
    assert len(KUKA_LWR4_POSES) == 3 and "home" in KUKA_LWR4_POSES
    assert "nowhere" not in KUKA_LWR4_POSES and KUKA_LWR4_POSES.get("nowhere") is None
    np.testing.assert_array_equal(dict(KUKA_LWR4_POSES)["home"], KUKA_LWR4_POSES["home"])
    with pytest.raises(TypeError):
        KUKA_LWR4_POSES["home"] = np.zeros(7)  # read-only mapping


# ----------------------------------------------------------------------------- regeneration


def test_trajectory_is_regenerated_by_wrist_center_inverse_kinematics():
    """Fig. 2.13: the stored 20 configurations come out of the library's IK (§2.3, §2.6.1)."""
    traj = DATA["fig_2_13_trajectory"]
    x = traj["ee_position_x"]
    line = straight_line([x[0], 0.0, 0.2], [x[-1], 0.0, 0.2], 20)
    np.testing.assert_allclose(line[:, 0], x, rtol=0, atol=1e-15)
    path = solve_kuka_lwr4_trajectory()
    np.testing.assert_allclose(path.positions, line)
    assert path.start_index == 9  # the point next to fig_2_13 (x = 0.60 m lies between 9 and 10)
    np.testing.assert_allclose(path.q, kuka_lwr4_trajectory(), rtol=0, atol=1e-10)
    assert path.position_error.max() <= 1e-12 and path.orientation_error.max() <= 1e-12


def test_fig_2_13_pose_is_regenerated_from_home(robot):
    R = np.array(DATA["fig_2_13_trajectory"]["ee_rotation"])
    sol = solve_ik(robot, [0.60, 0.0, 0.20], KUKA_LWR4_POSES["home"], rotation=R)
    np.testing.assert_allclose(sol.q, KUKA_LWR4_POSES["fig_2_13"], rtol=0, atol=1e-10)


def test_stiff_pose_is_regenerated_by_the_compliance_search(robot):
    """§2.6.2: C_zz = 0.2 m/N (eq. 2.36, K_θ = I), tool down at y = 0, z = 0.2 m."""
    res = find_kuka_lwr4_stiff_pose()
    # the optimum is flat to first order along its one-dimensional constraint set
    np.testing.assert_allclose(res.q, KUKA_LWR4_POSES["stiff"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(robot.cartesian_compliance(res.q)[2, 2], 0.2, rtol=1e-9)
    np.testing.assert_allclose(res.position[0], 0.457, atol=5e-4)  # documented x
    np.testing.assert_allclose(res.position[1:], [0.0, 0.2], atol=1e-10)
    np.testing.assert_allclose(np.degrees(res.limit_margin), 10.7, atol=0.05)
    assert res.orientation_error < 1e-10


def test_gains_are_regenerated_by_the_pole_placement_rule():
    """The stored gains are the documented rule's output to six significant digits."""
    design = design_kuka_lwr4_gains()
    ctrl = DATA["joint_controller"]
    for name in ("KP", "KD", "KT", "KS"):
        # half a unit in the sixth significant digit
        np.testing.assert_allclose(
            getattr(design.gains, name), ctrl[name]["value"], rtol=5e-6, atol=0, err_msg=name
        )
    np.testing.assert_array_equal(design.active_damping, ctrl["design"]["active_damping"])
    stored = np.array(ctrl["closed_loop_poles_at_fig_2_13"]["value"])  # (7, 2 pairs, re/im)
    upper = design.closed_loop_poles[:, [1, 3]]  # one pole of each pair, slow pair first
    np.testing.assert_allclose(upper.real, stored[..., 0], rtol=1e-5)
    np.testing.assert_allclose(upper.imag, stored[..., 1], rtol=1e-5)
    np.testing.assert_allclose(
        design.mode_frequency_hz,
        DATA["elastic_joint"]["stiffness"]["two_mass_resonance_hz_at_fig_2_13"],
        atol=0.005,
    )
    np.testing.assert_allclose(
        design.link_inertia,
        DATA["elastic_joint"]["stiffness"]["reference_link_inertia_M_ii_at_fig_2_13"],
        rtol=5e-6,
    )


# ----------------------------------------------------------------------------- joint model


def _single_joint(robot, i, M_ii):
    K, D, B = robot.stiffness[i], robot.damping[i], robot.rotor_inertia[i]
    g = robot.gains
    A = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [-K / M_ii, K / M_ii, -D / M_ii, D / M_ii],
            [K / B, -K / B, D / B, -D / B],
        ]
    )  # x = [q, θ, q̇, θ̇]
    Bu = np.array([[0.0], [0.0], [0.0], [1 / B]])
    F = np.array(  # τ_m = −F x (eq. 2.40 with τ = K (θ − q))
        [[-g.KT[i] * K, g.KP[i] + g.KT[i] * K, -g.KS[i] * K, g.KD[i] + g.KS[i] * K]]
    )
    return A, Bu, F


def test_joint_resonances_at_the_reference_pose(robot):
    M = np.diag(robot.mass_matrix(KUKA_LWR4_POSES["fig_2_13"]))
    K, B = robot.stiffness, robot.rotor_inertia
    f_r = np.sqrt(K * (1 / B + 1 / M)) / (2 * np.pi)
    documented = DATA["elastic_joint"]["stiffness"]
    np.testing.assert_allclose(f_r, documented["two_mass_resonance_hz_at_fig_2_13"], atol=0.01)
    np.testing.assert_allclose(
        np.sqrt(K / M) / (2 * np.pi), documented["locked_rotor_resonance_hz_at_fig_2_13"], atol=0.01
    )
    assert np.all((f_r[:4] > 10) & (f_r[:4] < 30))  # joints carrying the arm
    assert np.all(f_r[4:] > 100)  # wrist joints: light links, stiff drives
    zeta = DATA["elastic_joint"]["damping"]["joint_damping_ratio"]
    np.testing.assert_allclose(robot.damping, 2 * zeta * np.sqrt(K * B * M / (B + M)), rtol=1e-5)


@pytest.mark.parametrize("joint", range(7), ids=lambda i: f"joint{i + 1}")
def test_single_joint_closed_loop_matches_the_documented_design(robot, joint):
    design = DATA["joint_controller"]["design"]
    M = np.diag(robot.mass_matrix(KUKA_LWR4_POSES["fig_2_13"]))
    A, Bu, F = _single_joint(robot, joint, M[joint])
    poles = np.linalg.eigvals(A - Bu @ F)
    poles = poles[np.argsort(np.abs(poles))]
    wn, zeta = np.abs(poles), -poles.real / np.abs(poles)
    np.testing.assert_allclose(wn[:2] / (2 * np.pi), design["slow_pair_hz"], rtol=1e-3)
    np.testing.assert_allclose(zeta[:2], design["slow_pair_damping"], atol=1e-3)
    if design["active_damping"][joint]:
        np.testing.assert_allclose(
            zeta[2:], design["mode_pair_damping_joints_with_active_damping"], atol=1e-3
        )
    else:
        assert zeta[2:].min() > 0.02
    documented = DATA["joint_controller"]["closed_loop_poles_at_fig_2_13"]
    np.testing.assert_allclose(zeta[::2], documented["damping_ratio"][joint], atol=1e-3)
    # the loop sampled at 1 kHz with a zero-order hold stays stable
    dt = DATA["outer_loop"]["fri_sample_time"]["value"]
    Ad, Bd, *_ = ss.cont2discrete((A, Bu, np.eye(4), np.zeros((4, 1))), dt)
    assert np.abs(np.linalg.eigvals(Ad - Bd @ F)).max() < 0.99
    # and the continuous loop is stable over the whole configuration set
    for q in kuka_lwr4_trajectory():
        A, Bu, F = _single_joint(robot, joint, robot.mass_matrix(q)[joint, joint])
        assert np.linalg.eigvals(A - Bu @ F).real.max() < 0


@pytest.mark.parametrize("pose", ["home", "fig_2_13", "stiff", "trajectory"])
def test_coupled_joint_loop_is_stable(robot, pose):
    Qs = kuka_lwr4_trajectory() if pose == "trajectory" else [KUKA_LWR4_POSES[pose]]
    for q in Qs:
        lin = robot.linearize(q)
        n = lin.n
        Minv, Binv = np.linalg.inv(lin.M), np.linalg.inv(lin.B)
        Z, eye = np.zeros((n, n)), np.eye(n)
        # τ_m = −KP θ − KD θ̇ − KT K (θ − q) − KS K (θ̇ − q̇); gravity compensated (eq. 2.42)
        Fq, Fth = -lin.KT @ lin.K, lin.KP + lin.KT @ lin.K
        Fqd, Fthd = -lin.KS @ lin.K, lin.KD + lin.KS @ lin.K
        A = np.block(
            [
                [Z, Z, eye, Z],
                [Z, Z, Z, eye],
                [-Minv @ lin.K, Minv @ lin.K, -Minv @ lin.D1, Minv @ lin.D1],
                [
                    Binv @ (lin.K - Fq),
                    -Binv @ (lin.K + Fth),
                    Binv @ (lin.D1 - Fqd),
                    -Binv @ (lin.D1 + Fthd),
                ],
            ]
        )
        assert np.linalg.eigvals(A).real.max() < 0


# ----------------------------------------------------------------------------- API and errors


def test_overrides_replace_only_what_is_given(robot):
    soft = kuka_lwr4(stiffness=0.5 * robot.stiffness, name="soft")
    np.testing.assert_allclose(soft.stiffness, 0.5 * robot.stiffness)
    np.testing.assert_array_equal(soft.damping, robot.damping)
    assert soft.name == "soft"
    gains = JointControllerGains(KP=1000.0, KD=10.0, KT=0.0, KS=0.0)
    other = kuka_lwr4(gains=gains, damping=0.0, rotor_inertia=1.0)
    np.testing.assert_array_equal(other.gains.KP, np.full(7, 1000.0))
    np.testing.assert_array_equal(other.damping, 0.0)
    np.testing.assert_array_equal(other.rotor_inertia, 1.0)


@pytest.mark.parametrize(
    "kwargs",
    [{"stiffness": -1}, {"damping": -1.0}, {"rotor_inertia": 0.0}, {"stiffness": np.ones(6)}],
    ids=["negative-K", "negative-D1", "zero-B", "wrong-length"],
)
def test_bad_parameters_raise(kwargs):
    with pytest.raises(ParameterError):
        kuka_lwr4(**kwargs)


def test_configuration_outside_limits_raises(robot):
    q = KUKA_LWR4_POSES["home"].copy()
    q[1] = np.radians(121.0)
    with pytest.raises(ConfigurationError, match="joint 2"):
        robot.linearize(q)


def test_missing_frame_raises(robot):
    with pytest.raises(FrameNotFoundError):
        ElasticJointRobot.from_urdf(
            kuka_lwr4_urdf(),
            stiffness=robot.stiffness,
            damping=robot.damping,
            rotor_inertia=robot.rotor_inertia,
            gains=robot.gains,
            frames=InteractionFrames(
                operator="lwr_operator_sensor",
                end_effector="no_such_frame",
                wrist_center="lwr_wrist_center",
            ),
        )
