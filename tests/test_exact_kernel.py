"""The compiled exact zero test decides as the numpy functions it replaces.

:func:`compliant.robust.exact.zero_possible` runs compiled; the reference is the numpy path it
replaced: :func:`disks_may_meet`, then :func:`zero_in_rectangles` where it allows a zero.
"""

from __future__ import annotations

import numpy as np
import pytest

from compliant.controllers import Admittance
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust.exact import Rectangle, disks_may_meet, zero_in_rectangles, zero_possible
from compliant.twoport import TwoPort
from compliant.uncertainty import UncertainImpedance


def _numpy_path(yoo, yee, det, ro, re):
    maybe = disks_may_meet(yoo, yee, det, ro, re)
    out = np.zeros(maybe.shape, dtype=bool)
    sub = lambda r: Rectangle(*(np.broadcast_to(x, maybe.shape)[maybe] for x in r))  # noqa: E731
    out[maybe] = zero_in_rectangles(yoo[maybe], yee[maybe], det[maybe], sub(ro), sub(re))
    return out


def _kuka_problems(kappa):
    """The KUKA two-port (z, Fig. 2.13) of 12 admittances on 60 frequencies against the human
    and stiff-environment boxes scaled by ``kappa`` (broadcast over (12, 60, n_kappa))."""
    tp = TwoPort.from_robot(
        kuka_lwr4(),
        KUKA_LWR4_POSES["fig_2_13"],
        regulator_o=Admittance(
            gain=np.geomspace(1e-3, 0.3, 4)[:, None], time_constant=np.geomspace(0.005, 0.2, 3)
        ),
        amplification=5.0,
    )
    w = np.geomspace(1e-1, 1e3, 60)
    Y = tp.axis_response(w, "z").reshape(12, 60, 2, 2)
    yoo, yee = Y[..., 0, 0, None], Y[..., 1, 1, None]
    det = (Y[..., 0, 0] * Y[..., 1, 1] - Y[..., 0, 1] * Y[..., 1, 0])[..., None]
    boxes = []
    for imp in (UncertainImpedance.human(), UncertainImpedance.stiff_environment()):
        c, a, b = imp.rectangle(w)
        boxes.append(Rectangle(c[:, None], kappa * a[:, None], kappa * b[:, None]))
    shape = np.broadcast_shapes(yoo.shape, np.shape(kappa))
    flat = lambda x: np.broadcast_to(x, shape).ravel()  # noqa: E731
    return (
        flat(yoo),
        flat(yee),
        flat(det),
        Rectangle(*(flat(x) for x in boxes[0])),
        Rectangle(*(flat(x) for x in boxes[1])),
    )


def test_kuka_problems_swept_in_kappa():
    """Every problem of a κ sweep over four decades decides as on the numpy path, and both
    answers occur."""
    problems = _kuka_problems(np.geomspace(1e-2, 1e2, 200))
    fast, ref = zero_possible(*problems), _numpy_path(*problems)
    assert 0.05 < ref.mean() < 0.95
    np.testing.assert_array_equal(fast, ref)


def test_kuka_problems_near_the_flip():
    """Near the κ where the decision flips (bisected on the numpy path to the last bits), the
    decisions are the same from 1e-12 relative on either side: the two paths round
    differently (numpy's vectorized complex products and moduli), so at the flip itself, where
    rounding decides, they may not."""
    lo, hi = np.full((12, 60, 1), 1e-3), np.full((12, 60, 1), 1e3)
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        hit = _numpy_path(*_kuka_problems(mid)).reshape(12, 60, 1)
        hi, lo = np.where(hit, mid, hi), np.where(hit, lo, mid)
    for factor, expected in ((1 - 1e-12, False), (1 + 1e-12, True)):
        problems = _kuka_problems(hi * factor)
        ref = _numpy_path(*problems)
        assert np.all(ref == expected)
        np.testing.assert_array_equal(zero_possible(*problems), ref)


@pytest.mark.parametrize(
    "case", ["zero widths", "no determinant", "zero entries", "not finite", "huge and tiny"]
)
def test_degenerate_problems(case):
    rng = np.random.default_rng(3)
    n = 20000

    def c(scale=1.0):
        return scale * (rng.normal(size=n) + 1j * rng.normal(size=n))

    yoo, yee, det, co, ce = c(), c(), c(0.3), c(2.0), c(2.0)
    ao, ae, bo, be = (10 ** rng.uniform(-2, 0.5, n) for _ in range(4))
    pick = rng.uniform(size=n) < 0.3
    if case == "zero widths":
        ao, be = np.where(pick, 0.0, ao), np.where(rng.uniform(size=n) < 0.3, 0.0, be)
    elif case == "no determinant":
        det = np.where(pick, 0.0, det)
    elif case == "zero entries":
        yoo, yee = np.where(pick, 0.0, yoo), np.where(rng.uniform(size=n) < 0.3, 0.0, yee)
    elif case == "not finite":
        yoo = np.where(pick, np.nan, yoo)
        ae = np.where(rng.uniform(size=n) < 0.1, np.inf, ae)
    else:
        yoo, yee, det = (x * 10 ** rng.uniform(-150, 150, n) for x in (yoo, yee, det))
    ro, re = Rectangle(co, ao, bo), Rectangle(ce, ae, be)
    with np.errstate(all="ignore"):
        ref = _numpy_path(yoo, yee, det, ro, re)
    assert ref.any() and not ref.all()
    np.testing.assert_array_equal(zero_possible(yoo, yee, det, ro, re), ref)


def test_broadcasting_and_shape():
    problems = _kuka_problems(np.geomspace(0.1, 10.0, 5))
    yoo, yee, det = (np.reshape(x, (12, 60, 5)) for x in problems[:3])
    ro, re = (Rectangle(*(np.reshape(x, (12, 60, 5)) for x in r)) for r in problems[3:])
    out = zero_possible(yoo, yee, det, ro, re)
    assert out.shape == (12, 60, 5) and out.dtype == bool
    np.testing.assert_array_equal(out.ravel(), zero_possible(*problems))
