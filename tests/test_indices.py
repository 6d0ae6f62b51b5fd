"""Two-port performance indices (seed 000, §2.5.1–2.5.2, eqs. 2.13–2.28)."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.controllers import Admittance
from compliant.errors import InputTypeError, NonFiniteError, ParameterError, ShapeError
from compliant.twoport.indices import (
    DEFAULT_OMEGA,
    amplification_cost,
    amplification_factor,
    global_cost,
    impedance_response,
    itae,
    normalize_costs,
    step_itae,
    transmitted_impedance,
    transmitted_impedance_max,
    transmitted_impedance_min,
    transparency_cost,
    z_width,
)

W = DEFAULT_OMEGA
S = 1j * W


def _two_port(Y_oo, Y_oe, Y_eo, Y_ee):
    """Stack per-frequency entries (..., n_omega) into (..., n_omega, 2, 2)."""
    Y_oo, Y_oe, Y_eo, Y_ee = np.broadcast_arrays(Y_oo, Y_oe, Y_eo, Y_ee)
    return np.stack([np.stack([Y_oo, Y_oe], -1), np.stack([Y_eo, Y_ee], -1)], -2)


def _random_two_port(shape, seed):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(*shape, 2, 2)) + 1j * rng.normal(size=(*shape, 2, 2))


def _rigid_mass(m):
    """Collocated rigid mass: V_o = V_e = (F_o − F_e)/(m s)."""
    y = 1 / (m * S)
    return _two_port(y, y, y, y)


ZE = impedance_response(0.5, 120.0, 4e4, W)  # inside the seed's environment set


def test_default_grid_is_the_seeds():
    assert DEFAULT_OMEGA.shape == (200,)
    assert DEFAULT_OMEGA[0] == pytest.approx(1e-2) and DEFAULT_OMEGA[-1] == pytest.approx(1e2)


def test_impedance_response_is_force_over_velocity():
    Z = impedance_response(2.0, 3.0, 5.0, W)
    np.testing.assert_allclose(Z, 2.0 * S + 3.0 + 5.0 / S, rtol=1e-14)
    grid = impedance_response(np.ones((3, 1)), np.arange(4.0), 1.0, W)
    assert grid.shape == (3, 4, 200)
    np.testing.assert_allclose(grid[2, 3], S + 3.0 + 1 / S, rtol=1e-14)


def test_impedance_response_at_zero_frequency():
    Z = impedance_response([1.0, 1.0], 3.0, [0.0, 5.0], [0.0, 1.0])
    assert Z[0, 0] == 3.0  # no stiffness: Z(0) = c
    assert np.isinf(Z[1, 0]) and Z[1, 0].real == 3.0 and Z[1, 0].imag == -np.inf
    np.testing.assert_allclose(Z[:, 1], [3.0 + 1j, 3.0 - 4j], rtol=1e-15)


# --- transmitted impedance and the sign of eq. 2.14 -----------------------------------------


def test_rigid_mass_transmits_its_inertia_plus_the_environment():
    m = 3.0
    Y = _rigid_mass(m)
    np.testing.assert_allclose(transmitted_impedance(Y, ZE), m * S + ZE, rtol=1e-12)
    np.testing.assert_allclose(transmitted_impedance_min(Y), m * S, rtol=1e-12)
    assert np.all(np.isinf(transmitted_impedance_max(Y)))  # det Y = 0: clamped, immovable
    assert np.all(np.isinf(transmitted_impedance(Y, np.inf)))
    assert np.all(np.isinf(z_width(Y)))


def test_literal_sign_of_the_seed_is_not_physical():
    # The printed "+" of (2.14) halves the mass and contradicts its own limit (2.20).
    m = 3.0
    Y = _rigid_mass(m)
    literal = transmitted_impedance(Y, ZE, literal=True)
    assert np.all(np.abs(literal - (m * S + ZE)) > 0.1 * np.abs(m * S))
    np.testing.assert_allclose(
        transmitted_impedance(Y, np.inf, literal=True), m * S / 2, rtol=1e-12
    )
    Y_oo, Y_oe, Y_eo, Y_ee = (Y[..., i, j] for i, j in [(0, 0), (0, 1), (1, 0), (1, 1)])
    np.testing.assert_allclose(literal, 1 / (Y_oo + Y_oe * Y_eo / (1 / ZE + Y_ee)), rtol=1e-12)


def test_transmitted_impedance_solves_the_coupled_ports():
    # Solve [V_o; V_e] = Y [F_o; −Z_e V_e] with F_o = 1 directly: Z_t = 1/V_o.
    Y = _random_two_port((200,), seed=1)
    rng = np.random.default_rng(2)
    Ze = rng.normal(size=200) + 1j * rng.normal(size=200)
    A = np.zeros((200, 2, 2), complex)
    A[:, 0, 0] = A[:, 1, 1] = 1
    A[:, :, 1] += Y[:, :, 1] * Ze[:, None]  # V = Y[:, 0] F_o − Y[:, 1] Z_e V_e
    V = np.linalg.solve(A, Y[:, :, 0:1])[..., 0]
    np.testing.assert_allclose(transmitted_impedance(Y, Ze), 1 / V[:, 0], rtol=1e-10)


def test_limits_are_z_tmin_and_z_tmax():
    Y = _random_two_port((4, 200), seed=3)
    np.testing.assert_allclose(transmitted_impedance(Y, 0.0), transmitted_impedance_min(Y))
    np.testing.assert_allclose(transmitted_impedance(Y, np.inf), transmitted_impedance_max(Y))
    np.testing.assert_allclose(
        transmitted_impedance(Y, 1e12), transmitted_impedance_max(Y), rtol=1e-9
    )
    Y_oo, Y_oe, Y_eo, Y_ee = (Y[..., i, j] for i, j in [(0, 0), (0, 1), (1, 0), (1, 1)])
    np.testing.assert_allclose(transmitted_impedance_min(Y), 1 / Y_oo, rtol=1e-14)
    np.testing.assert_allclose(
        transmitted_impedance_max(Y), 1 / (Y_oo - Y_oe * Y_eo / Y_ee), rtol=1e-10
    )
    np.testing.assert_allclose(
        z_width(Y), transmitted_impedance_min(Y) - transmitted_impedance_max(Y), rtol=1e-14
    )


# --- ideal transparent amplifier (eqs. 2.16–2.18) -------------------------------------------


@pytest.mark.parametrize("beta", [5.0, 0.2, -3.0], ids=["amplify", "attenuate", "negative"])
def test_ideal_amplifier_conditions(beta):
    a = 1 / (2.0 * S + 40.0)  # any Y_ee = Y_oe
    Y = _two_port(beta * a, a, beta * a, a)  # (2.16), (2.17)
    # C_β compares magnitudes: zero for |β|.
    np.testing.assert_allclose(amplification_cost(Y, abs(beta)), 0.0, atol=1e-12)
    np.testing.assert_allclose(transparency_cost(Y), 0.0, atol=1e-12 * np.abs(beta * a).max())
    # det Y = 0, so Z_t = (1 + Y_ee Z_e)/Y_oo = Z_e/β + 1/(β Y_ee) ...
    Zt = transmitted_impedance(Y, ZE)
    np.testing.assert_allclose(Zt, ZE / beta + 1 / (beta * a), rtol=1e-12)
    # ... which tends to Z_e/β as 1/Y_ee → 0 (2.18): the operator feels Z_e scaled by 1/β,
    # i.e. perfect transparency (2.13) for β = 1.
    # Here |1/(Y_ee Z_e)| < 1e-7; the residual is rounding of det Y ≈ 0 times Z_e.
    big = 1e6 * a
    np.testing.assert_allclose(
        transmitted_impedance(_two_port(beta * big, big, beta * big, big), ZE),
        ZE / beta,
        rtol=1e-5,
    )
    # Clamped: det Y = 0 up to rounding, so Z_tmax is infinite or enormous.
    assert np.all(np.abs(transmitted_impedance_max(Y)) > 1e12 * np.abs(1 / (beta * a)))


def test_amplification_factor_of_ideal_amplifier_is_beta():
    beta = 5.0
    Y_oe, Y_ee = 1 / (S + 3.0), 1 / (2 * S + 1.0)  # Y_oe ≠ Y_ee, else (2.15) is 0/0
    Y = _two_port(beta * Y_oe, Y_oe, beta * Y_ee, Y_ee)
    np.testing.assert_allclose(amplification_factor(Y), beta, rtol=1e-12)
    np.testing.assert_allclose(amplification_cost(Y, beta), 0.0, atol=1e-12)
    same = _two_port(beta * Y_ee, Y_ee, beta * Y_ee, Y_ee)
    assert np.all(np.isinf(amplification_factor(same)))  # the seed's ill-conditioned case


def test_ideal_velocity_controlled_robot_with_admittance_regulators():
    # A perfectly stiff velocity servo V_o = V_e = G_o F_o − G_e F_e with G_e = G_o/5 is the
    # ideal amplifier of §2.5.2 (β_o = 1, β_e = 1/5): F_e/F_o = 5 and Z_t = Z_e/5 + 1/G_o.
    g_o = Admittance(gain=0.0115, time_constant=0.02)
    Go = g_o.frequency_response(W)
    Ge = g_o.scaled(1 / 5).frequency_response(W)
    Y = _two_port(Go, Ge, Go, Ge)
    np.testing.assert_allclose(amplification_cost(Y, 5.0), 0.0, atol=1e-12)
    np.testing.assert_allclose(transparency_cost(Y), 0.0, atol=1e-14)
    np.testing.assert_allclose(transmitted_impedance(Y, ZE), ZE / 5 + 1 / Go, rtol=1e-12)


def test_costs_are_the_printed_means():
    Y = _random_two_port((200,), seed=4)
    Y_oo, Y_oe, Y_eo, Y_ee = (np.abs(Y[..., i, j]) for i, j in [(0, 0), (0, 1), (1, 0), (1, 1)])
    assert amplification_cost(Y, 2.0) == pytest.approx(np.sum(np.abs(2 - Y_eo / Y_ee)) / 200)
    assert transparency_cost(Y) == pytest.approx(np.sum(np.abs(Y_oo - Y_oe * Y_eo / Y_ee)) / 200)


def test_indices_vectorize_over_the_parameter_grid():
    Y = _random_two_port((3, 4, 200), seed=5)
    beta = np.array([1.0, 2.0, 3.0, 4.0])
    c_b, c_t = amplification_cost(Y, beta), transparency_cost(Y)
    Zt, Zmax = transmitted_impedance(Y, ZE), transmitted_impedance_max(Y)
    af = amplification_factor(Y)
    assert c_b.shape == c_t.shape == (3, 4)
    assert Zt.shape == Zmax.shape == af.shape == (3, 4, 200)
    for i in range(3):
        for j in range(4):
            Yij = Y[i, j]
            assert c_b[i, j] == pytest.approx(amplification_cost(Yij, beta[j]), rel=1e-14)
            assert c_t[i, j] == pytest.approx(transparency_cost(Yij), rel=1e-14)
            np.testing.assert_allclose(Zt[i, j], transmitted_impedance(Yij, ZE), rtol=1e-14)
            np.testing.assert_allclose(Zmax[i, j], transmitted_impedance_max(Yij), rtol=1e-14)
            np.testing.assert_allclose(af[i, j], amplification_factor(Yij), rtol=1e-14)


@settings(max_examples=50, deadline=None)
@given(m=st.floats(0.1, 10), c=st.floats(0, 100), k=st.floats(0, 1e5), mass=st.floats(0.1, 10))
def test_rigid_mass_identity_holds_for_any_environment(m, c, k, mass):
    Ze = impedance_response(m, c, k, W)
    np.testing.assert_allclose(
        transmitted_impedance(_rigid_mass(mass), Ze), mass * S + Ze, rtol=1e-10
    )


# --- ITAE (eqs. 2.22, 2.25) ----------------------------------------------------------------


def _first_order_itae(T, tau):
    return T**2 * (1 - np.exp(-tau / T) * (1 + tau / T))


def test_itae_of_first_order_step_matches_closed_form():
    T, tau = 0.1, 1.0
    t = np.linspace(0, tau, 20001)
    y = 1 - np.exp(-t / T)
    assert itae(t, y, 1.0) == pytest.approx(_first_order_itae(T, tau), rel=1e-6)
    # Scaled response with its own set point: normalize removes the scale.
    assert itae(t, 3 * y, 3.0) == pytest.approx(3 * _first_order_itae(T, tau), rel=1e-6)
    assert itae(t, 3 * y, 3.0, normalize=True) == pytest.approx(_first_order_itae(T, tau), rel=1e-6)


def test_itae_vectorizes_over_leading_axes():
    t = np.linspace(0, 1, 5001)
    Ts = np.array([[0.05, 0.1, 0.2], [0.3, 0.02, 0.5]])
    y = 2.0 * (1 - np.exp(-t / Ts[..., None]))
    out = itae(t, y, 2.0)
    assert out.shape == (2, 3)
    np.testing.assert_allclose(out, 2 * _first_order_itae(Ts, 1.0), rtol=1e-5)


def test_step_itae_of_python_control_first_order_system():
    K, T = 2.0, 0.1
    sys = control.tf([K], [T, 1.0])
    closed = _first_order_itae(T, 1.0)
    assert step_itae(sys) == pytest.approx(K * closed, rel=1e-5)  # set point = DC gain K
    assert step_itae(sys, normalize=True) == pytest.approx(closed, rel=1e-5)
    t = np.linspace(0, 1.0, 2001)
    assert step_itae(sys) == pytest.approx(itae(t, K * (1 - np.exp(-t / T)), K), rel=1e-9)
    both = step_itae([sys, control.ss(control.tf([1.0], [0.2, 1.0]))], tau=2.0, n_samples=4001)
    assert both.shape == (2,)
    np.testing.assert_allclose(
        both, [K * _first_order_itae(T, 2.0), _first_order_itae(0.2, 2.0)], rtol=1e-5
    )
    assert step_itae(sys, set_point=0.0) > step_itae(sys)  # error against the wrong target


def test_step_itae_rejects_integrators_and_mimo():
    with pytest.raises(ParameterError, match="set_point"):
        step_itae(control.tf([1.0], [1.0, 0.0]))
    with pytest.raises(ShapeError):
        step_itae(control.ss(-np.eye(2), np.eye(2), np.eye(2), 0))
    with pytest.raises(TypeError):
        step_itae([1.0])


# --- normalization and global cost (eqs. 2.26–2.31) ----------------------------------------


def test_normalization_uses_valid_sets_only():
    costs = np.array([[5.0, 1.0, 3.0], [100.0, 2.0, 9.0]])
    valid = np.array([[True, True, True], [False, True, True]])
    out = normalize_costs(costs, valid)
    np.testing.assert_allclose(out[0], [0.5, 0.0, 0.25])
    assert np.isnan(out[1, 0])
    np.testing.assert_allclose(out[1, 1:], [0.125, 1.0])
    np.testing.assert_allclose(normalize_costs(costs).max(), 1.0)
    np.testing.assert_allclose(normalize_costs(costs).min(), 0.0)
    # An invalid set may hold a non-finite cost.
    costs[1, 0] = np.inf
    np.testing.assert_allclose(normalize_costs(costs, valid)[0], [0.5, 0.0, 0.25])


def test_controllers_share_a_common_baseline():
    pi, adm = np.array([2.0, 4.0]), np.array([[1.0, 3.0], [6.0, 5.0]])
    out = normalize_costs([pi, adm])  # eqs. 2.30–2.31: min 1, max 6
    assert isinstance(out, list) and out[1].shape == (2, 2)
    np.testing.assert_allclose(out[0], [0.2, 0.6])
    np.testing.assert_allclose(out[1], [[0.0, 0.4], [1.0, 0.8]])
    masked = normalize_costs([pi, adm], [np.array([True, False]), adm < 6])
    np.testing.assert_allclose(masked[1], [[0.0, 0.5], [np.nan, 1.0]])
    assert np.isnan(masked[0][1])


def test_global_cost_weights():
    rng = np.random.default_rng(6)
    c_b, c_t, c_i = rng.random((3, 50, 50))
    valid = rng.random((50, 50)) > 0.3
    n = [normalize_costs(c, valid) for c in (c_b, c_t, c_i)]
    C = global_cost(c_b, c_t, c_i, valid=valid)
    np.testing.assert_allclose(C, n[0] + n[1] + n[2], rtol=1e-14)
    assert np.all(np.isnan(C[~valid])) and np.nanmax(C) <= 3.0
    C2 = global_cost(c_b, c_t, c_i, weights=(2.0, 0.0, 0.5), valid=valid)
    np.testing.assert_allclose(C2, 2 * n[0] + 0.5 * n[2], rtol=1e-14)
    several = global_cost([c_b, c_b[:2]], [c_t, c_t[:2]], [c_i, c_i[:2]])
    assert len(several) == 2 and several[1].shape == (2, 50)


def test_normalization_errors():
    with pytest.raises(ParameterError):
        normalize_costs(np.ones(3), np.zeros(3, bool))
    with pytest.raises(NonFiniteError):
        normalize_costs(np.array([1.0, np.nan]))
    with pytest.raises(InputTypeError, match="boolean"):
        normalize_costs(np.ones(3), np.ones(3))  # not a boolean mask
    with pytest.raises(ShapeError):
        normalize_costs([np.ones(3), np.ones(2)], [np.ones(3, bool)])
    with pytest.raises(ParameterError):
        global_cost(np.ones(2), np.ones(2), np.ones(2), weights=(1.0, -1.0, 1.0))


# --- input validation ----------------------------------------------------------------------


def test_two_port_shape_and_finiteness():
    with pytest.raises(ShapeError):
        transparency_cost(np.ones((200, 2, 3)))
    with pytest.raises(ShapeError):
        transparency_cost(np.ones((2, 2)))
    Y = _rigid_mass(1.0)
    Y[3, 0, 1] = np.nan
    with pytest.raises(NonFiniteError):
        transmitted_impedance_min(Y)
    with pytest.raises(ShapeError):
        transmitted_impedance(_rigid_mass(1.0), np.ones(199))
    with pytest.raises(NonFiniteError):
        transmitted_impedance(_rigid_mass(1.0), np.full(200, np.nan))
    with pytest.raises(ShapeError):
        amplification_cost(_random_two_port((3, 200), seed=0), np.ones(4))
    with pytest.raises(ParameterError, match="omega must be non-negative"):
        impedance_response(1.0, 1.0, 1.0, [-1.0, 1.0])
    with pytest.raises(ShapeError):
        itae(np.linspace(0, 1, 10), np.ones(11), 1.0)
    with pytest.raises(ParameterError):
        itae(np.linspace(0, 1, 10), np.ones(10), 0.0, normalize=True)
