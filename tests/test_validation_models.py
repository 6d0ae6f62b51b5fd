"""Physically impossible models are refused with typed errors (issue 7 §3).

Each test reproduces an input that used to be accepted without a word and checks the error
type and that the message names the quantity, the offending value and the condition.
"""

import numpy as np
import pytest

from compliant._validation import SYMMETRY_RTOL, frequency_grid
from compliant.controllers import PI, Admittance, LeadLag, RationalRegulator
from compliant.design import design_impedance_controller
from compliant.design import impedance_design as design_module
from compliant.design.impedance_design import ASSIGNMENT_RTOL, verify_assignment
from compliant.errors import (
    CompliantError,
    EigenvalueAssignmentError,
    NotPositiveDefiniteError,
    ParameterError,
    ShapeError,
    UnstableTargetError,
)
from compliant.impedance import TargetImpedance
from compliant.plant import ManipulatorModel
from compliant.reproduce.kazerooni_data import EXAMPLE_6_1
from compliant.twoport import (
    DEFAULT_OMEGA,
    amplification_cost,
    global_cost,
    impedance_response,
    itae,
)
from compliant.uncertainty import UncertainImpedance

CASE1 = EXAMPLE_6_1["case 1"]
CASE2 = EXAMPLE_6_1["case 2"]


def _target(case=CASE1, **overrides):
    return TargetImpedance(**{"J": case.J, "C": case.C, "K": case.K, **overrides})


def _two_port(n_omega=200, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_omega, 2, 2)) + 1j * rng.normal(size=(n_omega, 2, 2))


# --- ManipulatorModel: M symmetric positive definite ----------------------------------------


@pytest.mark.parametrize(
    ("M", "condition"),
    [
        (-CASE1.M, "positive definite"),
        (np.array([[1.0, 0.0], [0.0, -0.5]]), "positive definite"),  # indefinite
        (np.array([[1.0, 2.0], [2.0, 1.0]]), "positive definite"),  # eigenvalues 3, -1
        (CASE1.M + np.array([[0.0, 1e-3], [0.0, 0.0]]), "symmetric"),
    ],
    ids=["negative-definite", "indefinite-diagonal", "indefinite-coupled", "non-symmetric"],
)
def test_manipulator_inertia_must_be_spd(M, condition):
    with pytest.raises(NotPositiveDefiniteError, match=f"M must be {condition}") as info:
        ManipulatorModel(M=M, Jc=CASE1.Jc)
    assert isinstance(info.value, ParameterError)
    if condition == "positive definite":
        lowest = np.linalg.eigvalsh(0.5 * (M + M.T)).min()
        assert f"{lowest:.6g}" in str(info.value)


def test_manipulator_inertia_symmetry_tolerance_is_relative():
    # An asymmetry 10x below the stated tolerance passes, 10x above fails, at any scale.
    for scale in (1e-6, 1.0, 1e6):
        M = scale * CASE1.M
        bump = np.array([[0.0, 1.0], [0.0, 0.0]]) * np.linalg.norm(M, 2)
        ManipulatorModel(M=M + 0.1 * SYMMETRY_RTOL * bump, Jc=CASE1.Jc)
        with pytest.raises(NotPositiveDefiniteError, match="symmetric"):
            ManipulatorModel(M=M + 10 * SYMMETRY_RTOL * bump, Jc=CASE1.Jc)


# --- TargetImpedance: stable target ---------------------------------------------------------


def test_negative_damping_target_is_refused_with_its_unstable_eigenvalues():
    # Case 1 with -C has its eigenvalues mirrored into the right half-plane, the largest
    # +25.487: the design used to return a closed loop with that pole.
    with pytest.raises(UnstableTargetError, match="asymptotically stable") as info:
        _target(C=-CASE1.C)
    assert "25.487" in str(info.value)
    assert isinstance(info.value, ParameterError)


def test_negative_stiffness_target_is_refused():
    with pytest.raises(UnstableTargetError, match=r"8\.284975"):
        _target(K=-CASE1.K)


def test_undamped_target_is_refused():
    # Eigenvalues ±jω on the imaginary axis: not asymptotically stable.
    with pytest.raises(UnstableTargetError):
        _target(C=np.zeros((2, 2)))


def test_stable_non_symmetric_target_is_accepted():
    t = _target(CASE2)
    assert not np.allclose(t.C, t.C.T)
    assert np.all(t.eigenvalues.real < 0)


# --- design_impedance_controller: assigned and stable closed-loop eigenvalues --------------


def _plant():
    return ManipulatorModel(M=CASE1.M, Jc=CASE1.Jc, actuator_bandwidths=CASE1.actuator_bandwidths)


@pytest.mark.parametrize(
    "poles",
    [[40.0, 50.0], [-40.0, 50.0], [10.0 + 5.0j, 10.0 - 5.0j], [0.0, -50.0]],
    ids=["both-positive", "one-positive", "complex-rhp", "at-origin"],
)
def test_actuator_poles_in_right_half_plane_are_refused(poles):
    with pytest.raises(ParameterError, match="open left half-plane") as info:
        design_impedance_controller(_plant(), _target(), actuator_poles=poles)
    assert "actuator_poles" in str(info.value) and "alpha" in str(info.value)


def test_design_closed_loop_has_the_assigned_eigenvalues():
    design = design_impedance_controller(_plant(), _target(), actuator_poles=[-40.0, -50.0])
    lam = np.sort_complex(np.linalg.eigvals(design.A_cl))
    S = np.sort_complex(design.assigned_eigenvalues)
    assert np.abs(lam - S).max() <= ASSIGNMENT_RTOL * np.abs(S).max()
    assert np.all(lam.real < 0)


def test_verify_assignment_detects_wrong_and_unstable_eigenvalues():
    S = np.array([-1.0, -2.0, -3.0])
    verify_assignment(np.diag(S), S)  # exact: passes
    with pytest.raises(EigenvalueAssignmentError, match="relative distance"):
        verify_assignment(np.diag([-1.0, -2.0, -3.0 + 1e-6]), S)
    with pytest.raises(EigenvalueAssignmentError, match="open left half-plane"):
        verify_assignment(np.diag([-1.0, -2.0, 3.0]), np.array([-1.0, -2.0, 3.0]))


def test_design_refuses_a_gain_that_misses_the_assignment(monkeypatch):
    original = design_module._eigenstructure

    def corrupted(plant, target, poles):
        S, U, m = original(plant, target, poles)
        return S, U, m * 1.01  # G no longer places the eigenvalues at S

    monkeypatch.setattr(design_module, "_eigenstructure", corrupted)
    with pytest.raises(EigenvalueAssignmentError, match="was assigned"):
        design_impedance_controller(_plant(), _target(), actuator_poles=[-40.0, -50.0])


# --- regulators: physically meaningful parameters ------------------------------------------


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: Admittance(gain=-0.05, time_constant=0.005), "gain"),
        (lambda: Admittance(gain=[0.01, -0.05], time_constant=0.005), "gain"),
        (lambda: Admittance(gain=0.05, time_constant=-0.005), "time_constant"),
        (lambda: Admittance.from_physical(-1.0, 0.5, 80.0), "beta"),
        (lambda: Admittance.from_physical(1.0, -0.5, 80.0), "virtual_mass"),
        (lambda: Admittance.from_physical(1.0, 0.5, -80.0), "virtual_damping"),
        (lambda: PI(kp=-0.01, ki=0.3), "kp"),
        (lambda: PI(kp=0.01, ki=-0.3), "ki"),
        (lambda: LeadLag(gain=-0.02, zero=2.0, pole=20.0), "gain"),
        (lambda: LeadLag(gain=0.02, zero=-2.0, pole=20.0), "zero"),
        (lambda: LeadLag(gain=0.02, zero=2.0, pole=-20.0), "pole"),
        (lambda: RationalRegulator(num=[1.0], den=[1.0, -2.0]), "den"),
        (lambda: RationalRegulator(num=[1.0], den=[1.0, -1.0, 4.0]), "den"),
    ],
    ids=[
        "admittance-gain",
        "admittance-gain-grid",
        "admittance-time-constant",
        "from-physical-beta",
        "from-physical-mass",
        "from-physical-damping",
        "pi-kp",
        "pi-ki",
        "leadlag-gain",
        "leadlag-zero",
        "leadlag-pole",
        "rational-rhp-pole",
        "rational-rhp-pair",
    ],
)
def test_meaningless_regulator_parameters_are_refused(build, name):
    with pytest.raises(ParameterError, match=name):
        build()


def test_regulators_at_the_boundary_are_accepted():
    assert Admittance(gain=0.0, time_constant=0.0).dc_gain() == 0.0  # regulator off
    assert RationalRegulator(num=[1.0], den=[1.0, 0.0]).dc_gain() == np.inf  # integrator
    osc = RationalRegulator(num=[1.0], den=[1.0, 0.0, 4.0])  # poles ±2j: marginal, allowed
    assert osc.den.tolist() == [1.0, 0.0, 4.0]


# --- performance indices --------------------------------------------------------------------


@pytest.mark.parametrize("beta", [-5.0, 0.0, [5.0, -5.0]], ids=["negative", "zero", "grid"])
def test_amplification_cost_needs_positive_beta(beta):
    Y = _two_port() if np.ndim(beta) == 0 else np.stack([_two_port(), _two_port(seed=1)])
    with pytest.raises(ParameterError, match="beta") as info:
        amplification_cost(Y, beta)
    assert "-5" in str(info.value) or "0.0" in str(info.value)


@pytest.mark.parametrize(
    ("m", "c", "k", "name"),
    [(-1.0, 1.0, 1.0, "m"), (1.0, -1.0, 1.0, "c"), (1.0, 1.0, [1.0, -1.0], "k")],
    ids=["mass", "damping", "stiffness"],
)
def test_impedance_response_must_be_passive(m, c, k, name):
    with pytest.raises(ParameterError, match=f"{name} must be >= 0"):
        impedance_response(m, c, k, DEFAULT_OMEGA)


def test_other_index_arguments_are_checked():
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ParameterError, match="strictly increasing"):
        itae(t[::-1], np.ones(11), 1.0)
    with pytest.raises(ParameterError, match="t must start"):
        itae(t - 0.5, np.ones(11), 1.0)
    with pytest.raises(ParameterError, match="not all 0"):
        global_cost(np.ones(2), np.ones(2), np.ones(2), weights=(0.0, 0.0, 0.0))
    with pytest.raises(ShapeError, match="n_omega >= 1"):
        amplification_cost(np.ones((0, 2, 2)), 5.0)


# --- uncertain impedances: passive boxes, motion ------------------------------------------


@pytest.mark.parametrize(
    ("c", "k", "name", "value"),
    [((-1.0, 41.0), (1.0, 401.0), "c", "-1.0"), ((0.01, 41.0), (-5.0, 401.0), "k", "-5.0")],
    ids=["negative-damping", "negative-stiffness"],
)
def test_uncertain_impedance_must_be_passive(c, k, name, value):
    with pytest.raises(ParameterError, match=f"{name} range must be non-negative") as info:
        UncertainImpedance(m=(0.1, 4.1), c=c, k=k)
    assert value in str(info.value) and "passive" in str(info.value)


def test_uncertain_impedance_boundary_and_mass():
    UncertainImpedance(m=(0.1, 4.1), c=(0.0, 41.0), k=(0.0, 401.0))  # c, k = 0 allowed
    with pytest.raises(ParameterError, match="mass range must be positive"):
        UncertainImpedance(m=(0.0, 4.1), c=(0.0, 41.0), k=(0.0, 401.0))


def test_uncertain_impedance_motion():
    human, wall = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    assert human.motion == wall.motion == "translational"
    assert human.units == ("kg", "N·s/m", "N/m")
    rot = UncertainImpedance(m=(0.01, 0.1), c=(0.0, 1.0), k=(0.0, 10.0), motion="rotational")
    assert rot.units == ("kg·m²", "N·m·s/rad", "N·m/rad")
    assert rot.scaled(0.5).motion == "rotational"
    assert UncertainImpedance(m=(1.0, 2.0), c=(0.0, 1.0), k=(0.0, 1.0)).motion == "translational"
    with pytest.raises(ParameterError, match="motion must be one of"):
        UncertainImpedance(m=(1.0, 2.0), c=(0.0, 1.0), k=(0.0, 1.0), motion="angular")


def test_scaled_box_may_leave_the_passive_region():
    human = UncertainImpedance.human()
    # c ∈ [0.01, 41] N·s/m: the lower bound reaches 0 at κ = 20.505/20.495.
    assert human.passivity_limit == pytest.approx(20.505 / 20.495, rel=1e-12)
    beyond = human.scaled(1.01)  # the margin's scaled box: a device, not a model
    assert beyond.c[0] < 0 and beyond.m[0] > 0
    assert beyond.nominal == pytest.approx(human.nominal, rel=1e-12)
    with pytest.raises(ParameterError, match="kappa"):
        human.scaled(human.mass_limit)


# --- frequency grids -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "evaluate",
    [
        frequency_grid,
        lambda w: _target().frequency_response(w),
        lambda w: Admittance(gain=0.02, time_constant=0.005).frequency_response(w),
        lambda w: UncertainImpedance.human().nominal_response(w),
        lambda w: impedance_response(1.0, 1.0, 1.0, w),
    ],
    ids=["frequency_grid", "target", "regulator", "uncertain-impedance", "impedance_response"],
)
def test_empty_and_negative_frequency_grids_are_refused(evaluate):
    with pytest.raises(ShapeError, match="at least one frequency"):
        evaluate(np.array([]))
    with pytest.raises(ParameterError, match="non-negative") as info:
        evaluate(np.array([-1.0, 1.0]))
    assert not isinstance(info.value, ShapeError)
    assert "-1" in str(info.value)


def test_every_new_error_is_a_compliant_value_error():
    for error in (NotPositiveDefiniteError, UnstableTargetError, EigenvalueAssignmentError):
        assert issubclass(error, CompliantError) and issubclass(error, ValueError)
