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

    timings = {}
    results = {}
    for extend in (False, True):
        t0 = time.perf_counter()
        twoport = TwoPort.from_robot(robot, q, regulator_o=grid)
        results[extend] = robust_stability_margin(twoport, human, wall, omega=w, extend=extend)
        timings["map", extend] = time.perf_counter() - t0
        t0 = time.perf_counter()
        classes = complementary_stability(
            TwoPort.from_robot(robot, q, regulator_o=grid), human, wall, omega=w, extend=extend
        )
        timings["class", extend] = time.perf_counter() - t0
        timings["agree", extend] = np.mean(classes == results[extend].complementary_stable)
    exact = results[False]

    rng = np.random.default_rng(1)
    stable_points = np.argwhere(exact.nominal_stable)
    picks = stable_points[rng.choice(len(stable_points), N_SAMPLE, replace=False)]
    t0 = time.perf_counter()
    worst = 0.0
    for i, j in picks:
        one = TwoPort.from_robot(robot, q, regulator_o=grid.at((int(i), int(j))))
        mu = robust_stability_margin(one, human, wall, omega=w, method="mu", extend=False)
        exact_grid = robust_stability_margin(one, human, wall, omega=w, refine=False, extend=False)
        ok = mu.lower <= exact_grid.margin * (1 + 1e-5) <= mu.upper * (1 + 1e-5)
        worst = max(worst, 0.0 if ok else 1.0)
    t_mu = (time.perf_counter() - t0) / N_SAMPLE * grid.batch_shape[0] * grid.batch_shape[1]

    for extend, label in (
        (False, "seed grid, 200 frequencies"),
        (True, "extended grid, 450 frequencies"),
    ):
        print(
            f"{label}: exact margin map {timings['map', extend]:.2f} s; classification "
            f"{timings['class', extend]:.2f} s (agrees with the refined map on "
            f"{timings['agree', extend]:.1%}); complementary stable "
            f"{np.mean(results[extend].complementary_stable):.1%}"
        )
    print(
        f"mu sweep with ab13md on the seed grid, extrapolated from {N_SAMPLE} points: {t_mu:.0f} s"
    )
    print(
        f"speed-up against the mu sweep (seed grid): map {t_mu / timings['map', False]:,.0f}x,"
        f" classification {t_mu / timings['class', False]:,.0f}x"
    )
    print(f"exact within the mu bounds at all sampled points: {worst == 0.0}")


if __name__ == "__main__":
    main()
