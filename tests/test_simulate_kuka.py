"""The nonlinear KUKA LWR 4+ model under the bilateral admittance loop (seed 000, app. 2.9.1)."""

import control
import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import InputTypeError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.simulate import (
    AdmittanceLoop,
    JointOptions,
    KelvinVoigt,
    PrescribedForces,
    Profile,
    SafetyLimits,
    Surface,
    firm_operator,
    simulate_bilateral,
)
from compliant.simulate.bilateral import _BilateralPlant
from compliant.twoport import OuterLoop, TwoPort


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


@pytest.fixture(scope="module")
def q0():
    return np.array(KUKA_LWR4_POSES["stiff"])


def _pulses(amplitude):
    operator = Profile(
        times=[0.02, 0.12, 0.32], values=[[0, 0, 0], [0, 0, amplitude], [0, 0, 0]], shape="smooth"
    )
    environment = Profile(
        times=[0.45, 0.55, 0.75],
        values=[[0, 0, 0], [0, 0, -2 * amplitude], [0, 0, 0]],
        shape="smooth",
    )
    return operator, environment


def test_gravity_alone_holds_the_pose(robot, q0):
    run = simulate_bilateral(robot, q0, AdmittanceLoop.amplification(0.017, 0.005), duration=0.3)
    assert np.abs(run.data.q.values - q0).max() < 1e-10
    assert np.abs(run.data.q_d.values - q0).max() < 1e-12


def test_the_seeds_literal_law_sags_under_gravity(robot, q0):
    """Eq. 2.40 with θ_d of eq. 2.42 settles at q = q_d − K_P⁻¹ (1 + K_T) g(q)."""
    run = simulate_bilateral(
        robot,
        q0,
        AdmittanceLoop.amplification(0.0, 0.005),
        duration=0.6,
        joint=JointOptions(compensation="seed"),
    )
    q_end = run.data.q.values[-1]
    g = robot.gravity(q_end)
    predicted = q0 - (1 + robot.gains.KT) * g / robot.gains.KP
    sag = q_end - q0
    assert np.abs(sag).max() > 1e-3
    assert np.abs(q_end - predicted).max() < 0.01 * np.abs(sag).max()


def test_small_amplitude_reproduces_the_linear_twoport(robot, q0):
    """Port velocities within 1 % of the sampled TwoPort's state space (Padé delay)."""
    operator, environment = _pulses(0.2)
    loop = AdmittanceLoop.amplification(0.017, 0.005)
    run = simulate_bilateral(
        robot,
        q0,
        loop,
        duration=1.0,
        prescribed=PrescribedForces(operator=operator, environment=environment),
    )
    twoport = TwoPort.from_robot(
        robot,
        q0,
        regulator_o=Admittance(gain=0.017, time_constant=0.005),
        amplification=5.0,
        outer_loop=OuterLoop(
            sample_time=1e-3, delay_samples=1, force_filter_bandwidth=2 * np.pi * 100
        ),
    )
    t = run.data.time.values
    U = np.vstack([operator(t)[:, 2], -environment(t)[:, 2]])
    linear = control.forced_response(twoport.axis_state_space("z"), T=t, U=U).outputs
    for name, y in (("operator_velocity", linear[0]), ("environment_velocity", linear[1])):
        v = run.data[name].sel(axis="z").values
        assert np.abs(v - y).max() < 0.01 * np.abs(y).max()
    assert np.abs(linear[0]).max() > 1e-3  # the response is not trivially small


def _port_work(run, operator, environment):
    t = run.data.time.values
    power = (
        operator(t)[:, 2] * run.data.operator_velocity.sel(axis="z").values
        - environment(t)[:, 2] * run.data.environment_velocity.sel(axis="z").values
    )
    return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])


def test_outer_loop_off_is_passive_and_on_it_creates_energy(robot, q0):
    """With the regulators off the work done on the robot never goes negative; with the
    amplification on, a robot pushing the environment three times harder than the operator
    returns more energy than it receives (the loop is active)."""
    operator, environment = _pulses(5.0)
    forces = PrescribedForces(operator=operator, environment=environment)
    off = simulate_bilateral(
        robot, q0, AdmittanceLoop.amplification(0.0, 0.005), duration=1.2, prescribed=forces
    )
    work = _port_work(off, operator, environment)
    assert work.min() > -1e-9 * np.abs(work).max()
    assert work[-1] > 0
    push = Profile(
        times=[0.02, 0.12, 0.6, 0.7], values=[[0, 0, 0], [0, 0, 5.0], [0, 0, 5.0], [0, 0, 0]]
    )
    harder = Profile(
        times=[0.02, 0.12, 0.6, 0.7], values=[[0, 0, 0], [0, 0, 15.0], [0, 0, 15.0], [0, 0, 0]]
    )
    on = simulate_bilateral(
        robot,
        q0,
        AdmittanceLoop.amplification(0.017, 0.005),
        duration=0.8,
        prescribed=PrescribedForces(operator=push, environment=harder),
    )
    assert _port_work(on, push, harder)[-1] < -0.1


def test_analytic_jacobian_matches_finite_differences(robot, q0):
    """The integrator's Jacobian, in contact with the hand on the handle."""
    tool = robot.frame_position(q0, robot.frames.end_effector)
    plant = _BilateralPlant(
        robot,
        q0,
        AdmittanceLoop.amplification(0.017, 0.005),
        JointOptions(),
        firm_operator(),
        Surface(law=KelvinVoigt(stiffness=9.15e4, damping=80.0), height=float(tool[2]) + 1e-3),
        None,
        SafetyLimits(),
    )
    rng = np.random.default_rng(1)
    n = robot.n
    x = np.zeros(plant.n_states)
    x[:n], x[2 * n : 3 * n] = q0, plant.dyn.equilibrium(q0)
    x += (
        1e-3
        * rng.standard_normal(x.size)
        * np.r_[np.ones(2 * n), 1e-2 * np.ones(2 * n), np.ones(6)]
    )
    hold = plant.sample(0, 0.0, x)
    active = np.array([True])
    A = plant.jacobian(0.2, x, hold, active)
    f0 = plant.derivative(0.2, x, hold, active)
    eps = 1e-7
    numeric = np.empty_like(A)
    for j in range(x.size):
        dx = np.zeros(x.size)
        dx[j] = eps
        numeric[:, j] = (
            plant.derivative(0.2, x + dx, hold, active)
            - plant.derivative(0.2, x - dx, hold, active)
        ) / (2 * eps)
    scale = np.abs(numeric).max(axis=1, keepdims=True) + 1e-12
    # exact but for the variation of the port Jacobians (geometric stiffness): small terms
    assert np.abs((A - numeric) / scale).max() < 2e-2
    assert np.isfinite(f0).all()


def test_a_port_cannot_be_driven_twice(robot, q0):
    push, _ = _pulses(1.0)
    with pytest.raises(InputTypeError, match="both"):
        simulate_bilateral(
            robot,
            q0,
            AdmittanceLoop.amplification(0.017, 0.005),
            duration=0.01,
            operator=firm_operator(),
            prescribed=PrescribedForces(operator=push),
        )
