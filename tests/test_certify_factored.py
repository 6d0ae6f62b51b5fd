"""The factored modal form of a regulator grid on one robot, Y = Y₀ + n [g_o, g_e].

Its bounds are checked against the two-port's own response (the robot's frequency-domain
basis and the regulators' polynomials, not the modal form) sampled inside each interval, and
its values against the generic modal form of the full batched realization.
"""

import numpy as np
import pytest

from compliant.controllers import PI, Admittance, LeadLag
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust.certify import FactoredModalForm, ModalForm, entrywise_det_radius
from compliant.twoport import OuterLoop, TwoPort

OMEGA = np.logspace(-2, 4, 120)


@pytest.fixture(scope="module")
def robot():
    return kuka_lwr4()


def _forms(tp: TwoPort, axis: str) -> tuple[FactoredModalForm, ModalForm]:
    f = tp.axis_factors(axis)
    H, go, ge = tp.axis_factor_response(OMEGA, axis)
    P = int(np.prod(go.shape[:-1]))
    flat = lambda x: x.reshape(P, *x.shape[-2:])  # noqa: E731
    regs = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    factored = FactoredModalForm.from_factors(
        f.A, f.B, f.C, regs, OMEGA, H, (go.reshape(P, -1), ge.reshape(P, -1))
    )
    A, B, C = (x.reshape(P, *x.shape[-2:]) for x in tp.axis_realization(axis))
    generic = ModalForm.from_realization(
        A, B, C, OMEGA, tp.axis_response(OMEGA, axis).reshape(P, OMEGA.size, 2, 2)
    )
    return factored, generic


CASES = {
    "admittance": (Admittance(gain=np.array([0.01, 0.05])[:, None], time_constant=[0.005, 0.05]),
                   OuterLoop()),
    "pi with force filter": (PI(kp=[0.01, 0.03], ki=[0.2, 1.0]),
                             OuterLoop(force_filter_bandwidth=200.0)),
    "lead/lag": (LeadLag(gain=[0.02, 0.04], zero=[5.0, 20.0], pole=[50.0, 10.0]), OuterLoop()),
}  # fmt: skip


@pytest.mark.parametrize("name", CASES)
def test_factored_bounds_hold_and_match_the_generic_form(robot, name):
    regulator, loop = CASES[name]
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=regulator,
                            outer_loop=loop)  # fmt: skip
    factored, generic = _forms(tp, "z")
    P = factored.size
    assert P == generic.size == int(np.prod(regulator.batch_shape))
    rng = np.random.default_rng(3)
    n = 3000
    p = rng.integers(0, P, n)
    lo = 10 ** rng.uniform(-1.5, 3.5, n)
    hi = lo * (1.0 + 10 ** rng.uniform(-5, -0.3, n))
    bound = factored.interval(lo, hi, p)
    generic_bound = generic.interval(lo, hi, p)
    centre, radius = bound.centre, bound.radius
    g_centre, g_radius = generic_bound.centre, generic_bound.radius
    # Same centre (both are the model's Y(jω_c), within rounding of the modal forms).
    scale = np.abs(g_centre).max(axis=(1, 2))[:, None, None]
    np.testing.assert_allclose(centre, g_centre, rtol=0, atol=1e-9 * scale.max())
    # The product-rule bound is about as tight as the generic one (never 10x looser where
    # the radius is above rounding).
    big = g_radius > 1e-9 * scale
    assert np.median(radius[big] / g_radius[big]) < 1.05
    assert np.quantile(radius[big] / g_radius[big], 0.99) < 10.0
    # Enclosure: the model's response (from the robot's basis, not the modal form) at
    # points inside each interval stays within the radius.
    grid = regulator.batch_shape
    for frac in (0.0, 0.13, 0.5, 0.77, 1.0):
        w = lo + frac * (hi - lo)
        rows = np.zeros((P, n))
        rows[p, np.arange(n)] = w
        rows[rows == 0] = 1.0
        Y = tp.axis_response_at(rows.reshape(*grid, n), "z").reshape(P, n, 2, 2)[p, np.arange(n)]
        assert np.all(np.abs(Y - centre) <= radius * (1 + 1e-9) + 1e-15)
        det = Y[:, 0, 0] * Y[:, 1, 1] - Y[:, 0, 1] * Y[:, 1, 0]
        rounding = 4e-16 * (np.abs(Y[:, 0, 0] * Y[:, 1, 1]) + np.abs(Y[:, 0, 1] * Y[:, 1, 0]))
        # The first-order decomposition: q(ω) = q_c + t·step + e, |e| ≤ rest, t ∈ [−1, 1].
        t = (w - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
        q = np.stack([Y[:, 0, 0], Y[:, 1, 1], det], axis=-1)
        for b in (bound, generic_bound):
            assert np.all(np.abs(det - b.det) <= b.det_radius * (1 + 1e-9) + rounding + 1e-15)
            qc = np.stack([b.centre[:, 0, 0], b.centre[:, 1, 1], b.det], axis=-1)
            slack = np.stack([np.zeros(n), np.zeros(n), rounding], axis=-1) + 1e-15
            assert np.all(np.abs(q - qc - t[:, None] * b.step) <= b.rest * (1 + 1e-9) + slack)
    # det Y from the minors of H keeps det Y's cancellations: much tighter than the entries'.
    entries = entrywise_det_radius(centre, radius)
    big = entries > 1e-9 * np.abs(bound.det).max()
    assert np.median(bound.det_radius[big] / entries[big]) < 0.5
    # The tail [Ω, ∞) of s·Y: the centre is C B (the high-frequency limit), the radius holds.
    tail_lo = 10 ** rng.uniform(2.5, 4, 200)
    tp_ = rng.integers(0, P, 200)
    t_bound = factored.tail(tail_lo, tp_)
    t_centre, t_radius = t_bound.centre, t_bound.radius
    for factor in (1.0, 3.0, 1e3):
        w = tail_lo * factor
        rows = np.ones((P, 200))
        rows[tp_, np.arange(200)] = w
        Y = tp.axis_response_at(rows.reshape(*grid, 200), "z").reshape(P, 200, 2, 2)
        sY = 1j * w[:, None, None] * Y[tp_, np.arange(200)]
        assert np.all(np.abs(sY - t_centre) <= t_radius * (1 + 1e-9) + 1e-15)
    # Point values agree with the two-port's response.
    Yq = factored.at(p[:50], lo[:50])
    rows = np.ones((P, 50))
    rows[p[:50], np.arange(50)] = lo[:50]
    ref = tp.axis_response_at(rows.reshape(*grid, 50), "z").reshape(P, 50, 2, 2)
    np.testing.assert_allclose(Yq, ref[p[:50], np.arange(50)], rtol=1e-8, atol=1e-14)


def test_subset_keeps_the_shared_robot_part(robot):
    regulator, _ = CASES["admittance"]
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=regulator)
    factored, _ = _forms(tp, "z")
    sub = factored.subset(np.array([3, 1]))
    assert sub.size == 2
    w = np.array([10.0, 100.0])
    np.testing.assert_allclose(sub.at(np.array([0, 1]), w), factored.at(np.array([3, 1]), w))


@pytest.mark.parametrize("name", CASES)
def test_expansion_about_zero_from_factors_matches_the_full_realization(robot, name):
    from compliant.twoport.model import ZeroExpansion

    regulator, loop = CASES[name]
    tp = TwoPort.from_robot(robot, KUKA_LWR4_POSES["fig_2_13"], regulator_o=regulator,
                            outer_loop=loop)  # fmt: skip
    f = tp.axis_factors("z")
    P = int(np.prod(regulator.batch_shape))
    flat = lambda x: x.reshape(P, *x.shape[-2:])  # noqa: E731
    regs = tuple(tuple(flat(x) for x in r) for r in (f.regulator_o, f.regulator_e))
    factored = ZeroExpansion.from_factors(f.A, f.B, f.C, regs)
    full = ZeroExpansion.from_realization(*(flat(x) for x in tp.axis_realization("z")))
    np.testing.assert_array_equal(factored.n_zero, full.n_zero)
    np.testing.assert_allclose(factored.radius, full.radius, rtol=1e-9)
    scale = np.abs(full.Y).max()
    np.testing.assert_allclose(factored.Y, full.Y, rtol=0, atol=1e-9 * scale)
    orders = np.arange(-3, 6)
    np.testing.assert_allclose(
        factored.coefficients(factored.Y[..., 1, 1], orders),
        full.coefficients(full.Y[..., 1, 1], orders),
        rtol=1e-6, atol=1e-12 * scale,
    )  # fmt: skip
    # The DFT form of the coefficients is the trapezoid rule of Cauchy's integral itself.
    theta = np.angle(full.s)
    direct = np.mean(full.Y[..., 1, 1][:, :, None] * np.exp(-1j * theta[:, :, None] * orders),
                     axis=1).real * full.radius[:, None] ** (-orders.astype(float))  # fmt: skip
    got = full.coefficients(full.Y[..., 1, 1], orders)
    kept = got != 0
    np.testing.assert_allclose(got[kept], direct[kept], rtol=1e-9, atol=1e-12 * scale)
