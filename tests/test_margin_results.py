"""The margin result as a report and as labelled data."""

import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import ShapeError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4, kuka_lwr4_trajectory
from compliant.robust import (
    Rectangle,
    Verdict,
    complementary_stability,
    destabilizing_grid_frequency,
    margin_verdict,
    robust_stability_margin,
    zero_witness,
)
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
    assert res.verdict == Verdict.STABLE_ON_BAND_ONLY and not res.complementary_stable
    text = res.summary()
    assert text.startswith(
        "No verdict on robust stability: stable for the modelled uncertainty on the 450 "
        "frequencies analysed in [0.0001, 1e+05] rad/s only"
    )
    assert "Grid-limited" in text and "On the analysed band only, it tolerates" in text


#: Admittance gain 0.05, time constant 0.005 s at Fig. 2.13, z axis: margin 0.435 over (0, ∞)
#: (a destabilizing pair inside the unscaled boxes); the grids below start above its critical
#: frequency, or miss it.
_UNSTABLE = dict(gain=0.05, time_constant=0.005)


@pytest.fixture(scope="module")
def unstable_case():
    tp = TwoPort.from_robot(
        kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"], regulator_o=Admittance(**_UNSTABLE)
    )
    return tp, UncertainImpedance.human(), UncertainImpedance.stiff_environment()


def test_the_unstable_case_is_unstable_over_the_whole_axis(unstable_case):
    """The reference: certified over (0, ∞) on the default grid, a destabilizing pair at
    κ = 0.435 inside the unscaled boxes; ``complementary_stability`` agrees."""
    tp, human, env = unstable_case
    full = robust_stability_margin(tp, human, env, axis="z")
    assert full.band == (0.0, np.inf) and full.upper < 0.44
    assert full.verdict == Verdict.NOT_COMPLEMENTARY_STABLE
    assert not complementary_stability(tp, human, env, axis="z")


@pytest.mark.parametrize(
    "grid",
    [
        dict(omega=np.logspace(4, 5, 30), extend=False),
        dict(omega=np.logspace(6, 7, 30)),
    ],
    ids=["[1e4, 1e5] not extended", "[1e6, 1e7] extended"],
)
def test_a_band_that_starts_above_the_critical_frequency_gives_no_verdict(unstable_case, grid):
    import warnings

    tp, human, env = unstable_case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = robust_stability_margin(tp, human, env, axis="z", **grid)
    assert res.certified and res.lower >= 1.0  # what holds on the band analysed
    assert res.band[0] > 1e3 and not res.band_closed
    assert res.verdict == Verdict.STABLE_ON_BAND_ONLY
    assert not res.complementary_stable
    assert not res.to_xarray().complementary_stable.values
    headline = res.summary().splitlines()[0]
    assert headline.startswith("No verdict on robust stability")
    assert f"on [{res.band[0]:.3g}, ∞) rad/s only" in headline
    assert not complementary_stability(tp, human, env, axis="z", **grid)


def test_mu_on_a_grid_that_misses_the_critical_frequency_gives_no_verdict(unstable_case):
    """μ on 20 frequencies below 1 rad/s: bounds at the mass cap, true margin 0.435."""
    tp, human, env = unstable_case
    res = robust_stability_margin(
        tp, human, env, axis="z", method="mu", omega=np.logspace(-2, 0, 20), extend=False
    )
    assert res.lower >= 1.0 and res.grid_limited
    assert res.verdict == Verdict.STABLE_ON_BAND_ONLY and not res.complementary_stable
    assert res.summary().startswith("No verdict on robust stability")


@pytest.mark.parametrize(
    ("inputs", "expected"),
    [
        (dict(nominal_stable=False, lower=2.0, upper=2.0, certified=True), "nominally unstable"),
        (dict(lower=1.0, upper=1.0, certified=True), "complementary stable"),
        (dict(lower=1.2, upper=1.3, certified=False), "stable on the analysed band only"),
        (dict(lower=1.2, upper=1.3, certified=True, band_closed=False), "stable on the"),
        (dict(lower=0.5, upper=0.9, certified=True), "not complementary stable"),
        (dict(lower=0.9, upper=1.1, certified=True), "undecided"),
    ],
    ids=["unstable nominal", "certified at 1", "grid", "band above 0", "pair below 1", "bracket"],
)
def test_the_verdict_rule(inputs, expected):
    args = dict(nominal_stable=True, band_closed=True) | inputs
    assert str(margin_verdict(**args)).startswith(expected)
    batch = margin_verdict(**{k: np.full((2, 3), v) for k, v in args.items()})
    assert batch.shape == (2, 3) and np.all(np.char.startswith(batch, expected))


def test_a_sets_margin_is_the_same_bits_whatever_batch_it_is_evaluated_in():
    """The study evaluates a set's margin in whatever batch a pruned search asks for it and
    relies on getting the bits an exhaustive chunk gives: each bracket is searched on its own
    (a fixed number of levels per round), not with a budget shared by the batch. The chunk is
    the seventh of the full study's admittance grid at the first configuration of Fig. 2.13;
    with a budget shared by the batch, its set 96 has another margin alone (by 1.5e-8)."""
    q = kuka_lwr4_trajectory()[0]
    robot = kuka_lwr4()
    gain, tau = np.meshgrid(
        np.geomspace(1e-3, 0.3, 50), np.geomspace(0.005, 0.2, 50), indexing="ij"
    )
    gain, tau = gain.ravel()[1500:1750], tau.ravel()[1500:1750]
    box = (UncertainImpedance.human(), UncertainImpedance.stiff_environment())

    def margins(index):
        reg = Admittance(gain=gain[index], time_constant=tau[index])
        tp = TwoPort.from_robot(robot, q, regulator_o=reg, amplification=5.0)
        m = robust_stability_margin(tp, *box, axis="z")
        return np.stack([np.atleast_1d(m.upper), np.atleast_1d(m.lower)])

    everything = margins(np.arange(gain.size))
    picked = np.array([3, 96, 130, 201])
    assert np.array_equal(margins(picked), everything[:, picked])
    assert np.array_equal(margins(np.array([96])), everything[:, [96]])


def test_a_destabilizing_grid_frequency_bounds_the_margin_and_no_other():
    """Sets with margin < 1 (high gains) get a frequency where the boxes scaled by the level
    hold a destabilizing pair: a pair (Z_o, Z_e) inside them with det(I + Y Z) = 0 there,
    checked by the determinant itself. Complementary-stable sets get none: a pair below κ*
    would contradict their certified margin."""
    q = KUKA_LWR4_POSES["fig_2_13"]
    gain, tau = np.meshgrid(np.geomspace(1e-3, 0.3, 6), np.geomspace(0.005, 0.2, 4))
    reg = Admittance(gain=gain.ravel(), time_constant=tau.ravel())
    tp = TwoPort.from_robot(kuka_lwr4(), q, regulator_o=reg, amplification=5.0)
    op, env = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    m = robust_stability_margin(tp, op, env, axis="z")
    level = 1.0 - 2e-6
    stable, frequency = destabilizing_grid_frequency(tp, op, env, axis="z", level=level)
    np.testing.assert_array_equal(stable, m.nominal_stable)
    found = ~np.isnan(frequency)
    assert found.any() and (stable & ~found).any()
    assert np.all(m.upper[found] < 1.0)
    assert not np.any(found & m.certified & (m.lower > level))
    # The pair at each frequency found, verified on the determinant.
    w = frequency[found]
    Y = tp.axis_response_at(np.where(found, frequency, 1.0)[:, None], "z")[found, 0]
    sides = [Rectangle(c, level * a, level * b) for c, a, b in (op.rectangle(w), env.rectangle(w))]
    det = Y[:, 0, 0] * Y[:, 1, 1] - Y[:, 0, 1] * Y[:, 1, 0]
    ok, z_o, z_e = zero_witness(Y[:, 0, 0], Y[:, 1, 1], det, *sides)
    assert ok.all()
    f = 1 + Y[:, 0, 0] * z_o + Y[:, 1, 1] * z_e + det * z_o * z_e
    assert np.all(np.abs(f) < 1e-9 * (1 + np.abs(Y[:, 0, 0] * z_o) + np.abs(det * z_o * z_e)))
    for z, (c, a, b) in ((z_o, op.rectangle(w)), (z_e, env.rectangle(w))):
        assert np.all(np.abs((z - c).real) <= level * a * (1 + 1e-9))
        assert np.all(np.abs((z - c).imag) <= level * b * (1 + 1e-9))
