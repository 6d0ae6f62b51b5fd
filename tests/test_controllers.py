"""Regulator structures: responses, Tustin, DC gain, state space, grids (seed 000, §2.5.2)."""

import dataclasses

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.controllers import PI, Admittance, LeadLag, RationalRegulator, Regulator
from compliant.errors import ImproperRegulatorError, ParameterError, ShapeError

OMEGA = np.logspace(-2, 2, 200)
T = 1e-3

SCALAR_REGULATORS = [
    (Admittance(gain=0.0115, time_constant=0.05), control.tf([0.0115], [0.05, 1.0])),
    (Admittance(gain=2.0, time_constant=0.0), control.tf([2.0], [1.0])),
    (PI(kp=0.01, ki=0.3), control.tf([0.01, 0.3], [1.0, 0.0])),
    (PI(kp=0.0, ki=0.3), control.tf([0.3], [1.0, 0.0])),
    (LeadLag(gain=0.02, zero=2.0, pole=20.0), control.tf([0.02, 0.04], [1.0, 20.0])),
    (LeadLag(gain=0.02, zero=20.0, pole=2.0), control.tf([0.02, 0.4], [1.0, 2.0])),
    (
        RationalRegulator(num=[1.0, 3.0, 2.0], den=[2.0, 1.0, 5.0]),
        control.tf([1.0, 3.0, 2.0], [2.0, 1.0, 5.0]),
    ),
]
IDS = ["admittance", "pure-gain", "pi", "integrator", "lead", "lag", "rational"]


def _tf_response(sys, omega):
    return np.asarray(sys(1j * np.asarray(omega)), dtype=complex)


@pytest.mark.parametrize(("reg", "sys"), SCALAR_REGULATORS, ids=IDS)
def test_frequency_response_equals_python_control(reg, sys):
    G = reg.frequency_response(OMEGA)
    assert reg.batch_shape == () and G.shape == (200,)
    np.testing.assert_allclose(G, _tf_response(sys, OMEGA), rtol=1e-12)


@pytest.mark.parametrize(("reg", "sys"), SCALAR_REGULATORS, ids=IDS)
def test_tustin_response_equals_sampled_system(reg, sys):
    w = np.concatenate([OMEGA, [1e3, 3e3]])  # up to ~1 rad/sample
    Gd = reg.discrete_frequency_response(w, T)
    sysd = control.sample_system(sys, T, "tustin")
    np.testing.assert_allclose(Gd, np.asarray(sysd(np.exp(1j * w * T))), rtol=1e-9)


@pytest.mark.parametrize(("reg", "sys"), SCALAR_REGULATORS, ids=IDS)
def test_state_space_and_dc_gain_equal_transfer_function(reg, sys):
    ss = reg.state_space()
    assert isinstance(ss, control.StateSpace)
    fr = np.squeeze(ss.frequency_response(OMEGA).complex)
    np.testing.assert_allclose(fr, _tf_response(sys, OMEGA), rtol=1e-10)
    assert reg.dc_gain().shape == ()
    np.testing.assert_allclose(reg.dc_gain(), control.dcgain(sys), rtol=1e-12)


def test_tustin_at_nyquist_is_high_frequency_gain():
    reg = LeadLag(gain=0.5, zero=1.0, pole=10.0)
    np.testing.assert_allclose(reg.discrete_frequency_response([np.pi / T], T), 0.5, rtol=1e-9)


def test_admittance_grid_shapes_match_elementwise_evaluation():
    gain = np.linspace(0.005, 0.03, 50)[:, None]
    tc = np.linspace(0.0, 0.2, 50)[None, :]
    reg = Admittance(gain=gain, time_constant=tc)
    assert reg.batch_shape == (50, 50)
    G = reg.frequency_response(OMEGA)
    Gd = reg.discrete_frequency_response(OMEGA, T)
    assert G.shape == Gd.shape == (50, 50, 200) and G.dtype == complex
    assert reg.dc_gain().shape == (50, 50)
    np.testing.assert_allclose(reg.dc_gain(), np.broadcast_to(gain, (50, 50)), rtol=0)
    for i, j in [(0, 0), (7, 31), (49, 49), (12, 0)]:
        one = reg.at((i, j))
        assert one.batch_shape == ()
        assert one.gain == gain[i, 0] and one.time_constant == tc[0, j]
        np.testing.assert_allclose(G[i, j], one.frequency_response(OMEGA), rtol=1e-12)
        np.testing.assert_allclose(Gd[i, j], one.discrete_frequency_response(OMEGA, T), rtol=1e-12)
        expected = gain[i, 0] / (tc[0, j] * 1j * OMEGA + 1)
        np.testing.assert_allclose(G[i, j], expected, rtol=1e-12)


def test_leadlag_and_pi_grids_broadcast():
    reg = LeadLag(gain=np.ones((3, 1, 1)), zero=np.arange(4.0)[:, None], pole=np.arange(1.0, 6.0))
    assert reg.batch_shape == (3, 4, 5)
    G = reg.frequency_response(OMEGA)
    assert G.shape == (3, 4, 5, 200)
    np.testing.assert_allclose(G[2, 3, 1], (1j * OMEGA + 3) / (1j * OMEGA + 2), rtol=1e-12)
    pi = PI(kp=np.array([0.0, 1.0]), ki=np.array([[1.0], [2.0], [0.5]]))
    assert pi.batch_shape == (3, 2) and pi.frequency_response(OMEGA).shape == (3, 2, 200)


def test_scaled_multiplies_the_overall_gain():
    g_o = Admittance(gain=np.array([0.01, 0.02]), time_constant=0.05)
    g_e = g_o.scaled(1 / 5)  # G_e = (β_e/β_o) G_o, β_o = 1, β_e = 1/5 (§2.5.2)
    assert type(g_e) is Admittance
    np.testing.assert_allclose(
        g_e.frequency_response(OMEGA), g_o.frequency_response(OMEGA) / 5, rtol=1e-14
    )
    for reg, _ in SCALAR_REGULATORS:
        scaled = reg.scaled(3.0)
        assert type(scaled) is type(reg)
        np.testing.assert_allclose(
            scaled.frequency_response(OMEGA), 3 * reg.frequency_response(OMEGA), rtol=1e-14
        )
    with pytest.raises(ParameterError):
        PI(kp=1.0, ki=1.0).scaled(-1.0)  # PI gains must stay >= 0
    with pytest.raises(ParameterError):
        g_o.scaled(np.array([1.0, 2.0]))


def test_parameters_and_replace():
    reg = LeadLag(gain=2.0, zero=[1.0, 2.0], pole=3.0)
    params = reg.parameters()
    assert list(params) == list(LeadLag.parameter_names) == ["gain", "zero", "pole"]
    np.testing.assert_array_equal(params["zero"], [1.0, 2.0])
    assert LeadLag(**params).batch_shape == (2,)
    with pytest.raises(ValueError, match="read-only"):
        reg.zero[0] = 5.0
    with pytest.raises(ParameterError):
        dataclasses.replace(reg, pole=-1.0)  # variants are validated too


def test_at_rejects_partial_or_out_of_range_index():
    reg = Admittance(gain=np.ones((2, 3)), time_constant=0.1)
    assert reg.at((-1, 2)).batch_shape == ()
    for bad in [0, (0,), (2, 0), (0, 0, 0), (0.5, 1)]:
        with pytest.raises(ShapeError):
            reg.at(bad)
    scalar = PI(kp=1.0, ki=2.0)
    assert scalar.at(()) is scalar


def test_leadlag_lead_has_positive_phase_lag_negative():
    # Phase of (jω + z)/(jω + p) is arctan(ω/z) − arctan(ω/p).
    lead = LeadLag(gain=1.0, zero=1.0, pole=10.0)  # pole > zero
    lag = LeadLag(gain=1.0, zero=10.0, pole=1.0)  # pole < zero
    assert np.all(np.angle(lead.frequency_response(OMEGA)) > 0)
    assert np.all(np.angle(lag.frequency_response(OMEGA)) < 0)
    np.testing.assert_allclose(
        np.angle(lead.frequency_response([np.sqrt(10.0)])),
        np.arctan(np.sqrt(10)) - np.arctan(1 / np.sqrt(10)),
        rtol=1e-12,
    )
    # Lead: DC gain K_u z/p below the high-frequency gain K_u; lag: above.
    assert lead.dc_gain() == pytest.approx(0.1) and lag.dc_gain() == pytest.approx(10.0)


def test_pi_integral_action():
    pi = PI(kp=0.01, ki=0.3)
    w = np.array([1e-8, 1e-6, 1e-4, 1e-2])
    mag = np.abs(pi.frequency_response(w))
    assert np.all(np.diff(mag) < 0) and mag[0] > 1e7
    np.testing.assert_allclose(mag[0], 0.3 / 1e-8, rtol=1e-6)
    assert pi.dc_gain() == np.inf
    assert np.isinf(pi.frequency_response([0.0])[0])
    np.testing.assert_allclose(pi.frequency_response([1e8]), 0.01, rtol=1e-6)  # → kp


def test_removable_singularities_at_zero_frequency():
    # kp s / s and K_u s / s are pure gains: their DC gain is finite.
    assert PI(kp=2.0, ki=0.0).dc_gain() == 2.0
    assert LeadLag(gain=3.0, zero=0.0, pole=0.0).dc_gain() == 3.0
    assert LeadLag(gain=3.0, zero=0.0, pole=1.0).dc_gain() == 0.0
    assert LeadLag(gain=3.0, zero=1.0, pole=0.0).dc_gain() == np.inf
    np.testing.assert_allclose(PI(kp=2.0, ki=0.0).frequency_response([0.0, 1.0]), [2.0, 2.0])


def test_from_physical_is_eq_2_29():
    beta, m_v, c_v = 1.0, np.array([0.5, 2.0]), 80.0
    reg = Admittance.from_physical(beta, m_v, c_v)
    np.testing.assert_allclose(reg.gain, beta / c_v, rtol=1e-15)
    np.testing.assert_allclose(reg.time_constant, m_v / c_v, rtol=1e-15)
    np.testing.assert_allclose(
        reg.frequency_response(OMEGA), beta / (m_v[:, None] * 1j * OMEGA + c_v), rtol=1e-12
    )


def test_rational_regulator_is_a_thin_subclass():
    assert issubclass(RationalRegulator, Regulator)
    reg = RationalRegulator(num=[0.0, 0.0, 4.0], den=[1.0, 2.0])  # leading zeros dropped
    np.testing.assert_array_equal(reg.num, [4.0])
    assert reg.batch_shape == () and reg.dc_gain() == 2.0
    strictly_proper = RationalRegulator(num=[1.0, 2.0], den=[1.0, 3.0, 2.0])
    np.testing.assert_allclose(
        strictly_proper.frequency_response(OMEGA), 1 / (1j * OMEGA + 1), rtol=1e-12
    )


@settings(max_examples=50, deadline=None)
@given(
    gain=st.floats(0, 10),
    zero=st.floats(0, 100),
    pole=st.floats(0.01, 100),
    factor=st.floats(0, 5),
)
def test_leadlag_scaling_is_linear(gain, zero, pole, factor):
    reg = LeadLag(gain=gain, zero=zero, pole=pole)
    np.testing.assert_allclose(
        reg.scaled(factor).frequency_response(OMEGA),
        factor * reg.frequency_response(OMEGA),
        rtol=1e-12,
        atol=1e-300,
    )


# --- errors ----------------------------------------------------------------------------------


def test_negative_time_constant_is_rejected():
    with pytest.raises(ParameterError, match="time_constant"):
        Admittance(gain=1.0, time_constant=[0.1, -0.1])


def test_non_finite_parameter_is_rejected():
    with pytest.raises(ParameterError, match="gain"):
        Admittance(gain=np.nan, time_constant=0.1)


def test_pi_needs_a_nonzero_gain():
    with pytest.raises(ParameterError):
        PI(kp=[0.0, 1.0], ki=0.0)


def test_leadlag_rejects_negative_frequencies():
    with pytest.raises(ParameterError, match="pole"):
        LeadLag(gain=1.0, zero=1.0, pole=-1.0)


def test_improper_rational_regulator():
    with pytest.raises(ImproperRegulatorError):
        RationalRegulator(num=[1.0, 0.0, 0.0], den=[1.0, 1.0])
    with pytest.raises(ImproperRegulatorError):
        RationalRegulator(num=[1.0], den=[0.0, 1.0])


def test_from_physical_undefined_and_negative():
    with pytest.raises(ImproperRegulatorError):
        Admittance.from_physical(1.0, 0.0, 0.0)
    with pytest.raises(ParameterError):
        Admittance.from_physical(1.0, -1.0, 10.0)
    with pytest.raises(ParameterError):
        Admittance.from_physical(1.0, 1.0, 0.0)  # pure virtual mass: no form (2.29)


def test_state_space_of_a_grid_names_batch_shape():
    with pytest.raises(ShapeError, match=r"\(2, 3\)"):
        Admittance(gain=np.ones((2, 3)), time_constant=0.1).state_space()


def test_parameters_must_broadcast():
    with pytest.raises(ShapeError):
        LeadLag(gain=1.0, zero=np.ones(3), pole=np.ones(4))


def test_bad_sample_time():
    with pytest.raises(ParameterError):
        PI(kp=1.0, ki=1.0).discrete_frequency_response(OMEGA, 0.0)
