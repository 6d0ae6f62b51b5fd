"""ManipulatorModel: the linearized manipulator and actuators (seed 001, ch. 4, app. C)."""

import control
import numpy as np
import pytest

from compliant import ManipulatorModel
from compliant.errors import NonFiniteError, ParameterError, ShapeError, SingularMatrixError
from compliant.reproduce.kazerooni_data import EXAMPLE_6_1, EXAMPLE_6_2

CASE1 = EXAMPLE_6_1["case 1"]


def test_example_6_1_matrices_with_actuators():
    p = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=[8.0, 10.0])
    assert p.A.shape == (6, 6) and p.B.shape == (6, 2) and p.L.shape == (6, 2)
    np.testing.assert_allclose(p.A[2:4, 4:6], CASE1.printed["A_manipulator_block"], rtol=5e-4)
    np.testing.assert_allclose(p.A[4:, 4:], np.diag([-8.0, -10.0]))
    np.testing.assert_allclose(p.B[4:], np.diag([8.0, 10.0]))
    np.testing.assert_allclose(p.L[2:4], np.linalg.solve(CASE1.M, CASE1.Jc.T))
    np.testing.assert_allclose(p.C, np.hstack([np.eye(2), np.zeros((2, 4))]))


def test_example_6_2_actuator_coupling():
    c = EXAMPLE_6_2["case 1"]
    p = ManipulatorModel(M=c.M, Jc=c.Jc, actuator_bandwidths=c.actuator_bandwidths)
    np.testing.assert_allclose(np.diag(p.A[2:4, 4:6]), c.printed["A_manipulator_block"], rtol=5e-4)


def test_fast_actuator_model_is_c1():
    p = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc)
    assert p.n_states == 4 and not p.has_actuators
    np.testing.assert_allclose(p.B[2:], np.linalg.inv(CASE1.M))
    np.testing.assert_allclose(p.L[2:], np.linalg.solve(CASE1.M, CASE1.Jc.T))


def test_gravity_and_torque_map_enter_a_and_b():
    GR = np.array([[2.0, 0.5], [0.5, 1.0]])
    Ts = np.array([[1.0, 0.0], [1.0, 1.0]])
    p = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, GR=GR, Ts=Ts, actuator_bandwidths=[8.0, 10.0])
    np.testing.assert_allclose(p.A[2:4, :2], -np.linalg.solve(CASE1.M, GR))
    np.testing.assert_allclose(p.A[2:4, 4:], np.linalg.solve(CASE1.M, Ts))
    lam = p.open_loop_eigenvalues
    mech = np.sqrt(-np.linalg.eigvals(np.linalg.solve(CASE1.M, GR)).astype(complex))
    expected = np.concatenate([mech, -mech, [-8.0, -10.0]])
    for x in expected:  # ±√eig(−M⁻¹GR) and the actuator poles −λ_a
        assert np.min(np.abs(lam - x)) < 1e-9 * np.abs(expected).max()


def test_plants_are_python_control_and_load_plant_is_exact():
    p = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, GR=np.eye(2), actuator_bandwidths=[8.0, 10.0])
    Gp, Gp0 = p.plant(), p.load_plant()
    assert isinstance(Gp, control.StateSpace) and Gp0.nstates == 4
    w = np.logspace(-1, 2, 20)
    full = control.StateSpace(p.A, p.L, p.C, 0).frequency_response(w).complex
    np.testing.assert_allclose(Gp0.frequency_response(w).complex, full, rtol=1e-10)


def test_singular_inertia_is_rejected():
    with pytest.raises(SingularMatrixError, match="M is singular"):
        ManipulatorModel(M=np.ones((2, 2)), Jc=np.eye(2))


def test_singular_jacobian_is_rejected():
    with pytest.raises(SingularMatrixError, match="Jc is singular"):
        ManipulatorModel(M=np.eye(2), Jc=[[1.0, 2.0], [2.0, 4.0]])


def test_singular_torque_map_is_rejected():
    with pytest.raises(SingularMatrixError, match="Ts is singular"):
        ManipulatorModel(M=np.eye(2), Jc=np.eye(2), Ts=np.zeros((2, 2)))


def test_mismatched_jacobian_is_rejected():
    with pytest.raises(ShapeError, match="Jc must be 2x2"):
        ManipulatorModel(M=np.eye(2), Jc=np.eye(3))


@pytest.mark.parametrize(
    ("bw", "error"),
    [([8.0], ShapeError), ([8.0, -1.0], ParameterError)],
    ids=["wrong-length", "negative"],
)
def test_bad_actuator_bandwidths_are_rejected(bw, error):
    with pytest.raises(error, match="actuator_bandwidths"):
        ManipulatorModel(M=np.eye(2), Jc=np.eye(2), actuator_bandwidths=bw)


def test_non_finite_gravity_is_rejected():
    with pytest.raises(NonFiniteError, match="GR"):
        ManipulatorModel(M=np.eye(2), Jc=np.eye(2), GR=[[np.inf, 0.0], [0.0, 1.0]])
