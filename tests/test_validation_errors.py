"""Errors that mean what they say (issue 7 §4).

ShapeError is for shapes only; out-of-range values are ParameterError, wrong kinds of
argument InputTypeError, an unstable model given to the reduction UnstableModelError. A
python-control system given as a regulator works.
"""

import inspect

import control
import numpy as np
import pytest

from compliant.controllers import Admittance, RationalRegulator, as_regulator
from compliant.design import return_difference_singular_values
from compliant.errors import (
    InputTypeError,
    ParameterError,
    ShapeError,
    UnstableModelError,
    UnsupportedModelError,
)
from compliant.plant import ManipulatorModel
from compliant.twoport import DEFAULT_OMEGA, OuterLoop, TwoPort
from compliant.uncertainty import UncertainImpedance, lft_matrix

REG = Admittance(gain=0.017, time_constant=0.005)
W = np.logspace(-2, 2, 50)


@pytest.fixture(scope="module")
def tp(arm4, arm4_q):
    return TwoPort.from_robot(arm4, arm4_q, regulator_o=REG)


def _relative(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


# --- values out of range are ParameterError, not ShapeError --------------------------------


def test_unknown_variant_is_a_parameter_error(arm4, arm4_q):
    with pytest.raises(ParameterError, match="variant must be 'physical' or 'seed'") as info:
        TwoPort.from_robot(arm4, arm4_q, regulator_o=REG, variant="printed")
    assert "'printed'" in str(info.value) and not isinstance(info.value, ShapeError)


@pytest.mark.parametrize(
    "build",
    [
        lambda: ManipulatorModel(M=np.eye(2), Jc=np.eye(2), actuator_bandwidths=[-8.0, 10.0]),
        lambda: OuterLoop(force_filter_bandwidth=-100.0),
        lambda: OuterLoop(sample_time=-1e-3),
    ],
    ids=["actuator-bandwidth", "force-filter-bandwidth", "sample-time"],
)
def test_negative_bandwidth_is_a_parameter_error(build):
    with pytest.raises(ParameterError, match="positive") as info:
        build()
    assert not isinstance(info.value, ShapeError)
    assert "-" in str(info.value)  # the offending value is quoted


@pytest.mark.parametrize(
    "evaluate",
    [
        lambda tp, w: tp.basis(w),
        lambda tp, w: tp.axis_response(w, "z"),
        lambda tp, w: tp.outer_loop.path_response(w),
        lambda tp, w: return_difference_singular_values(-np.eye(2), np.eye(2), np.eye(2), w),
        lambda tp, w: UncertainImpedance.human().rectangle(w),
    ],
    ids=["basis", "axis_response", "path_response", "return-difference", "rectangle"],
)
def test_negative_omega_is_a_parameter_error(tp, evaluate):
    with pytest.raises(ParameterError, match="omega must be non-negative") as info:
        evaluate(tp, np.array([-2.5, 1.0]))
    assert "-2.5" in str(info.value) and not isinstance(info.value, ShapeError)


def test_zero_omega_where_a_pole_sits_is_a_parameter_error(tp):
    with pytest.raises(ParameterError, match="omega must be positive"):
        tp.basis([0.0, 1.0])
    with pytest.raises(ParameterError, match="omega must be positive"):
        UncertainImpedance.human().response([0.0], 1.0, 1.0, 1.0)


@pytest.mark.parametrize("axis", ["w", 6, -1, True, 2.0], ids=["name", "6", "-1", "bool", "float"])
def test_unknown_axis_is_a_parameter_error(tp, axis):
    with pytest.raises(ParameterError, match="axis must be one of") as info:
        tp.axis_response(W, axis)
    assert repr(axis) in str(info.value)


def test_seed_variant_has_no_state_space(arm4, arm4_q):
    seed = TwoPort.from_robot(arm4, arm4_q, regulator_o=REG, variant="seed")
    for call in (
        seed.state_space,
        lambda: seed.axis_realization("z"),
        lambda: seed.step_response_eo("z"),
        lambda: seed.itae_eo("z"),
    ):
        with pytest.raises(UnsupportedModelError, match="physical variant only"):
            call()


# --- an unstable model given to the reduction -----------------------------------------------


def test_unstable_model_given_to_the_reduction(arm4, arm4_q):
    # With gravity stiffness θ_d stays a state: poles at s = 0, no balanced truncation.
    tp = TwoPort.from_robot(arm4, arm4_q, regulator_o=REG, include_gravity_stiffness=True)
    with pytest.raises(UnstableModelError, match="asymptotically stable") as info:
        tp.reduced_axis_model("z")
    assert "'z'" in str(info.value) and not isinstance(info.value, ShapeError)


def test_reduction_of_a_stable_model_still_works(tp):
    red = tp.reduced_axis_model("z")
    assert red.stable and red.max_relative_error < 1e-3
    with pytest.raises(ParameterError, match="threshold"):
        tp.reduced_axis_model("z", threshold=-1.0)


# --- wrong kinds of argument: typed errors ---------------------------------------------------


@pytest.mark.parametrize("which", ["regulator_o", "regulator_e"])
def test_float_as_regulator_is_a_typed_error(arm4, arm4_q, which):
    kwargs = {"regulator_o": REG, which: 0.05}
    with pytest.raises(InputTypeError, match=which) as info:
        TwoPort.from_robot(arm4, arm4_q, **kwargs)
    message = str(info.value)
    assert "0.05" in message and "Regulator" in message and "Admittance(gain=" in message
    assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)


def test_float_as_regulator_in_the_constructor(tp):
    with pytest.raises(InputTypeError, match="regulator_e must be a Regulator"):
        TwoPort(linearization=tp.linearization, regulator_o=REG, regulator_e=0.05)


def test_tuple_as_uncertain_impedance_is_a_typed_error():
    Y = np.ones((DEFAULT_OMEGA.size, 2, 2)) / (1j * DEFAULT_OMEGA[:, None, None] + 1.0)
    human = UncertainImpedance.human()
    with pytest.raises(InputTypeError, match="operator must be an UncertainImpedance") as info:
        lft_matrix(Y, ((0.1, 4.1), (0.01, 41.0), (1.0, 401.0)), human, DEFAULT_OMEGA)
    assert "tuple" in str(info.value)
    with pytest.raises(InputTypeError, match="environment"):
        lft_matrix(Y, human, (0.1, 1.0), DEFAULT_OMEGA)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("delay_samples", 1.5),
        ("delay_samples", True),
        ("delay_samples", -1),
        ("delay_samples", 2.0),
        ("pade_order", 0),
        ("pade_order", 2.5),
    ],
    ids=["delay-1.5", "delay-bool", "delay-negative", "delay-float", "pade-0", "pade-float"],
)
def test_outer_loop_counts_must_be_integers(field, value):
    with pytest.raises(ParameterError, match=f"{field} must be an integer") as info:
        OuterLoop(sample_time=1e-3, **{field: value})
    assert repr(value) in str(info.value)


def test_outer_loop_accepts_numpy_integers():
    loop = OuterLoop(sample_time=1e-3, delay_samples=np.int64(2), pade_order=np.int32(4))
    assert type(loop.delay_samples) is int and loop.delay == pytest.approx(3e-3, rel=1e-15)


def test_step_response_axis_is_explicit():
    parameter = inspect.signature(TwoPort.step_response_eo).parameters["axis"]
    assert parameter.default is inspect.Parameter.empty


# --- python-control systems as regulators --------------------------------------------------


@pytest.mark.parametrize(
    "system",
    [
        control.tf([0.017], [0.005, 1.0]),
        control.ss(control.tf([0.017], [0.005, 1.0])),
        control.ss([[-200.0]], [[1.0]], [[3.4]], [[5e-16]]),  # rounding-size D
    ],
    ids=["transfer-function", "state-space", "state-space-tiny-D"],
)
def test_python_control_regulator_works(arm4, arm4_q, system):
    # regulator_o=control.tf(...) used to fail with AttributeError.
    wrapped = TwoPort.from_robot(arm4, arm4_q, regulator_o=system)
    reference = TwoPort.from_robot(arm4, arm4_q, regulator_o=REG)
    assert isinstance(wrapped.regulator_o, RationalRegulator)
    assert _relative(wrapped.axis_response(W, "z"), reference.axis_response(W, "z")) < 1e-12
    np.testing.assert_allclose(
        wrapped.regulator_e.frequency_response(W),
        reference.regulator_e.frequency_response(W),
        rtol=1e-12,
    )
    ss = wrapped.axis_state_space("z")
    ref = reference.axis_state_space("z")
    assert _relative(ss.frequency_response(W).complex, ref.frequency_response(W).complex) < 1e-9


def test_python_control_regulator_for_both_ports(arm4, arm4_q):
    g = control.tf([0.017], [0.005, 1.0])
    both = TwoPort.from_robot(arm4, arm4_q, regulator_o=g, regulator_e=g / 5)
    reference = TwoPort.from_robot(arm4, arm4_q, regulator_o=REG)
    assert _relative(both.axis_response(W, "x"), reference.axis_response(W, "x")) < 1e-12


def test_unusable_python_control_regulators_are_refused():
    with pytest.raises(UnsupportedModelError, match="continuous time"):
        as_regulator(control.tf([0.017], [1.0, -0.5], 1e-3))
    with pytest.raises(ShapeError, match="SISO"):
        as_regulator(control.ss(-np.eye(2), np.eye(2), np.eye(2), 0))
    with pytest.raises(ParameterError, match="right half-plane"):
        as_regulator(control.tf([1.0], [1.0, -3.0]))
    with pytest.raises(InputTypeError, match="regulator must be"):
        as_regulator("admittance")


def test_rounding_size_feedthrough_is_dropped_and_a_real_one_kept():
    tiny = as_regulator(control.ss([[-200.0]], [[1.0]], [[3.4]], [[5e-16]]))
    assert tiny.num.size == 1 and tiny.num[0] == pytest.approx(3.4, rel=1e-12)
    lead = as_regulator(control.tf([0.02, 0.04], [1.0, 20.0]))  # D = 0.02, a real lead
    np.testing.assert_allclose(lead.num, [0.02, 0.04], rtol=1e-15)
