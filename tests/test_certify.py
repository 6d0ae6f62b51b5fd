"""The certified frequency search: margins that do not depend on the grid.

The reference values here do not come from the certified search: a brute-force exact
evaluation on a very dense grid, closed-loop poles of the physical loop with parameters drawn
inside the scaled boxes, and a local optimization of the rightmost pole.
"""

import warnings

import control
import numpy as np
import pytest
from scipy.optimize import minimize

from compliant.errors import GridLimitedWarning
from compliant.response import FrequencyResponse
from compliant.robust import nominal_stability, robust_stability_margin
from compliant.robust.certify import IntervalBound, ModalForm, excluded, hull_rectangle
from compliant.robust.exact import Rectangle, zero_in_rectangles
from compliant.robust.search import zero_exists
from compliant.uncertainty import UncertainImpedance

HUMAN = UncertainImpedance.human()
#: The environment of the two-mass reproducer: a very stiff wall.
WALL = UncertainImpedance(m=(0.1, 1.0), c=(50.0, 300.0), k=(1.682e5, 1.0093e6))


def two_mass_robot(m1, m2, k12, c12, kv1, kv2, mv, cv, bo=1.0, be=0.2):
    """Handle mass m1 and tool mass m2 joined by k12, c12, each velocity-servoed (gains kv)
    toward the admittance command (mv s + cv) v_d = bo F_o − be F_e.

    Inputs [F_o, −F_e], outputs [V_o, V_e]; states [x2 − x1, v1, v2, v_d].
    """
    A = np.array(
        [
            [0, -1, 1, 0],
            [k12 / m1, -(c12 + kv1) / m1, c12 / m1, kv1 / m1],
            [-k12 / m2, c12 / m2, -(c12 + kv2) / m2, kv2 / m2],
            [0, 0, 0, -cv / mv],
        ]
    )
    B = np.array([[0, 0], [1 / m1, 0], [0, 1 / m2], [bo / mv, be / mv]])
    C = np.array([[0, 1, 0, 0], [0, 0, 1, 0]], dtype=float)
    return control.ss(A, B, C, np.zeros((2, 2)))


REPRODUCER = dict(
    m1=2.97894, m2=3.01928, k12=4971.49, c12=15.3733, kv1=319.533, kv2=354.749,
    mv=0.26729, cv=35.1348,
)  # fmt: skip


def _random_robots(n, seed):
    """Two-mass robots around the reproducer (each parameter within a factor e^±0.4) whose
    margin is bounded by a destabilizing pair (not the mass cap) in the band searched."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        p = {k: v * np.exp(rng.uniform(-0.4, 0.4)) for k, v in REPRODUCER.items()}
        sys = two_mass_robot(**p)
        stable, _ = nominal_stability(sys.A, sys.B, sys.C, HUMAN, WALL)
        if not stable:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GridLimitedWarning)
            res = robust_stability_margin(
                sys, HUMAN, WALL, omega=np.logspace(-2, 3.5, 50), search="grid", extend=False
            )
        if res.capped_by == "" and 0.2 < res.margin < 1.2:
            out.append((p, sys))
    return out


def _closed_loop_rightmost(sys, op, env):
    """Real part of the rightmost pole of the loop with fixed impedances (m, c, k) each."""
    o = UncertainImpedance(m=(op[0],) * 2, c=(op[1],) * 2, k=(op[2],) * 2)
    e = UncertainImpedance(m=(env[0],) * 2, c=(env[1],) * 2, k=(env[2],) * 2)
    _, poles = nominal_stability(sys.A, sys.B, sys.C, o, e)
    return float(np.nanmax(poles.real))


def _box(imp, kappa):
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    return np.array([mn, cn, kn]), kappa * np.array([md, cd, kd])


def test_reproducer_gives_the_true_margin_on_every_grid():
    sys = two_mass_robot(**REPRODUCER)
    margins = []
    for n in (20, 50, 200, 2000):
        res = robust_stability_margin(sys, HUMAN, WALL, omega=np.logspace(-2, 3.5, n))
        assert res.certified and not res.grid_limited and res.band[1] == np.inf
        assert res.lower <= res.margin <= res.lower / (1 - 1e-6) * (1 + 1e-12)
        margins.append(res.margin)
        assert res.critical_frequency == pytest.approx(574.40, abs=0.05)
    assert margins == pytest.approx([0.71541] * 4, abs=5e-6)
    assert max(margins) / min(margins) - 1 < 1e-6
    # The grid alone is optimistic, and says so.
    with pytest.warns(GridLimitedWarning):
        grid = robust_stability_margin(
            sys, HUMAN, WALL, omega=np.logspace(-2, 3.5, 200), search="grid", extend=False
        )
    assert grid.grid_limited and not grid.certified
    assert grid.margin == pytest.approx(0.72358, abs=1e-5)


@pytest.mark.parametrize("case", range(4), ids=lambda i: f"robot{i}")
def test_random_two_ports_margin_is_grid_independent_and_matches_brute_force(case):
    _, sys = _random_robots(4, seed=11)[case]
    found = [
        robust_stability_margin(sys, HUMAN, WALL, omega=np.logspace(-2, 3.5, n))
        for n in (20, 50, 200, 2000)
    ]
    margins = np.array([r.margin for r in found])
    assert all(r.certified for r in found)
    assert margins.max() / margins.min() - 1 < 1e-6
    # Brute force: the exact per-frequency test on 50,000 points over a decade around the
    # critical frequency and 50,000 points within 0.1 % of it.
    w_star = found[-1].critical_frequency
    dense = np.union1d(
        np.geomspace(w_star / 3, w_star * 3, 50_000),
        np.geomspace(w_star * (1 - 1e-3), w_star * (1 + 1e-3), 50_000),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GridLimitedWarning)
        brute = robust_stability_margin(sys, HUMAN, WALL, omega=dense, search="grid", extend=False)
    assert brute.margin == pytest.approx(margins.min(), rel=1e-6)
    # The certified lower bounds never exceed the brute-force minimum (≥ the true margin);
    # the upper ends lie within the bracket's width, 1e-6 relative, above it.
    assert all(r.lower <= brute.margin for r in found)
    assert margins.max() <= brute.margin * (1 + 1.5e-6)


@pytest.mark.parametrize("case", range(3), ids=lambda i: f"robot{i}")
def test_margin_is_tight_from_both_sides(case):
    """At 1.001 x margin a destabilizing pair exists; at 0.999 x a search finds none."""
    _, sys = _random_robots(3, seed=5)[case]
    res = robust_stability_margin(sys, HUMAN, WALL)
    d = res.destabilizing
    op = np.array([d["m_o"], d["c_o"], d["k_o"]])
    env = np.array([d["m_e"], d["c_e"], d["k_e"]])
    for imp, x in ((HUMAN, op), (WALL, env)):
        c, r = _box(imp, res.margin)
        assert np.all(np.abs(x - c) <= r * (1 + 1e-6))
    assert abs(_closed_loop_rightmost(sys, op, env)) < 1e-6 * res.critical_frequency
    # 1.001 x: push the witness a little further out of the nominal box: unstable.
    stretch = [c + 1.001 * (x - c) for (c, _), x in ((_box(HUMAN, 1), op), (_box(WALL, 1), env))]
    assert _closed_loop_rightmost(sys, *stretch) > 0
    # 0.999 x: sampling plus local optimization of the rightmost pole finds no instability.
    rng = np.random.default_rng(case)
    co, ro = _box(HUMAN, 0.999 * res.margin)
    ce, re = _box(WALL, 0.999 * res.margin)
    corners = np.array(np.meshgrid(*[[-1, 1]] * 6)).reshape(6, -1).T
    samples = np.vstack([corners, rng.uniform(-1, 1, (400, 6))])

    def rightmost(u):
        u = np.clip(u, -1, 1)
        return _closed_loop_rightmost(sys, co + ro * u[:3], ce + re * u[3:])

    values = np.array([rightmost(u) for u in samples])
    assert values.max() < 0
    for u0 in samples[np.argsort(values)[-5:]]:
        opt = minimize(lambda u: -rightmost(u), u0, method="Powell", bounds=[(-1, 1)] * 6)
        assert -opt.fun < 0


def test_interval_exclusion_agrees_with_dense_sampling():
    """An interval the bound excludes has no zero at any of 2,000 frequencies inside it."""
    sys = two_mass_robot(**REPRODUCER)
    w = np.logspace(1, 3.5, 120)
    Y = np.moveaxis(sys(1j * w), -1, 0)[None]
    form = ModalForm.from_realization(sys.A[None], sys.B[None], sys.C[None], w, Y)
    lo, hi = w[:-1], w[1:]
    p = np.zeros(lo.size, dtype=int)
    kappa = np.full(lo.size, 0.7)
    bound = form.interval(lo, hi, p)
    centre, radius = bound.centre, bound.radius
    out = excluded(bound, hull_rectangle(HUMAN, kappa, lo, hi), hull_rectangle(WALL, kappa, lo, hi))
    assert out.mean() > 0.5  # the bound is useful
    for i in np.flatnonzero(out)[::7]:
        ws = np.linspace(lo[i], hi[i], 2000)
        Ys = np.moveaxis(sys(1j * ws), -1, 0)
        zero = zero_exists(Ys, HUMAN.rectangle(ws), WALL.rectangle(ws), np.full(ws.size, 0.7))
        assert not zero.any()
    # The radius bounds the actual variation.
    for i in range(0, lo.size, 10):
        ws = np.linspace(lo[i], hi[i], 200)
        Ys = np.moveaxis(sys(1j * ws), -1, 0)
        assert np.all(np.abs(Ys - centre[i]) <= radius[i] * (1 + 1e-9) + 1e-15)
        # det Y from its own modal form: it holds, and it is no looser than the entries' bound.
        dets = Ys[:, 0, 0] * Ys[:, 1, 1] - Ys[:, 0, 1] * Ys[:, 1, 0]
        rounding = 4e-16 * (np.abs(Ys[:, 0, 0] * Ys[:, 1, 1]) + np.abs(Ys[:, 0, 1] * Ys[:, 1, 0]))
        assert np.all(np.abs(dets - bound.det[i]) <= bound.det_radius[i] * (1 + 1e-9) + rounding)


def test_frequency_response_input_is_grid_limited_and_validated():
    sys = two_mass_robot(**REPRODUCER)
    w = np.logspace(-2, 3.5, 200)
    data = np.moveaxis(sys(1j * w), -1, 0)
    fr = FrequencyResponse(w, data)
    with pytest.warns(GridLimitedWarning):
        res = robust_stability_margin(fr, HUMAN, WALL, nominal_stable=True)
    assert res.grid_limited and res.band == (w[0], w[-1]) and not res.certified
    with pytest.warns(GridLimitedWarning):
        frd = robust_stability_margin(fr.to_frd(), HUMAN, WALL, nominal_stable=True)
    assert frd.margin == pytest.approx(res.margin, rel=1e-12)


def _two_free_masses():
    """Y = diag(1/(s + 1), 1/(s + 2)): two decoupled unit masses with dampers 1 and 2."""
    return control.ss(-np.diag([1.0, 2.0]), np.eye(2), np.eye(2), np.zeros((2, 2)))


def test_real_pole_through_zero_bounds_the_margin():
    """Operator factor (1 + m)s² + (1 + c)s + k: a real root crosses s = 0 when k = 0.

    The human box reaches k = 0 at κ = k_n/k_d = 201/200, before its damping reaches
    c = −1 (κ = 21.505/20.495) and before the mass cap (1.05); the environment factor
    (1 + m)s² + (2 + c)s + k stays stable in the wall's box up to κ = 1.36.
    """
    res = robust_stability_margin(_two_free_masses(), HUMAN, UncertainImpedance.stiff_environment())
    assert res.capped_by == "zero frequency" and res.critical_frequency == 0.0
    assert res.margin == pytest.approx(201 / 200, rel=1e-6)
    assert res.certified


def test_complex_crossing_of_a_decoupled_port():
    """With k ≥ 50 N/m the operator loses stability at c = −1 (κ = 21.505/20.495) through
    s = ±j√(k/(1 + m)), the smallest crossing over the box's (m, k)."""
    op = UncertainImpedance(m=(0.1, 4.1), c=(0.01, 41.0), k=(50.0, 401.0))
    res = robust_stability_margin(_two_free_masses(), op, UncertainImpedance.stiff_environment())
    kappa = 21.505 / 20.495
    assert res.capped_by == "" and res.certified
    assert res.margin == pytest.approx(kappa, rel=1e-6)
    d = res.destabilizing
    assert d["c_o"] == pytest.approx(-1.0, abs=1e-5)
    w = np.sqrt(d["k_o"] / (1 + d["m_o"]))
    assert res.critical_frequency == pytest.approx(w, rel=1e-4)


def test_exclusion_is_sound_on_explicit_interval_families():
    """``excluded`` on families q(t) = q_c + t·step + e (|t| ≤ 1, |e| ≤ rest) for Y_oo, Y_ee and
    det Y, with thin tall rectangles as for a stiff environment: wherever it excludes, no member
    of the family (t on 41 points, e at ±rest along 8 directions) has a zero in the rectangles;
    and it excludes most problems whose members all lack one."""
    rng = np.random.default_rng(5)
    n = 4000
    cplx = lambda scale, size=n: scale * (rng.normal(size=size) + 1j * rng.normal(size=size))  # noqa: E731
    yc = np.stack([cplx(1.0), cplx(1.0), cplx(0.3)], axis=-1)
    step = yc * cplx(0.02, (n, 3))
    rest = np.abs(yc) * 10 ** rng.uniform(-6, -3, (n, 3))
    ro = Rectangle(cplx(1.0), 10 ** rng.uniform(-1.5, 0, n), 10 ** rng.uniform(-1.5, 0, n))
    re = Rectangle(cplx(1.0), 10 ** rng.uniform(-2, -1, n), 10 ** rng.uniform(-0.5, 0.5, n))
    centre = np.zeros((n, 2, 2), complex)
    centre[:, 0, 0], centre[:, 1, 1] = yc[:, 0], yc[:, 1]
    radius = np.zeros((n, 2, 2))
    radius[:, 0, 0], radius[:, 1, 1] = (np.abs(step) + rest)[:, :2].T
    bound = IntervalBound(centre, radius, yc[:, 2], np.abs(step[:, 2]) + rest[:, 2], step, rest)
    out = excluded(bound, ro, re)
    any_zero = np.zeros(n, dtype=bool)
    directions = np.exp(2j * np.pi * np.arange(8) / 8)
    for t in np.linspace(-1.0, 1.0, 41):
        for d in (0.0, *directions):
            y = yc + t * step + d * rest
            any_zero |= zero_in_rectangles(y[:, 0], y[:, 1], y[:, 2], ro, re)
    assert not np.any(out & any_zero)
    assert 0.1 < any_zero.mean() < 0.9
    assert out.sum() > 0.8 * (~any_zero).sum()


def test_directed_growth_bounds_the_displacement_of_the_zero():
    """The enlargements of ``_directed_growth`` bound Re and Im of Φ/β(z) (the displacement of
    the Möbius image) for z, Z sampled in the rectangles, t ∈ [−1, 1] and remainders e inside
    their bounds, where |β(z)| ≥ g = min |β| over the first rectangle."""
    from compliant.robust.certify import _directed_growth, _min_modulus

    rng = np.random.default_rng(8)
    n, k = 3000, 64
    cplx = lambda scale, size=n: scale * (rng.normal(size=size) + 1j * rng.normal(size=size))  # noqa: E731
    y_b, y_det = cplx(1.0), cplx(0.3)
    s_a, s_b, s_det = cplx(0.02), cplx(0.02), cplx(0.006)
    q = 10 ** rng.uniform(-6, -3, (n, 3))
    first = (cplx(1.0), 10 ** rng.uniform(-1.5, 0, n), 10 ** rng.uniform(-1.5, 0, n))
    second = (cplx(1.0), 10 ** rng.uniform(-2, -1, n), 10 ** rng.uniform(-0.5, 0.5, n))
    reach = [np.abs(r[0]) + np.hypot(r[1], r[2]) for r in (first, second)]
    rest = q[:, 0] * reach[0] + q[:, 1] * reach[1] + q[:, 2] * reach[0] * reach[1]
    g = _min_modulus(y_b, y_det, first)
    grow_a, grow_b = _directed_growth(s_a, s_b, s_det, y_b, y_det, first, second, g, rest)
    finite = np.isfinite(grow_a)
    assert finite.mean() > 0.9
    u = lambda: rng.uniform(-1, 1, (k, n))  # noqa: E731
    z = first[0] + first[1] * u() + 1j * first[2] * u()
    Z = second[0] + second[1] * u() + 1j * second[2] * u()
    t = u()
    e = [q[:, i] * rng.uniform(0, 1, (k, n)) * np.exp(2j * np.pi * u()) for i in range(3)]
    phi = t * (s_a * z + (s_b + s_det * z) * Z) + e[0] * z + e[1] * Z + e[2] * z * Z
    shift = phi / (y_b + y_det * z)
    slack = 1 + 1e-9
    assert np.all(np.abs(shift.real)[:, finite] <= grow_a[finite] * slack)
    assert np.all(np.abs(shift.imag)[:, finite] <= grow_b[finite] * slack)


def test_grid_frequencies_are_not_evaluated_twice():
    """``known``: midpoints on grid frequencies whose κ the grid search has bounded are
    skipped. The certified brackets with and without the skip intersect, the skip never
    evaluates a known frequency, and it evaluates fewer points."""
    from compliant.robust.certify import _on_grid, certified_minimum
    from compliant.robust.certify import seed_intervals as _seed_intervals
    from compliant.robust.margin import extended_grid
    from compliant.robust.search import kappa_brackets, kappa_search

    grid = np.array([1.0, 2.0, 4.0])
    np.testing.assert_array_equal(
        _on_grid(np.array([1.0, 2.0 * (1 + 1e-13), 3.0, 4.0, 8.0]), grid),
        [True, True, False, True, False],
    )
    assert not _on_grid(np.array([1.0]), np.zeros(0)).any()

    sys = two_mass_robot(**REPRODUCER)
    A, B, C = (np.asarray(x)[None] for x in (sys.A, sys.B, sys.C))
    w = extended_grid(np.logspace(-2, 3.5, 200))
    Y = np.stack([np.asarray(sys(1j * x)) for x in w])[None]
    form = ModalForm.from_realization(A, B, C, w, Y)
    cap, tol_b = min(HUMAN.mass_limit, WALL.mass_limit), 2.5e-7
    _, hi = kappa_search(Y[0], w, HUMAN, WALL, cap, tol_b, False)
    start = np.array([np.nanmin(hi)])
    seen = {True: [], False: []}

    def run(skip):
        def evaluate(p, points, best):
            seen[skip].append(points)
            return kappa_brackets(form.at(p, points), points, p, 1, HUMAN, WALL, cap, tol_b,
                                  True, start=best)  # fmt: skip

        return certified_minimum(
            form, _seed_intervals(w), start, evaluate, HUMAN, WALL, 1e-6,
            known=w if skip else None,
        )  # fmt: skip

    with_skip, without = run(True), run(False)
    assert with_skip.certified[0] and without.certified[0]
    assert with_skip.lower[0] <= without.upper[0] and without.lower[0] <= with_skip.upper[0]
    skipped, full = np.concatenate(seen[True]), np.concatenate(seen[False])
    assert not _on_grid(skipped, w).any()
    assert _on_grid(full, w).sum() > 10  # the first levels' midpoints are grid frequencies
    assert skipped.size < full.size
