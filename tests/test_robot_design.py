"""Joint-controller gains by pole placement, any elastic-joint robot (seed 000, eqs. 2.37–2.41)."""

import dataclasses
import inspect

import numpy as np
import pytest

import compliant.robots
from compliant.errors import ParameterError
from compliant.robots import (
    KUKA_LWR4_POSES,
    JointControllerGains,
    design_joint_gains,
    joint_loop_poles,
    joint_loop_polynomial,
    kuka_lwr4,
)


def state_matrix(M, B, K, D, gains):
    """Single-joint closed loop, x = [q, θ, q̇, θ̇], written out from eqs. 2.37–2.41."""
    KP, KD, KT, KS = gains
    A = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [-K / M, K / M, -D / M, D / M],
            [K / B, -K / B, D / B, -D / B],
        ],
        dtype=float,
    )
    # τ_m = −KP θ − KD θ̇ − KT K (θ − q) − KS K (θ̇ − q̇)
    F = np.array([-KT * K, KP + KT * K, -KS * K, KD + KS * K])
    A[3] -= F / B
    return A


def pairs(poles):
    """(natural frequency (rad/s), damping ratio) of the upper-half-plane poles, by frequency."""
    upper = poles[poles.imag > 0]
    upper = upper[np.argsort(np.abs(upper))]
    return np.abs(upper), -upper.real / np.abs(upper)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_polynomial_is_the_characteristic_polynomial_of_the_state_model(seed):
    rng = np.random.default_rng(seed)
    M, B, K, D = (
        rng.uniform(0.01, 3.0),
        rng.uniform(0.1, 3.0),
        rng.uniform(1e2, 2e4),
        rng.uniform(0, 8),
    )
    gains = rng.uniform([100, 1, 0, 0], [1e4, 400, 3, 0.03])
    a = joint_loop_polynomial(M, B, K, D, gains)
    expected = M * B * np.poly(state_matrix(M, B, K, D, gains))
    np.testing.assert_allclose(a, expected, rtol=1e-9)


@pytest.mark.parametrize("threshold_hz", [np.inf, 0.0], ids=["active", "passive"])
def test_design_places_the_prescribed_poles_on_a_generic_arm(arm4, arm4_q, threshold_hz):
    slow_hz = 2.0
    design = design_joint_gains(
        arm4,
        arm4_q,
        slow_pair_hz=slow_hz,
        slow_pair_damping=0.8,
        mode_damping=0.7,
        active_damping_max_hz=threshold_hz,
    )
    M = np.diag(arm4.mass_matrix(arm4_q))
    np.testing.assert_allclose(design.link_inertia, M)
    f_r = np.sqrt(arm4.stiffness * (1 / arm4.rotor_inertia + 1 / M)) / (2 * np.pi)
    np.testing.assert_allclose(design.mode_frequency_hz, f_r)
    assert np.all(design.active_damping == (threshold_hz > 0))
    g = design.gains
    for i in range(arm4.n):
        gains = (g.KP[i], g.KD[i], g.KT[i], g.KS[i])
        A = state_matrix(M[i], arm4.rotor_inertia[i], arm4.stiffness[i], arm4.damping[i], gains)
        wn, zeta = pairs(np.linalg.eigvals(A))
        np.testing.assert_allclose(wn[0], 2 * np.pi * slow_hz, rtol=1e-8)
        np.testing.assert_allclose(zeta[0], 0.8, atol=1e-8)
        if threshold_hz > 0:  # rule 2: the mode stays at f_r and gets ζ = 0.7
            np.testing.assert_allclose(wn[1], 2 * np.pi * f_r[i], rtol=1e-8)
            np.testing.assert_allclose(zeta[1], 0.7, atol=1e-8)
        else:  # rule 3: no torque feedback; the mode stays a stable oscillatory pair
            assert g.KT[i] == g.KS[i] == 0.0
            assert wn.size == 2 and 0 < zeta[1] < 1
    assert np.all(g.KP > 0) and np.all(g.KD >= 0)
    np.testing.assert_allclose(
        design.closed_loop_poles, joint_loop_poles(arm4, arm4_q, g), rtol=1e-12
    )


def test_design_follows_the_robot_parameters():
    """Doubling the KUKA's stiffness moves the modes by √2 and re-designs the gains."""
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    nominal = design_joint_gains(robot, q)
    stiffer = design_joint_gains(kuka_lwr4(stiffness=2.0 * robot.stiffness), q)
    np.testing.assert_allclose(stiffer.mode_frequency_hz, nominal.mode_frequency_hz * np.sqrt(2))
    for d in (nominal, stiffer):
        wn, zeta = (
            np.abs(d.closed_loop_poles),
            -d.closed_loop_poles.real / np.abs(d.closed_loop_poles),
        )
        np.testing.assert_allclose(wn[:, :2], 2 * np.pi * 8.0, rtol=1e-8)
        np.testing.assert_allclose(zeta[:, :2], 0.7, atol=1e-8)
        active = d.active_damping
        np.testing.assert_allclose(zeta[active, 2:], 0.5, atol=1e-8)
        np.testing.assert_allclose(wn[active, 2] / (2 * np.pi), d.mode_frequency_hz[active])
    assert np.all(np.abs(stiffer.gains.KT[:4] / nominal.gains.KT[:4] - 1) > 0.1)


def test_joint_loop_poles_use_the_given_gains(arm4, arm4_q):
    other = JointControllerGains(KP=50.0, KD=1.0, KT=0.0, KS=0.0)
    M = np.diag(arm4.mass_matrix(arm4_q))
    poles = joint_loop_poles(arm4, arm4_q, other)
    A = state_matrix(M[0], arm4.rotor_inertia[0], arm4.stiffness[0], arm4.damping[0], (50, 1, 0, 0))
    expected = np.linalg.eigvals(A)
    np.testing.assert_allclose(np.sort_complex(poles[0]), np.sort_complex(expected), rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"slow_pair_hz": 0.0},
        {"slow_pair_hz": np.nan},
        {"slow_pair_damping": 1.5},
        {"mode_damping": 0.0},
        {"active_damping_max_hz": -1.0},
    ],
    ids=["zero-frequency", "nan-frequency", "overdamped", "zero-mode-damping", "negative-limit"],
)
def test_design_rejects_bad_parameters(arm4, arm4_q, kwargs):
    with pytest.raises(ParameterError, match=next(iter(kwargs))):
        design_joint_gains(arm4, arm4_q, **kwargs)


def test_design_refuses_negative_gains(arm4, arm4_q):
    """On the light arm, an 8 Hz slow pair with ζ = 0.5 modes needs negative torque feedback."""
    with pytest.raises(ParameterError, match=r"joint 2: K_T = -0\.77"):
        design_joint_gains(arm4, arm4_q)


ROBOTS_PUBLIC = [
    getattr(compliant.robots, name)
    for name in compliant.robots.__all__
    if callable(getattr(compliant.robots, name))
]


@pytest.mark.parametrize("obj", ROBOTS_PUBLIC, ids=lambda o: o.__name__)
def test_public_robot_api_documents_its_parameters(obj):
    doc = inspect.getdoc(obj) or ""
    if dataclasses.is_dataclass(obj):
        names = [f.name for f in dataclasses.fields(obj)]
    else:
        names = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
    assert doc and not [n for n in names if n not in doc]
