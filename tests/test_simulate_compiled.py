"""The compiled rigid-body dynamics and bilateral loop against pinocchio and the reference path."""

import numpy as np
import pinocchio as pin
import pytest

from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.simulate import (
    AdmittanceLoop,
    JointOptions,
    SafetyLimits,
    Surface,
    chain,
    firm_operator,
    simulate_bilateral,
)
from compliant.simulate.bilateral import _BilateralPlant, _run_dataset
from compliant.simulate.elastic_joint import ElasticJointDynamics
from compliant.simulate.impacts import GAP, SURFACES
from compliant.simulate.integrator import IntegratorSettings, integrate


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


def test_chain_dynamics_match_pinocchio(robot):
    """M(q), h(q, q̇), q̈ and the port frames of the 7-DoF chain with a 3 kg hand, to 1e-10."""
    dyn = ElasticJointDynamics(robot, JointOptions(), hand_mass=3.0)
    model, data = dyn.model, dyn.model.createData()
    rot, trans, axis, mass, com, inertia, gravity = chain.SerialChain.from_model(model).arrays()
    rng = np.random.default_rng(7)
    for _ in range(4):
        q, v = rng.uniform(-2.0, 2.0, 7), rng.normal(0.0, 2.0, 7)
        a, tau = rng.normal(0.0, 5.0, 7), rng.normal(0.0, 30.0, 7)
        R, p, z = chain.kinematics(rot, trans, axis, q)
        M_ref = pin.crba(model, data, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        M = chain.mass_matrix(R, p, z, mass, com, inertia)
        assert np.abs(M - M_ref).max() < 1e-10 * np.abs(M_ref).max()
        h = chain.rnea(R, p, z, mass, com, inertia, -gravity, v, np.zeros(7))
        h_ref = pin.nonLinearEffects(model, data, q, v)
        assert np.abs(h - h_ref).max() < 1e-10 * np.abs(h_ref).max()
        ddq, _ = chain.forward_dynamics(R, p, z, mass, com, inertia, gravity, v, tau)
        ddq_ref = pin.aba(model, data, q, v, tau)
        assert np.abs(ddq - ddq_ref).max() < 1e-10 * np.abs(ddq_ref).max()
        for frame_id in dyn.frames.values():
            frame = model.frames[frame_id]
            joint, offset = frame.parentJoint - 1, np.array(frame.placement.translation)
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            J_ref = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)
            assert np.abs(chain.frame_jacobian(R, p, z, joint, offset) - J_ref).max() < 1e-10
            position = chain.frame_position(R, p, joint, offset)
            assert np.abs(position - data.oMf[frame_id].translation).max() < 1e-12
            pin.forwardKinematics(model, data, q, v, a)
            acc_ref = pin.getFrameClassicalAcceleration(
                model, data, frame_id, pin.LOCAL_WORLD_ALIGNED
            ).linear
            acc = chain.frame_acceleration(R, p, z, joint, offset, v, a)
            assert np.abs(acc - acc_ref).max() < 1e-10 * max(1.0, np.abs(acc_ref).max())


def test_a_branched_model_is_refused(robot):
    model = pin.Model(robot.model)
    model.addJoint(2, pin.JointModelRZ(), pin.SE3.Identity(), "branch")
    with pytest.raises(Exception, match=r"serial chain|one-dimensional"):
        chain.SerialChain.from_model(model)


def test_compiled_run_matches_the_reference_path(robot):
    """An impact on rubber (contact onset located, hand inertia in F_o): the compiled loop and
    integrate() on the pinocchio plant agree to rounding, and repeat to the bit."""
    q0 = np.array(KUKA_LWR4_POSES["stiff"])
    tool = robot.frame_position(q0, robot.frames.end_effector)
    surface = Surface(law=SURFACES["rubber"][0], height=float(tool[2]) - GAP)
    loop = AdmittanceLoop.amplification(0.017, 0.005)
    args = {"duration": 0.4, "operator": firm_operator(), "surface": surface, "substeps": 2}
    fast = simulate_bilateral(robot, q0, loop, **args)
    again = simulate_bilateral(robot, q0, loop, **args)
    plant = _BilateralPlant(
        robot, q0, loop, JointOptions(), firm_operator(), surface, None, SafetyLimits()
    )
    x0 = np.zeros(plant.n_states)
    x0[:7], x0[14:21] = q0, plant.dyn.equilibrium(q0)
    reference = _run_dataset(
        plant, integrate(plant, x0, 0.4, IntegratorSettings(sample_time=1e-3, substeps=2)), loop
    )
    assert len(fast.events) == len(reference.events) >= 1
    onsets = [e.time for e in fast.events], [e.time for e in reference.events]
    assert np.abs(np.subtract(*onsets)).max() < 1e-9
    for name in ("contact_force", "operator_force", "q", "tool_height"):
        a, b = fast.data[name].values, reference.data[name].values
        assert np.abs(a - b).max() <= 1e-7 * np.abs(b).max(), name
        assert np.array_equal(a, again.data[name].values), name
    assert fast.data.contact_force.values.max() > 50.0  # the tool did press on the surface


def test_environment_mass_in_both_paths(robot):
    """A 0.8 kg environment body at the tool: the sensor reads F_e = m_e a_e − (surface push);
    the compiled derivative and Jacobian equal the reference's, which matches finite
    differences."""
    from compliant.simulate import KelvinVoigt, bilateral_kernel

    q0 = np.array(KUKA_LWR4_POSES["stiff"])
    tool = robot.frame_position(q0, robot.frames.end_effector)
    surface = Surface(
        law=KelvinVoigt(stiffness=9.15e4, damping=80.0), height=float(tool[2]) + 1e-3, mass=0.8
    )
    loop = AdmittanceLoop.amplification(0.017, 0.005)
    plant = _BilateralPlant(
        robot, q0, loop, JointOptions(), firm_operator(), surface, None, SafetyLimits()
    )
    rng = np.random.default_rng(3)
    x = np.zeros(plant.n_states)
    x[:7], x[14:21] = q0, plant.dyn.equilibrium(q0)
    x += 1e-3 * rng.standard_normal(x.size) * np.r_[np.ones(14), 1e-2 * np.ones(14), np.ones(6)]
    hold, active = plant.sample(0, 0.0, x), np.array([True])
    f = plant.derivative(0.2, x, hold, active)
    # F_e of the filter's input: m_e a_e minus the surface push, a_e from pinocchio
    n, dyn = 7, plant.dyn
    ddq = f[n : 2 * n]
    a_e = dyn.frame_acceleration("end_effector", x[:n], x[n : 2 * n], ddq)
    dyn.kinematics(x[:n])
    delta = surface.height - dyn.frame_position("end_effector")[2]
    rate = -(dyn.frame_jacobian("end_effector")[2] @ x[n : 2 * n])
    push = surface.law.force(float(delta), float(rate))[0]
    F_e = 0.8 * a_e - np.array([0.0, 0.0, push])
    assert np.abs(f[4 * n + 3 :] - plant.wf * (F_e - x[4 * n + 3 :])).max() < 1e-9 * plant.wf
    model = bilateral_kernel.kernel_model(plant, IntegratorSettings(sample_time=1e-3))
    kin = bilateral_kernel._kinematics(model, x[:n])
    w = bilateral_kernel.workspace(n, model.gravity)
    f_fast = bilateral_kernel._derivative(model, 0.2, x, kin, hold, active, w)
    assert np.abs(f_fast - f).max() < 1e-12 * np.abs(f).max()
    A = plant.jacobian(0.2, x, hold, active)
    eps, numeric = 1e-7, np.empty_like(A)
    for j in range(x.size):
        dx = np.zeros(x.size)
        dx[j] = eps
        numeric[:, j] = (
            plant.derivative(0.2, x + dx, hold, active)
            - plant.derivative(0.2, x - dx, hold, active)
        ) / (2 * eps)
    scale = np.abs(numeric).max(axis=1, keepdims=True) + 1e-12
    assert np.abs((A - numeric) / scale).max() < 2e-2
    A_fast = bilateral_kernel.jacobian(model, 0.2, x, hold, active)
    assert np.abs((A_fast - A) / scale).max() < 1e-8


def test_the_kernel_rebalances_a_stiff_contact(robot):
    """In contact with aluminium (5·10⁶ N/m) the Jacobian's rows span orders of magnitude: the
    compiled balancing (powers of 2) brings ‖D⁻¹AD‖₁ within a factor 2 of LAPACK's gebal."""
    from compliant.simulate import bilateral_kernel
    from compliant.simulate.integrator import balancing

    q0 = np.array(KUKA_LWR4_POSES["stiff"])
    tool = robot.frame_position(q0, robot.frames.end_effector)
    surface = Surface(law=SURFACES["aluminium"][0], height=float(tool[2]) + 1e-4)
    loop = AdmittanceLoop.amplification(0.017, 0.005)
    plant = _BilateralPlant(
        robot, q0, loop, JointOptions(), firm_operator(), surface, None, SafetyLimits()
    )
    x = np.zeros(plant.n_states)
    x[:7], x[14:21] = q0, plant.dyn.equilibrium(q0)
    hold = plant.sample(0, 0.0, x)
    A = plant.jacobian(0.0, x, hold, np.array([True]))

    def norm(scale):
        return np.abs(A * scale[None, :] / scale[:, None]).sum(axis=0).max()

    scale = bilateral_kernel.balancing(A)
    assert np.array_equal(np.exp2(np.round(np.log2(scale))), scale)
    assert norm(scale) < 2.0 * norm(balancing(A))
    assert norm(scale) < 1e-2 * norm(np.ones(A.shape[0]))
