"""The modal step response of Y_eo against the exact discretization (seed 000, eq. 2.25).

``TwoPort.step_response_eo(method="modal")`` filters H₂'s modal step response by each
first-order regulator in closed form; ``method="exact"`` discretizes H₂ and the regulator
together by a matrix exponential per distinct denominator (python-control's step response for
a step). They must agree to 1e-9 of the response's largest value on every structure.
"""

from __future__ import annotations

import numpy as np
import pytest

import compliant.twoport.model as model
from compliant.controllers import PI, Admittance, LeadLag
from compliant.errors import ParameterError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.twoport import TwoPort, itae, performance_costs

GRIDS = {
    "admittance": Admittance(
        gain=np.geomspace(1e-3, 0.3, 7)[:, None], time_constant=np.geomspace(0.005, 0.2, 6)
    ),
    "pi": PI(kp=np.geomspace(1e-4, 0.1, 6)[:, None], ki=np.geomspace(1e-3, 10.0, 5)),
    "lead_lag": LeadLag(
        gain=np.geomspace(1e-3, 0.3, 3)[:, None, None],
        zero=np.geomspace(0.1, 200.0, 4)[:, None],
        pole=np.geomspace(0.1, 200.0, 4),
    ),
}


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


@pytest.mark.parametrize("pose", ["fig_2_13", "stiff"])
@pytest.mark.parametrize("structure", list(GRIDS))
def test_modal_step_response_matches_the_exact_discretization(robot, pose, structure):
    q = KUKA_LWR4_POSES[pose]
    tp = TwoPort.from_robot(robot, q, regulator_o=GRIDS[structure], amplification=5.0)
    for axis in ("x", "z"):
        kw = {"reference": "asymptote", "missing": "nan"}
        t, y_m, sp_m = tp.step_response_eo(axis, method="modal", **kw)
        _, y_e, sp_e = tp.step_response_eo(axis, method="exact", **kw)
        scale = np.abs(y_e).max(axis=-1, keepdims=True)
        assert np.all(np.abs(y_m - y_e) <= 1e-9 * scale)
        np.testing.assert_array_equal(np.isnan(sp_m), np.isnan(sp_e))
        ok = ~np.isnan(sp_e)
        assert np.all(np.abs(sp_m - sp_e)[ok] <= 1e-9 * np.broadcast_to(scale, sp_e.shape)[ok])
    costs = performance_costs(tp, "z", 5.0)
    _, y_e, sp_e = tp.step_response_eo("z", method="exact", reference="asymptote", missing="nan")
    ok = np.all(np.isfinite(sp_e), axis=-1)
    np.testing.assert_allclose(costs["C_I"][ok], itae(t, y_e[ok], sp_e[ok]), rtol=1e-8)


def test_a_regulator_pole_near_a_pole_of_h2_falls_back_to_the_exact_discretization(
    robot, monkeypatch
):
    tp = TwoPort.from_robot(
        robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=GRIDS["admittance"], amplification=5.0
    )
    _, y_exact, _ = tp.step_response_eo("z", method="exact")
    monkeypatch.setattr(model, "MODAL_SEPARATION", np.inf)  # every pole "near": all exact
    _, y_fallback, _ = tp.step_response_eo("z", method="modal")
    np.testing.assert_array_equal(y_fallback, y_exact)


def test_an_unknown_method_is_refused(robot):
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=GRIDS["pi"])
    with pytest.raises(ParameterError, match="method must be 'modal' or 'exact'"):
        tp.step_response_eo("z", method="expm")
