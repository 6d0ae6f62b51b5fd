"""Robust-stability margin map of the KUKA LWR 4+ z axis: exact method against an ab13md sweep.

One run measures, on the same 50 × 50 (β_o/c_v, m_v/c_v) admittance grid × 200 frequencies:
- the exact margin map (all 2,500 two-ports at once),
- the stable/unstable classification of the grid (margin ≥ 1),
- the μ sweep (slycot ``ab13md`` per frequency and grid point), timed on a sample of grid
  points and extrapolated to the grid,
and checks that the exact margins lie within the μ bounds at the sampled points.

Run: ``.venv/bin/python bench/bench_margin.py`` (or ``make bench``).
"""

from __future__ import annotations

import time

import numpy as np

from compliant.controllers import Admittance
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import complementary_stability, robust_stability_margin
from compliant.twoport import DEFAULT_OMEGA, TwoPort
from compliant.uncertainty import UncertainImpedance

N_SAMPLE = 2


def main() -> None:
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    gains = np.logspace(-3, np.log10(0.3), 50)
    taus = np.logspace(np.log10(0.002), np.log10(0.2), 50)
    grid = Admittance(gain=gains[:, None], time_constant=taus[None, :])
    human, wall = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    w = DEFAULT_OMEGA

    t0 = time.perf_counter()
    twoport = TwoPort.from_robot(robot, q, regulator_o=grid)
    exact = robust_stability_margin(twoport, human, wall, omega=w)
    t_exact = time.perf_counter() - t0

    t0 = time.perf_counter()
    classes = complementary_stability(
        TwoPort.from_robot(robot, q, regulator_o=grid), human, wall, omega=w
    )
    t_class = time.perf_counter() - t0
    agree = np.mean(classes == exact.complementary_stable)

    rng = np.random.default_rng(1)
    stable_points = np.argwhere(exact.nominal_stable)
    picks = stable_points[rng.choice(len(stable_points), N_SAMPLE, replace=False)]
    t0 = time.perf_counter()
    worst = 0.0
    for i, j in picks:
        one = TwoPort.from_robot(robot, q, regulator_o=grid.at((int(i), int(j))))
        mu = robust_stability_margin(one, human, wall, omega=w, method="mu")
        exact_grid = robust_stability_margin(one, human, wall, omega=w, refine=False)
        ok = mu.lower <= exact_grid.margin * (1 + 1e-5) <= mu.upper * (1 + 1e-5)
        worst = max(worst, 0.0 if ok else 1.0)
    t_mu = (time.perf_counter() - t0) / N_SAMPLE * grid.batch_shape[0] * grid.batch_shape[1]

    print(f"exact margin map, 2,500 points x 200 frequencies (with refinement): {t_exact:7.2f} s")
    print(
        f"classification margin >= 1 (complementary_stability):         {t_class:7.2f} s "
        f"(agrees with the refined map on {agree:.1%} of the grid)"
    )
    print(f"mu sweep with ab13md, extrapolated from {N_SAMPLE} points:           {t_mu:9.0f} s")
    print(
        f"speed-up of the exact map against the mu sweep: {t_mu / t_exact:,.0f}x; "
        f"classification: {t_mu / t_class:,.0f}x"
    )
    print(
        f"complementary stable: {np.mean(exact.complementary_stable):.1%} of the grid; "
        f"exact within the mu bounds at all sampled points: {worst == 0.0}"
    )


if __name__ == "__main__":
    main()
