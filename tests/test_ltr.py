"""Tests of loop transfer recovery by eigenstructure assignment (seed 001, ch. 7)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.linalg import block_diag
from scipy.optimize import linear_sum_assignment

from compliant.design.ltr import (
    LTRObserver,
    design_ltr_observer,
    loop_transfer_function,
    transmission_zeros,
)
from compliant.errors import (
    DependentEigenvectorsError,
    NonFiniteError,
    ParameterError,
    PoleCollisionError,
    RecoveryNotGuaranteedWarning,
    ShapeError,
    SingularMatrixError,
    UncontrollableError,
    UnobservableError,
)
from compliant.reproduce.kazerooni_data import CHAPTER_7 as EX

OMEGA = np.logspace(-2, 2, 60)


def max_rel_mismatch(computed: np.ndarray, expected: np.ndarray) -> float:
    """Largest |computed - expected| / |expected| after pairing the two sets one to one."""
    computed, expected = np.asarray(computed, complex), np.asarray(expected, complex)
    assert computed.shape == expected.shape, (computed, expected)
    if computed.size == 0:
        return 0.0
    cost = np.abs(computed[:, None] - expected[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.abs(expected[cols])))


def system_matrix(A, B, C, s):
    n, m = B.shape
    return np.block([[s * np.eye(n) - A, B], [C, np.zeros((m, m))]])


@pytest.fixture(scope="module")
def observer() -> LTRObserver:
    return design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [-30.0, -36.0])


def plant_with_zeros(rng: np.random.Generator, zero_block: np.ndarray, m: int = 2):
    """Random (A, B, C) whose finite transmission zeros are the eigenvalues of zero_block.

    In coordinates [η; ξ] with y = ξ and B = [0; B2], the zero dynamics is η' = A11 η, so
    the zeros are eig(A11); a random similarity hides the structure.
    """
    j = zero_block.shape[0]
    n = j + m
    A = rng.standard_normal((n, n))
    Q = rng.standard_normal((j, j)) + 2 * np.eye(j)
    A[:j, :j] = Q @ zero_block @ np.linalg.inv(Q)
    B = np.vstack([np.zeros((j, m)), rng.standard_normal((m, m)) + 2 * np.eye(m)])
    C = np.hstack([np.zeros((m, j)), np.eye(m)])
    T = rng.standard_normal((n, n)) + 3 * np.eye(n)
    Ti = np.linalg.inv(T)
    return T @ A @ Ti, T @ B, C @ Ti


def random_spectrum(rng: np.random.Generator, size: int, low: float, high: float):
    """A real block with random real eigenvalues or a complex pair in -[low, high]."""
    values, blocks = [], []
    while len(values) < size:
        a = -rng.uniform(low, high)
        if size - len(values) >= 2 and rng.random() < 0.5:
            b = rng.uniform(0.1, 0.5) * high
            values += [a + 1j * b, a - 1j * b]
            blocks.append(np.array([[a, b], [-b, a]]))
        else:
            values.append(a)
            blocks.append(np.array([[a]]))
    return np.array(values), block_diag(*blocks)


# --- transmission zeros ---------------------------------------------------------------


def test_chapter_7_zeros_and_directions():
    tz = transmission_zeros(EX.A, EX.B, EX.C)
    # The zeros are exact: det C (sI - A)^-1 B ∝ (s + 1)(4s + 1).
    assert_allclose(tz.zeros, EX.printed["zeros"], rtol=1e-9)
    assert_allclose(tz.input_directions, EX.printed["w"], atol=1e-12)
    assert_allclose(tz.state_directions, EX.printed["v_finite"], atol=1e-12)
    for s, z, w in zip(tz.zeros, tz.state_directions, tz.input_directions, strict=True):
        # Sign convention of eq. 7.12 and, since s is no eigenvalue of A, eq. 7.18.
        assert np.linalg.norm(np.concatenate([z, -w]) @ system_matrix(EX.A, EX.B, EX.C, s)) < 1e-12
        assert_allclose(z, w @ EX.C @ np.linalg.inv(s * np.eye(4) - EX.A), atol=1e-12)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 7), m=st.integers(1, 3))
def test_zeros_agree_with_python_control(seed, n, m):
    rng = np.random.default_rng(seed)
    m = min(m, n)
    A, B, C = rng.standard_normal((n, n)), rng.standard_normal((n, m)), rng.standard_normal((m, n))
    tz = transmission_zeros(A, B, C)
    assert max_rel_mismatch(tz.zeros, control.StateSpace(A, B, C, 0).zeros()) < 1e-7
    P_norm = np.linalg.norm(system_matrix(A, B, C, 0.0))
    for s, z, w in zip(tz.zeros, tz.state_directions, tz.input_directions, strict=True):
        y = np.concatenate([z, -w])
        residual = np.linalg.norm(y @ system_matrix(A, B, C, s))
        assert residual <= 1e-10 * (P_norm + abs(s)) * np.linalg.norm(y)
        assert np.linalg.norm(w) == pytest.approx(1.0)


@pytest.mark.parametrize("n", [3, 6, 8], ids=lambda n: f"n={n}")
def test_high_relative_degree_gives_no_spurious_zeros(n):
    # y = x1 + 0.5 x2 on a chain of integrators: one zero at -2, n - 1 zeros at infinity. A
    # threshold on the QZ output of the undeflated pencil reports spurious finite zeros
    # here after a similarity transform (|beta/alpha| ~ eps^(1/n)).
    A, B, C = np.diag(np.ones(n - 1), 1), np.eye(n)[:, -1:], np.eye(n)[:1] + 0.5 * np.eye(n)[1:2]
    T = np.random.default_rng(n).standard_normal((n, n)) + 2 * np.eye(n)
    Ti = np.linalg.inv(T)
    assert_allclose(transmission_zeros(T @ A @ Ti, T @ B, C @ Ti).zeros, [-2.0], rtol=1e-8)


def test_semisimple_multiple_zero_gets_independent_directions():
    # diag((s+1)/((s+2)(s+3)), (s+1)/((s+4)(s+5))): zero -1 of multiplicity 2 and null space
    # of dimension 2, so n independent left eigenvectors exist (§7.5).
    b, c = np.array([[0.0], [1.0]]), np.array([[1.0, 1.0]])
    A = block_diag([[0.0, 1.0], [-6.0, -5.0]], [[0.0, 1.0], [-20.0, -9.0]])
    B, C = block_diag(b, b), block_diag(c, c)
    tz = transmission_zeros(A, B, C)
    assert_allclose(tz.zeros, [-1.0, -1.0], rtol=1e-9)
    assert np.linalg.matrix_rank(tz.input_directions) == 2
    obs = design_ltr_observer(A, B, C, np.ones((2, 4)), [-20.0, -30.0])
    assert max_rel_mismatch(np.linalg.eigvals(A - obs.H @ C), [-1, -1, -20, -30]) < 1e-8


# --- the example of section 7.6 --------------------------------------------------------


def test_chapter_7_observer(observer):
    A, C, H = EX.A, EX.C, observer.H
    assert_allclose(observer.observer_poles, [-1.0, -0.25, -30.0, -36.0], rtol=1e-12)
    assert_allclose(observer.left_eigenvectors[:2], EX.printed["v_finite"], atol=1e-12)
    # The printed v3, v4 have 4 decimals.
    assert_allclose(observer.left_eigenvectors[2:], EX.printed["v_infinite"], atol=5e-4)
    # H is exact (the printed H[3, 1] = 0.9 is a misprint for 9: with 0.9, -36 is not an
    # eigenvalue of A - HC).
    assert_allclose(H, EX.printed["H"], rtol=1e-9, atol=1e-12)
    assert max_rel_mismatch(np.linalg.eigvals(A - H @ C), observer.observer_poles) < 1e-9
    V, W, mu = observer.left_eigenvectors, observer.input_directions, observer.observer_poles
    assert_allclose(V @ (A - H @ C), mu[:, None] * V, atol=1e-10)  # eq. 7.5
    assert_allclose(V @ H, -W, atol=1e-10)  # eq. 7.43
    assert not observer.mirrored


def test_chapter_7_state_feedback_loop():
    # The printed G is rounded to 4 digits; rounding it (±5e-5 per entry) moves the loop
    # zero -1.3675 over [-1.375, -1.352] and the pole -6.12 by a similar amount. The
    # printed G gives -4.3287 (0.04 %) and -1.3636 (0.28 %), and poles within 0.4 %.
    loop_zeros = transmission_zeros(EX.A, EX.B, EX.G).zeros
    assert max_rel_mismatch(loop_zeros, EX.printed["loop_zeros"]) < 5e-3
    feedback_poles = np.linalg.eigvals(EX.A - EX.B @ EX.G)
    assert max_rel_mismatch(feedback_poles, EX.printed["state_feedback_poles"]) < 5e-3


@pytest.mark.parametrize(
    ("poles", "row"), list(EX.table_7_1.items()), ids=[str(k) for k in EX.table_7_1]
)
def test_table_7_1(poles, row):
    zeros, eigenvalues = row
    obs = design_ltr_observer(EX.A, EX.B, EX.C, EX.G, poles)
    # The zeros of K(s) reproduce to ~0.3 %. Its eigenvalues to ~1 %: the table was computed
    # with another velocity feedback B_v G_v than the printed one (docs/kazerooni.md).
    poles_k = obs.compensator_poles()
    assert max_rel_mismatch(obs.compensator_zeros(), zeros) < 5e-3
    assert max_rel_mismatch(poles_k, eigenvalues) < 1e-2
    # H_p C_v = I makes A - BG - HC block lower triangular: the two fast eigenvalues are
    # exactly those of diag(μ₃, μ₄) - B_v G_v.
    fast = np.linalg.eigvals(np.diag(poles) - EX.B[2:] @ EX.G[:, 2:])
    assert max_rel_mismatch(poles_k[np.abs(poles_k) > 2], fast) < 1e-12
    # Corollary 2: two eigenvalues of K(s) cancel the plant zeros; with v_i = z_i and
    # z_i B = 0 they are eigenvalues of A - BG - HC exactly, not only in the limit.
    assert max_rel_mismatch(poles_k[np.abs(poles_k) < 2], EX.printed["zeros"]) < 1e-8


def test_recovery_improves_as_remaining_poles_move_left():
    # Fig. 7-6: the farther mu_3, mu_4, the closer K G_p is to G (sI - A)^-1 B.
    omega = np.logspace(-2, 0, 200)
    errors = []
    for scale in (1.0, 3.0, 9.0):
        obs = design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [-10.0 * scale, -12.0 * scale])
        recovered, target = obs.loop_transfer(omega)
        rel = np.linalg.norm(recovered - target, 2, axis=(1, 2)) / np.linalg.norm(
            target, 2, axis=(1, 2)
        )
        errors.append(rel.max())
    assert errors[0] > errors[1] > errors[2]


# --- frequency responses ---------------------------------------------------------------


def test_loop_transfer_function_matches_python_control():
    expected = np.moveaxis(control.StateSpace(EX.A, EX.B, EX.G, 0)(1j * OMEGA), -1, 0)
    got = loop_transfer_function(EX.A, EX.B, EX.G, OMEGA)
    assert got.shape == (OMEGA.size, 2, 2)
    assert_allclose(got, expected, rtol=1e-10)


def test_loop_transfer_and_singular_values(observer):
    recovered, target = observer.loop_transfer(OMEGA)
    K = np.moveaxis(observer.compensator()(1j * OMEGA), -1, 0)
    Gp = np.moveaxis(control.StateSpace(EX.A, EX.B, EX.C, 0)(1j * OMEGA), -1, 0)
    assert recovered.shape == target.shape == (OMEGA.size, 2, 2)
    assert_allclose(recovered, K @ Gp, rtol=1e-9)
    assert_allclose(target, loop_transfer_function(EX.A, EX.B, EX.G, OMEGA), rtol=1e-12)
    sv_recovered, sv_target = observer.loop_singular_values(OMEGA)
    assert sv_recovered.shape == sv_target.shape == (OMEGA.size, 2)
    assert np.all(np.diff(sv_target, axis=1) <= 0)
    assert_allclose(sv_recovered[:, 0], np.linalg.norm(recovered, 2, axis=(1, 2)), rtol=1e-12)


# --- random minimum-phase plants ---------------------------------------------------------


@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), j=st.integers(1, 3))
def test_observer_eigenstructure_on_random_plants(seed, j):
    rng = np.random.default_rng(seed)
    zeros, block = random_spectrum(rng, j, 0.2, 5.0)
    A, B, C = plant_with_zeros(rng, block)
    n = A.shape[0]
    assert max_rel_mismatch(transmission_zeros(A, B, C).zeros, zeros) < 1e-8
    poles, _ = random_spectrum(rng, n - j, 10.0, 50.0)
    obs = design_ltr_observer(A, B, C, rng.standard_normal((2, n)), poles)
    closed = A - obs.H @ C
    assert max_rel_mismatch(np.linalg.eigvals(closed), np.concatenate([zeros, poles])) < 1e-6
    V, mu = obs.left_eigenvectors, obs.observer_poles
    residual = np.linalg.norm(V @ closed - mu[:, None] * V, axis=1)
    assert np.all(residual <= 1e-9 * np.linalg.norm(closed) * np.linalg.norm(V, axis=1))
    # The finite modes cancel: v_i B = 0, the zero is an input-decoupling zero of A - HC.
    assert_allclose(V[:j] @ B, 0.0, atol=1e-9 * np.linalg.norm(B) * np.abs(V[:j]).max())


@pytest.mark.parametrize(
    ("block", "mirrors"),
    [
        (np.diag([2.0, -1.0]), [-2.0, -1.0]),
        (np.array([[1.0, 2.0], [-2.0, 1.0]]), [-1 + 2j, -1 - 2j]),
    ],
    ids=["real", "complex pair"],
)
def test_non_minimum_phase_plant_is_mirrored(block, mirrors):
    A, B, C = plant_with_zeros(np.random.default_rng(3), block)
    with pytest.warns(RecoveryNotGuaranteedWarning, match="mirrored"):
        obs = design_ltr_observer(A, B, C, np.ones((2, 4)), [-20.0 + 3j, -20.0 - 3j])
    assert obs.mirrored
    eigenvalues = np.linalg.eigvals(A - obs.H @ C)
    assert np.all(eigenvalues.real < 0)
    assert max_rel_mismatch(eigenvalues, [*mirrors, -20 + 3j, -20 - 3j]) < 1e-8


# --- errors ---------------------------------------------------------------------------------


def test_non_square_plant_raises():
    with pytest.raises(ShapeError):
        transmission_zeros(EX.A, EX.B, EX.C[:1])
    with pytest.raises(ShapeError):
        design_ltr_observer(EX.A, EX.B[:3], EX.C, EX.G, [-30.0, -36.0])


def test_mismatched_gain_raises():
    with pytest.raises(ShapeError):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G[:, :3], [-30.0, -36.0])


def test_nan_raises():
    A = EX.A.copy()
    A[0, 0] = np.nan
    with pytest.raises(NonFiniteError):
        design_ltr_observer(A, EX.B, EX.C, EX.G, [-30.0, -36.0])


def test_uncontrollable_raises():
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    B = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(UncontrollableError):
        design_ltr_observer(A, B, EX.C, EX.G, [-30.0, -36.0])


def test_unobservable_raises():
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    C = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]])
    with pytest.raises(UnobservableError):
        design_ltr_observer(A, EX.B + np.eye(4, 2), C, EX.G, [-30.0, -36.0])


def test_wrong_number_of_poles_raises():
    with pytest.raises(ShapeError, match="2 poles"):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [-30.0, -36.0, -40.0])


def test_poles_not_self_conjugate_raise():
    with pytest.raises(ParameterError, match="self-conjugate"):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [-30.0 + 1j, -36.0])


def test_non_conjugate_input_directions_raise():
    with pytest.raises(ParameterError, match="not real"):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [-30 + 5j, -30 - 5j], np.eye(2))


@pytest.mark.parametrize(
    ("poles", "directions"),
    [([-1.0, -36.0], None), ([-30.0, -30.0], [[1.0, 0.0], [1.0, 0.0]])],
    ids=["pole at a zero, same w", "double pole, same w"],
)
def test_dependent_left_eigenvectors_raise(poles, directions):
    with pytest.raises(DependentEigenvectorsError, match=r"-1\.|-30\."):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G, poles, directions)


def test_defective_multiple_zero_raises():
    # (s + 1)^2 / (s + 2)^3 has one left null vector at its double zero.
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-8.0, -12.0, -6.0]])
    B, C = np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 2.0, 1.0]])
    assert_allclose(transmission_zeros(A, B, C).zeros, [-1.0, -1.0], rtol=1e-7)
    with pytest.raises(DependentEigenvectorsError):
        design_ltr_observer(A, B, C, np.ones((1, 3)), [-20.0])


def test_pole_at_an_eigenvalue_of_a_raises():
    # A pole at 0 (the double integrator's eigenvalue) is refused as unstable first.
    with pytest.raises(ParameterError):
        design_ltr_observer(EX.A, EX.B, EX.C, EX.G, [0.0, -36.0])
    # A stable eigenvalue of A cannot be placed through eq. 7.41 (μI - A singular).
    A = EX.A.copy()
    A[2, 2] = -5.0
    with pytest.raises(PoleCollisionError):
        design_ltr_observer(A, EX.B, EX.C, EX.G, [-5.0, -36.0])


def test_degenerate_plant_raises():
    with pytest.raises(SingularMatrixError):
        transmission_zeros(EX.A, EX.B[:, [0, 0]], EX.C)
