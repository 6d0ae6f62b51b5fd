"""The compiled grid searches (compliant.robust.search_kernel) against the numpy κ brackets
and zero tests they replace, on the KUKA z axis: the pruned grid search with every regulator
structure of the study, the grid witness at two scales of the boxes."""

import numpy as np
import pytest

from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust.problem import problem_of
from compliant.robust.search import (
    SCOUT_STEP,
    WITNESS_STEP,
    factored_grid_witness,
    grid_witness,
    kappa_brackets,
    kappa_search,
    zero_exists,
)
from compliant.twoport import TwoPort
from tests.kuka_grids import CAP, GRID, HUMAN, WALL, random_regulator

TOL = 2.5e-7


def _numpy_pruned_search(Y, omega):
    """The pruned grid search in numpy: the scout frequencies first, their minima pruning
    the others (kappa_brackets with prune)."""
    n_pt, n_w = Y.shape[:2]
    lo, hi = np.empty((n_pt, n_w)), np.empty((n_pt, n_w))
    scout = np.arange(0, n_w, SCOUT_STEP)
    others = np.setdiff1d(np.arange(n_w), scout)
    best = None
    for cols in (scout, others):
        lo_c, hi_c = kappa_brackets(
            Y[:, cols].reshape(-1, 2, 2),
            np.tile(omega[cols], n_pt),
            np.repeat(np.arange(n_pt), cols.size),
            n_pt,
            HUMAN,
            WALL,
            CAP,
            TOL,
            True,
            start=best,
        )
        lo[:, cols], hi[:, cols] = lo_c.reshape(n_pt, -1), hi_c.reshape(n_pt, -1)
        best = np.min(np.where(np.isnan(hi[:, cols]), np.inf, hi[:, cols]), axis=1)
    return lo, hi


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_compiled_grid_search_equals_the_numpy_one(structure):
    robot = kuka_lwr4().linearize(KUKA_LWR4_POSES["fig_2_13"])
    regulator = random_regulator(structure, 60, 21)
    twoport = TwoPort(linearization=robot, regulator_o=regulator, regulator_e=regulator.scaled(0.2))
    Y = problem_of(twoport, GRID, "z").Y
    lo, hi = kappa_search(Y, GRID, HUMAN, WALL, CAP, TOL, True)
    ref_lo, ref_hi = _numpy_pruned_search(Y, GRID)
    # The same rounds, levels and pruning: the same decisions, to the bit on these grids.
    np.testing.assert_array_equal(np.isnan(hi), np.isnan(ref_hi))
    np.testing.assert_array_equal(lo, ref_lo)
    np.testing.assert_array_equal(hi[~np.isnan(hi)], ref_hi[~np.isnan(ref_hi)])
    # Pruning took place and left valid brackets: every two-port's minimum was found.
    assert np.isnan(hi).mean() > 0.1
    assert np.all(lo <= np.where(np.isnan(hi), np.inf, hi))
    _, full_hi = kappa_search(Y, GRID, HUMAN, WALL, CAP, TOL, False)
    np.testing.assert_allclose(np.nanmin(hi, axis=1), np.min(full_hi, axis=1), rtol=4 * TOL)


def _numpy_witness(Y, omega, level):
    """The grid witness in numpy: every 16th frequency, then every 4th, then the rest, the
    first frequency of a pass with a destabilizing pair of the scaled boxes."""
    n_pt, n_w = Y.shape[:2]
    found = np.full(n_pt, np.nan)
    tested = np.zeros(n_w, dtype=bool)
    for step in (WITNESS_STEP, SCOUT_STEP, 1):
        cols = np.flatnonzero(~tested & (np.arange(n_w) % step == 0))
        tested[cols] = True
        for p in np.flatnonzero(np.isnan(found)):
            w = omega[cols]
            zero = zero_exists(
                Y[p, cols], HUMAN.rectangle(w), WALL.rectangle(w), np.full(w.size, level)
            )
            if zero.any():
                found[p] = w[np.argmax(zero)]
    return found


@pytest.mark.parametrize("level", [0.3, 0.9])
def test_compiled_grid_witness_equals_the_numpy_one(level):
    robot = kuka_lwr4().linearize(KUKA_LWR4_POSES["fig_2_13"])
    regulator = random_regulator("admittance", 80, 21)
    twoport = TwoPort(linearization=robot, regulator_o=regulator, regulator_e=regulator.scaled(0.2))
    Y = problem_of(twoport, GRID, "z").Y
    found = grid_witness(Y, GRID, HUMAN, WALL, level)
    np.testing.assert_array_equal(found, _numpy_witness(Y, GRID, level))
    assert 0 < np.isfinite(found).sum() < found.size  # both outcomes present
    # From the robot's part and the regulators (Y formed where tested): the same frequencies.
    H, g_o, g_e = twoport.axis_factor_response(GRID, "z")
    factored = factored_grid_witness(H, g_o, g_e, GRID, HUMAN, WALL, level)
    np.testing.assert_array_equal(factored, found)
