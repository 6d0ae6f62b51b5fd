"""Benchmark of optimization studies (run on demand, not a test).

    python bench/bench_study.py [--units N] [--sample N] [--skip-full]

1. ``studies/demo.toml`` end to end on the default executor (all cores): time per stage.
2. The same study on a Dask LocalCluster of 2 workers: time per stage and whether the results
   are identical to the default run.
3. For each structure of ``studies/full.toml``: ``--units`` sampled units (250 parameter sets
   each, spread over the configurations, axes and the grid) evaluated in full (every set's
   certified margin and costs, as the exhaustive evaluation does) in one vectorized call each,
   against the same work done point by point on ``--sample`` sets of the first of them; and
   the time per parameter set of each stage on the same sets: nominal stability by the
   closed-loop eigenvalues and by the certified count (``compliant.robust.winding``), costs, the
   screening (count and the grid's destabilizing pairs), the certified margin.
4. The exhaustive full study extrapolated from the sampled units (the baseline), and
   ``studies/full.toml`` run as shipped (pruned evaluation, default executor): wall time per
   stage, units and parameter sets per kind, and the ratio to the baseline.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from compliant.errors import GridLimitedWarning, NoSetPointError, UnstableNominalLoopError
from compliant.robust import destabilizing_grid_frequency, robust_stability_margin
from compliant.robust.nominal import nominal_loop
from compliant.robust.problem import analysis_grid, expansion_of, extended_grid, problem_of
from compliant.robust.winding import nominal_stable
from compliant.study import (
    DaskExecutor,
    LocalExecutor,
    StudySpec,
    chunk_grid,
    evaluate_unit,
    level_zero_grids,
    run_study,
)
from compliant.study.evaluate import WITNESS_LEVEL, robot_at
from compliant.twoport import (
    TwoPort,
    amplification_cost,
    itae,
    performance_costs,
    transparency_cost,
)

ROOT = Path(__file__).resolve().parents[1]


def _identical(a, b) -> bool:
    for name in a.datasets:
        for da, db in zip(a.datasets[name], b.datasets[name], strict=True):
            try:
                xr.testing.assert_identical(da, db)
            except AssertionError:
                return False
    return a.optimum.equals(b.optimum)


def _stages(run) -> str:
    return ", ".join(f"{k} {v:.1f} s" for k, v in run.stage_seconds.items())


def _margin(spec, tp, axis) -> None:
    """The study's certified margin of the two-ports of ``tp`` (nominally unstable: none)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GridLimitedWarning)
        try:
            robust_stability_margin(
                tp, spec.operator, spec.environment, omega=spec.margin_omega, axis=axis
            )
        except UnstableNominalLoopError:
            pass


def _point_by_point(spec, robot, q, unit, index) -> float:
    """Seconds for the unit's sets at ``index``, one call of each kind per set."""
    structure = spec.structure(unit.structure)
    t0 = time.perf_counter()
    for i in index:
        reg = structure.regulator({k: v[i] for k, v in unit.parameters.items()})
        tp = TwoPort.from_robot(robot, q, regulator_o=reg, amplification=spec.amplification)
        _margin(spec, tp, unit.axis)
        Y = tp.axis_response(spec.cost_omega, unit.axis)
        amplification_cost(Y, spec.amplification)
        transparency_cost(Y)
        try:
            t, y, sp = tp.step_response_eo(unit.axis, tau=spec.cost.itae_horizon)
            itae(t, y, sp)
        except NoSetPointError:
            pass
    return time.perf_counter() - t0


def _stage_seconds(spec, q, unit) -> dict[str, float]:
    """Seconds per parameter set of each stage on the sets of ``unit``, each stage alone
    (the second of two calls: the first compiles and fills caches). The two nominal-stability
    stages each build their two-port afresh (the linearization's bases are shared, as in a
    study), so that neither finds the other's regulator responses."""
    structure = spec.structure(unit.structure)
    lin = robot_at(spec.robot, q).linearize(q)
    regulator = structure.regulator(unit.parameters)

    def fresh() -> TwoPort:
        return TwoPort(
            linearization=lin,
            regulator_o=regulator,
            regulator_e=regulator.scaled(1.0 / spec.amplification),
        )

    tp = fresh()
    grid = extended_grid(analysis_grid(spec.margin_omega))

    def eigenvalues() -> None:
        prob = problem_of(fresh(), grid, unit.axis)
        nominal_loop(prob.realization, spec.operator, spec.environment, expansion_of(prob))

    def counted() -> None:
        prob = problem_of(fresh(), grid, unit.axis)
        nominal_stable(prob, spec.operator, spec.environment, grid[-1])

    def costs() -> None:
        performance_costs(
            tp,
            unit.axis,
            spec.amplification,
            spec.cost_omega,
            tau=spec.cost.itae_horizon,
            n_samples=spec.cost.itae_samples,
            reference=spec.cost.itae_reference,
        )

    def screening() -> None:
        destabilizing_grid_frequency(
            tp, spec.operator, spec.environment, spec.margin_omega, axis=unit.axis,
            level=WITNESS_LEVEL,
        )  # fmt: skip

    def margin() -> None:
        _margin(spec, tp, unit.axis)

    out = {}
    for name, stage in (
        ("nominal stability, closed-loop eigenvalues", eigenvalues),
        ("nominal stability, certified count", counted),
        ("costs", costs),
        ("screening (certified count + grid witness)", screening),
        ("certified margin (nominal included)", margin),
    ):
        stage()
        t0 = time.perf_counter()
        stage()
        out[name] = (time.perf_counter() - t0) / unit.size
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="do not run studies/full.toml")
    parser.add_argument("--units", type=int, default=3, help="units sampled per structure")
    parser.add_argument("--sample", type=int, default=10, help="sets done point by point")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    print(f"# Study benchmark ({cores} cores)\n")

    demo = StudySpec.from_toml(ROOT / "studies" / "demo.toml")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        local = run_study(demo, Path(tmp) / "local", executor=LocalExecutor(), progress=None)
        t_local = time.perf_counter() - t0
        t0 = time.perf_counter()
        dask = run_study(demo, Path(tmp) / "dask", executor=DaskExecutor(workers=2), progress=None)
        t_dask = time.perf_counter() - t0
    per_set = local.unit_seconds.sum() / local.unit_sizes.sum()
    print("## demo.toml end to end\n")
    print(f"- {local.units} units, {local.unit_sizes.sum()} parameter sets")
    print(f"- default ({local.executor}): {t_local:.1f} s; {_stages(local)}")
    print(f"- {dask.executor}: {t_dask:.1f} s (cluster start and stop included); {_stages(dask)}")
    print(f"- identical results: {'yes' if _identical(local.results, dask.results) else 'NO'}")
    print(f"- unit time where it ran: {per_set * 1e3:.1f} ms per parameter set\n")

    full = StudySpec.from_toml(ROOT / "studies" / "full.toml")
    robot = full.robot.build()
    t0 = time.perf_counter()
    configurations = full.configurations.resolve(robot)
    t_conf = time.perf_counter() - t0
    grids = level_zero_grids(full, len(configurations))
    units = {
        s.name: [
            u
            for key, values in grids.items()
            if key[0] == s.name
            for u in chunk_grid(full, s, values, level=0, configuration=key[1], axis=key[2])
        ]
        for s in full.structures
    }
    rng = np.random.default_rng(0)
    print("## full.toml: one unit against point by point\n")
    print(f"configurations resolved in {t_conf:.2f} s\n")
    print(
        "| structure | units | sets | batched, s per unit | ms/set | point by point, ms/set "
        "| ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    seconds_per_set = {}
    for name, us in units.items():
        picks = [
            us[int(k)] for k in rng.choice(len(us), size=min(args.units, len(us)), replace=False)
        ]
        times = []
        for unit in picks:
            t0 = time.perf_counter()
            evaluate_unit(full, configurations[unit.configuration][1], unit)
            times.append(time.perf_counter() - t0)
        unit = picks[0]
        index = rng.choice(unit.size, size=min(args.sample, unit.size), replace=False)
        q = configurations[unit.configuration][1]
        single = _point_by_point(full, robot, q, unit, index) / index.size
        seconds_per_set[name] = sum(times) / sum(u.size for u in picks)
        first = times[0] / unit.size
        print(
            f"| {name} | {', '.join(u.key for u in picks)} | {sum(u.size for u in picks)} | "
            f"{', '.join(f'{t:.1f}' for t in times)} | {seconds_per_set[name] * 1e3:.1f} | "
            f"{single * 1e3:.1f} | {single / first:.1f} (against {unit.key}) |"
        )
    print("\n## full.toml: time per parameter set of each stage (sampled units, µs)\n")
    stages = {name: [] for name in units}
    for name, us in units.items():
        for unit in us[:: max(1, len(us) // args.units)][: args.units]:
            stages[name].append(_stage_seconds(full, configurations[unit.configuration][1], unit))
    names = list(stages[next(iter(stages))][0])
    print("| structure | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for name, rows in stages.items():
        mean = {k: np.mean([r[k] for r in rows]) * 1e6 for k in names}
        print(f"| {name} | " + " | ".join(f"{mean[k]:.0f}" for k in names) + " |")
    n_sets = {name: sum(u.size for u in us) for name, us in units.items()}
    cpu = sum(seconds_per_set[k] * n_sets[k] for k in n_sets)
    levels = full.refinement.levels + 1
    baseline = levels * cpu / cores
    print("\n## full.toml exhaustive (every set's margin), extrapolated from the sampled units\n")
    print(
        f"- level 0: {sum(len(u) for u in units.values())} units, {sum(n_sets.values())} "
        f"parameter sets ({', '.join(f'{k} {v}' for k, v in n_sets.items())})"
    )
    print(
        f"- level 0: about {cpu:.0f} s of CPU, {cpu / cores:.0f} s of wall time on {cores} "
        f"cores; all {levels} levels (refinement levels of the same size): about "
        f"{baseline:.0f} s of wall time"
    )
    if args.skip_full:
        return
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = run_study(full, Path(tmp) / "full", progress=None)
        wall = time.perf_counter() - t0
    print(f"\n## full.toml as shipped (pruned evaluation, {run.executor})\n")
    print(f"- full study: {wall:.1f} s wall ({wall / baseline:.3f} of the exhaustive estimate)")
    print(f"- stages: {_stages(run)}")
    kinds = {
        "k": "full (the maps)",
        "c": "costs",
        "s": "screening (nominal stability, grid pairs)",
        "m": "certified margins (open sets)",
    }
    print("\n| units | count | parameter sets | CPU s | µs per set |\n|---|---|---|---|---|")
    for tag, label in kinds.items():
        keys = [k for k in run.unit_keys if k.rsplit("-", 1)[1].startswith(tag)]
        mask = np.isin(run.unit_keys, keys)
        n, cpu_s = int(run.unit_sizes[mask].sum()), float(run.unit_seconds[mask].sum())
        print(f"| {label} | {mask.sum()} | {n} | {cpu_s:.1f} | {cpu_s / max(n, 1) * 1e6:.0f} |")
    optimum = run.results.optimum
    print(
        f"\n- margins decided: {int(optimum.n_evaluated.sum())} of "
        f"{int(optimum.n_sets.sum())} parameter sets"
    )


if __name__ == "__main__":
    main()
