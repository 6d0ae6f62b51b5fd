"""The compiled cost kernels against the numpy definitions they replace (eqs. 2.23–2.25)."""

from __future__ import annotations

import numpy as np
import pytest

from compliant.controllers import PI, Admittance, LeadLag
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.twoport import (
    OuterLoop,
    TwoPort,
    amplification_cost,
    itae,
    performance_costs,
    transparency_cost,
)

REGULATORS = {
    "admittance": Admittance(
        gain=np.geomspace(1e-3, 0.3, 5)[:, None], time_constant=np.geomspace(0.005, 0.2, 4)
    ),
    "pi": PI(kp=np.geomspace(1e-4, 0.1, 4)[:, None], ki=np.geomspace(1e-3, 10.0, 3)),
    "lead_lag": LeadLag(
        gain=np.geomspace(1e-3, 0.3, 2)[:, None, None],
        zero=np.geomspace(0.1, 200.0, 3)[:, None],
        pole=np.geomspace(0.1, 200.0, 3),
    ),
}
OMEGA = np.geomspace(1e-2, 1e2, 80)


@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled 1 kHz"])
@pytest.mark.parametrize("structure", list(REGULATORS))
def test_performance_costs_match_the_numpy_definitions(structure, sampled):
    loop = OuterLoop(sample_time=1e-3) if sampled else OuterLoop()
    tp = TwoPort.from_robot(
        kuka_lwr4(),
        KUKA_LWR4_POSES["fig_2_13"],
        regulator_o=REGULATORS[structure],
        amplification=5.0,
        outer_loop=loop,
    )
    costs = performance_costs(tp, "z", 5.0, OMEGA, reference="asymptote")
    Y = tp.axis_response(OMEGA, "z")
    # Rounding of terms of the size of β (C_β: |β − |Y_eo|/|Y_ee||) and of |Y_oo| (C_T).
    np.testing.assert_allclose(costs["C_beta"], amplification_cost(Y, 5.0), atol=1e-12 * 5.0)
    scale = np.abs(Y[..., 0, 0]).mean(axis=-1)
    np.testing.assert_array_less(np.abs(costs["C_T"] - transparency_cost(Y)), 1e-12 * scale)
    if sampled:
        return  # the sampled loop's step response is not modelled (continuous path only)
    t, y, sp = tp.step_response_eo("z", reference="asymptote", missing="nan")
    ok = np.all(np.isfinite(sp), axis=-1)
    np.testing.assert_allclose(costs["C_I"][ok], itae(t, y[ok], sp[ok]), rtol=1e-12)
    np.testing.assert_array_equal(np.isnan(costs["C_I"]), ~ok)


def test_the_dc_reference_leaves_integrating_regulators_without_a_cost():
    tp = TwoPort.from_robot(
        kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=REGULATORS["pi"], amplification=5.0
    )
    costs = performance_costs(tp, "z", 5.0, OMEGA, reference="dc")
    assert np.all(np.isnan(costs["C_I"]))  # every PI set ramps: no constant set point
    costs = performance_costs(tp, "z", 5.0, OMEGA, reference="asymptote")
    assert np.all(np.isfinite(costs["C_I"]))


def test_a_regulator_pole_on_the_grid_gives_an_infinite_response_not_an_error():
    from compliant.twoport.kernels import rational_response

    s = 1j * np.array([1.0, 2.0, 3.0])
    num = np.array([[1.0 + 0j, 0.0]])  # G = s/(s² + 4): poles at ±2j
    den = np.array([[1.0 + 0j, 0.0, 4.0]])
    g = rational_response(num, den, s)
    assert np.isinf(g[0, 1]) and np.allclose(g[0, [0, 2]], s[[0, 2]] / (s[[0, 2]] ** 2 + 4))
