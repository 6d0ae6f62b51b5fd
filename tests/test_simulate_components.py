"""Contact laws, friction, profiles, metrics, discrete blocks, datasets and the operator."""

import control
import numpy as np
import pytest

from compliant.errors import InputTypeError, ParameterError, ShapeError
from compliant.simulate import (
    DelayLine,
    DiscreteSystem,
    Friction,
    HuntCrossley,
    KelvinVoigt,
    Operator,
    Profile,
    contact_force,
    envelope_fit,
    envelope_growth_rate,
    limit_cycle,
    residual_amplitude,
    settling_time,
    time_series,
    zero_order_hold,
)

LAWS = [
    KelvinVoigt(stiffness=5e4, damping=80.0),
    HuntCrossley(stiffness=1e7, damping=2e6, exponent=1.5),
    HuntCrossley(stiffness=1e5, damping=1e4, exponent=1.0),
]


@pytest.mark.parametrize("law", LAWS, ids=["kelvin-voigt", "hunt-crossley-1.5", "hunt-crossley-1"])
def test_law_derivatives_match_finite_differences(law):
    d, r, e = 2e-3, 0.05, 1e-8
    F, dF_dd, dF_dr = law.force(d, r)
    assert dF_dd == pytest.approx(
        (law.force(d + e, r)[0] - law.force(d - e, r)[0]) / (2 * e), rel=1e-5
    )
    assert dF_dr == pytest.approx(
        (law.force(d, r + e)[0] - law.force(d, r - e)[0]) / (2 * e), rel=1e-5
    )
    arrays = law.force(np.array([d]), np.array([r]))
    assert np.allclose([a[0] for a in arrays], [F, dF_dd, dF_dr])


@pytest.mark.parametrize("law", LAWS, ids=["kelvin-voigt", "hunt-crossley-1.5", "hunt-crossley-1"])
def test_activation_sign_is_where_the_clipped_law_pushes(law):
    rng = np.random.default_rng(0)
    d = rng.uniform(-2e-3, 2e-3, 2000)
    r = rng.uniform(-2.0, 2.0, 2000)
    F = law.force(d, r)[0]
    active = law.activation(d, r) > 0
    assert np.all(active == ((d > 0) & (F > 0)))
    assert np.all(contact_force(law, d, r) >= 0)
    assert np.all(contact_force(law, d, r)[~active] == 0)


def test_kelvin_voigt_jumps_at_impact_hunt_crossley_does_not():
    kv, hc = (
        KelvinVoigt(stiffness=1e4, damping=50.0),
        HuntCrossley(stiffness=1e4, damping=5e3, exponent=1.0),
    )
    assert float(contact_force(kv, 1e-12, 0.5)) == pytest.approx(25.0, rel=1e-6)
    assert float(contact_force(hc, 1e-12, 0.5)) < 1e-6


def test_law_parameters_are_validated():
    with pytest.raises(ParameterError, match="stiffness"):
        KelvinVoigt(stiffness=0.0)
    with pytest.raises(ParameterError, match="damping"):
        KelvinVoigt(stiffness=1.0, damping=-1.0)
    with pytest.raises(ParameterError, match="exponent"):
        HuntCrossley(stiffness=1.0, exponent=0.5)


def test_friction_slope_and_levels():
    f = Friction(
        coulomb=2.0, viscous=0.5, static=3.0, stribeck_velocity=0.01, smoothing_velocity=1e-3
    )
    v = np.array([-0.3, -1e-3, 2e-4, 0.02, 1.0])
    tau, slope = f.torque_and_slope(v)
    assert np.allclose(tau, f.torque(v))
    e = 1e-7
    numeric = (f.torque(v + e) - f.torque(v - e)) / (2 * e)
    assert np.allclose(slope, numeric, rtol=1e-5)
    assert f.torque(1.0) == pytest.approx(2.0 + 0.5, rel=1e-6)  # far from the Stribeck peak
    assert float(f.torque(0.0)) == 0.0
    assert f.torque_and_slope(0.02)[0] == pytest.approx(f.torque(np.array([0.02]))[0])
    with pytest.raises(ParameterError, match="static"):
        Friction(coulomb=2.0, viscous=0.0, static=1.0)


def test_profile_shapes_and_period():
    p = Profile(times=[0.0, 1.0, 2.0], values=[[0.0, 0.0], [1.0, 2.0], [1.0, 0.0]], shape="smooth")
    assert np.allclose(p(0.5), [0.5, 1.0])
    assert np.allclose(p(np.array([-1.0, 3.0])), [[0.0, 0.0], [1.0, 0.0]])
    eps = 1e-6
    assert np.allclose((p(1.0 + eps) - p(1.0 - eps)) / (2 * eps), 0.0, atol=1e-3)  # C¹ at a knot
    saw = Profile(times=[0.0, 1.0, 2.0], values=[0.0, 1.0, 0.0], period=2.0)
    t = np.linspace(0.0, 6.0, 61)
    assert np.allclose(saw(t), [saw(float(x)) for x in t])
    assert saw(4.5) == pytest.approx(0.5)
    with pytest.raises(ParameterError, match="increasing"):
        Profile(times=[0.0, 0.0], values=[1.0, 2.0])
    with pytest.raises(ShapeError):
        Profile(times=[0.0, 1.0], values=[1.0])


def test_metrics_on_known_signals():
    t = np.linspace(0.0, 10.0, 10001)
    decaying = 0.5 * np.exp(-2.0 * t) * np.sin(2 * np.pi * 3.0 * t)
    assert envelope_growth_rate(t, decaying, (1.0, 3.0)) == pytest.approx(-2.0, rel=0.1)
    growing = np.exp(0.7 * t) * np.sin(2 * np.pi * 2.0 * t)
    assert envelope_growth_rate(t, growing, (2.0, 8.0)) == pytest.approx(0.7, rel=0.05)
    fit = envelope_fit(t, growing, (2.0, 8.0))
    assert fit.r_squared > 0.9 and fit.peaks > 20
    # beating of 2 and 2.2 Hz: the peaks swing with the 5 s beat, no exponential fits them
    beating = np.sin(2 * np.pi * 2.0 * t) + 0.9 * np.sin(2 * np.pi * 2.2 * t)
    assert envelope_fit(t, beating, (0.5, 6.0)).r_squared < 0.5
    cycle = limit_cycle(t, 3.0 + 0.25 * np.sin(2 * np.pi * t / 0.8), (2.0, 8.4))
    assert cycle.period == pytest.approx(0.8, rel=1e-3)
    assert cycle.amplitude == pytest.approx(0.25, rel=1e-3)
    assert cycle.mean == pytest.approx(3.0, rel=1e-3)
    assert residual_amplitude(t, np.sin(t), (0.0, 10.0)) == pytest.approx(1.0, rel=1e-4)
    step = 1.0 - np.exp(-t)
    assert settling_time(t, step, 1.0, 0.05) == pytest.approx(-np.log(0.05), abs=2e-3)
    assert np.isnan(settling_time(t, np.sin(t), 0.0, 0.1))


def test_tustin_regulator_and_delay_line():
    T = 1e-3
    reg = DiscreteSystem([control.tf([0.017], [0.005, 1.0])], T)
    y = [reg.step([1.0])[0] for _ in range(3000)]
    assert y[-1] == pytest.approx(0.017, rel=1e-9)
    assert (reg.n_inputs, reg.n_outputs) == (1, 1)
    # bilinear map of G(s) = 0.017/(0.005 s + 1): y_k = a y_{k−1} + b (u_k + u_{k−1})
    a = (2 * 0.005 - T) / (2 * 0.005 + T)
    assert y[1] - a * y[0] == pytest.approx(2 * 0.017 * T / (2 * 0.005 + T), rel=1e-12)
    line = DelayLine(samples=2, width=2)
    out = [line.push([k, -k]) for k in range(4)]
    assert np.allclose(out, [[0, 0], [0, 0], [0, 0], [1, -1]])
    with pytest.raises(InputTypeError):
        DiscreteSystem([1.0], T)
    with pytest.raises(ShapeError):
        reg.step([1.0, 2.0])


def test_zero_order_hold_of_a_double_integrator():
    Ad, Bd = zero_order_hold([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.1)
    assert np.allclose(Ad, [[1.0, 0.1], [0.0, 1.0]])
    assert np.allclose(Bd, [[0.005], [0.1]])


def test_time_series_carries_units():
    ds = time_series(
        [0.0, 1.0],
        {"f": (("axis",), [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], "N", "force")},
        coords={"axis": ["x", "y", "z"]},
        attrs={"note": "test"},
    )
    assert ds["f"].attrs == {"units": "N", "long_name": "force"}
    assert ds.time.attrs["units"] == "s"
    assert float(ds["f"].sel(axis="z")[1]) == 6.0
    with pytest.raises(ShapeError, match="variable 'g'"):
        time_series([0.0, 1.0], {"g": ((), [1.0], "N", "bad")})


def test_operator_must_lie_in_the_human_box():
    push = Profile(times=[0.0], values=[[0.0, 0.0, -20.0]])
    hand = Operator(mass=3.0, damping=30.0, stiffness=10.0, force=push)
    assert hand.impedance(2.0) == pytest.approx(6.0j + 30.0 + 10.0 / 2.0j)
    with pytest.raises(ParameterError, match="mass"):
        Operator(mass=5.0, damping=30.0, stiffness=10.0, force=push)
    with pytest.raises(InputTypeError, match="three channels"):
        Operator(mass=1.0, damping=1.0, stiffness=1.0, force=Profile(times=[0.0], values=[1.0]))
