"""Robust (complementary) stability margins: exact against μ, hand-solvable and physical cases."""

import control
import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.errors import ParameterError, UnstableNominalLoopError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import (
    Verdict,
    nominal_stability,
    robust_stability_margin,
    zero_in_rectangles,
    zero_witness,
)
from compliant.robust.exact import Rectangle, zero_possible
from compliant.robust.search import SCOUT_STEP, kappa_brackets, kappa_search
from compliant.twoport import OuterLoop, TwoPort
from compliant.uncertainty import UncertainImpedance, lft_matrix

HUMAN = UncertainImpedance.human()
WALL = UncertainImpedance.stiff_environment()


def _admittance_robot(Mr=1.0, Kv=100.0, tau=0.05, a_o=0.02, a_e=0.2):
    """1-DoF mass under a velocity loop tracking an admittance command (collocated ports)."""
    s = control.tf("s")
    row = [(tau * s + 1 + Kv * a) / ((tau * s + 1) * (Mr * s + Kv)) for a in (a_o, a_e)]
    return control.ss(
        control.tf(
            [[row[0].num[0][0], row[1].num[0][0]]] * 2, [[row[0].den[0][0], row[1].den[0][0]]] * 2
        )
    )


def _routh_critical_stiffness(Mr, Kv, tau, a_o, a_e, op, m_e, c_e):
    """k_e where a₂a₁ = a₃a₀ for the cubic (τs+1)(M s+K_v)s + Σ b_x(s)(m s² + c s + k)."""
    bo, be = 1 + Kv * a_o, 1 + Kv * a_e
    mo, co, ko = op
    a3 = tau * (Mr + mo + m_e)
    a2 = Mr + tau * Kv + bo * mo + tau * co + be * m_e + tau * c_e
    alpha1 = Kv + bo * co + tau * ko + be * c_e
    beta0 = bo * ko
    assert np.all(a3 * be - a2 * tau > 0)  # large k_e destabilizes
    return (a2 * alpha1 - a3 * beta0) / (a3 * be - a2 * tau)


def test_margin_crosses_one_at_the_routh_hurwitz_boundary():
    """Environment k_e ∈ [k_lo, k_hi] and c_e ∈ [2, 4]; operator fixed (zero-width box).

    The characteristic polynomial is cubic; by Routh–Hurwitz the loop is stable iff
    a₂a₁ > a₃a₀, i.e. k_e < k*(c_e). The box at κ = 1 is unstable iff k_hi > min over c_e of
    k*(c_e): with k_hi equal to that minimum the margin is exactly 1.
    """
    params = dict(Mr=1.0, Kv=100.0, tau=0.05, a_o=0.02, a_e=0.2)
    Y = _admittance_robot(**params)
    op = (1.0, 5.0, 100.0)
    operator = UncertainImpedance(m=(1.0, 1.0), c=(5.0, 5.0), k=(100.0, 100.0))
    c_box = (2.0, 4.0)
    k_star = _routh_critical_stiffness(
        **params, op=op, m_e=0.5, c_e=np.linspace(*c_box, 20001)
    ).min()
    w = np.logspace(-1, 3, 400)
    for k_lo in (0.2 * k_star, 0.5 * k_star):
        environment = UncertainImpedance(m=(0.5, 0.5), c=c_box, k=(k_lo, k_star))
        res = robust_stability_margin(Y, operator, environment, omega=w)
        assert res.nominal_stable and res.nominal_stability_method == "poles"
        assert res.margin == pytest.approx(1.0, rel=1e-5)
        assert res.lower <= res.margin <= res.upper
        assert res.destabilizing["k_e"] == pytest.approx(k_star, rel=1e-4)
    environment = UncertainImpedance(m=(0.5, 0.5), c=c_box, k=(0.2 * k_star, 0.9 * k_star))
    res = robust_stability_margin(Y, operator, environment, omega=w)
    assert res.margin > 1.0 and res.complementary_stable


def test_destabilizing_values_put_poles_on_the_imaginary_axis():
    Y = _admittance_robot()
    operator = UncertainImpedance(m=(0.5, 1.5), c=(2.0, 8.0), k=(50.0, 150.0))
    environment = UncertainImpedance(m=(0.2, 0.8), c=(1.0, 3.0), k=(100.0, 3000.0))
    res = robust_stability_margin(Y, operator, environment, omega=np.logspace(-1, 3, 300))
    assert res.margin < 1 and res.capped_by == ""
    d = res.destabilizing
    w = res.critical_frequency
    s = 1j * w
    Z = np.diag([d["m_o"] * s + d["c_o"] + d["k_o"] / s, d["m_e"] * s + d["c_e"] + d["k_e"] / s])
    Yw = control.ss(Y)(s)
    assert abs(np.linalg.det(np.eye(2) + Yw @ Z)) < 1e-5
    for name, imp in (("o", operator), ("e", environment)):
        scaled = imp.scaled(res.upper * (1 + 1e-9))
        for p, (lo, hi) in zip("mck", (scaled.m, scaled.c, scaled.k), strict=True):
            assert lo - 1e-9 <= d[f"{p}_{name}"] <= hi + 1e-9  # inside the κ-scaled box
    at = UncertainImpedance(m=(d["m_o"],) * 2, c=(d["c_o"],) * 2, k=(d["k_o"],) * 2)
    ae = UncertainImpedance(m=(d["m_e"],) * 2, c=(d["c_e"],) * 2, k=(d["k_e"],) * 2)
    ss = control.ss(Y)
    _, poles = nominal_stability(ss.A, ss.B, ss.C, at, ae)
    near = poles[np.nanargmin(np.abs(np.abs(poles.imag) - w))]
    assert abs(near.real) < 1e-4 * w and abs(abs(near.imag) - w) < 1e-4 * w


def _random_two_port(rng, n=4):
    """Stable, strictly proper, non-collocated 2x2 two-port: det(Y) ≢ 0."""
    A = -np.diag(rng.uniform(0.5, 20.0, n)) + 0.5 * rng.normal(size=(n, n))
    A -= (max(0.0, np.linalg.eigvals(A).real.max()) + 0.5) * np.eye(n)
    B = rng.normal(size=(n, 2))
    C = B.T + 0.3 * rng.normal(size=(2, n))
    return control.ss(A, 0.2 * B, C, 0)


@pytest.mark.parametrize("seed", range(3))
def test_exact_margin_lies_within_the_mu_bounds(seed):
    rng = np.random.default_rng(seed)
    w = np.logspace(-1, 2, 20)
    for _ in range(50):
        Y = _random_two_port(rng)
        op = UncertainImpedance(
            m=(0.1, rng.uniform(0.5, 2)), c=(0.1, rng.uniform(1, 5)), k=(1.0, rng.uniform(5, 50))
        )
        env = UncertainImpedance(
            m=(0.1, rng.uniform(0.5, 2)), c=(0.1, rng.uniform(1, 5)), k=(1.0, rng.uniform(5, 500))
        )
        ss = control.ss(Y)
        if nominal_stability(ss.A, ss.B, ss.C, op, env)[0]:
            break
    else:
        pytest.fail("no nominally stable random two-port found")
    exact = robust_stability_margin(Y, op, env, omega=w, search="grid", extend=False)
    mu = robust_stability_margin(Y, op, env, omega=w, method="mu", extend=False)
    k = exact.per_frequency
    finite = np.isfinite(k)
    # Per frequency: 1/μ_upper ≤ κ(ω) (the real μ is bounded by ab13md) and κ(ω) = 1/μ_lower.
    assert np.all(1.0 / mu.mu_upper[finite] <= k[finite] * (1 + 1e-5))
    assert mu.lower <= exact.margin * (1 + 1e-5)
    # Refinement between grid frequencies can only lower the margin.
    refined = robust_stability_margin(Y, op, env, omega=w, extend=False)
    assert refined.margin <= exact.margin * (1 + 1e-9)


def test_collocated_two_port_brackets_too():
    Y = _admittance_robot()
    w = np.logspace(-1, 3, 16)
    op = UncertainImpedance(m=(0.5, 1.5), c=(2.0, 8.0), k=(50.0, 150.0))
    env = UncertainImpedance(m=(0.2, 0.8), c=(1.0, 3.0), k=(100.0, 3000.0))
    exact = robust_stability_margin(Y, op, env, omega=w, search="grid", extend=False)
    mu = robust_stability_margin(Y, op, env, omega=w, method="mu", extend=False)
    assert mu.lower <= exact.margin * (1 + 1e-5)
    assert np.all(
        1.0 / mu.mu_upper
        <= np.where(np.isfinite(exact.per_frequency), exact.per_frequency, np.inf) * (1 + 1e-5)
    )


def test_passive_robot_with_passive_boxes_is_complementary_stable():
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    off = TwoPort.from_robot(robot, q, regulator_o=Admittance(gain=0.0, time_constant=0.01))
    res = robust_stability_margin(off, HUMAN, WALL, axis="z")
    assert res.nominal_stable and res.margin >= 1.0 and res.complementary_stable


def test_kuka_margin_map_against_mu_at_sampled_points():
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    gains = np.array([0.01, 0.05, 0.2])
    taus = np.array([0.005, 0.05])
    grid = Admittance(gain=gains[:, None], time_constant=taus[None, :])
    tp = TwoPort.from_robot(robot, q, regulator_o=grid)
    w = np.logspace(-2, 2, 40)
    res = robust_stability_margin(tp, HUMAN, WALL, omega=w, search="grid", extend=False, axis="z")
    assert np.shape(res.margin) == (3, 2)
    assert res.verdict[0, 0] == Verdict.STABLE_ON_BAND_ONLY  # a grid: no verdict beyond it
    assert res.verdict[2, 0] == Verdict.NOMINALLY_UNSTABLE
    assert not np.any(res.complementary_stable)
    sampled = [(i, j) for i in range(3) for j in range(2) if res.nominal_stable[i, j]]
    assert len(sampled) >= 2
    for i, j in sampled[-2:]:
        one = TwoPort.from_robot(robot, q, regulator_o=grid.at((i, j)))
        mu = robust_stability_margin(one, HUMAN, WALL, omega=w, method="mu", extend=False, axis="z")
        # μ refines its peaks between grid points, so it is compared with references that
        # see between them too: a dense exact grid over the band (≥ the band's minimum) and
        # the certified margin over [w₀, ∞) (≤ it).
        dense = robust_stability_margin(
            one,
            HUMAN,
            WALL,
            omega=np.logspace(-2, 2, 4000),
            search="grid",
            extend=False,
            axis="z",
        )
        certified = robust_stability_margin(one, HUMAN, WALL, omega=w, extend=False, axis="z")
        assert mu.lower <= dense.margin * (1 + 1e-5)
        assert certified.margin <= mu.upper * (1 + 1e-5)
        assert mu.lower <= mu.upper
        single = robust_stability_margin(
            one, HUMAN, WALL, omega=w, search="grid", extend=False, axis="z"
        )
        assert single.margin == pytest.approx(res.margin[i, j], rel=1e-5)


def test_sampled_outer_loop_decides_nominal_stability_on_pade():
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    loop = OuterLoop(sample_time=1e-3, force_filter_bandwidth=2 * np.pi * 100)
    reg = Admittance(gain=0.03, time_constant=0.005)  # below the mass cap, so not capped
    sampled = robust_stability_margin(
        TwoPort.from_robot(robot, q, regulator_o=reg, outer_loop=loop), HUMAN, WALL, axis="z"
    )
    continuous = robust_stability_margin(
        TwoPort.from_robot(robot, q, regulator_o=reg), HUMAN, WALL, axis="z"
    )
    assert sampled.nominal_stability_method == "pade"
    assert continuous.nominal_stability_method == "poles"
    assert sampled.nominal_stable and continuous.nominal_stable
    # The delay and the filters cost phase: here the sampled loop is less robust.
    assert sampled.capped_by == "" and continuous.capped_by == ""
    assert sampled.margin < continuous.margin


def test_frequency_response_input_needs_a_stability_statement():
    Y = _admittance_robot()
    w = np.logspace(-1, 3, 50)
    Yw = np.moveaxis(control.ss(Y).frequency_response(w).complex, -1, 0)
    op = UncertainImpedance(m=(0.5, 1.5), c=(2.0, 8.0), k=(50.0, 150.0))
    env = UncertainImpedance(m=(0.2, 0.8), c=(1.0, 3.0), k=(100.0, 3000.0))
    with pytest.raises(ParameterError, match="nominal_stable"):
        robust_stability_margin(Yw, op, env, omega=w)
    res = robust_stability_margin(Yw, op, env, omega=w, nominal_stable=True, extend=False)
    model = robust_stability_margin(Y, op, env, omega=w, search="grid", extend=False)
    assert res.margin == pytest.approx(model.margin, rel=1e-6)
    assert res.nominal_stability_method == "stated" and res.notes


def test_unstable_nominal_loop_is_an_error():
    Y = _admittance_robot()
    op = UncertainImpedance(m=(1.0, 1.0), c=(5.0, 5.0), k=(100.0, 100.0))
    env = UncertainImpedance(m=(0.5, 0.5), c=(2.0, 2.0), k=(1e6, 1e6))  # beyond Routh
    with pytest.raises(UnstableNominalLoopError):
        robust_stability_margin(Y, op, env)


def test_uncertain_impedance_validation_and_presets():
    assert HUMAN.m == (0.1, 4.1) and HUMAN.c == (0.01, 41.0) and HUMAN.k == (1.0, 401.0)
    assert WALL.k == (4e4, 2.6e5)
    assert HUMAN.mass_limit == pytest.approx(1.05)
    with pytest.raises(ParameterError, match="low > high"):
        UncertainImpedance(m=(2.0, 1.0), c=(0.0, 1.0), k=(0.0, 1.0))
    with pytest.raises(ParameterError, match="positive"):
        UncertainImpedance(m=(-1.0, 1.0), c=(0.0, 1.0), k=(0.0, 1.0))
    with pytest.raises(ParameterError):
        HUMAN.scaled(2.0)


def test_lft_reproduces_the_characteristic_function():
    Y = _admittance_robot()
    w = np.array([0.5, 3.0, 40.0])
    Yw = np.moveaxis(control.ss(Y).frequency_response(w).complex, -1, 0)
    M = lft_matrix(Yw, HUMAN, WALL, w)
    rng = np.random.default_rng(3)
    delta = rng.uniform(-1, 1, 6)
    vals = {}
    for port, imp, d in (("o", HUMAN, delta[:3]), ("e", WALL, delta[3:])):
        (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
        vals[port] = (mn + md * d[0]) * 1j * w + (cn + cd * d[1]) + (kn + kd * d[2]) / (1j * w)
    Zn = np.zeros((3, 2, 2), complex)
    Zn[:, 0, 0], Zn[:, 1, 1] = HUMAN.nominal_response(w), WALL.nominal_response(w)
    Z = np.zeros((3, 2, 2), complex)
    Z[:, 0, 0], Z[:, 1, 1] = vals["o"], vals["e"]
    lhs = np.linalg.det(np.eye(2) + Yw @ Z)
    rhs = np.linalg.det(np.eye(2) + Yw @ Zn) * np.linalg.det(np.eye(6) - np.diag(delta) @ M)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9)


def test_exact_zero_test_against_sampling():
    rng = np.random.default_rng(7)
    n = 400

    def c():
        return rng.normal(size=n) + 1j * rng.normal(size=n)

    yoo, yee, det, co, ce = c(), c(), c(), c(), c()
    ao, bo, ae, be = (rng.uniform(0.05, 1.5, n) for _ in range(4))
    ro, re = Rectangle(co, ao, bo), Rectangle(ce, ae, be)
    hit = zero_in_rectangles(yoo, yee, det, ro, re)
    found, zo, ze = zero_witness(yoo, yee, det, ro, re)
    np.testing.assert_array_equal(found, hit)
    # Every reported zero is a solution inside both rectangles.
    f = 1 + yoo * zo + yee * ze + det * zo * ze
    scale = 1 + np.abs(yoo * zo) + np.abs(yee * ze) + np.abs(det * zo * ze)
    assert np.all(np.abs(f[hit]) <= 1e-9 * scale[hit])
    for z, ctr, a, b in ((zo, co, ao, bo), (ze, ce, ae, be)):
        d = z[hit] - ctr[hit]
        assert np.all(np.abs(d.real) <= a[hit] * (1 + 1e-9))
        assert np.all(np.abs(d.imag) <= b[hit] * (1 + 1e-9))
    # Every solution found by sampling well inside the rectangles is reported.
    g = np.linspace(-1, 1, 201)
    X, Yg = np.meshgrid(g, g)
    for i in range(n):
        zs = ce[i] + ae[i] * X + 1j * be[i] * Yg
        zm = -(1 + yee[i] * zs) / (yoo[i] + det[i] * zs)
        r = np.maximum(np.abs((zm - co[i]).real) / ao[i], np.abs((zm - co[i]).imag) / bo[i])
        if r.min() <= 0.98:
            assert hit[i]


def test_prefilter_never_rejects_a_zero():
    """zero_possible (disk images against the rectangles, both ways) decides exactly as the
    exact test on 200,000 random problems, thin and wide rectangles alike."""
    rng = np.random.default_rng(11)
    n = 200_000

    def c(scale=1.0):
        return scale * (rng.normal(size=n) + 1j * rng.normal(size=n))

    yoo, yee, det, co, ce = c(), c(), c(0.3), c(2.0), c(2.0)
    ao, ae = 10 ** rng.uniform(-2, 0.5, n), 10 ** rng.uniform(-2, 0.5, n)
    bo, be = 10 ** rng.uniform(-2, 0.5, n), 10 ** rng.uniform(-2, 0.5, n)
    ro, re = Rectangle(co, ao, bo), Rectangle(ce, ae, be)
    exact = zero_in_rectangles(yoo, yee, det, ro, re)
    assert 0.05 < exact.mean() < 0.95
    np.testing.assert_array_equal(zero_possible(yoo, yee, det, ro, re), exact)


def test_prefilter_keeps_zeros_of_nearly_affine_maps():
    """A zero placed inside thin rectangles of a nearly affine Möbius map (|det Z|/|Y| from
    10⁻¹⁶ to 10⁻⁹, where the disk image's centre is a difference of two terms ~|Y|/|det|):
    the prefilter must not round it away."""
    rng = np.random.default_rng(1)
    n = 20000

    def c(size=n):
        return rng.normal(size=size) + 1j * rng.normal(size=size)

    y1, y2 = c(), c()
    zo = c() * 10 ** rng.uniform(0, 3, n)
    ratio = 10 ** rng.uniform(-16, -9, n)
    y3 = ratio * np.abs(y2) / np.abs(zo) * np.exp(2j * np.pi * rng.uniform(size=n))
    ze = -(1 + y1 * zo) / (y2 + y3 * zo)  # f(zo, ze) = 0
    wo, we = np.abs(zo) * 10 ** rng.uniform(-6, -3, n), np.abs(ze) * 10 ** rng.uniform(-6, -3, n)
    ro = Rectangle(zo + 0.3 * wo * (rng.uniform(-1, 1, n) + 1j * rng.uniform(-1, 1, n)), wo, wo)
    re = Rectangle(ze + 0.3 * we * (rng.uniform(-1, 1, n) + 1j * rng.uniform(-1, 1, n)), we, we)
    assert zero_in_rectangles(y1, y2, y3, ro, re).all()
    assert zero_possible(y1, y2, y3, ro, re).all()
    assert zero_possible(y2, y1, y3, re, ro).all()


def test_brackets_just_below_the_running_minimum_approach_it_geometrically(monkeypatch):
    """A pair whose κ(ω) lies just below its two-port's running minimum (the start) gets its
    first round of levels geometrically below the start. Its bracket still holds κ(ω) (it
    meets the bracket of the plain bisection from [0, cap]), lies below the start, and is
    within the tolerance, for a start from 10⁻⁶ to 20 % above κ. With the start 10⁻⁶ above,
    levels spread evenly over [0, start] would need six rounds of 15 tests to reach the
    tolerance 10⁻⁷ (16⁶ > 10⁷); the geometric round leaves a bracket about 2·10⁻⁶ wide, which
    two more rounds close: at most 1 + 3·15 exact tests per pair."""
    from compliant.robust import search

    robot = kuka_lwr4()
    grid = Admittance(
        gain=np.logspace(-1.5, np.log10(0.3), 6)[:, None], time_constant=np.array([0.05, 0.1, 0.2])
    )
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    w = np.logspace(1, 3, 30)
    Y = tp.axis_response(w, "z").reshape(-1, 2, 2)
    omega = np.tile(w, 18)
    cap, tol = min(HUMAN.mass_limit, WALL.mass_limit), 1e-7
    lo_f, hi_f = kappa_brackets(
        Y, omega, np.arange(omega.size), omega.size, HUMAN, WALL, cap, tol, False
    )
    below = np.isfinite(hi_f) & (hi_f < cap / 1.25)
    n = int(below.sum())
    assert n >= 15
    Y, omega, lo_f, hi_f = Y[below], omega[below], lo_f[below], hi_f[below]
    tests = []
    counted = search.zero_exists

    def counting(Yq, ro, re, kappa):
        tests.append(np.size(kappa))
        return counted(Yq, ro, re, kappa)

    monkeypatch.setattr(search, "zero_exists", counting)
    for above in (1e-6, 1e-3, 0.2):
        tests.clear()
        start = hi_f * (1 + above)
        lo, hi = kappa_brackets(Y, omega, np.arange(n), n, HUMAN, WALL, cap, tol, True, start=start)
        assert np.all(np.isfinite(hi) & (hi <= start))
        assert np.all((lo <= hi_f * (1 + 1e-12)) & (hi >= lo_f * (1 - 1e-12)))
        assert np.all(hi - lo <= tol * hi * (1 + 1e-9))
        if above == 1e-6:
            assert sum(tests) <= (1 + 3 * 15) * n


def test_pruned_grid_search_keeps_every_minimum_and_valid_brackets():
    """The pruned κ search (a scout on every SCOUT_STEP-th frequency, then one test per pair against
    the running minima) against the unpruned one, two-port by two-port: the same minimum to
    the bisection tolerance, lower ends that stay below κ(ω), and every finite bracket
    holding κ(ω)."""
    robot = kuka_lwr4()
    # Every seventh point of the 50 x 50 map's axes: 25 of the 64 two-ports have a minimum
    # below the mass cap, 19 of them off the scouted frequencies.
    gains = np.logspace(-3, np.log10(0.3), 50)[::7]
    taus = np.logspace(np.log10(0.002), np.log10(0.2), 50)[::7]
    grid = Admittance(gain=gains[:, None], time_constant=taus)
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=grid)
    w = np.logspace(-1, 3.5, 91)
    Y = tp.axis_response(w, "z")
    cap, tol = min(HUMAN.mass_limit, WALL.mass_limit), 1e-7
    lo_p, hi_p = kappa_search(Y, w, HUMAN, WALL, cap, tol, True)
    lo_f, hi_f = kappa_search(Y, w, HUMAN, WALL, cap, tol, False)  # every pair bisected
    finite = lambda h: np.where(np.isnan(h), np.inf, h)  # noqa: E731
    least = finite(hi_f).min(-1)
    off_scout = np.isfinite(least) & (finite(hi_f).argmin(-1) % SCOUT_STEP != 0)
    assert off_scout.sum() >= 10
    np.testing.assert_allclose(finite(hi_p).min(-1), least, rtol=3 * tol)
    # A pair is pruned only where κ(ω) cannot lower its two-port's minimum.
    pruned = np.isnan(hi_p)
    assert pruned.sum() > 100
    assert np.all(
        hi_f[pruned] >= np.broadcast_to(least[..., None], pruned.shape)[pruned] * (1 - 3 * tol)
    )
    assert np.all(lo_p <= hi_f * (1 + 1e-12))
    held = np.isfinite(hi_p) & np.isfinite(hi_f)
    assert np.all((lo_p[held] <= hi_f[held] * (1 + 1e-12)) & (hi_p[held] >= lo_f[held]))
