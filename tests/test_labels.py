"""Arrays over a regulator grid as labelled data."""

import numpy as np
import pytest

from compliant.controllers import PI, Admittance
from compliant.errors import ShapeError
from compliant.labels import grid_axes, labelled
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.twoport import TwoPort, transparency_cost


def test_grid_axes_name_the_parameters_that_vary_along_them():
    g, t = np.array([0.01, 0.02, 0.05]), np.array([0.005, 0.05])
    dims, coords = grid_axes(Admittance(gain=g[:, None], time_constant=t))
    assert dims == ("gain", "time_constant")
    np.testing.assert_array_equal(coords["gain"], g)
    np.testing.assert_array_equal(coords["time_constant"], t)
    # Both parameters varying along one axis: it is unnamed.
    dims, coords = grid_axes(PI(kp=[0.01, 0.02], ki=[0.1, 0.2]))
    assert dims == ("batch_0",) and coords == {}


def test_costs_and_responses_are_labelled_with_units():
    g, t = np.array([0.01, 0.05]), np.array([0.005, 0.02, 0.2])
    grid = Admittance(gain=g[:, None], time_constant=t)
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    w = np.logspace(-1, 2, 30)
    Y = tp.axis_response(w, "z")
    cost = labelled(transparency_cost(Y), grid, name="C_T", units="1")
    assert cost.dims == ("gain", "time_constant") and cost.gain.attrs["units"] == "m/(N·s)"
    assert float(cost.sel(gain=0.05, time_constant=0.02)) == transparency_cost(Y)[1, 1]
    resp = labelled(Y, grid, name="Y", units="m/(N·s)", trailing=("omega", "output", "input"),
                    trailing_coords={"omega": w, "output": ["V_o", "V_e"],
                                     "input": ["F_o", "-F_e"]})  # fmt: skip
    np.testing.assert_array_equal(resp.sel(output="V_e", input="F_o").values, Y[..., 1, 0])
    with pytest.raises(ShapeError, match="do not match"):
        labelled(Y, grid, name="Y", units="m/(N·s)")
