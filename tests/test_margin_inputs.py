"""What the margin accepts: validated responses, python-control objects, typed refusals."""

import warnings

import control
import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import (
    GridLimitedWarning,
    InputTypeError,
    NonFiniteError,
    ParameterError,
    ShapeError,
)
from compliant.response import FrequencyResponse
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import complementary_stability, robust_stability_margin
from compliant.robust.margin import extended_grid
from compliant.twoport import DEFAULT_OMEGA, TwoPort
from compliant.uncertainty import UncertainImpedance

HUMAN = UncertainImpedance.human()
WALL = UncertainImpedance.stiff_environment()


@pytest.fixture(scope="module")
def kuka():
    """The KUKA z-axis two-port of the seed's pose with a gain whose margin is 0.435."""
    return TwoPort.from_robot(
        kuka_lwr4(),
        KUKA_LWR4_POSES["fig_2_13"],
        regulator_o=Admittance(gain=0.05, time_constant=0.005),
    )


@pytest.fixture(scope="module")
def kuka_margin(kuka):
    return robust_stability_margin(kuka, HUMAN, WALL, axis="z")


def test_kuka_model_margin_is_certified(kuka_margin):
    assert kuka_margin.certified and not kuka_margin.grid_limited
    assert kuka_margin.margin == pytest.approx(0.435, abs=1e-3)
    assert kuka_margin.critical_frequency == pytest.approx(149.6, abs=0.5)


def test_non_finite_response_is_refused(kuka):
    w = np.logspace(-2, 3, 300)
    Y = kuka.axis_response(w, "z")
    with pytest.raises(NonFiniteError):
        robust_stability_margin(np.full_like(Y, np.nan), HUMAN, WALL, omega=w, nominal_stable=True)
    hole = Y.copy()
    k = np.argmin(np.abs(w - 136.0))
    hole[k - 10 : k + 11] = np.nan
    with pytest.raises(NonFiniteError, match="21"):
        FrequencyResponse(w, hole)


def test_raw_response_is_grid_limited_and_says_so(kuka, kuka_margin):
    w = DEFAULT_OMEGA
    with pytest.warns(GridLimitedWarning):
        res = robust_stability_margin(
            kuka.axis_response(w, "z"), HUMAN, WALL, omega=w, nominal_stable=True
        )
    assert res.grid_limited and not res.certified and res.band == (w[0], w[-1])
    # The grid of the seed misses the joint resonance at 150 rad/s: the verdict is flagged.
    assert res.margin > 1.0 > kuka_margin.margin


def test_python_control_forms_give_the_same_margin(kuka, kuka_margin):
    ss = kuka.axis_state_space("z")
    from_ss = robust_stability_margin(ss, HUMAN, WALL)
    assert from_ss.certified
    assert from_ss.margin == pytest.approx(kuka_margin.margin, rel=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control's conversion warnings
        tf = control.tf(ss)
    # Realized entry by entry (232 states, ill-conditioned modes): compared on the grid with
    # refinement, where the certified search would spend its budget on the conditioning.
    with pytest.warns(GridLimitedWarning):
        from_tf = robust_stability_margin(tf, HUMAN, WALL, search="refined")
    assert from_tf.nominal_stable
    # The transfer function's polynomials hold coefficients over 100 decades; its response
    # agrees with the state space to about 2e-7, and the margin with it.
    assert from_tf.margin == pytest.approx(kuka_margin.margin, rel=1e-6)
    reduced = kuka.reduced_axis_model("z").system
    assert np.abs(reduced.D).max() > 0  # rounding-size D, accepted
    from_reduced = robust_stability_margin(reduced, HUMAN, WALL)
    assert from_reduced.margin == pytest.approx(kuka_margin.margin, rel=1e-6)


def test_frd_is_accepted_with_a_stability_statement(kuka):
    w = np.logspace(-2, 4, 300)
    frd = FrequencyResponse(w, kuka.axis_response(w, "z")).to_frd()
    with pytest.raises(ParameterError, match="nominal_stable"):
        robust_stability_margin(frd, HUMAN, WALL)
    with pytest.warns(GridLimitedWarning):
        res = robust_stability_margin(frd, HUMAN, WALL, nominal_stable=True)
    assert res.nominal_stability_method == "stated" and res.grid_limited


def test_real_feedthrough_is_refused():
    sys = control.ss([[-1.0, 0], [0, -2.0]], np.eye(2), np.eye(2), 0.5 * np.eye(2))
    with pytest.raises(ValueError, match="strictly proper"):
        robust_stability_margin(sys, HUMAN, WALL)


def test_bad_arguments_get_typed_errors(kuka):
    with pytest.raises(ParameterError, match="method"):
        robust_stability_margin(kuka, HUMAN, WALL, axis="z", method="hinf")
    with pytest.raises(ParameterError, match="tol"):
        robust_stability_margin(kuka, HUMAN, WALL, axis="z", tol=-1.0)
    with pytest.raises(ParameterError, match="search"):
        robust_stability_margin(kuka, HUMAN, WALL, axis="z", search="dense")
    with pytest.raises(ParameterError, match="axis"):
        robust_stability_margin(kuka, HUMAN, WALL)
    with pytest.raises(InputTypeError, match="operator"):
        robust_stability_margin(kuka, (0.1, 4.1), WALL, axis="z")
    with pytest.raises(ParameterError, match="rotational"):
        robust_stability_margin(kuka, HUMAN, WALL, axis="rx")
    with pytest.raises(ParameterError, match="twoport"):
        robust_stability_margin(0.5, HUMAN, WALL)
    with pytest.raises(ShapeError):
        FrequencyResponse(np.array([1.0, 2.0]), np.zeros((3, 2, 2)))
    with pytest.raises(ParameterError):
        FrequencyResponse(np.array([2.0, 1.0]), np.zeros((2, 2, 2)))


def test_classification_agrees_with_the_certified_margin(kuka):
    grid = Admittance(gain=np.array([0.002, 0.01, 0.05])[:, None], time_constant=[0.005, 0.05])
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    res = robust_stability_margin(tp, HUMAN, WALL, axis="z")
    verdict = complementary_stability(tp, HUMAN, WALL, axis="z")
    assert np.array_equal(verdict, res.complementary_stable)
    assert verdict[0, 0] and not verdict[2, 0]


def test_extended_grid_keeps_the_density():
    w = np.logspace(-2, 2, 200)
    ext = extended_grid(w)
    assert ext[0] == pytest.approx(1e-4) and ext[-1] == pytest.approx(1e5)
    assert np.all(np.diff(ext) > 0) and np.isin(w, ext).all()
    ratios = np.diff(np.log10(ext))
    assert ratios.max() == pytest.approx(ratios.min(), rel=0.05)
