"""Every regulator structure through nominal stability, the margin and the ITAE set point.

The structures of seed 000, §2.5.2 (admittance 2.29, PI, lead/lag 2.32) and a rational
regulator, with and without a pole at s = 0 (integral action: force integrated into velocity).
The references do not use the code under test: closed-loop poles are generalized eigenvalues
of the coupled loop written as a descriptor system (no Schur complement, no count of fixed
modes), built on python-control's own interconnection of the two-port; set points come from
long python-control simulations.
"""

import re
import warnings

import control
import numpy as np
import pytest
import scipy.linalg

from compliant.controllers import PI, Admittance, LeadLag, RationalRegulator
from compliant.errors import GridLimitedWarning, NoSetPointError
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import complementary_stability, nominal_stability, robust_stability_margin
from compliant.robust.nominal import nominal_loop
from compliant.robust.search import zero_exists
from compliant.twoport import TwoPort, itae, step_itae
from compliant.uncertainty import UncertainImpedance

HUMAN = UncertainImpedance.human()
WALL = UncertainImpedance.stiff_environment()
#: The stiff wall of the two-mass reproducer (tests/test_certify.py).
TWO_MASS_WALL = UncertainImpedance(m=(0.1, 1.0), c=(50.0, 300.0), k=(1.682e5, 1.0093e6))

#: One regulator per structure; "integrates" marks a pole at s = 0.
STRUCTURES = {
    "admittance": (Admittance(gain=0.03, time_constant=0.02), False),
    "pi": (PI(kp=0.02, ki=0.4), True),
    "lead_lag": (LeadLag(gain=0.03, zero=20.0, pole=60.0), False),
    "lead_lag_pole_0": (LeadLag(gain=0.02, zero=15.0, pole=0.0), True),
    "rational_integrator": (RationalRegulator(num=[0.001, 0.03, 0.3], den=[0.02, 1.0, 0.0]), True),
}


# -- independent references ------------------------------------------------------------------


def closed_loop_poles(sys, op, env):
    """Finite generalized eigenvalues of the coupled loop as a descriptor system.

    States z = [x; ξ; u]: ẋ = A x + B u, ξ̇ = C x (port positions), and the impedances
    0 = u + diag(m) C ẋ + diag(c) C x + diag(k) ξ, with u = [F_o; −F_e]. op, env: (m, c, k).
    """
    A, B, C = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C))
    N = A.shape[0]
    m, c, k = (np.diag([op[i], env[i]]) for i in range(3))
    E = np.zeros((N + 4, N + 4))
    F = np.zeros((N + 4, N + 4))
    E[: N + 2, : N + 2] = np.eye(N + 2)
    E[N + 2 :, :N] = m @ C
    F[:N, :N], F[:N, N + 2 :] = A, B
    F[N : N + 2, :N] = C
    F[N + 2 :, :N], F[N + 2 :, N : N + 2], F[N + 2 :, N + 2 :] = -c @ C, -k, -np.eye(2)
    lam = scipy.linalg.eigvals(F, E)
    return lam[np.isfinite(lam)]


def fixed_mode_count(sys, op, env, seed=0):
    """Eigenvalues at s = 0 for the given impedances and for two random others: modes that no
    impedance moves (the minimum over the three) are fixed, not closed-loop poles."""
    rng = np.random.default_rng(seed)
    counts = []
    for scale in (None, rng.uniform(0.5, 2.0, 6), rng.uniform(0.5, 2.0, 6)):
        o, e = (op, env) if scale is None else (op * scale[:3], env * scale[3:])
        lam = closed_loop_poles(sys, o, e)
        counts.append(int(np.sum(np.abs(lam) < 1e-7 * np.abs(lam).max())))
    return min(counts)


def rightmost(sys, op, env, n_fixed):
    """Largest real part of the closed-loop poles, the n_fixed fixed modes at s = 0 removed."""
    lam = closed_loop_poles(sys, op, env)
    lam = lam[np.argsort(np.abs(lam))][n_fixed:]
    return float(lam.real.max())


def _fixed(imp):
    (m, c, k) = imp.nominal
    return UncertainImpedance(m=(m, m), c=(c, c), k=(k, k))


def _box(imp, kappa):
    (mn, cn, kn), (md, cd, kd) = imp.nominal, imp.deviation
    return np.array([mn, cn, kn]), kappa * np.array([md, cd, kd])


def check_margin(sys, res, op_box, env_box, n_fixed, rng, samples=150):
    """1.001 x the witness is unstable; nothing sampled in the 0.999 x boxes is."""
    d = res.destabilizing
    op = np.array([d["m_o"], d["c_o"], d["k_o"]])
    env = np.array([d["m_e"], d["c_e"], d["k_e"]])
    (co, _), (ce, _) = _box(op_box, 1.0), _box(env_box, 1.0)
    # The witness puts a pole on the jω axis at the critical frequency.
    lam = closed_loop_poles(sys, op, env)
    on_axis = lam[np.argmin(np.abs(lam - 1j * res.critical_frequency))]
    assert abs(on_axis - 1j * res.critical_frequency) < 1e-4 * res.critical_frequency
    assert rightmost(sys, co + 1.001 * (op - co), ce + 1.001 * (env - ce), n_fixed) > 0
    co, ro = _box(op_box, 0.999 * res.margin)
    ce, re = _box(env_box, 0.999 * res.margin)
    corners = np.array(np.meshgrid(*[[-1, 1]] * 6)).reshape(6, -1).T
    u = np.vstack([corners, rng.uniform(-1, 1, (samples, 6))])
    worst = max(rightmost(sys, co + ro * x[:3], ce + re * x[3:], n_fixed) for x in u)
    assert worst < 0


# -- two-mass amplifiers with any regulator (tests/test_certify.py) ---------------------------

REPRODUCER = dict(
    m1=2.97894, m2=3.01928, k12=4971.49, c12=15.3733, kv1=319.533, kv2=354.749,
)  # fmt: skip


def two_mass(regulator, m1, m2, k12, c12, kv1, kv2, bo=1.0, be=0.2, filter_bandwidth=300.0):
    """Handle mass m1 and tool mass m2 joined by k12, c12, each velocity-servoed (gains kv)
    to v_d = G(s) w_f, w_f the measured force b_o F_o − b_e F_e through a first-order sensor
    filter of bandwidth ω_f (rad/s), G realized by python-control. Inputs [F_o, −F_e],
    outputs [V_o, V_e]; states [x2 − x1, v1, v2, w_f, regulator]."""
    g = control.ss(control.tf(*(np.asarray(x, dtype=float) for x in regulator._num_den())))
    Ag, Bg, Cg, Dg = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (g.A, g.B, g.C, g.D))
    r = Ag.shape[0]
    A = np.zeros((4 + r, 4 + r))
    B = np.zeros((4 + r, 2))
    A[0, 1:3] = [-1.0, 1.0]
    A[1, :3] = [k12 / m1, -(c12 + kv1) / m1, c12 / m1]
    A[2, :3] = [-k12 / m2, c12 / m2, -(c12 + kv2) / m2]
    # v_d = Cg x_g + Dg w_f drives both velocity servos.
    for i, kv, m in ((1, kv1, m1), (2, kv2, m2)):
        A[i, 3], A[i, 4:] = kv / m * Dg[0, 0], kv / m * Cg[0]
    A[3, 3] = -filter_bandwidth
    A[4:, 3] = Bg[:, 0]
    A[4:, 4:] = Ag
    B[1, 0], B[2, 1] = 1 / m1, 1 / m2
    B[3] = filter_bandwidth * np.array([bo, be])
    C = np.zeros((2, 4 + r))
    C[0, 1], C[1, 2] = 1.0, 1.0
    return control.ss(A, B, C, np.zeros((2, 2)))


def _log_uniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


#: Random regulators of each structure near ones whose margin a crossing bounds.
RANDOM_REGULATORS = {
    "admittance": lambda r: Admittance(
        gain=_log_uniform(r, 0.02, 0.06), time_constant=_log_uniform(r, 0.005, 0.03)
    ),
    "pi": lambda r: PI(kp=_log_uniform(r, 0.01, 0.03), ki=_log_uniform(r, 0.3, 3.0)),
    "lead_lag": lambda r: LeadLag(
        gain=_log_uniform(r, 0.03, 0.1), zero=_log_uniform(r, 5, 20), pole=_log_uniform(r, 2, 200)
    ),
    "lead_lag_pole_0": lambda r: LeadLag(
        gain=_log_uniform(r, 0.01, 0.03), zero=_log_uniform(r, 10, 150), pole=0.0
    ),
    "rational_integrator": lambda r: RationalRegulator(
        num=[_log_uniform(r, 1e-5, 2e-4), _log_uniform(r, 0.02, 0.05), _log_uniform(r, 0.3, 1.5)],
        den=[_log_uniform(r, 0.003, 0.01), 1.0, 0.0],
    ),
}


def random_two_mass(structure, seed):
    """A two-mass amplifier (parameters within e^±0.4 of the reproducer) with a random
    regulator of the structure, nominally stable, its margin bounded by a crossing."""
    rng = np.random.default_rng(seed)
    while True:
        p = {k: v * np.exp(rng.uniform(-0.4, 0.4)) for k, v in REPRODUCER.items()}
        reg = RANDOM_REGULATORS[structure](rng)
        sys = two_mass(reg, **p)
        if not nominal_stability(sys.A, sys.B, sys.C, HUMAN, TWO_MASS_WALL)[0]:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GridLimitedWarning)
            res = robust_stability_margin(
                sys, HUMAN, TWO_MASS_WALL, omega=np.logspace(-2, 3.5, 50), search="grid"
            )
        if res.capped_by == "" and 0.2 < res.margin < 1.0:
            return reg, sys


# -- two-mass amplifiers: nominal stability and the certified margin --------------------------

CASES = [(name, seed) for name in RANDOM_REGULATORS for seed in (0, 2)]


@pytest.mark.parametrize("case", CASES, ids=[f"{n}-{s}" for n, s in CASES])
def test_two_mass_nominal_poles_and_margin_match_the_closed_loop(case):
    name, seed = case
    _, sys = random_two_mass(name, seed)
    op, env = np.array(HUMAN.nominal), np.array(TWO_MASS_WALL.nominal)
    stable, poles = nominal_stability(sys.A, sys.B, sys.C, HUMAN, TWO_MASS_WALL)
    n_fixed = fixed_mode_count(sys, op, env)
    # One fixed mode for the conserved port positions; the single integrator of this
    # regulator is seen by both ports, so it adds none.
    assert n_fixed == 1 and np.isnan(poles).sum() == n_fixed
    ref = closed_loop_poles(sys, op, env)
    ref = ref[np.argsort(np.abs(ref))][n_fixed:]
    mine = poles[~np.isnan(poles)]
    gap = np.abs(np.sort_complex(mine)[:, None] - np.sort_complex(ref)[None, :]).min(axis=1)
    assert mine.size == ref.size and gap.max() < 1e-8 * np.abs(ref).max()
    assert stable and ref.real.max() < 0
    res = robust_stability_margin(sys, HUMAN, TWO_MASS_WALL)
    assert res.certified and res.capped_by == "" and res.band == (0.0, np.inf)
    check_margin(sys, res, HUMAN, TWO_MASS_WALL, n_fixed, np.random.default_rng(seed))


# -- the KUKA LWR 4+ two-port (z axis, pose of Fig. 2.13) -------------------------------------

#: One regulator per structure whose margin a crossing bounds on the KUKA z axis.
KUKA_REGULATORS = {
    "admittance": (Admittance(gain=0.05, time_constant=0.005), False),
    "pi": (PI(kp=0.0019307, ki=0.13895), True),
    "lead_lag": (LeadLag(gain=0.1, zero=50.0, pole=100.0), False),
    "lead_lag_pole_0": (LeadLag(gain=0.05, zero=0.02, pole=0.0), True),
    "rational_integrator": (RationalRegulator(num=[0.03, 2.0], den=[0.003, 1.0, 0.0]), True),
}


@pytest.fixture(scope="module")
def kuka():
    return kuka_lwr4(), KUKA_LWR4_POSES["fig_2_13"]


@pytest.mark.parametrize("name", list(KUKA_REGULATORS))
def test_kuka_nominal_poles_and_margin_match_the_closed_loop(kuka, name):
    reg, integrates = KUKA_REGULATORS[name]
    tp = TwoPort.from_robot(*kuka, regulator_o=reg)
    ref_sys = tp.axis_state_space("z")  # python-control's own interconnection
    op, env = np.array(HUMAN.nominal), np.array(WALL.nominal)
    stable, poles = nominal_stability(*tp.axis_realization("z"), HUMAN, WALL)
    n_fixed = fixed_mode_count(ref_sys, op, env)
    # Port positions conserve one combination; with integral action each port's regulator
    # integrates, and the combination of the two integrators that v_d does not see is fixed.
    assert n_fixed == 1 + integrates and np.isnan(poles).sum() == n_fixed
    ref = closed_loop_poles(ref_sys, op, env)
    ref = ref[np.argsort(np.abs(ref))][n_fixed:]
    mine = poles[~np.isnan(poles)]
    # python-control's realization repeats the robot's states per port: its extra modes are
    # eigenvalues of the robot, unaffected by the loop. Every pole of ours is one of its poles
    # and each of its poles is one of ours or a robot mode.
    scale = np.abs(ref).max()
    assert np.abs(mine[:, None] - ref[None, :]).min(axis=1).max() < 1e-9 * scale
    robot_modes = np.linalg.eigvals(tp._mechanical_state_space().A)
    known = np.concatenate([mine, robot_modes])
    assert np.abs(ref[:, None] - known[None, :]).min(axis=1).max() < 1e-9 * scale
    assert stable and ref.real.max() < 0
    res = robust_stability_margin(tp, HUMAN, WALL, axis="z")
    assert res.certified and res.capped_by == "" and res.band == (0.0, np.inf)
    check_margin(ref_sys, res, HUMAN, WALL, n_fixed, np.random.default_rng(1), samples=100)


def test_kuka_unstable_integrating_loop_is_found_unstable(kuka):
    """High integral gain with little proportional gain destabilizes the nominal loop."""
    tp = TwoPort.from_robot(*kuka, regulator_o=PI(kp=0.001, ki=0.14))
    op, env = np.array(HUMAN.nominal), np.array(WALL.nominal)
    stable, poles = nominal_stability(*tp.axis_realization("z"), HUMAN, WALL)
    ref_sys = tp.axis_state_space("z")
    assert not stable
    assert rightmost(ref_sys, op, env, fixed_mode_count(ref_sys, op, env)) > 0
    assert np.nanmax(poles.real) > 0


def test_kuka_grid_mixing_integrating_and_not_equals_single_margins(kuka):
    grid = LeadLag(gain=0.05, zero=np.array([0.02, 1.0])[:, None], pole=[0.0, 0.5, 100.0])
    tp = TwoPort.from_robot(*kuka, regulator_o=grid)
    res = robust_stability_margin(tp, HUMAN, WALL, axis="z")
    assert np.all(res.certified)
    for index in np.ndindex(grid.batch_shape):
        one = robust_stability_margin(
            TwoPort.from_robot(*kuka, regulator_o=grid.at(index)), HUMAN, WALL, axis="z"
        )
        # Both brackets are certified, so each margin lies above the other's lower bound;
        # the searches may visit different frequencies (the batch prunes against its own
        # running minima), so the margins agree to the tolerance, not to the digit.
        assert one.lower <= res.margin[index] and res.lower[index] <= one.margin
        assert res.margin[index] == pytest.approx(one.margin, rel=1e-6)
    verdict = complementary_stability(tp, HUMAN, WALL, axis="z")
    assert np.array_equal(verdict, res.complementary_stable)


def test_repeated_regulator_pole_is_certified_or_flagged(kuka):
    """A double integrator (a Jordan block at s = 0): nominal stability is still exact; the
    certified search either closes or says that it did not, with a warning."""
    reg = RationalRegulator(num=[0.01, 0.05, 0.01], den=[1.0, 0.0, 0.0])
    tp = TwoPort.from_robot(*kuka, regulator_o=reg)
    ref_sys = tp.axis_state_space("z")
    op, env = np.array(HUMAN.nominal), np.array(WALL.nominal)
    stable, poles = nominal_stability(*tp.axis_realization("z"), HUMAN, WALL)
    n_fixed = fixed_mode_count(ref_sys, op, env)
    assert np.isnan(poles).sum() == n_fixed == 3  # positions and two integrator pairs
    assert stable == (rightmost(ref_sys, op, env, n_fixed) < 0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = robust_stability_margin(tp, HUMAN, WALL, axis="z")
    if not res.certified:
        assert any(issubclass(w.category, GridLimitedWarning) for w in caught)
        assert any("pole at s = 0" in note for note in res.notes)


# -- s = 0: a real pole through zero with an integrating port --------------------------------


def _integrating_port(a=0.1):
    """Y = diag((s + a)/(s (s + 1)), 1/(s + 2)): the operator port integrates (a/s at s = 0)."""
    A = np.diag([0.0, -1.0, -2.0])
    B = np.array([[a, 0.0], [1.0 - a, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return control.ss(A, B, C, np.zeros((2, 2)))


@pytest.mark.parametrize(
    "operator, kappa",
    [
        # s(s + 1) + (s + a)(m s² + c s + k) = (1 + m)s³ + (1 + c + a m)s² + (k + a c)s + a k:
        # with c ∈ [10, 12] the Hurwitz conditions hold until k = 0, at κ = 201/200.
        (UncertainImpedance(m=(0.1, 4.1), c=(10.0, 12.0), k=(1.0, 401.0)), 201 / 200),
        # No spring: (1 + m)s² + (1 + c + a m)s + a c loses stability when c = 0.
        (UncertainImpedance(m=(0.1, 4.1), c=(0.01, 41.0), k=(0.0, 0.0)), 20.505 / 20.495),
    ],
    ids=["spring", "damper"],
)
def test_real_pole_through_zero_of_an_integrating_port(operator, kappa):
    sys = _integrating_port()
    op, env = np.array(operator.nominal), np.array(WALL.nominal)
    stable, poles = nominal_stability(sys.A, sys.B, sys.C, operator, WALL)
    ref = closed_loop_poles(sys, op, env)
    ref = ref[np.argsort(np.abs(ref))][fixed_mode_count(sys, op, env) :]
    mine = np.sort_complex(poles[~np.isnan(poles)])
    assert mine.size == ref.size
    assert np.abs(mine - np.sort_complex(ref)).max() < 1e-9 * np.abs(ref).max()
    assert stable and ref.real.max() < 0
    res = robust_stability_margin(sys, operator, WALL)
    assert res.capped_by == "zero frequency" and res.critical_frequency == 0.0
    assert res.margin == pytest.approx(kappa, rel=1e-9) and res.certified
    # Just below κ the operator's polynomial is Hurwitz at every vertex, just above it is not.
    (mn, cn, kn), (md, cd, kd) = operator.nominal, operator.deviation
    a = 0.1
    for scale, hurwitz in ((0.999, True), (1.001, False)):
        ok = []
        for sm, sc, sk in np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T:
            x = scale * kappa
            m, c, k = mn + sm * x * md, cn + sc * x * cd, kn + sk * x * kd
            poly = [1 + m, 1 + c + a * m, k + a * c, a * k] if kn else [1 + m, 1 + c + a * m, a * c]
            ok.append(np.all(np.roots(poly).real < 0))
        assert all(ok) == hurwitz


def test_mu_bounds_bracket_the_certified_margin_of_an_integrating_loop():
    _, sys = random_two_mass("pi", 2)
    certified = robust_stability_margin(sys, HUMAN, TWO_MASS_WALL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GridLimitedWarning)
        mu = robust_stability_margin(
            sys, HUMAN, TWO_MASS_WALL, omega=np.logspace(1, 3.5, 50), method="mu", extend=False
        )
    assert mu.nominal_stable and mu.capped_by == ""
    assert mu.lower <= certified.margin <= mu.upper * (1 + 1e-6)
    assert mu.upper / mu.lower - 1 < 0.01


# -- ITAE set points (eqs. 2.22, 2.25) and the batched step response ---------------------------


def _simulate(sys, tau, n):
    t = np.linspace(0.0, tau, n)
    return t, np.asarray(control.step_response(sys, T=t).outputs).reshape(-1)


def test_batched_step_response_equals_the_per_regulator_simulation(kuka):
    grid = Admittance(gain=np.array([0.01, 0.05])[:, None], time_constant=[0.0, 0.005, 0.02])
    t, y, set_point = TwoPort.from_robot(*kuka, regulator_o=grid).step_response_eo("z")
    assert y.shape == (2, 3, t.size) and set_point.shape == (2, 3)
    ci = itae(t, y, set_point)
    for index in np.ndindex(grid.batch_shape):
        one = TwoPort.from_robot(*kuka, regulator_o=grid.at(index)).axis_state_space("z")[1, 0]
        ref = np.asarray(control.step_response(one, T=t).outputs).reshape(-1)
        assert np.abs(y[index] - ref).max() <= 1e-9 * np.abs(ref).max()
        dc = float(np.real(control.dcgain(one)))
        assert set_point[index] == pytest.approx(dc, rel=1e-9)
        assert ci[index] == pytest.approx(float(itae(t, ref, dc)), rel=1e-9)
        # The steady state of a 10 s simulation (the slowest mode decays within 1 s).
        assert set_point[index] == pytest.approx(_simulate(one, 10.0, 10001)[1][-1], rel=1e-9)


@pytest.mark.parametrize(
    "regulator",
    [
        LeadLag(gain=0.03, zero=20.0, pole=60.0),
        LeadLag(gain=0.03, zero=2.0, pole=0.5),
        RationalRegulator(num=[0.001, 0.03, 0.2], den=[0.02, 1.0, 0.5]),
    ],
    ids=["lead", "lag", "rational"],
)
def test_set_point_is_the_end_of_a_long_simulation(kuka, regulator):
    tp = TwoPort.from_robot(*kuka, regulator_o=regulator)
    _, _, set_point = tp.step_response_eo("z")
    # Slowest regulator pole 0.5 rad/s: after 60 s its mode is e^-30 of its size.
    _, long = _simulate(tp.axis_state_space("z")[1, 0], 60.0, 30001)
    assert float(set_point) == pytest.approx(long[-1], rel=1e-9)


@pytest.mark.parametrize("name", ["pi", "lead_lag_pole_0", "rational_integrator"])
def test_integral_action_ramps_and_has_no_set_point(kuka, name):
    reg, _ = STRUCTURES[name]
    tp = TwoPort.from_robot(*kuka, regulator_o=reg)
    with pytest.raises(NoSetPointError, match="pole of order 1 at s = 0") as info:
        tp.step_response_eo("z")
    slope = float(re.search(r"slope ([-+0-9.e]+)", str(info.value)).group(1))
    # The residue of G at s = 0 times n_e(0) = (J_e J_w⁺)_zz, the environment port's
    # velocity per unit wrist-centre velocity command.
    num, den = (np.asarray(x, dtype=float) for x in reg._num_den())
    residue = num[-1] / den[-2]
    n_e = float(np.real(tp.basis([1e-9]).N[0, 8, 2]))
    assert slope == pytest.approx(residue * n_e, rel=1e-6)
    t, long = _simulate(tp.axis_state_space("z")[1, 0], 30.0, 30001)
    assert (long[-1] - long[20000]) / (t[-1] - t[20000]) == pytest.approx(slope, rel=1e-6)


@pytest.mark.parametrize("name", ["pi", "lead_lag_pole_0", "rational_integrator"])
def test_integral_action_is_measured_against_its_ramp_asymptote(kuka, name):
    """reference="asymptote": the set point is the ramp the response settles onto, which a
    30 s simulation by python-control finds independently (a line fitted to its last 10 s)."""
    reg, _ = STRUCTURES[name]
    tp = TwoPort.from_robot(*kuka, regulator_o=reg)
    t, y, ramp = tp.step_response_eo("z", reference="asymptote")
    assert ramp.shape == y.shape
    t_long, long = _simulate(tp.axis_state_space("z")[1, 0], 30.0, 30001)
    slope, intercept = np.polyfit(t_long[20000:], long[20000:], 1)
    assert (ramp[-1] - ramp[0]) / t[-1] == pytest.approx(slope, rel=1e-6)
    assert ramp[0] == pytest.approx(intercept, rel=1e-6, abs=1e-6 * abs(slope))
    # C_I against the fitted line from the independent simulation on [0, 1 s].
    reference = itae(t_long[:1001], long[:1001], intercept + slope * t_long[:1001])
    assert float(itae(t, y, ramp)) == pytest.approx(float(reference), rel=1e-5)
    # The literal reading has no set point: NaN with missing="nan", else NoSetPointError.
    _, _, dc = tp.step_response_eo("z", missing="nan")
    assert np.isnan(dc)


def test_asymptote_of_a_regulator_without_integral_action_is_its_dc_set_point(kuka):
    grid = LeadLag(gain=0.03, zero=[2.0, 20.0], pole=[0.5, 60.0])
    tp = TwoPort.from_robot(*kuka, regulator_o=grid)
    t, y, dc = tp.step_response_eo("z")
    _, _, ramp = tp.step_response_eo("z", reference="asymptote")
    np.testing.assert_allclose(ramp, np.broadcast_to(dc[:, None], ramp.shape), rtol=1e-12)
    np.testing.assert_allclose(itae(t, y, ramp), itae(t, y, dc), rtol=1e-12)


def test_grid_with_some_integrating_sets_names_them(kuka):
    grid = LeadLag(gain=0.03, zero=20.0, pole=[60.0, 0.0, 5.0, 0.0])
    with pytest.raises(NoSetPointError, match=r"2 of 4 responses \(first at index \(1,\)\)"):
        TwoPort.from_robot(*kuka, regulator_o=grid).step_response_eo("z")


def test_step_itae_set_point_is_the_steady_state():
    first_order = control.tf([1.0], [1.0, 1.0])
    # An integrator no output sees: the DC gain of this realization is C(−A)⁻¹B, singular.
    hidden = control.ss(np.diag([0.0, -1.0]), [[1.0], [1.0]], [[0.0, 1.0]], [[0.0]])
    assert step_itae(hidden) == pytest.approx(float(step_itae(first_order)), rel=1e-9)
    with pytest.raises(NoSetPointError, match="ramps with slope 2"):
        step_itae(control.tf([2.0], [1.0, 0.0]))
    with pytest.raises(NoSetPointError, match="right half-plane"):
        step_itae(control.tf([1.0], [1.0, -1.0]))
    with pytest.raises(NoSetPointError, match="imaginary axis"):
        step_itae(control.tf([1.0], [1.0, 0.0, 4.0]))


def test_low_band_from_the_expansion_holds_and_stops_before_a_crossing(kuka):
    """The band (0, ω_L] that the expansion at s = 0 clears: the exact zero test finds no zero
    in it on 4,000 frequencies, and for this PI (margin 0.6116 at 13.3 rad/s) the band at
    κ = 0.62 ends below the crossing that exists there."""
    tp = TwoPort.from_robot(*kuka, regulator_o=KUKA_REGULATORS["pi"][0])
    res = robust_stability_margin(tp, HUMAN, WALL, axis="z")
    _, _, end = nominal_loop(tp.axis_realization("z"), HUMAN, WALL)
    kappa = 0.62
    assert res.margin < kappa and res.critical_frequency == pytest.approx(13.303, rel=1e-3)
    band = float(end.band(kappa, HUMAN, WALL))
    assert 5.0 < band < res.critical_frequency
    # The grid's lowest frequency is 1e-4 rad/s; far below it the exact test itself loses
    # the digits of det Y (entries ~1/ω, det Y finite).
    w = np.geomspace(1e-4, band, 4000)
    zero = zero_exists(
        tp.axis_response(w, "z"), HUMAN.rectangle(w), WALL.rectangle(w), np.full(w.size, kappa)
    )
    assert not zero.any()
    w_c = np.array([res.critical_frequency])
    assert zero_exists(
        tp.axis_response(w_c, "z"), HUMAN.rectangle(w_c), WALL.rectangle(w_c), np.array([kappa])
    ).all()
