"""Per-axis two-port of the KUKA LWR 4+ for a 2,500-point regulator grid (issue: speed by design).

Measures, in one run:
- the precomputation per configuration (linearization + regulator-independent basis),
- the evaluation of Y for 50 × 50 admittance parameter sets × 200 frequencies × 3 axes,
- the baseline: building a python-control model per parameter set (the robot's state space
  with that regulator) and evaluating its frequency response on the same grid, timed on a
  sample of parameter sets and extrapolated to the full grid.

Run: ``.venv/bin/python bench/bench_twoport.py`` (or ``make bench``).
"""

from __future__ import annotations

import time

import numpy as np

from compliant.controllers import Admittance
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.twoport import DEFAULT_OMEGA, TwoPort

AXES = ("x", "y", "z")
N_SAMPLE = 10


def main() -> None:
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    gain = np.linspace(0.002, 0.05, 50)
    time_constant = np.linspace(0.002, 0.1, 50)
    grid = Admittance(gain=gain[:, None], time_constant=time_constant[None, :])
    w = DEFAULT_OMEGA

    t0 = time.perf_counter()
    twoport = TwoPort.from_robot(robot, q, regulator_o=grid)
    basis = twoport.basis(w)
    t_pre = time.perf_counter() - t0

    t0 = time.perf_counter()
    g_o = grid.frequency_response(w)
    g_e = grid.scaled(0.2).frequency_response(w)
    Y = [basis.axis_response(g_o, g_e, axis) for axis in AXES]
    t_eval = time.perf_counter() - t0
    assert Y[0].shape == (50, 50, 200, 2, 2)

    rng = np.random.default_rng(0)
    picks = rng.choice(2500, size=N_SAMPLE, replace=False)
    t0 = time.perf_counter()
    worst = 0.0
    for p in picks:
        i, j = divmod(int(p), 50)
        one = TwoPort.from_robot(robot, q, regulator_o=grid.at((i, j)))
        for a, axis in enumerate(AXES):
            fr = one.axis_state_space(axis).frequency_response(w).complex
            ref = Y[a][i, j]
            worst = max(
                worst, float(np.abs(np.moveaxis(fr, -1, 0) - ref).max() / np.abs(ref).max())
            )
    t_base = (time.perf_counter() - t0) / N_SAMPLE * 2500

    print(f"precomputation per configuration: {t_pre * 1e3:8.1f} ms")
    print(f"2,500 sets x 200 freq x 3 axes:   {t_eval * 1e3:8.1f} ms")
    print(f"python-control per set (extrapolated from {N_SAMPLE} sets): {t_base:8.1f} s")
    print(
        f"speed-up of the evaluation: {t_base / t_eval:,.0f}x "
        f"(including precomputation: {t_base / (t_eval + t_pre):,.0f}x)"
    )
    print(f"largest relative difference to python-control on the sample: {worst:.1e}")


if __name__ == "__main__":
    main()
