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
