"""Robust-stability margin map of the KUKA LWR 4+ z axis: exact method against a μ sweep.

One run measures, on the 50 × 50 (β_o/c_v, m_v/c_v) admittance grid with the human and
stiff-environment boxes:
- the exact margin map (all 2,500 two-ports at once) with the certified frequency search
  (the default), with the grid search refined between grid points on the extended grid (the
  default before the certified search, and the baseline of its speed target: "no slower than
  2x"), and with the grid search on the seed's 200 frequencies alone;
- the stable/unstable classification of the grid (margin ≥ 1);
in ROUNDS rounds of alternating order after one untimed warm-up round (medians and ranges
reported, and the certified/refined ratio per round);
- the μ path of :mod:`compliant.robust.mu` (slycot ``ab13md`` upper bound, verified lower
  bound, peak zoom) on the extended grid (450 frequencies in [1e-4, 1e5] rad/s), timed on a
  random sample of nominally stable grid points and extrapolated to the 2,500 points. The
  cost of an ab13md call is heavy-tailed, so the spread is reported: median, mean and max
  per frequency (individually timed calls) and per two-port (the whole search);
and checks that the exact margins lie within the μ bounds at the sampled points.

Run: ``.venv/bin/python bench/bench_margin.py [--samples N] [--maps-only]`` (or ``make bench``);
N ≥ 20; ``--maps-only`` times the exact maps and the classification and skips the μ path.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from compliant.controllers import Admittance
from compliant.robots import KUKA_LWR4_POSES, kuka_lwr4
from compliant.robust import complementary_stability, robust_stability_margin
from compliant.robust.margin import extended_grid
from compliant.robust.mu import mu_lower_bound, mu_peak_search, mu_upper_bound
from compliant.twoport import DEFAULT_OMEGA, TwoPort
from compliant.uncertainty import UncertainImpedance, lft_matrix

N_SAMPLE = 20
#: Rounds of the timed map searches (medians are reported).
ROUNDS = 5
#: The timed searches: the default certified search; the grid search with refinement on the
#: extended grid (the default before the certified search, the baseline of its speed target);
#: the seed's grid search on the 200 frequencies alone.
SEARCHES = {
    "certified": {},
    "refined": {"search": "refined"},
    "grid": {"search": "grid", "extend": False},
}
ORDER = ("certified", "refined", "grid", "class")
#: ab13md calls timed one by one per sampled two-port (at random grid frequencies).
N_CALLS = 20
AXIS = "z"


def _spread(x: np.ndarray, unit: str, scale: float = 1.0) -> str:
    x = np.asarray(x) * scale
    stats = {"median": np.median(x), "mean": np.mean(x), "max": np.max(x)}
    return ", ".join(f"{name} {v:.3g} {unit}" for name, v in stats.items())


def main(n_sample: int = N_SAMPLE, maps_only: bool = False) -> None:
    if n_sample < 20:
        raise SystemExit("sample at least 20 two-ports: the μ cost per call is heavy-tailed")
    robot = kuka_lwr4()
    q = KUKA_LWR4_POSES["fig_2_13"]
    gains = np.logspace(-3, np.log10(0.3), 50)
    taus = np.logspace(np.log10(0.002), np.log10(0.2), 50)
    grid = Admittance(gain=gains[:, None], time_constant=taus[None, :])
    human, wall = UncertainImpedance.human(), UncertainImpedance.stiff_environment()
    w = DEFAULT_OMEGA
    n_map = grid.batch_shape[0] * grid.batch_shape[1]

    def run(name: str) -> tuple[float, object]:
        twoport = TwoPort.from_robot(robot, q, regulator_o=grid)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the grid searches warn that they are grid-limited
            if name == "class":
                out = complementary_stability(twoport, human, wall, omega=w, axis=AXIS)
            else:
                options = SEARCHES[name]
                out = robust_stability_margin(twoport, human, wall, omega=w, axis=AXIS, **options)
        return time.perf_counter() - t0, out

    # One untimed round pays the process's warm-up (first allocations, first calls); the timed
    # rounds alternate their order, so that neither search always runs first.
    for name in ORDER:
        run(name)
    times: dict[str, list[float]] = {name: [] for name in ORDER}
    for r in range(ROUNDS):
        for name in ORDER if r % 2 == 0 else ORDER[::-1]:
            elapsed, out = run(name)
            times[name].append(elapsed)
            if r == 0:
                if name == "certified":
                    exact = out
                elif name == "grid":
                    seed_grid = out
                elif name == "class":
                    classes = out
    timings = {name: float(np.median(t)) for name, t in times.items()}
    ratios = np.array(times["certified"]) / np.array(times["refined"])
    agree = np.mean(classes == exact.complementary_stable)
    optimistic = np.mean(seed_grid.margin > exact.margin * (1 + 1e-6))
    spread = lambda name: f"[{min(times[name]):.2f}-{max(times[name]):.2f}]"  # noqa: E731
    print(
        f"exact margin map (medians of {ROUNDS} rounds, range in brackets): certified "
        f"frequency search {timings['certified']:.2f} s {spread('certified')}; grid search "
        f"with refinement on the extended grid {timings['refined']:.2f} s {spread('refined')}; "
        f"grid search on the seed's {w.size} frequencies {timings['grid']:.2f} s "
        f"{spread('grid')} (margin above the certified one at {optimistic:.1%} of the points)"
    )
    print(
        f"ratio certified/refined grid search per round: "
        f"{', '.join(f'{x:.2f}' for x in ratios)} (median {np.median(ratios):.2f}); "
        f"certified/seed grid {timings['certified'] / timings['grid']:.1f}"
    )
    print(
        f"classification margin >= 1: {timings['class']:.2f} s {spread('class')} (agrees with "
        f"the certified map on {agree:.1%}); complementary stable "
        f"{np.mean(exact.complementary_stable):.1%}"
    )
    if maps_only:
        return

    # μ sample: the whole μ search per two-port, and single ab13md calls timed one by one.
    w_mu = extended_grid(w)
    rng = np.random.default_rng(1)
    stable_points = np.argwhere(exact.nominal_stable)
    picks = stable_points[rng.choice(len(stable_points), n_sample, replace=False)]
    per_twoport, per_call, per_lower, evaluations = [], [], [], []
    inside, compared, converged = 0, 0, 0
    for i, j in picks:
        one = TwoPort.from_robot(robot, q, regulator_o=grid.at((int(i), int(j))))

        def lft(x: np.ndarray, one: TwoPort = one) -> np.ndarray:
            return lft_matrix(one.axis_response(x, AXIS), human, wall, x)

        t0 = time.perf_counter()
        res = mu_peak_search(lft, w_mu)
        per_twoport.append(time.perf_counter() - t0)
        evaluations.append(res.upper_evaluations)
        converged += res.converged
        M = lft(w_mu)
        for k in rng.choice(w_mu.size, N_CALLS, replace=False):
            t0 = time.perf_counter()
            mu_upper_bound(M[k])
            per_call.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        mu_lower_bound(M)
        per_lower.append((time.perf_counter() - t0) / w_mu.size)
        print(
            f"  sample {len(per_twoport)}/{n_sample} (β_o/c_v = {gains[i]:.3g}, m_v/c_v = "
            f"{taus[j]:.3g} s): {per_twoport[-1]:.1f} s, μ bounds on the margin "
            f"[{res.margin_lower:.4f}, {res.margin_upper:.4f}], exact {exact.margin[i, j]:.4f}",
            flush=True,
        )
        if exact.capped_by[i, j] == "":  # μ has no mass cap and no s = 0 crossing
            compared += 1
            lo, hi = exact.lower[i, j], exact.upper[i, j]
            inside += res.margin_lower <= hi * (1 + 1e-9) and res.margin_upper >= lo * (1 - 1e-9)

    print(f"mu path on {w_mu.size} frequencies + peak zoom, {n_sample} sampled two-ports:")
    print(f"  ab13md per frequency ({len(per_call)} calls timed): {_spread(per_call, 'ms', 1e3)}")
    print(f"  verified lower bound per frequency: {_spread(per_lower, 'ms', 1e3)}")
    print(
        f"  per two-port: {_spread(per_twoport, 's')}; ab13md calls per two-port "
        f"median {np.median(evaluations):.0f}; converged {converged}/{n_sample}"
    )
    t_mean, t_median = np.mean(per_twoport) * n_map, np.median(per_twoport) * n_map
    print(
        f"  extrapolated to the {n_map} two-ports: {t_mean:.0f} s from the mean "
        f"({t_mean / 3600:.1f} h), {t_median:.0f} s from the median"
    )
    print(
        f"speed-up of the certified exact map against the mu sweep: "
        f"{t_mean / timings['certified']:,.0f}x (mean), {t_median / timings['certified']:,.0f}x "
        "(median)"
    )
    print(
        f"exact margin within the mu bounds at {inside}/{compared} sampled points "
        f"({n_sample - compared} capped by the mass or s = 0, not compared)"
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=N_SAMPLE, help="two-ports sampled (>= 20)")
    parser.add_argument("--maps-only", action="store_true", help="time the exact maps, skip mu")
    args = parser.parse_args()
    main(args.samples, args.maps_only)
