"""Plots of results: what is drawn is the result's data."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import ShapeError
from compliant.plotting.results import (
    characteristic_locus,
    plot_margin_curve,
    plot_margin_map,
    plot_nyquist,
    plot_twoport_entries,
)
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import robust_stability_margin
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

GAINS = np.array([0.003, 0.03, 0.3])
TAUS = np.array([0.002, 0.02])


@pytest.fixture(scope="module")
def grid_result():
    grid = Admittance(gain=GAINS[:, None], time_constant=TAUS[None, :])
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    res = robust_stability_margin(
        tp, UncertainImpedance.human(), UncertainImpedance.stiff_environment(), axis="z"
    )
    return tp, res


def test_margin_map_draws_the_margins_and_the_unstable_points(grid_result):
    _, res = grid_result
    fig = plot_margin_map(res.__class__(**{**res.__dict__, "margin": res.margin.T,
                                           "nominal_stable": res.nominal_stable.T}),
                          GAINS, TAUS, x_label="β_o/c_v", y_label="m_v/c_v (s)")  # fmt: skip
    ax = fig.axes[0]
    meshes = ax.collections
    shown = np.asarray(meshes[0].get_array()).reshape(TAUS.size, GAINS.size)
    stable = res.nominal_stable.T
    assert stable.any() and not stable.all()
    np.testing.assert_allclose(shown[stable], res.margin.T[stable])
    assert np.ma.getmaskarray(meshes[0].get_array()).reshape(shown.shape)[~stable].all()
    assert fig.axes[1].get_ylabel().startswith("robust-stability margin")
    assert ax.get_xscale() == "log"
    plt.close(fig)
    with pytest.raises(ShapeError, match="batch shape"):
        plot_margin_map(res, GAINS, TAUS, x_label="x", y_label="y")


def test_margin_curve_marks_the_margin_and_critical_frequency(grid_result):
    _, res = grid_result
    i = np.argwhere(res.nominal_stable & np.isfinite(res.critical_frequency))[0]
    fig = plot_margin_curve(res, tuple(i))
    ax = fig.axes[0]
    line = ax.lines[0]
    np.testing.assert_allclose(line.get_xdata(), res.omega)
    hline = next(ln for ln in ax.lines if ln.get_label().startswith("margin"))
    assert hline.get_ydata()[0] == pytest.approx(res.margin[tuple(i)])
    plt.close(fig)


def test_nyquist_curve_is_the_characteristic_function(grid_result):
    tp, _ = grid_result
    w = np.logspace(-1, 3, 300)
    Y = tp.axis_response(w, "z")[0, 0]
    op, env = (2.0, 10.0, 100.0), (0.5, 100.0, 1e5)
    f = characteristic_locus(w, Y, op, env)
    s = 1j * w
    Z = np.zeros((w.size, 2, 2), dtype=complex)
    Z[:, 0, 0] = op[0] * s + op[1] + op[2] / s
    Z[:, 1, 1] = env[0] * s + env[1] + env[2] / s
    np.testing.assert_allclose(f, np.linalg.det(np.eye(2) + Y @ Z), rtol=1e-10)
    fig = plot_nyquist(w, Y, op, env)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), f.imag)
    plt.close(fig)
    fig = plot_twoport_entries(w, Y)
    np.testing.assert_allclose(fig.axes[0].lines[1].get_ydata(), np.abs(Y[:, 0, 1]))
    plt.close(fig)
    with pytest.raises(ShapeError):
        characteristic_locus(w[:-1], Y, op, env)
