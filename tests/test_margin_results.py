"""The margin result as a report and as labelled data."""

import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import ShapeError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import robust_stability_margin
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

GAINS = np.array([0.005, 0.05])
TAUS = np.array([0.005, 0.05, 0.2])


@pytest.fixture(scope="module")
def result():
    grid = Admittance(gain=GAINS[:, None], time_constant=TAUS[None, :])
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    return robust_stability_margin(
        tp, UncertainImpedance.human(), UncertainImpedance.stiff_environment(), axis="z"
    )


def test_summary_states_the_verdict_bounds_and_what_limited_the_margin(result):
    unstable = np.argwhere(result.nominal_stable & (result.upper < 1.0))
    capped = np.argwhere(result.capped_by == "mass")
    assert unstable.size and capped.size
    text = result.summary(tuple(unstable[0]))
    i = tuple(unstable[0])
    assert text.startswith("The loop is NOT robustly stable")
    assert f"{100 * result.lower[i]:.4g}%" in text
    assert f"±j{result.critical_frequency[i]:.6g} rad/s" in text
    assert f"k_e = {result.destabilizing['k_e'][i]:.4g}" in text
    assert "Certified over every frequency" in text
    text = result.summary(tuple(capped[0]))
    assert "a mass of the scaled boxes reaches zero" in text
    if result.lower[tuple(capped[0])] >= 1:
        assert text.startswith("The loop is robustly stable")


def test_to_xarray_labels_the_batch_and_the_frequencies(result):
    ds = result.to_xarray(
        dims=("gain", "time_constant"), coords={"gain": GAINS, "time_constant": TAUS}
    )
    assert ds.margin.dims == ("gain", "time_constant")
    np.testing.assert_array_equal(ds.margin.values, result.margin)
    np.testing.assert_array_equal(ds.complementary_stable.values, result.complementary_stable)
    assert ds.per_frequency.dims == ("gain", "time_constant", "omega")
    assert ds.omega.attrs["units"] == "rad/s" and ds.k_e.attrs["units"] == "N/m"
    j = int(np.argmin(result.margin[1]))
    assert float(ds.margin.sel(gain=0.05, time_constant=TAUS[j])) == result.margin[1, j]
    with pytest.raises(ShapeError, match="batch shape"):
        result.to_xarray(dims=("gain",))


def test_results_are_read_only(result):
    for array in (result.margin, result.per_frequency, result.destabilizing["k_e"]):
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0.0


def test_any_two_port_with_the_protocol_is_analysed_like_a_two_port(result):
    from compliant.twoport import AxisTwoPort

    grid = Admittance(gain=GAINS[:, None], time_constant=TAUS[None, :])
    inner = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)

    class Wrapped:  # not a TwoPort: only the members of the protocol
        delay = property(lambda self: inner.delay)
        axis_response = staticmethod(inner.axis_response)
        axis_response_at = staticmethod(inner.axis_response_at)
        axis_realization = staticmethod(inner.axis_realization)
        axis_factors = staticmethod(inner.axis_factors)
        axis_factor_response = staticmethod(inner.axis_factor_response)

    wrapped = Wrapped()
    assert isinstance(wrapped, AxisTwoPort) and not isinstance(wrapped, TwoPort)
    res = robust_stability_margin(
        wrapped, UncertainImpedance.human(), UncertainImpedance.stiff_environment(), axis="z"
    )
    np.testing.assert_array_equal(res.margin, result.margin)
    np.testing.assert_array_equal(res.certified, result.certified)


def test_capped_by_is_an_enum_for_one_two_port_and_its_values_for_a_batch(result):
    from compliant.robust import CappedBy

    assert set(np.unique(result.capped_by)) <= {str(c) for c in CappedBy}
    i = tuple(np.argwhere(result.capped_by == CappedBy.MASS)[0])
    grid = Admittance(gain=GAINS[i[0]], time_constant=TAUS[i[1]])
    tp = TwoPort.from_robot(kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    one = robust_stability_margin(
        tp, UncertainImpedance.human(), UncertainImpedance.stiff_environment(), axis="z"
    )
    assert one.capped_by is CappedBy.MASS


def test_a_grid_limited_summary_does_not_claim_robust_stability():
    import warnings

    tp = TwoPort.from_robot(
        kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"],
        regulator_o=Admittance(gain=0.005, time_constant=0.005),
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = robust_stability_margin(
            tp, UncertainImpedance.human(), UncertainImpedance.stiff_environment(), axis="z",
            search="grid",
        )  # fmt: skip
    assert res.grid_limited and res.lower >= 1
    text = res.summary()
    assert text.startswith("The loop is robustly stable on the frequencies analysed only")
    assert "Grid-limited" in text
