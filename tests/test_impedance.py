"""TargetImpedance: state space, response and eigenstructure (seed 001, ch. 2–3, app. A–B)."""

import control
import numpy as np
import pytest

from compliant import TargetImpedance
from compliant.errors import (
    NonFiniteError,
    NotPositiveDefiniteError,
    ParameterError,
    ShapeError,
    SingularMatrixError,
    UnstableTargetError,
)
from compliant.impedance import modal_matrix
from compliant.reproduce.kazerooni_data import APPENDIX_B, EXAMPLE_6_1

CASE1 = EXAMPLE_6_1["case 1"]
CASE2 = EXAMPLE_6_1["case 2"]
OMEGA = np.logspace(-2, 3, 50)


def test_state_space_matches_closed_form_frequency_response():
    t = TargetImpedance(J=CASE2.J, C=CASE2.C, K=CASE2.K)
    assert t.A_t.shape == (4, 4) and t.B_t.shape == (4, 2) and t.C_t.shape == (2, 4)
    Gt = t.frequency_response(OMEGA)
    assert Gt.shape == (50, 2, 2)
    direct = np.array([t.C_t @ np.linalg.solve(1j * w * np.eye(4) - t.A_t, t.B_t) for w in OMEGA])
    np.testing.assert_allclose(Gt, direct, rtol=1e-10)
    fr = t.state_space().frequency_response(OMEGA)
    np.testing.assert_allclose(np.moveaxis(fr.complex, -1, 0), Gt, rtol=1e-10)


def test_dc_gain_is_static_compliance():
    t = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    np.testing.assert_allclose(t.frequency_response([0.0])[0], np.linalg.inv(CASE1.K), rtol=1e-12)


def test_eigenvalues_and_latent_vectors_solve_the_matrix_polynomial():
    t = TargetImpedance(J=CASE2.J, C=CASE2.C, K=CASE2.K)
    for lam, q in zip(t.eigenvalues, t.latent_vectors.T, strict=True):
        D = t.J * lam**2 + t.C * lam + t.K
        assert np.linalg.norm(D @ q) < 1e-10 * np.linalg.norm(D)  # eq. 3.5
        assert np.isclose(np.linalg.norm(q), 1.0)
    Z = t.eigenvectors
    np.testing.assert_allclose(t.A_t @ Z, Z * t.eigenvalues, atol=1e-9)  # eq. 3.1
    # Printed case-1 eigenvalues (inputs printed to 4–5 digits: 0.5 %).
    np.testing.assert_allclose(
        np.sort(TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K).eigenvalues),
        np.sort(CASE1.printed["Lambda"]),
        rtol=5e-3,
    )


def test_joint_space_eigenvectors_are_case_1_V():
    t = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    V = t.joint_space_eigenvectors(CASE1.Jc)
    # Diagonal target: q_i are unit vectors, so V matches the print up to the sign of each
    # column (eq. 3.5 defines q_i up to a factor): align that sign per column, then compare
    # signed values.
    order = [int(np.argmin(abs(t.eigenvalues - p))) for p in CASE1.printed["Lambda"]]
    printed = CASE1.printed["V"]
    V = V[:, order].real
    V = V * np.sign(np.sum(V * printed, axis=0))
    np.testing.assert_allclose(V, printed, rtol=5e-3)


@pytest.mark.parametrize(
    ("J", "C", "K", "simple"),
    [
        (np.eye(2), 3 * np.eye(2), 2 * np.eye(2), True),  # repeated but semisimple
        (np.eye(2), 2 * np.eye(2), np.eye(2), False),  # critically damped: Jordan blocks
        (np.diag([1.0, 2.0]), np.diag([3.0, 1.0]), np.diag([2.0, 5.0]), True),  # distinct
        (np.eye(1), 2 * np.eye(1), np.eye(1), False),
    ],
    ids=["semisimple", "critical", "distinct", "scalar-critical"],
)
def test_is_simple(J, C, K, simple):
    assert TargetImpedance(J=J, C=C, K=K).is_simple() is simple


def test_stability_and_theorem_1():
    t1 = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    assert t1.is_stable() and t1.satisfies_theorem_1()
    t2 = TargetImpedance(J=CASE2.J, C=CASE2.C, K=CASE2.K)
    # Case 2: C is not symmetric, yet the target is stable (Theorem 1 is only sufficient).
    assert t2.is_stable() and not t2.satisfies_theorem_1()
    with pytest.raises(UnstableTargetError, match="C and K"):
        TargetImpedance(J=np.eye(1), C=-np.eye(1), K=np.eye(1))


def test_operating_range_solves_inequality_2_3():
    t = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    beta = 0.5
    w0 = t.operating_range(beta)
    assert np.isnan(w0[0, 1]) and np.isnan(w0[1, 0])  # k_ij = 0: (2.4) cannot hold
    for i in range(2):
        s = 1j * w0[i, i]
        lhs = abs(t.J[i, i] * s**2 + t.C[i, i] * s)
        assert np.isclose(lhs, beta * abs(t.K[i, i]), rtol=1e-12)
    assert t.operating_frequency(beta) == pytest.approx(np.nanmin(np.diag(w0)))
    assert t.operating_frequency(0.9) > t.operating_frequency(0.5)
    with pytest.raises(ParameterError, match="beta"):
        t.operating_range(1.5)


def test_appendix_b_damping_matrix():
    ex = APPENDIX_B
    R, omega2 = modal_matrix(ex.J, ex.K)
    np.testing.assert_allclose(R.T @ ex.J @ R, np.eye(2), atol=1e-12)  # B.19
    # The columns of R are defined up to sign (B.19): align the sign per column, compare signed.
    R = R * np.sign(np.sum(R * ex.printed["R"], axis=0))
    np.testing.assert_allclose(R, ex.printed["R"], rtol=5e-3)
    np.testing.assert_allclose(omega2, np.diag(ex.printed["RtKR"]), rtol=5e-3)
    t = TargetImpedance.from_damping_ratio(J=ex.J, K=ex.K, zeta=1.2)
    np.testing.assert_allclose(t.C, ex.printed["C"], rtol=5e-3)
    np.testing.assert_allclose(
        np.sort(t.eigenvalues), np.sort(ex.printed["eigenvalues"]), rtol=5e-3
    )
    # Rᵀ C R = 2 ξ Ω (B.23): modal damping is exact.
    np.testing.assert_allclose(R.T @ t.C @ R, np.diag(2 * 1.2 * np.sqrt(omega2)), atol=1e-12)
    assert np.all(t.eigenvalues.imag == 0) and t.is_simple() and t.satisfies_theorem_1()


def test_from_damping_ratio_per_mode():
    t = TargetImpedance.from_damping_ratio(
        J=np.diag([1.0, 4.0]), K=np.diag([4.0, 4.0]), zeta=[0.5, 2.0]
    )
    # Modes: ω = 1 (second coordinate) with ζ = 0.5, ω = 2 (first) with ζ = 2.
    assert np.isclose(t.C[1, 1] / (2 * 4.0 * 1.0), 0.5)
    assert np.isclose(t.C[0, 0] / (2 * 1.0 * 2.0), 2.0)
    with pytest.raises(ShapeError):
        TargetImpedance.from_damping_ratio(J=np.eye(2), K=np.eye(2), zeta=[1.0, 1.0, 1.0])
    with pytest.raises(ParameterError, match="zeta"):
        TargetImpedance.from_damping_ratio(J=np.eye(2), K=np.eye(2), zeta=-1.0)
    with pytest.raises(NotPositiveDefiniteError, match="K must be positive definite"):
        TargetImpedance.from_damping_ratio(J=np.eye(2), K=-np.eye(2), zeta=1.0)


def test_non_square_matrix_is_rejected():
    with pytest.raises(ShapeError, match="J must be square"):
        TargetImpedance(J=np.ones((2, 3)), C=np.eye(2), K=np.eye(2))


def test_mismatched_sizes_are_rejected():
    with pytest.raises(ShapeError, match="C must be 2x2"):
        TargetImpedance(J=np.eye(2), C=np.eye(3), K=np.eye(2))


def test_non_finite_entries_are_rejected():
    with pytest.raises(NonFiniteError, match="K"):
        TargetImpedance(J=np.eye(2), C=np.eye(2), K=np.array([[1.0, np.nan], [0.0, 1.0]]))


@pytest.mark.parametrize("name", ["J", "K"])
def test_singular_inertia_or_stiffness_is_rejected(name):
    mats = {"J": np.eye(2), "C": np.eye(2), "K": np.eye(2)}
    mats[name] = np.array([[1.0, 1.0], [1.0, 1.0]])
    with pytest.raises(SingularMatrixError, match=f"{name} is singular"):
        TargetImpedance(**mats)


def test_state_space_is_python_control():
    t = TargetImpedance(J=CASE1.J, C=CASE1.C, K=CASE1.K)
    sys = t.state_space()
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_allclose(np.sort(sys.poles()), np.sort(t.eigenvalues), rtol=1e-10)
