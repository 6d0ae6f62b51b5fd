"""μ bounds independent of the exact solver (compliant.robust.mu) against the exact margin.

The two-ports are physical: a handle mass m1 and a tool mass m2 joined by a spring-damper
(k12, c12), each velocity-servoed (gains kv1, kv2) toward the admittance command
(mv s + cv) v_d = bo F_o − be F_e, against the human box and a stiff environment. Their
destabilizing dips are narrow, so on a coarse grid the critical frequency lies between grid
points and the grid alone overestimates the margin; the μ path must find it by itself. The
reference is the exact margin of ``robust_stability_margin(..., method="exact")``.
"""

import warnings

import control
import numpy as np
import pytest

from compliant.errors import NonFiniteError, ParameterError, ShapeError
from compliant.robust import nominal_stability, robust_stability_margin
from compliant.robust.mu import (
    VERIFY_TOL,
    destabilizing_parameters,
    mu_lower_bound,
    mu_peak_search,
    mu_upper_bound,
)
from compliant.uncertainty import UncertainImpedance, lft_matrix

HUMAN = UncertainImpedance.human()
#: The two-mass amplifier of issue 11, whose true margin is 0.71541 at 574.4 rad/s.
REPRODUCER = dict(
    m1=2.97894,
    m2=3.01928,
    k12=4971.49,
    c12=15.3733,
    kv1=319.533,
    kv2=354.749,
    mv=0.26729,
    cv=35.1348,
    bo=1.0,
    be=0.2,
)
REPRODUCER_ENV = UncertainImpedance(m=(0.1, 1.0), c=(50.0, 300.0), k=(1.682e5, 1.0093e6))
#: 40 points over [1, 1e4] rad/s: consecutive points 26 % apart, far wider than the dips.
BAND = np.logspace(0, 4, 40)
#: Random variants used below (all nominally stable with a frequency-critical margin).
SEEDS = (0, 1, 3, 4)


def _two_mass(m1, m2, k12, c12, kv1, kv2, mv, cv, bo, be):
    """States [x2 − x1, v1, v2, v_d], inputs [F_o, −F_e], outputs [V_o, V_e] (issue 11)."""
    A = np.array(
        [
            [0.0, -1.0, 1.0, 0.0],
            [k12 / m1, -(c12 + kv1) / m1, c12 / m1, kv1 / m1],
            [-k12 / m2, c12 / m2, -(c12 + kv2) / m2, kv2 / m2],
            [0.0, 0.0, 0.0, -cv / mv],
        ]
    )
    B = np.array([[0.0, 0.0], [1 / m1, 0.0], [0.0, 1 / m2], [bo / mv, be / mv]])
    C = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    return A, B, C


def _random_case(seed):
    """High-gain servo loops (kv up to 1000 N·s/m) and a stiff environment (k up to 2e6 N/m)."""
    rng = np.random.default_rng(seed)
    params = dict(
        m1=rng.uniform(1, 5),
        m2=rng.uniform(1, 5),
        k12=10 ** rng.uniform(3, 4.3),
        c12=rng.uniform(5, 30),
        kv1=10 ** rng.uniform(2, 3),
        kv2=10 ** rng.uniform(2, 3),
        mv=rng.uniform(0.1, 0.5),
        cv=rng.uniform(20, 60),
        bo=1.0,
        be=rng.uniform(0.1, 0.5),
    )
    k_lo = 10 ** rng.uniform(4.5, 5.5)
    env = UncertainImpedance(m=(0.1, 1.0), c=(50.0, 300.0), k=(k_lo, 6 * k_lo))
    return _two_mass(**params), env


def _response(A, B, C, w):
    return C @ np.linalg.solve(1j * w[:, None, None] * np.eye(A.shape[0]) - A, B)


def _lft(A, B, C, operator, environment):
    return lambda w: lft_matrix(_response(A, B, C, w), operator, environment, w)


def _exact(A, B, C, environment, omega=None):
    omega = np.logspace(0, 4, 400) if omega is None else omega
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robust_stability_margin(
            control.ss(A, B, C, 0), HUMAN, environment, omega=omega, method="exact"
        )


@pytest.fixture(scope="module")
def cases():
    out = []
    for seed in SEEDS:
        (A, B, C), env = _random_case(seed)
        exact = _exact(A, B, C, env)
        search = mu_peak_search(_lft(A, B, C, HUMAN, env), BAND)
        out.append((seed, (A, B, C), env, exact, search))
    return out


def test_exact_margin_lies_in_the_mu_bracket_between_grid_points(cases):
    """1/μ_upper peak ≤ exact margin ≤ 1/μ_lower peak, both bounds from mu.py alone."""
    for seed, _, _, exact, res in cases:
        assert exact.capped_by == "", seed
        w_star = exact.critical_frequency
        assert BAND[0] < w_star < BAND[-1]
        # Between grid points: at least 1 % from the nearest one.
        assert np.min(np.abs(np.log(BAND / w_star))) > 0.01, seed
        # On the grid alone the μ_upper peak misses the dip: its bound is above the margin.
        grid_only = 1.0 / np.nanmax(res.mu_upper[res.on_grid])
        assert grid_only > exact.upper * 1.001, seed
        assert res.converged
        assert res.margin_lower <= exact.upper * (1 + 1e-9), seed
        assert res.margin_upper >= exact.lower * (1 - 1e-9), seed
        # Tightness: the verified Δ is the exact one to 1e-5, ab13md within 2 %.
        assert res.margin_upper <= exact.upper * (1 + 1e-5), seed
        assert res.margin_lower >= exact.lower * 0.98, seed
        assert abs(res.peak_lower_frequency / w_star - 1) < 1e-4, seed
        assert abs(res.peak_upper_frequency / w_star - 1) < 0.02, seed


def test_peak_delta_puts_a_closed_loop_pole_on_the_imaginary_axis(cases):
    for seed, (A, B, C), env, _, res in cases:
        w = res.peak_lower_frequency
        delta = res.peak_delta
        assert np.max(np.abs(delta)) == pytest.approx(1.0 / res.peak_lower, rel=1e-12)
        M = _lft(A, B, C, HUMAN, env)(np.array([w]))[0]
        X = delta[:, None] * M
        sv = np.linalg.svd(X, compute_uv=False)
        assert abs(np.linalg.det(np.eye(6) - X)) <= VERIFY_TOL * (1 + sv[0]) * (1 + sv[1])
        p = destabilizing_parameters(delta, HUMAN, env)
        mo, co, ko, me, ce, ke = (p[name] for name in ("m_o", "c_o", "k_o", "m_e", "c_e", "k_e"))
        assert mo == pytest.approx(HUMAN.nominal[0] + HUMAN.deviation[0] * delta[0], rel=1e-14)
        assert ke == pytest.approx(env.nominal[2] + env.deviation[2] * delta[5], rel=1e-14)
        s = 1j * w
        Z = np.diag([mo * s + co + ko / s, me * s + ce + ke / s])
        assert abs(np.linalg.det(np.eye(2) + _response(A, B, C, np.array([w]))[0] @ Z)) < 1e-8
        fixed_o = UncertainImpedance(m=(mo, mo), c=(co, co), k=(ko, ko))
        fixed_e = UncertainImpedance(m=(me, me), c=(ce, ce), k=(ke, ke))
        _, poles = nominal_stability(A, B, C, fixed_o, fixed_e)
        near = poles[np.nanargmin(np.abs(poles - 1j * w))]
        assert abs(near.real) < 1e-6 * w and abs(near.imag / w - 1) < 1e-6, seed


def test_mu_lower_never_exceeds_mu_upper(cases):
    for seed, _, _, _, res in cases:
        both = np.isfinite(res.mu_upper)
        assert both.sum() > BAND.size
        assert np.all(res.mu_lower[both] <= res.mu_upper[both] * (1 + 1e-9)), seed
        assert np.all(res.mu_lower[res.on_grid] > 0)  # a verified Δ at every grid point


def test_bounds_on_random_non_collocated_two_ports():
    """Random stable two-ports (det Y ≢ 0): 1/μ_lower(ω) = exact κ(ω) ≥ 1/μ_upper(ω)."""
    rng = np.random.default_rng(7)
    op = UncertainImpedance(m=(0.5, 1.5), c=(1.0, 8.0), k=(20.0, 200.0))
    env = UncertainImpedance(m=(0.2, 0.8), c=(1.0, 3.0), k=(100.0, 3000.0))
    w = np.logspace(-1, 2, 6)
    compared = 0
    for _ in range(3):
        n = 4
        A = -np.diag(rng.uniform(0.5, 20.0, n)) + 0.5 * rng.normal(size=(n, n))
        A -= (max(0.0, np.linalg.eigvals(A).real.max()) + 0.5) * np.eye(n)
        B = 0.2 * rng.normal(size=(n, 2))
        C = B.T + 0.3 * rng.normal(size=(2, n))
        M = _lft(A, B, C, op, env)(w)
        low = mu_lower_bound(M)
        assert np.all(low.verified) and np.all(low.residual <= VERIFY_TOL)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            exact = robust_stability_margin(
                _response(A, B, C, w), op, env, omega=w, nominal_stable=True, search="grid"
            )
        kappa = np.asarray(exact.per_frequency)
        finite = np.isfinite(kappa)  # below the mass cap 1.6
        ratio = 1.0 / low.mu_lower[finite] / kappa[finite]
        assert np.all(ratio >= 1 - 2e-6) and np.all(ratio <= 1 + 1e-5)
        # ab13md where κ(ω) is finite (elsewhere its cost is heavy-tailed, up to seconds).
        assert np.all(low.mu_lower[finite] <= mu_upper_bound(M[finite]) * (1 + 1e-9))
        compared += finite.sum()
    assert compared >= 6


def test_lower_bound_equals_the_exact_per_frequency_margin():
    """On a grid, 1/μ_lower(ω) equals the exact κ(ω) (whose bracket is 1e-6 wide)."""
    A, B, C = _two_mass(**REPRODUCER)
    w = np.logspace(2, 3.5, 120)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = robust_stability_margin(
            control.ss(A, B, C, 0), HUMAN, REPRODUCER_ENV, omega=w, search="grid", extend=False
        )
    kappa = np.asarray(exact.per_frequency)
    finite = np.isfinite(kappa)
    assert finite.sum() >= 20
    low = mu_lower_bound(_lft(A, B, C, HUMAN, REPRODUCER_ENV)(w))
    assert np.all(low.verified)
    ratio = 1.0 / low.mu_lower[finite] / kappa[finite]
    assert np.all(ratio >= 1 - 2e-6) and np.all(ratio <= 1 + 1e-5)


def test_issue_11_reproducer_is_bracketed_on_a_coarse_grid():
    """On 50 points the grid alone gives 1/μ_upper = 0.77 > 0.71541; the zoom fixes it."""
    A, B, C = _two_mass(**REPRODUCER)
    exact = _exact(A, B, C, REPRODUCER_ENV)
    assert exact.margin == pytest.approx(0.71541, abs=2e-5)
    w = np.logspace(-2, 3.5, 50)
    res = mu_peak_search(_lft(A, B, C, HUMAN, REPRODUCER_ENV), w)
    grid_only = 1.0 / np.nanmax(res.mu_upper[res.on_grid])
    assert grid_only > 0.75
    # The pruned grid evaluation (mixed bound only where the complex one exceeds the best
    # value so far) never exceeds the peak of the full mixed-bound sweep.
    mixed = mu_upper_bound(_lft(A, B, C, HUMAN, REPRODUCER_ENV)(w))
    assert np.max(res.mu_upper[res.on_grid]) <= np.max(mixed) * (1 + 1e-12)
    assert 1.0 / np.max(mixed) > 0.75
    assert res.upper_evaluations < w.size + 20  # the zoom's ~100 points mostly pruned
    assert res.margin_lower <= exact.upper * (1 + 1e-9) <= res.margin_upper * (1 + 1e-5)
    assert res.margin_lower > 0.70


def test_a_fixed_damping_gives_a_segment_value_set():
    """Operator damping and environment mass fixed: one port's value set is a segment."""
    A, B, C = _two_mass(**REPRODUCER)
    op = UncertainImpedance(m=(0.1, 4.1), c=(20.0, 20.0), k=(1.0, 401.0))
    env = UncertainImpedance(m=(0.3, 0.3), c=(50.0, 300.0), k=(1.682e5, 1.0093e6))
    w = np.logspace(2, 3.5, 120)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = robust_stability_margin(
            control.ss(A, B, C, 0), op, env, omega=w, search="grid", extend=False
        )
    kappa = np.asarray(exact.per_frequency)
    finite = np.isfinite(kappa)
    assert finite.sum() >= 10
    low = mu_lower_bound(_lft(A, B, C, op, env)(w))
    assert np.all(low.verified[finite])
    assert np.all(low.delta[finite][:, [1, 3]] == 0)  # the fixed parameters stay nominal
    ratio = 1.0 / low.mu_lower[finite] / kappa[finite]
    assert np.all(ratio >= 1 - 2e-6) and np.all(ratio <= 1 + 1e-5)


def test_fixed_operator_at_the_routh_hurwitz_boundary():
    """A point value set (fixed operator) on the 1-DoF case of tests/test_robust.py.

    1-DoF mass under a velocity loop tracking an admittance command (collocated ports);
    environment m_e = 0.5, c_e ∈ [2, 4], k_e ∈ [k*/5, k*] with k* the Routh–Hurwitz critical
    stiffness minimized over c_e: the margin is 1, with k_e = k* and c_e at its low end.
    """
    Mr, Kv, tau, a_o, a_e = 1.0, 100.0, 0.05, 0.02, 0.2
    s = control.tf("s")
    row = [(tau * s + 1 + Kv * a) / ((tau * s + 1) * (Mr * s + Kv)) for a in (a_o, a_e)]
    num, den = [row[0].num[0][0], row[1].num[0][0]], [row[0].den[0][0], row[1].den[0][0]]
    sys = control.ss(control.tf([num] * 2, [den] * 2))
    mo, co, ko, me = 1.0, 5.0, 100.0, 0.5
    c_e = np.linspace(2.0, 4.0, 20001)
    bo, be = 1 + Kv * a_o, 1 + Kv * a_e
    a3 = tau * (Mr + mo + me)
    a2 = Mr + tau * Kv + bo * mo + tau * co + be * me + tau * c_e
    a1 = Kv + bo * co + tau * ko + be * c_e
    k_star = np.min((a2 * a1 - a3 * bo * ko) / (a3 * be - a2 * tau))
    op = UncertainImpedance(m=(mo, mo), c=(co, co), k=(ko, ko))
    env = UncertainImpedance(m=(me, me), c=(2.0, 4.0), k=(0.2 * k_star, k_star))
    res = mu_peak_search(_lft(sys.A, sys.B, sys.C, op, env), np.logspace(-1, 3, 30))
    assert res.margin_upper == pytest.approx(1.0, rel=1e-5)
    assert 0.98 <= res.margin_lower <= 1.0
    assert np.all(res.peak_delta[:4] == 0)  # fixed operator and mass
    assert res.peak_delta[4] == pytest.approx(-1.0, rel=1e-5)  # c_e = 2
    assert res.peak_delta[5] == pytest.approx(1.0, rel=1e-5)  # k_e = k*


def test_upper_bound_is_vectorized_and_validated():
    A, B, C = _two_mass(**REPRODUCER)
    w = np.array([300.0, 574.4, 900.0])
    M = _lft(A, B, C, HUMAN, REPRODUCER_ENV)(w)
    stack = np.stack([M, 2 * M])
    up = mu_upper_bound(stack)
    assert up.shape == (2, 3)
    assert np.allclose(up[0], [mu_upper_bound(m) for m in M], rtol=1e-12)
    assert np.allclose(up[1], 2 * up[0], rtol=1e-3)  # μ is homogeneous
    assert np.all(mu_upper_bound(M, complexify=0.05) >= up[0] * (1 - 1e-9))
    with pytest.raises(ParameterError):
        mu_upper_bound(M, complexify=-0.1)
    with pytest.raises(ShapeError):
        mu_upper_bound(np.zeros((3, 6, 5)))
    with pytest.raises(NonFiniteError):
        mu_upper_bound(np.full((6, 6), np.nan))


def test_lower_bound_validation():
    rng = np.random.default_rng(0)
    with pytest.raises(ShapeError):  # no LFT structure
        mu_lower_bound(rng.normal(size=(6, 6)))
    with pytest.raises(ShapeError):
        mu_lower_bound(np.zeros((4, 4)))
    with pytest.raises(ParameterError):
        mu_lower_bound(np.zeros((6, 6)), rays=2)
    zero = mu_lower_bound(np.zeros((2, 6, 6)))  # nothing destabilizes M = 0
    assert np.all(zero.mu_lower == 0) and not np.any(zero.verified)
    with pytest.raises(ParameterError):
        mu_peak_search(lambda w: np.zeros((w.size, 6, 6)), [-1.0, 1.0])
    with pytest.raises(ShapeError):
        mu_peak_search(lambda w: np.zeros((w.size, 5, 5)), [1.0, 2.0])
