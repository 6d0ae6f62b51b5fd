"""TwoPort: derivation checks, state space, reduction, sampled loop (seed 000, app. 2.9.1)."""

import numpy as np
import pytest

from compliant._frequency import state_space_response
from compliant.controllers import Admittance, LeadLag
from compliant.errors import ConfigurationError, ParameterError, ShapeError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.twoport import DEFAULT_OMEGA, OuterLoop, TwoPort, itae, step_itae
from tests.arm4 import four_dof_robot

W = DEFAULT_OMEGA
REG = Admittance(gain=0.017, time_constant=0.005)


@pytest.fixture(scope="module")
def kuka():
    return kuka_lwr4()


@pytest.fixture(scope="module")
def q0():
    return KUKA_LWR4_POSES["fig_2_13"]


def _relative(a, b):
    return np.linalg.norm(a - b, axis=(-2, -1)) / np.linalg.norm(b, axis=(-2, -1))


@pytest.mark.parametrize("robot_name", ["kuka", "arm4"])
def test_fast_response_equals_state_space(robot_name, kuka, q0, arm4, arm4_q):
    robot, q = (kuka, q0) if robot_name == "kuka" else (arm4, arm4_q)
    tp = TwoPort.from_robot(robot, q, regulator_o=REG)
    ss = tp.state_space()
    assert np.all(ss.poles().real < 0)  # no spurious pole at s = 0 (difference coordinates)
    full = state_space_response(ss.A, ss.B, ss.C, W, ss.D)
    assert _relative(tp.frequency_response(W), full).max() < 1e-8
    ax = tp.axis_state_space("z")
    np.testing.assert_allclose(
        tp.axis_response(W, "z"),
        state_space_response(ax.A, ax.B, ax.C, W, ax.D),
        rtol=1e-8,
        atol=1e-14,
    )


def test_dc_gains_of_the_admittance_regulator(kuka, q0):
    # N(0) = J J_w⁺ and a wrist-centre translation moves the end effector equally:
    # Y_eo(0) = G_o(0) = β_o/c_v, Y_ee(0) = G_e(0) = G_o(0)/5 (docs/twoport.md).
    Y = TwoPort.from_robot(kuka, q0, regulator_o=REG).axis_response([1e-5], "z")[0]
    assert Y[1, 0] == pytest.approx(0.017, rel=1e-6)
    assert Y[1, 1] == pytest.approx(0.017 / 5, rel=1e-6)
    for axis in ("x", "y"):
        Yx = TwoPort.from_robot(kuka, q0, regulator_o=REG).axis_response([1e-5], axis)[0]
        assert Yx[1, 0] == pytest.approx(0.017, rel=1e-6)


def test_grid_evaluation_equals_pointwise(kuka, q0):
    grid = Admittance(
        gain=np.array([0.01, 0.02, 0.03])[:, None], time_constant=np.array([0.005, 0.05])[None, :]
    )
    tp = TwoPort.from_robot(kuka, q0, regulator_o=grid)
    Y = tp.axis_response(W, "z")
    assert Y.shape == (3, 2, 200, 2, 2)
    for i in range(3):
        for j in range(2):
            one = TwoPort.from_robot(kuka, q0, regulator_o=grid.at((i, j)))
            np.testing.assert_allclose(Y[i, j], one.axis_response(W, "z"), rtol=1e-12)


def test_regulators_off_give_a_passive_admittance(kuka, q0):
    off = Admittance(gain=0.0, time_constant=0.01)
    Y = TwoPort.from_robot(kuka, q0, regulator_o=off).frequency_response(W)
    herm = 0.5 * (Y + np.conj(np.swapaxes(Y, -1, -2)))
    lam = np.linalg.eigvalsh(herm)
    assert lam.min() > -1e-9 * np.abs(lam).max()  # positive real on the jω axis
    for axis in ("x", "y", "z"):
        Yx = TwoPort.from_robot(kuka, q0, regulator_o=off).axis_response(W, axis)
        assert np.all(Yx[:, 0, 0].real > 0) and np.all(Yx[:, 1, 1].real > 0)


def test_stiff_joints_tend_to_the_rigid_robot(arm4_q):
    robot = four_dof_robot(stiffness=2e7)
    tp = TwoPort.from_robot(robot, arm4_q, regulator_o=REG)
    lin = tp.linearization
    w = np.logspace(-2, 1, 30)
    s = 1j * w[:, None, None]
    J = np.vstack([lin.J_operator, lin.J_end_effector])
    Pr = (lin.M + lin.B) * s**2 + lin.KD * s + lin.KP + (lin.KT + lin.KS * s) @ (lin.M * s**2)
    Rw = np.linalg.pinv(lin.J_wrist_center)
    g = REG.frequency_response(w)
    G = np.concatenate([g[:, None, None] * np.eye(6), g[:, None, None] / 5 * np.eye(6)], axis=-1)
    rhs = (np.eye(4) + lin.KT + lin.KS * s) @ J.T + lin.KP @ Rw @ G / s
    rigid = s * (J @ np.linalg.solve(Pr, rhs))
    assert _relative(tp.frequency_response(w), rigid).max() < 1e-4


def test_seed_variant_differs_by_the_factor_2_and_s(kuka, q0):
    w = np.logspace(-1, 2, 20)
    phys = TwoPort.from_robot(kuka, q0, regulator_o=REG).basis(w)
    seed = TwoPort.from_robot(kuka, q0, regulator_o=REG, variant="seed").basis(w)
    s = 1j * w[:, None, None]
    np.testing.assert_allclose(seed.Y0, -2.0 / s * phys.Y0, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(seed.N, phys.N / s, rtol=1e-8, atol=1e-14)


def test_sampled_outer_loop(kuka, q0):
    loop = OuterLoop(sample_time=1e-3, delay_samples=1, force_filter_bandwidth=2 * np.pi * 100)
    sampled = TwoPort.from_robot(kuka, q0, regulator_o=REG, outer_loop=loop)
    b = sampled.basis(W)
    expected = (
        np.exp(-2j * W * 1e-3)
        * loop.force_filter_bandwidth
        / (1j * W + loop.force_filter_bandwidth)
    )
    np.testing.assert_allclose(b.path, expected, rtol=1e-14)
    cont = TwoPort.from_robot(kuka, q0, regulator_o=REG).axis_response(W, "z")
    Ys = sampled.axis_response(W, "z")
    assert _relative(Ys, cont)[W < 1].max() < 1e-2  # the loop is slow against 1 kHz
    ax = sampled.axis_state_space("z")  # Padé approximation of the delay
    pade = state_space_response(ax.A, ax.B, ax.C, W, ax.D)
    assert _relative(pade, Ys).max() < 1e-3


def test_model_reduction_removes_negligible_states(kuka, q0):
    red = TwoPort.from_robot(kuka, q0, regulator_o=REG).reduced_axis_model("z")
    assert red.n_removed > 0 and red.system.nstates == red.full.nstates - red.n_removed
    assert red.stable and red.max_relative_error < 1e-6
    assert np.all(red.hankel_singular_values[red.system.nstates :] < 1e-7)


def test_step_response_and_itae(kuka, q0):
    grid = Admittance(gain=np.array([0.01, 0.02]), time_constant=np.array([0.005, 0.02]))
    tp = TwoPort.from_robot(kuka, q0, regulator_o=grid)
    t, y, sp = tp.step_response_eo("z", tau=1.0, n_samples=1001)
    assert y.shape == (2, 1001)
    np.testing.assert_allclose(sp, [0.01, 0.02], rtol=1e-9)
    np.testing.assert_allclose(y[:, -1], sp, rtol=1e-4)  # settled within τ = 1 s
    ci = itae(t, y, sp)
    for i in range(2):
        one = TwoPort.from_robot(kuka, q0, regulator_o=grid.at(i)).axis_state_space("z")
        assert ci[i] == pytest.approx(step_itae(one[1, 0], tau=1.0, n_samples=1001), rel=1e-6)


def test_other_structures(kuka, q0):
    lead = LeadLag(gain=0.02, zero=50.0, pole=200.0)
    Y = TwoPort.from_robot(kuka, q0, regulator_o=lead).axis_response(W, "z")
    assert Y[0, 1, 0] == pytest.approx(0.02 * 50 / 200, rel=1e-4)


def test_bad_inputs(kuka, q0):
    lo, _ = kuka.joint_limits
    with pytest.raises(ConfigurationError):
        TwoPort.from_robot(kuka, lo - 0.1, regulator_o=REG)
    grid = Admittance(gain=np.ones(3), time_constant=0.01)
    with pytest.raises(ShapeError, match="do not broadcast"):
        TwoPort.from_robot(
            kuka, q0, regulator_o=grid, regulator_e=Admittance(gain=np.ones(4), time_constant=0.01)
        )
    with pytest.raises(ShapeError, match="parameter grid"):
        TwoPort.from_robot(kuka, q0, regulator_o=grid).state_space()
    tp = TwoPort.from_robot(kuka, q0, regulator_o=REG)
    with pytest.raises(ParameterError, match="axis"):
        tp.axis_response(W, "w")
    with pytest.raises(ParameterError, match="positive"):
        tp.basis([0.0, 1.0])
    with pytest.raises(ParameterError):
        OuterLoop(sample_time=-1.0)
    with pytest.raises(ParameterError):
        TwoPort.from_robot(kuka, q0, regulator_o=REG, amplification=0.0)


def test_state_space_models_name_their_signals():
    from compliant.controllers import Admittance
    from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4

    tp = TwoPort.from_robot(
        kuka_lwr4(),
        KUKA_LWR4_POSES["fig_2_13"],
        regulator_o=Admittance(gain=0.017, time_constant=0.005),
    )
    sys = tp.axis_state_space("z")
    assert sys.input_labels == ["F_o[z]", "-F_e[z]"]
    assert sys.output_labels == ["V_o[z]", "V_e[z]"]
    full = tp.state_space()
    assert full.input_labels[6] == "-F_e[x]" and full.output_labels[11] == "V_e[rz]"
