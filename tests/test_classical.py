"""The classical two-port tests (compliant.robust.classical) on two-ports with a known answer.

- A passive mechanical two-port: two masses joined by a spring-damper, each with viscous
  friction to ground (every element passive): passive and absolutely stable.
- A lossless transmission line (y-parameters in closed form): on the boundary of both, η = 1
  and Y + Yᴴ = 0.
- Active amplifiers: a unilateral one (η = ∞: absolutely stable, not passive) and a
  reciprocal one with gain (η < 1: neither, and a pair of passive loads that zeroes
  det(I + Y Z)).

The Z-width test is checked against a dense sampling of the environment box, and η against its
invariance between the immittance forms of one two-port.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import ParameterError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust.classical import (
    classical_tests,
    llewellyn_eta,
    passivity_eigenvalue,
    transmitted_admittance_range,
)
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

W = np.logspace(-2, 3, 300)
WALL = UncertainImpedance.stiff_environment()


def _two_masses(m1=2.0, m2=1.0, k=400.0, c=3.0, c1=0.5, c2=0.8) -> control.StateSpace:
    """States [x2 − x1, v1, v2]; inputs [F_o, −F_e]; outputs [V_o, V_e]."""
    A = np.array(
        [
            [0.0, -1.0, 1.0],
            [k / m1, -(c + c1) / m1, c / m1],
            [-k / m2, c / m2, -(c + c2) / m2],
        ]
    )
    B = np.array([[0.0, 0.0], [1.0 / m1, 0.0], [0.0, 1.0 / m2]])
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return control.ss(A, B, C, 0)


def _line(w, length=1.0, speed=50.0, z0=2.0):
    """Lossless line: y11 = y22 = −j cot(θ)/Z₀, y12 = y21 = j/(Z₀ sin θ), θ = ω l / v."""
    theta = w * length / speed
    Y = np.empty((w.size, 2, 2), dtype=complex)
    Y[:, 0, 0] = Y[:, 1, 1] = -1j / (z0 * np.tan(theta))
    Y[:, 0, 1] = Y[:, 1, 0] = 1j / (z0 * np.sin(theta))
    return Y


def test_a_passive_mechanical_two_port_is_passive_and_absolutely_stable():
    res = classical_tests(_two_masses(), WALL, W, extend=False)
    assert res.twoport_stable and res.passive and res.absolutely_stable
    assert np.all(res.passivity >= 0) and np.all(res.eta >= 1.0)
    # The value of η at one frequency, from the entries directly.
    Y = control.ss(_two_masses())(1j * 10.0)
    y = np.asarray(Y)
    expected = (2 * y[0, 0].real * y[1, 1].real - (y[0, 1] * y[1, 0]).real) / abs(y[0, 1] * y[1, 0])
    i = np.argmin(np.abs(W - 10.0))
    one = classical_tests(_two_masses(), WALL, [10.0], extend=False)
    assert one.eta[0] == pytest.approx(expected, rel=1e-10)
    assert res.eta[i] > 1.0


def test_a_lossless_line_sits_on_the_boundary_of_both_tests():
    w = np.linspace(1.0, 140.0, 200)  # below the first resonance θ = π (ω = 157 rad/s)
    Y = _line(w)
    res = classical_tests(Y, WALL, w, twoport_stable=True)
    np.testing.assert_allclose(res.eta, 1.0, rtol=1e-12)
    np.testing.assert_allclose(res.passivity, 0.0, atol=1e-12)
    assert res.absolutely_stable and res.passive
    # Gain in the transfer term breaks passivity, but η stays 1 (y12 y21 stays negative real):
    # a lossless line with gain is still absolutely stable.
    active = Y.copy()
    active[:, 1, 0] *= 1.2
    res = classical_tests(active, WALL, w, twoport_stable=True)
    assert not res.passive and res.absolutely_stable
    np.testing.assert_allclose(res.eta, 1.0, rtol=1e-12)
    # A negative conductance at the operator port breaks both (Llewellyn's condition 1).
    leaky = Y.copy()
    leaky[:, 0, 0] -= 0.01
    res = classical_tests(leaky, WALL, w, twoport_stable=True)
    assert not res.passive and not res.absolutely_stable and np.all(res.re_oo < 0)


def test_a_unilateral_amplifier_is_absolutely_stable_but_not_passive():
    Y = np.broadcast_to(np.array([[0.5, 0.0], [4.0, 0.2]], dtype=complex), (W.size, 2, 2))
    res = classical_tests(Y, WALL, W, twoport_stable=True)
    assert np.all(np.isposinf(res.eta)) and res.absolutely_stable
    # λ_min of [[0.5, 2], [2, 0.2]] = 0.35 − sqrt(0.0225 + 4) < 0
    np.testing.assert_allclose(res.passivity, 0.35 - np.sqrt(0.0225 + 4.0), rtol=1e-12)
    assert not res.passive


def test_a_reciprocal_amplifier_with_gain_fails_both_and_passive_loads_zero_its_loop():
    Y = np.array([[1.0, 2.0], [2.0, 1.0]], dtype=complex)
    _, _, eta = llewellyn_eta(Y)
    assert eta == pytest.approx(-0.5)
    assert passivity_eigenvalue(Y) == pytest.approx(-1.0)
    res = classical_tests(np.broadcast_to(Y, (3, 2, 2)), WALL, [1.0, 2.0, 3.0], twoport_stable=True)
    assert not res.absolutely_stable and not res.passive
    # det(I + Y diag(z, z)) = 1 + 2 z − 3 z² vanishes at the passive load z = 1.
    z = 1.0
    assert np.linalg.det(np.eye(2) + Y * z) == pytest.approx(0.0, abs=1e-12)


def test_eta_is_the_same_for_the_y_and_z_forms():
    rng = np.random.default_rng(3)
    Y = rng.normal(size=(50, 2, 2)) + 1j * rng.normal(size=(50, 2, 2))
    Z = np.linalg.inv(Y)
    np.testing.assert_allclose(llewellyn_eta(Y)[2], llewellyn_eta(Z)[2], rtol=1e-9)


def test_the_box_minimum_is_exact_against_a_dense_sampling():
    """min Re Y_t over the rectangle, computed per side in closed form, equals the minimum of
    a 400 × 400 sampling of the rectangle to the sampling's resolution, and never exceeds it."""
    w = np.logspace(0, 3, 12)
    Y = control.ss(_two_masses())(1j * w)
    Y = np.moveaxis(np.asarray(Y), -1, 0)
    env = UncertainImpedance(m=(0.1, 1.0), c=(5.0, 60.0), k=(1e2, 1e4))
    lowest, pole, z_lo, z_hi = transmitted_admittance_range(Y, env, w)
    centre, a, b = env.rectangle(w)
    s = np.linspace(-1.0, 1.0, 401)
    Ze = centre[:, None, None] + a[:, None, None] * s[None, :, None] + 1j * b[:, None, None] * s
    y11, y22 = Y[:, 0, 0, None, None], Y[:, 1, 1, None, None]
    dY = np.linalg.det(Y)[:, None, None]
    Yt = (y11 + dY * Ze) / (1.0 + y22 * Ze)
    sampled = Yt.real.min(axis=(1, 2))
    assert not pole.any()
    assert np.all(lowest <= sampled + 1e-12 * np.abs(sampled))
    np.testing.assert_allclose(lowest, sampled, rtol=1e-3, atol=1e-9)
    Zt = np.abs(1.0 / Yt)
    assert np.all(z_lo >= Zt.min(axis=(1, 2)) * (1 - 1e-12))
    assert np.all(z_hi <= Zt.max(axis=(1, 2)) * (1 + 1e-12))


def test_the_kuka_two_port_is_tested_as_a_batch():
    grid = Admittance(gain=np.array([0.005, 0.05])[:, None], time_constant=[0.005, 0.05, 0.2])
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    res = classical_tests(tp, WALL, axis="z")
    assert np.shape(res.passive) == (2, 3) and res.eta.shape == (2, 3, res.omega.size)
    assert res.z_width.shape == (2, 3, res.omega.size, 2)
    one = classical_tests(
        TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid.at((1, 2))),
        WALL,
        axis="z",
    )
    np.testing.assert_allclose(one.eta, res.eta[1, 2], rtol=1e-9)
    assert one.passive == res.passive[1, 2] and one.box_passive == res.box_passive[1, 2]


def test_bad_input_is_refused():
    with pytest.raises(ParameterError, match="twoport_stable"):
        classical_tests(_line(W[:10]), WALL, W[:10])
    with pytest.raises(ParameterError, match="do not state it"):
        classical_tests(_two_masses(), WALL, W, twoport_stable=True)
