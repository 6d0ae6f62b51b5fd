"""Nominal stability of a regulator grid by the certified argument principle.

The count of closed-loop poles in the right half-plane (compliant.robust.winding) is checked
against the closed-loop eigenvalues (numpy's LAPACK, an independent method) on every regulator
structure of the study: on random grids, and on parameter sets within 1e-9 (relative, in the
gain) of a stability boundary located by bisection on the eigenvalues.
"""

import numpy as np
import pytest

from compliant.controllers import PI, Admittance, LeadLag
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import destabilizing_grid_frequency
from compliant.robust.nominal import ZeroEnd, nominal_loop
from compliant.robust.problem import analysis_grid, expansion_of, extended_grid, problem_of
from compliant.robust.winding import nominal_stable, right_half_plane_zeros
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance

HUMAN = UncertainImpedance.human()
WALL = UncertainImpedance.stiff_environment()
GRID = extended_grid(analysis_grid(np.logspace(-2, 2, 200)))
AXIS = "z"


@pytest.fixture(scope="module")
def robot():
    """The KUKA LWR 4+ linearized at the first configuration of Fig. 2.13."""
    q = KUKA_LWR4_POSES["fig_2_13"]
    return kuka_lwr4().linearize(q)


def _regulator(structure: str, gain: np.ndarray, rng: np.random.Generator):
    """A regulator of the structure with the given gains, the other parameters drawn."""
    n = gain.size
    if structure == "admittance":
        return Admittance(gain=gain, time_constant=10 ** rng.uniform(np.log10(0.005), -0.7, n))
    if structure == "pi":
        return PI(kp=gain, ki=10 ** rng.uniform(-3, 1, n))
    return LeadLag(
        gain=gain, zero=10 ** rng.uniform(-1, 2.3, n), pole=10 ** rng.uniform(-1, 2.3, n)
    )


def _gains(structure: str) -> tuple[float, float]:
    return (1e-4, 0.1) if structure == "pi" else (1e-3, 0.3)


def _twoport(linearization, regulator) -> TwoPort:
    return TwoPort(
        linearization=linearization, regulator_o=regulator, regulator_e=regulator.scaled(0.2)
    )


def _eigen(prob) -> tuple[np.ndarray, np.ndarray]:
    """Stability and the number of closed-loop poles with Re > 0, from the eigenvalues."""
    stable, poles, _ = nominal_loop(prob.realization, HUMAN, WALL, expansion_of(prob))
    unstable = np.sum(np.nan_to_num(poles.real, nan=-1.0) > 0, axis=-1)
    return stable.ravel(), unstable.ravel()


def _count(prob):
    n = int(np.prod(prob.batch))
    end = ZeroEnd.from_expansion(expansion_of(prob), HUMAN, WALL, (n,))
    return right_half_plane_zeros(prob.modal_form(np.arange(n)), end, HUMAN, WALL, GRID[-1])


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_count_equals_the_eigenvalues_on_random_sets(robot, structure):
    rng = np.random.default_rng(11)
    lo, hi = _gains(structure)
    regulator = _regulator(structure, 10 ** rng.uniform(np.log10(lo), np.log10(hi), 300), rng)
    prob = problem_of(_twoport(robot, regulator), GRID, AXIS)
    stable, unstable = _eigen(prob)
    counted = _count(prob)
    # Away from the boundary the count decides (almost) every set, and exactly.
    assert counted.decided.mean() > 0.95
    np.testing.assert_array_equal(counted.zeros[counted.decided], unstable[counted.decided])
    assert 0 < stable.sum() < stable.size  # both kinds present: the test can fail
    assert np.all(counted.zeros[~counted.decided] == -1)
    np.testing.assert_array_equal(nominal_stable(prob, HUMAN, WALL, GRID[-1]), stable)


def _boundary_gains(robot, structure: str, rng: np.random.Generator, n_lines: int):
    """Gains within 1e-9 (relative) of a flip of the eigenvalue verdict along the gain, with
    the other parameters of each line fixed (the regulators' gain lines)."""
    lo, hi = _gains(structure)
    found = []
    for _ in range(n_lines * 4):
        gains = np.geomspace(lo, hi, 40)
        template = _regulator(structure, gains[:1], rng)
        params = {k: np.broadcast_to(np.ravel(v), gains.shape).copy()
                  for k, v in template.parameters().items()}  # fmt: skip
        key = "kp" if structure == "pi" else "gain"
        params[key] = gains
        reg = type(template)(**params)
        stable, _ = _eigen(problem_of(_twoport(robot, reg), GRID, AXIS))
        flips = np.flatnonzero(stable[1:] != stable[:-1])
        if not flips.size:
            continue
        a, b = gains[flips[0]], gains[flips[0] + 1]
        sa = stable[flips[0]]
        for _ in range(60):  # bisection in log gain on the eigenvalue verdict
            mid = np.sqrt(a * b)
            params[key] = np.array([mid])
            one = {k: np.ravel(v)[:1] if k != key else v for k, v in params.items()}
            s, _ = _eigen(problem_of(_twoport(robot, type(template)(**one)), GRID, AXIS))
            a, b = (mid, b) if s[0] == sa else (a, mid)
            if b / a - 1 < 1e-12:
                break
        edge = np.sqrt(a * b)
        base = {k: np.ravel(v)[:1] for k, v in params.items() if k != key}
        found.append((base, key, edge * (1 + np.array([-1e-6, -1e-9, 1e-9, 1e-6]))))
        if len(found) == n_lines:
            break
    assert len(found) == n_lines, "no stability boundary crossed by the gain lines"
    return found


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_sets_within_1e9_of_the_boundary(robot, structure):
    rng = np.random.default_rng(5)
    lines = _boundary_gains(robot, structure, rng, n_lines=3)
    kind = {"admittance": Admittance, "pi": PI, "lead_lag": LeadLag}[structure]
    params: dict[str, list] = {}
    for base, key, gains in lines:
        for k, v in base.items():
            params.setdefault(k, []).append(np.repeat(v, gains.size))
        params.setdefault(key, []).append(gains)
    regulator = kind(**{k: np.concatenate(v) for k, v in params.items()})
    prob = problem_of(_twoport(robot, regulator), GRID, AXIS)
    stable, unstable = _eigen(prob)
    counted = _count(prob)
    # Decided sets are counted exactly, even this close; the others go to the eigenvalues.
    np.testing.assert_array_equal(counted.zeros[counted.decided], unstable[counted.decided])
    np.testing.assert_array_equal(nominal_stable(prob, HUMAN, WALL, GRID[-1]), stable)
    # Each line holds both verdicts at ±1e-6 (the bisection found a real boundary), and the
    # bisected intervals resolve a closed-loop pole that close to the axis.
    verdicts = stable.reshape(len(lines), 4)
    assert np.all(verdicts[:, 0] != verdicts[:, 3])
    assert np.all(counted.decided.reshape(len(lines), 4)[:, [0, 3]])


def test_screening_decides_as_the_eigenvalues(robot):
    rng = np.random.default_rng(2)
    regulator = _regulator("lead_lag", 10 ** rng.uniform(-3, np.log10(0.3), 120), rng)
    tp = _twoport(robot, regulator)
    stable, _ = destabilizing_grid_frequency(tp, HUMAN, WALL, np.logspace(-2, 2, 200), axis=AXIS)
    expected, _ = _eigen(problem_of(tp, GRID, AXIS))
    np.testing.assert_array_equal(stable.ravel(), expected)


def _f(Y: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """f = det(I + Y Z) with the nominal impedances, from a response Y (..., 2, 2)."""
    (mo, co, ko), (me, ce, ke) = HUMAN.nominal, WALL.nominal
    zo = co + 1j * (mo * omega - ko / omega)
    ze = ce + 1j * (me * omega - ke / omega)
    det = Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0]
    return 1.0 + Y[..., 0, 0] * zo + Y[..., 1, 1] * ze + det * zo * ze


@pytest.mark.parametrize("structure", ["admittance", "pi", "lead_lag"])
def test_discs_hold_the_model_response(robot, structure):
    """The discs hold f computed from the two-port's own response (the robot's basis and the
    regulators' polynomials, not the modal form) at points inside each interval, and the
    tail's disc holds f far above its start and at ∞."""
    from compliant.robust.winding import _discs, _tail

    rng = np.random.default_rng(8)
    lo_g, hi_g = _gains(structure)
    P = 12
    regulator = _regulator(structure, 10 ** rng.uniform(np.log10(lo_g), np.log10(hi_g), P), rng)
    tp = _twoport(robot, regulator)
    form = problem_of(tp, GRID, AXIS).modal_form(np.arange(P))
    n = 400
    p = rng.integers(0, P, n)
    lo = 10 ** rng.uniform(-2, 4, n)
    hi = lo * (1.0 + 10 ** rng.uniform(-4, -0.5, n))
    centre, radius = _discs(form, HUMAN, WALL, lo, hi, p)
    assert np.all(np.isfinite(centre)) and np.all(radius >= 0)
    for frac in (0.0, 0.21, 0.5, 0.83, 1.0):
        w = lo + frac * (hi - lo)
        grid = np.ones((P, n))
        grid[p, np.arange(n)] = w
        Y = tp.axis_response_at(grid, AXIS)[p, np.arange(n)]
        miss = np.abs(_f(Y, w) - centre)
        assert np.all(miss <= radius), f"largest excess {np.max(miss - radius):.3g}"
    # The tail from the grid's top: far above it, and the value at ∞.
    top = np.full(P, GRID[-1])
    centre_t, radius_t, at_infinity = _tail(form, HUMAN, WALL, top, np.arange(P))
    for factor in (1.0, 3.0, 100.0, 1e4):
        w = np.full((P, 1), GRID[-1] * factor)
        f = _f(tp.axis_response_at(w, AXIS)[:, 0], w[:, 0])
        assert np.all(np.abs(f - centre_t) <= radius_t)
    assert np.all(np.abs(at_infinity - centre_t) <= radius_t)
