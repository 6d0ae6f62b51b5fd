"""The compiled certified search (compliant.robust.certify_kernel) on regulator grids.

It is checked three ways on every regulator structure of the study at the KUKA z axis:
against the numpy branch and bound (compliant.robust.certify.certified_minimum with the same
κ brackets) on the same modal form; for independence of the batch (a two-port searched alone
gives the same bits as in a grid); and against the model itself: the certified lower bound
must not exceed κ(ω) bracketed from the two-port's own frequency response (not the modal
form) on a dense grid, and the upper bound is attained where the search says.
"""

from functools import partial

import numpy as np
import pytest

from compliant.controllers import Admittance, RationalRegulator
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust.certify import (
    FactoredModalForm,
    certified_margin_search,
    search_above_low_band,
)
from compliant.robust.nominal import nominal_loop
from compliant.robust.problem import (
    expansion_of,
    modal_form_of,
    problem_of,
)
from compliant.robust.search import certified_brackets, kappa_brackets, kappa_search
from compliant.twoport import TwoPort
from tests.kuka_grids import CAP, GRID, HUMAN, WALL, random_regulator

AXIS = "z"
GAP = 1e-6
TOL = GAP / 4


@pytest.fixture(scope="module")
def robot():
    """The KUKA LWR 4+ linearized at the first configuration of Fig. 2.13."""
    return kuka_lwr4().linearize(KUKA_LWR4_POSES["fig_2_13"])


def _problem(robot, structure: str, n: int, seed: int = 3):
    """The search's inputs for the nominally stable sets of a random grid of the structure:
    (two-port, modal form, band ends, starting bounds, stable indices), as the margin's steps
    compute them."""
    regulator = random_regulator(structure, n, seed)
    twoport = TwoPort(linearization=robot, regulator_o=regulator, regulator_e=regulator.scaled(0.2))
    prob = problem_of(twoport, GRID, AXIS)
    stable, _, end = nominal_loop(prob.realization, HUMAN, WALL, expansion_of(prob))
    idx = np.flatnonzero(stable.ravel())
    assert 5 <= idx.size  # enough nominally stable sets for the comparison to mean something
    _, hi = kappa_search(prob.Y, GRID, HUMAN, WALL, CAP, TOL, True)
    start = np.nanmin(np.where(np.isnan(hi), np.inf, hi), axis=-1)
    ends = np.minimum(np.minimum(end.kappa(HUMAN, WALL), CAP), start)[idx]
    gap = np.where(ends >= CAP, 1e-3, GAP)
    threshold = np.zeros(n)
    threshold[idx] = ends * (1 - gap)
    low = end.band(threshold, HUMAN, WALL)[idx]
    form = modal_form_of(prob, idx, GRID)
    assert isinstance(form, FactoredModalForm)
    return twoport, form, low, ends, gap, idx


def _numpy_search(form, low, start, gap):
    evaluate = partial(certified_brackets, operator=HUMAN, environment=WALL, cap=CAP, tol=TOL)
    return search_above_low_band(form, GRID, low, start, evaluate, HUMAN, WALL, gap=gap, known=GRID)


def _compiled_search(form, low, start, gap):
    return certified_margin_search(
        form, GRID, low, start, HUMAN, WALL, gap=gap, cap=CAP, tol=TOL, known=GRID
    )


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_compiled_search_agrees_with_the_numpy_search(robot, structure):
    _, form, low, start, gap, _ = _problem(robot, structure, 40)
    (ref, ref_covered), (got, covered) = (
        f(form, low, start, gap) for f in (_numpy_search, _compiled_search)
    )
    np.testing.assert_array_equal(covered, ref_covered)
    # Both searches are rigorous: each one's certified lower bound lies below the other's
    # upper bound (a zero was found there), and where the same decisions were taken (all sets
    # on these grids) the bounds agree to the bisection's rounding.
    both = ref.certified & got.certified
    assert both.mean() > 0.9
    assert np.all(got.lower[both] <= ref.upper[both] * (1 + 1e-12))
    assert np.all(ref.lower[both] <= got.upper[both] * (1 + 1e-12))
    np.testing.assert_allclose(got.upper, ref.upper, rtol=GAP)
    np.testing.assert_array_equal(got.certified, ref.certified)
    assert np.all(got.upper <= start)
    assert np.any(got.upper < start * (1 - GAP))  # the search improved on the grid's bound


def test_a_two_port_searched_alone_gives_the_same_bits(robot):
    _, form, low, start, gap, _ = _problem(robot, "admittance", 30, seed=5)
    grid_run, _ = _compiled_search(form, low, start, gap)
    for p in (0, 7, form.size - 1):
        one, _ = _compiled_search(form.subset(np.array([p])), low[[p]], start[[p]], gap[[p]])
        for field in ("upper", "lower", "frequency", "certified", "intervals"):
            np.testing.assert_array_equal(getattr(one, field), getattr(grid_run, field)[[p]])


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_compiled_bounds_hold_on_the_model_response(robot, structure):
    twoport, form, low, start, gap, idx = _problem(robot, structure, 12, seed=8)
    cs, _ = _compiled_search(form, low, start, gap)
    # κ(ω) from the model's own response (not the modal form) on a dense grid over the band
    # the search covers and a decade beyond: no bracket's upper end lies below the certified
    # lower bound.
    dense = np.logspace(np.log10(GRID[0]), np.log10(GRID[-1]) + 1, 6000)
    n = idx.size
    Y = twoport.axis_response(dense, AXIS).reshape(-1, dense.size, 2, 2)[idx]
    _, hi = _brackets(Y.reshape(-1, 2, 2), np.tile(dense, n), np.repeat(np.arange(n), dense.size))
    kappa_min = np.min(np.where(np.isnan(hi), np.inf, hi).reshape(n, dense.size), axis=1)
    assert cs.certified.all()
    assert np.all(cs.lower <= kappa_min * (1 + 1e-9))
    # The search is at least as good as the dense grid (it finds minima between its points).
    assert np.all(cs.upper <= np.minimum(kappa_min, CAP) * (1 + 1e-6))
    # Where the search found its bound at a frequency, the model's κ there is that bound.
    found = np.flatnonzero(np.isfinite(cs.frequency))
    assert found.size
    w = cs.frequency[found]
    Yw = twoport.axis_response(w, AXIS).reshape(-1, w.size, 2, 2)[idx[found], np.arange(w.size)]
    _, at = _brackets(Yw, w, np.arange(found.size))
    np.testing.assert_allclose(at, cs.upper[found], rtol=1e-6)


def _brackets(Y, w, owner):
    """κ brackets at the points (one per row), without pruning."""
    n = int(owner.max()) + 1
    return kappa_brackets(Y, w, owner, n, HUMAN, WALL, CAP, TOL, False)


def test_regulators_of_different_orders(robot):
    # A second-order operator regulator against a first-order environment one: the kernel
    # pads the shorter modal form with zero residues, which must change nothing.
    regulator_o = RationalRegulator(num=[0.02], den=[2e-5, 0.012, 1.0])
    regulator_e = Admittance(gain=0.004, time_constant=0.01)
    twoport = TwoPort(linearization=robot, regulator_o=regulator_o, regulator_e=regulator_e)
    prob = problem_of(twoport, GRID, AXIS)
    stable, _, end = nominal_loop(prob.realization, HUMAN, WALL, expansion_of(prob))
    assert bool(np.all(stable))
    form = modal_form_of(prob, np.array([0]), GRID)
    assert form.regulator_poles[0].shape[-1] == 2 and form.regulator_poles[1].shape[-1] == 1
    _, hi = kappa_search(prob.Y, GRID, HUMAN, WALL, CAP, TOL, False)
    start = np.minimum(np.nanmin(hi.reshape(1, -1), axis=-1), CAP)
    low = np.reshape(end.band(np.float64(start[0] * (1 - GAP)), HUMAN, WALL), 1)
    gap = np.full(1, GAP)
    ref, _ = _numpy_search(form, low, start, gap)
    got, _ = _compiled_search(form, low, start, gap)
    assert got.certified[0] and ref.certified[0]
    np.testing.assert_allclose(got.upper, ref.upper, rtol=GAP)
    assert got.lower[0] <= ref.upper[0] and ref.lower[0] <= got.upper[0]
