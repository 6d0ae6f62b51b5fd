"""Impedance controller synthesis (seed 001, ch. 5, app. C–D): algebra, properties, errors."""

import numpy as np
import pytest
import scipy.optimize
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from compliant import (
    LinearEnvironment,
    ManipulatorModel,
    TargetImpedance,
    design_impedance_controller,
    force_free_inertia,
    ideal_contact_eigenvalues,
    satisfies_theorem_2,
)
from compliant.design.impedance_design import _eigenstructure
from compliant.errors import (
    DefectiveImpedanceError,
    ParameterError,
    PoleCollisionError,
    ShapeError,
    SingularEigenvectorMatrixError,
)
from compliant.reproduce.kazerooni_data import EXAMPLE_6_1

CASE1 = EXAMPLE_6_1["case 1"]
CASE2 = EXAMPLE_6_1["case 2"]
OMEGA = np.logspace(-2, 3, 80)


def _case1(alpha=5.0, fast=False):
    bw = None if fast else CASE1.actuator_bandwidths
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=bw)
    target = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    return design_impedance_controller(plant, target, alpha=None if fast else alpha)


def test_case_1_structure_u11_is_v_and_u22_is_identity():
    d = _case1()
    V = d.target.joint_space_eigenvectors(CASE1.Jc)
    np.testing.assert_allclose(d.U[:4, :4], V, atol=1e-12)
    np.testing.assert_allclose(d.U[4:, 4:], np.eye(2), atol=1e-12)
    np.testing.assert_allclose(d.actuator_poles, [-40.0, -50.0])
    assert d.G.dtype == float and d.G.shape == (2, 6) and d.Gd.shape == (2, 2)
    np.testing.assert_allclose(d.G @ d.U, -d.m, atol=1e-9)  # m_i = −G u_i (eq. 5.16)


def test_gd_equals_closed_form_5_40():
    GR = np.array([[3.0, 1.0], [1.0, 2.0]])
    Ts = np.array([[1.0, 0.0], [0.5, 1.0]])
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, GR=GR, Ts=Ts, actuator_bandwidths=[8, 10])
    d = design_impedance_controller(
        plant, TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K), alpha=5.0
    )
    G1, G3 = d.G[:, :2], d.G[:, 4:]
    Tsi = np.linalg.inv(Ts)
    Gd = ((G3 + np.eye(2)) @ Tsi @ GR + G1) @ np.linalg.inv(CASE1.Jc) @ np.linalg.inv(CASE1.K) - (
        G3 + np.eye(2)
    ) @ Tsi @ CASE1.Jc.T
    np.testing.assert_allclose(d.Gd, Gd, rtol=1e-9, atol=1e-9)


def test_gd_equals_c5_for_fast_actuators():
    GR = np.array([[3.0, 1.0], [1.0, 2.0]])
    Ts = np.array([[1.0, 0.0], [0.5, 1.0]])
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, GR=GR, Ts=Ts)
    d = design_impedance_controller(plant, TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K))
    G1 = d.G[:, :2]
    Gd = np.linalg.solve(Ts, GR + Ts @ G1) @ np.linalg.inv(CASE1.Jc) @ np.linalg.inv(
        CASE1.K
    ) - np.linalg.solve(Ts, CASE1.Jc.T)  # eq. C.5, from the DC condition 5.37, with Ts⁻¹ on Jcᵀ
    np.testing.assert_allclose(d.Gd, Gd, rtol=1e-9, atol=1e-9)


def test_fast_actuators_achieve_the_target_at_every_frequency():
    d = _case1(fast=True)
    np.testing.assert_allclose(
        d.compliance_response(OMEGA), d.target.frequency_response(OMEGA), rtol=1e-9, atol=1e-12
    )


def test_force_free_inertia_removes_the_feedforward():
    plant = ManipulatorModel(M=CASE2.M, Jc=CASE2.Jc)
    J = force_free_inertia(plant)
    np.testing.assert_allclose(J, CASE2.printed["J"], rtol=5e-3)  # eq. 5.41, case 2
    d = design_impedance_controller(plant, TargetImpedance(J=J, C=CASE2.C, K=CASE2.K))
    assert np.abs(d.Gd).max() < 1e-10 * np.abs(d.G).max()
    np.testing.assert_allclose(force_free_inertia(plant, gamma=2.0), 2 * J)  # eq. 5.42
    with pytest.raises(ParameterError):
        force_free_inertia(plant, gamma=0.0)


def test_case_2_without_feedforward_converges_as_alpha_grows():
    plant = ManipulatorModel(M=CASE2.M, Jc=CASE2.Jc, actuator_bandwidths=[8.0, 10.0])
    target = TargetImpedance(J=force_free_inertia(plant), C=CASE2.C, K=CASE2.K)
    band = OMEGA[OMEGA <= 0.6283]
    dev = [
        design_impedance_controller(plant, target, alpha=a)
        .without_feedforward()
        .target_deviation(band)
        .max()
        for a in (10.0, 100.0, 1000.0)
    ]
    assert dev[0] > dev[1] > dev[2]
    assert 0.08 < dev[2] / dev[1] < 0.12  # ∝ 1/α: a factor 10 per decade of α


def test_closed_loop_state_space_matches_compliance_response():
    d = _case1()
    fr = d.closed_loop().frequency_response(OMEGA).complex
    np.testing.assert_allclose(np.moveaxis(fr, -1, 0), d.compliance_response(OMEGA), rtol=1e-9)


def test_coupled_eigenvalues_equal_ideal_contact_when_target_is_exact():
    d = _case1(fast=True)
    env = LinearEnvironment(
        J_e=np.diag([0.01, 0.02]), C_e=np.diag([0.5, 1.0]), K_e=np.diag([30.0, 100.0])
    )
    assert satisfies_theorem_2(d.target, env)
    lam = d.coupled_eigenvalues(env)
    ideal = ideal_contact_eigenvalues(d.target, env)
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(ideal), rtol=1e-7)
    assert np.all(ideal.real < 0)


def test_coupled_eigenvalues_with_actuators_detect_instability():
    d = _case1(alpha=5.0)
    soft = LinearEnvironment(J_e=np.zeros((2, 2)), C_e=np.zeros((2, 2)), K_e=np.eye(2))
    assert np.all(d.coupled_eigenvalues(soft).real < 0)
    # A very stiff wall drives the loop unstable although the ideal contact is stable.
    stiff = LinearEnvironment(J_e=np.zeros((2, 2)), C_e=np.zeros((2, 2)), K_e=1e5 * np.eye(2))
    assert np.all(ideal_contact_eigenvalues(d.target, stiff).real < 0)
    assert np.any(d.coupled_eigenvalues(stiff).real > 0)
    with pytest.raises(ShapeError):
        d.coupled_eigenvalues(LinearEnvironment(J_e=np.eye(3), C_e=np.eye(3), K_e=np.eye(3)))


def test_robustness_is_sigma_min_of_return_difference():
    d = _case1()
    w = np.array([0.5, 5.0, 50.0, 500.0])
    loop = d.loop_transfer(w)
    Go = np.eye(2) + np.linalg.inv(loop)
    np.testing.assert_allclose(
        d.robustness(w), np.linalg.svd(Go, compute_uv=False)[:, -1], rtol=1e-10
    )


# --- errors -------------------------------------------------------------------------------


def test_defective_target_is_rejected():
    plant = ManipulatorModel(M=np.eye(2), Jc=np.eye(2))
    target = TargetImpedance(J=np.eye(2), C=2 * np.eye(2), K=np.eye(2))  # critically damped
    with pytest.raises(DefectiveImpedanceError, match="defective"):
        design_impedance_controller(plant, target)


def test_actuator_pole_on_a_target_eigenvalue_is_rejected():
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=[8.0, 10.0])
    target = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    with pytest.raises(PoleCollisionError, match="target eigenvalue"):
        design_impedance_controller(plant, target, actuator_poles=[target.eigenvalues[0], -50.0])


def test_actuator_pole_on_an_open_loop_eigenvalue_is_rejected():
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=[8.0, 10.0])
    target = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    with pytest.raises(PoleCollisionError, match="open-loop eigenvalue"):
        design_impedance_controller(plant, target, alpha=1.0)  # −λ_a are open-loop poles


def test_singular_eigenvector_matrix_is_rejected():
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=[8.0, 10.0])
    target = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)

    def det_u(s):
        return np.linalg.det(_eigenstructure(plant, target, np.array([-40.0, s]))[1]).real

    # det U changes sign between -15.22 and -15.26: U is singular at a pole that is
    # neither a target nor an open-loop eigenvalue (the full-rank argument of §5.2.3 fails).
    s = scipy.optimize.brentq(det_u, -15.22, -15.26, xtol=1e-14)
    with pytest.raises(SingularEigenvectorMatrixError, match="singular"):
        design_impedance_controller(plant, target, actuator_poles=[-40.0, s])


def test_pole_specification_errors():
    plant = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=[8.0, 10.0])
    fast = ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc)
    target = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    with pytest.raises(ParameterError, match="exactly one"):
        design_impedance_controller(plant, target)
    with pytest.raises(ParameterError, match="only to plants with actuator"):
        design_impedance_controller(fast, target, alpha=5.0)
    with pytest.raises(ParameterError, match="self-conjugate"):
        design_impedance_controller(plant, target, actuator_poles=[-40 + 1j, -40 + 2j])
    with pytest.raises(ShapeError, match="dimension"):
        design_impedance_controller(ManipulatorModel(M=np.eye(3), Jc=np.eye(3)), target)


# --- properties on random plants ----------------------------------------------------------


@st.composite
def designs(draw, fast=False):
    n = draw(st.integers(2, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n))
    M = X @ X.T + n * np.eye(n)
    Jc = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    Y = rng.normal(size=(n, n))
    GR = 0.5 * (Y + Y.T)
    Ts = np.eye(n) + np.tril(0.3 * rng.normal(size=(n, n)), -1)
    bw = None if fast else rng.uniform(20.0, 60.0, n)
    plant = ManipulatorModel(M=M, Jc=Jc, GR=GR, Ts=Ts, actuator_bandwidths=bw)
    J = np.diag(rng.uniform(0.5, 2.0, n))
    K = J * np.diag(rng.uniform(1.0, 5.0, n)) ** 2
    target = TargetImpedance.from_damping_ratio(J=J, K=K, zeta=rng.uniform(1.1, 2.0, n))
    alpha = None if fast else draw(st.floats(3.0, 10.0))
    return design_impedance_controller(plant, target, alpha=alpha)


PROPERTY = settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


@PROPERTY
@given(designs())
def test_assigned_eigenvalues_and_eigenvectors(d):
    n = d.plant.n
    lam = d.closed_loop_eigenvalues
    S = d.assigned_eigenvalues
    for s in S:
        assert np.min(np.abs(lam - s)) < 1e-6 * np.abs(S).max()
    # The dominant closed-loop eigenvectors' manipulator part spans V, column by column.
    V = d.target.joint_space_eigenvectors(d.plant.Jc)
    vals, vecs = np.linalg.eig(d.A_cl)
    for k, lam_k in enumerate(d.target.eigenvalues):
        x = vecs[: 2 * n, np.argmin(np.abs(vals - lam_k))]
        sv = np.linalg.svd(np.column_stack([x, V[:, k]]), compute_uv=False)
        assert sv[-1] < 1e-6 * sv[0]
    assert d.G.dtype == float and np.all(np.isfinite(d.G))


@PROPERTY
@given(designs())
def test_static_compliance_is_inverse_stiffness(d):
    np.testing.assert_allclose(
        d.compliance_response([0.0])[0],
        np.linalg.inv(d.target.K),
        rtol=1e-7,
        atol=1e-9 * np.abs(np.linalg.inv(d.target.K)).max(),
    )


@PROPERTY
@given(designs(fast=True))
def test_force_free_inertia_gives_zero_feedforward_with_fast_actuators(d):
    target = TargetImpedance.from_damping_ratio(
        J=force_free_inertia(d.plant), K=d.target.K, zeta=1.3
    )
    d2 = design_impedance_controller(d.plant, target)
    assert np.abs(d2.Gd).max() <= 1e-8 * np.abs(d2.G).max()


@PROPERTY
@given(designs())
def test_deviation_from_target_decreases_with_alpha(d):
    """Theorem 5.3.1: Jc G_cl → G_t on the operating range as the actuator poles go left."""
    w = np.logspace(-2, np.log10(0.5 * np.abs(d.target.eigenvalues).min()), 30)
    alpha0 = abs(d.actuator_poles[0].real / d.plant.actuator_bandwidths[0])
    dev = [
        design_impedance_controller(d.plant, d.target, alpha=alpha0 * f).target_deviation(w).max()
        for f in (1.0, 4.0, 16.0)
    ]
    assert dev[0] > dev[1] > dev[2]
