"""Running a study: on all cores of this machine, or on a Dask distributed cluster.

:func:`run_study` plans the units of each refinement level, evaluates those the results store
does not hold yet on an executor, writes each finished unit to the store at once, and finally
assembles the results. The executors differ only in where :func:`~compliant.study.evaluate_unit`
runs; every unit is a deterministic function of the specification and its configuration, so
every executor gives identical results (units and assembly run with one BLAS thread), and a run
that was killed and started again ends with the same results as one that was not. The worker
processes of :class:`LocalExecutor` end as soon as the process that started them is gone, so a
run killed with SIGKILL leaves nothing behind that holds its store.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from itertools import count
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol, TextIO

import numpy as np
from numpy.typing import NDArray

from compliant._threads import single_threaded
from compliant.errors import CorruptUnitError, ParameterError
from compliant.study.evaluate import MARGIN_FIELDS, SCREEN_FIELDS, evaluate_unit
from compliant.study.progress import Progress, format_duration
from compliant.study.pruning import Orders, next_requests
from compliant.study.results import StudyResults, assemble
from compliant.study.scoring import Block
from compliant.study.spec import StudySpec
from compliant.study.store import ResultsStore
from compliant.study.units import Grids, Unit, chunk_grid, level_zero_grids, refined_grid

#: Parameter sets per costs unit of a pruned evaluation (costs are cheap: fewer, larger units).
COST_UNIT_SETS = 2500

BlockKey = tuple[int, str, int, str]

__all__ = ["DaskExecutor", "Executor", "LocalExecutor", "StudyRun", "run_study"]


class Executor(Protocol):
    """Where units run: a context manager that maps a function over argument tuples."""

    def __enter__(self) -> Executor: ...

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None: ...

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]
    ) -> Iterator[tuple[int, Any]]:
        """Yield (index into ``tasks``, ``fn(*tasks[index])``) as each finishes."""
        ...

    def describe(self) -> str:
        """Words for the report, e.g. "this machine, 2 processes"."""
        ...


def _workers(workers: object) -> int:
    """``workers`` as an int ≥ 1, ``os.cpu_count()`` for None."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    return workers


#: How often (s) a worker process checks that the process that started it is alive.
PARENT_POLL_SECONDS = 0.1


def _exit_with_parent() -> None:
    """In a worker process: end the process at once when its parent is gone.

    A process whose parent dies is given another parent (``init`` or a subreaper), so a change
    of ``os.getppid()`` means the run that started the worker was killed; nothing of the
    worker's is needed then (the run writes every unit itself).
    """
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="compliant-exit-with-parent", daemon=True).start()


class LocalExecutor:
    """All cores of this machine, one process each, with no set-up.

    The worker processes end within :data:`PARENT_POLL_SECONDS` of the death of the process
    that started them, however it died (a SIGKILL included).

    Parameters
    ----------
    workers : int, optional
        Number of processes, ≥ 1; ``os.cpu_count()`` by default. With 1 the units run in the
        calling process.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = _workers(workers)
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> LocalExecutor:
        if self.workers > 1:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, initializer=_exit_with_parent
            )
        return self

    def __exit__(self, kind: object, value: object, traceback: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]
    ) -> Iterator[tuple[int, Any]]:
        """Yield (index, result) as each task finishes.

        Parameters
        ----------
        fn : callable
            A module-level function (it is sent to the worker processes).
        tasks : sequence of tuple
            Its argument tuples.
        """
        if self._pool is None:
            for i, args in enumerate(tasks):
                yield i, fn(*args)
            return
        futures = {self._pool.submit(fn, *args): i for i, args in enumerate(tasks)}
        for future in as_completed(futures):
            yield futures[future], future.result()

    def describe(self) -> str:
        """Words for the report."""
        if self.workers == 1:
            return "this machine, in the calling process"
        return f"this machine, {self.workers} processes"


class DaskExecutor:
    """A Dask distributed cluster: a running scheduler, or a local cluster started for the run.

    Parameters
    ----------
    address : str, optional
        Address of a running scheduler (``tcp://host:8786``); its workers need ``compliant``
        installed.
    workers : int, optional
        Without ``address``: the number of worker processes of a
        :class:`distributed.LocalCluster` (one thread each); ``os.cpu_count()`` by default.
    """

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        if address is not None and workers is not None:
            raise ParameterError("give a scheduler address or a number of workers, not both")
        if address is not None and not (isinstance(address, str) and address):
            raise ParameterError(f"address must be a scheduler address string, got {address!r}")
        self.address = address
        self.workers = _workers(workers)
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> DaskExecutor:
        from distributed import Client, LocalCluster

        if self.address is not None:
            try:
                self._client = Client(self.address)
            except OSError as err:
                raise ConnectionError(
                    f"cannot reach the Dask scheduler at {self.address!r}: {err}"
                ) from None
        else:
            self._cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            self._client = Client(self._cluster)
        return self

    def __exit__(self, kind: object, value: object, traceback: object) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]]
    ) -> Iterator[tuple[int, Any]]:
        """Yield (index, result) as each task finishes on the cluster.

        Parameters
        ----------
        fn : callable
            A module-level function importable on the workers.
        tasks : sequence of tuple
            Its argument tuples.
        """
        from distributed import as_completed as dask_completed

        futures = {self._client.submit(fn, *args, pure=False): i for i, args in enumerate(tasks)}
        for future in dask_completed(list(futures)):
            yield futures[future], future.result()

    def describe(self) -> str:
        """Words for the report."""
        if self.address is not None:
            return f"Dask scheduler {self.address}"
        return f"Dask LocalCluster, {self.workers} workers"


def timed_evaluate(spec: StudySpec, q: NDArray, unit: Unit) -> tuple[dict[str, NDArray], float]:
    """:func:`~compliant.study.evaluate_unit` and its duration (s) where it ran; an error is
    annotated with the unit's key."""
    t0 = time.perf_counter()
    try:
        out = evaluate_unit(spec, q, unit)
    except Exception as err:
        err.add_note(f"in study unit {unit.key}")
        raise
    return out, time.perf_counter() - t0


@dataclass(frozen=True, kw_only=True)
class StudyRun:
    """What a run did.

    Attributes
    ----------
    results : StudyResults
        The assembled results.
    store : Path
        The results directory.
    executor : str
        Where the units ran.
    units : int
        Units of the study (all levels).
    reused : int
        Units found finished in the store.
    computed : int
        Units evaluated in this run.
    stage_seconds : dict of str to float
        Wall time of each stage of this run (s): ``configurations``, ``level 0``, …,
        ``assembly``.
    unit_seconds : ndarray
        Time each unit took where it ran (s), for every unit of the study (also the reused
        ones, as recorded when they were computed), in planning order.
    unit_sizes : ndarray
        Parameter sets of each unit, in the same order.
    unit_keys : ndarray of str
        The units' keys (:attr:`Unit.key`), in the same order.
    """

    results: StudyResults
    store: Path
    executor: str
    units: int
    reused: int
    computed: int
    stage_seconds: dict[str, float]
    unit_seconds: NDArray
    unit_sizes: NDArray
    unit_keys: NDArray


#: Time per parameter set of each kind of unit, relative to a screening (orders of magnitude of
#: ``bench/bench_study.py``'s stages): the order in which a round's units are started.
RELATIVE_COST = {"costs": 0.1, "screen": 1.0, "full": 5.0, "margin": 100.0}


def _not_evaluated(n: int) -> dict[str, NDArray]:
    """The margin fields of sets whose margins are not (yet) computed."""
    out: dict[str, NDArray] = {}
    for name in MARGIN_FIELDS:
        if name in ("evaluated", "nominal_stable", "certified", "band_closed"):
            out[name] = np.zeros(n, dtype=bool)
        elif name == "capped_by":
            out[name] = np.full(n, -1, dtype=np.int8)
        else:
            out[name] = np.full(n, np.nan)
    return out


def _gather(
    units: list[Unit], stored: dict[str, dict[str, NDArray]]
) -> tuple[dict[str, NDArray], dict[str, NDArray], list[float]]:
    """Concatenate the results (and parameters) of a grid's units in chunk order; costs
    units leave the margin fields "not evaluated"."""
    parts = [dict(stored[u.key]) for u in units]
    seconds = [float(p.pop("seconds")) for p in parts]
    block = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    params = {k: np.concatenate([u.parameters[k] for u in units]) for k in units[0].parameters}
    if "evaluated" not in block:
        block.update(_not_evaluated(next(iter(params.values())).size))
    block["screened"] = block["evaluated"].copy()
    return params, block, seconds


def _evaluate_units(
    units: list[Unit],
    spec: StudySpec,
    configurations: list[tuple[str, NDArray]],
    store: ResultsStore,
    executor: Executor,
    report: Progress,
    label: str,
) -> tuple[dict[str, dict[str, NDArray]], int]:
    """Results of ``units``: those the store holds intact, the others evaluated on
    ``executor`` and each written to the store as it finishes; and how many were reused."""
    stored = _reusable(store, units, report)
    # Longest first, so that a round does not end with one core busy and the others idle.
    todo = sorted(
        (u for u in units if u.key not in stored),
        key=lambda u: -u.size * RELATIVE_COST[u.kind],
    )
    report.start(label, len(units), len(units) - len(todo))
    tasks = [(spec, configurations[u.configuration][1], u) for u in todo]
    for i, (result, elapsed) in executor.map_unordered(timed_evaluate, tasks):
        stored[todo[i].key] = {**result, "seconds": np.array(elapsed)}
        store.save(todo[i], stored[todo[i].key])
        report.advance()
    report.finish()
    return stored, len(units) - len(todo)


def _margin_units(
    spec: StudySpec,
    level: int,
    n_configurations: int,
    blocks: dict[BlockKey, tuple[dict[str, NDArray], Block]],
    counters: dict[BlockKey, int],
    orders: dict[tuple[int, str], Orders],
    finished: set[tuple[int, str]],
) -> list[Unit]:
    """The screening and margin units a pruned evaluation asks for next, over levels
    0 … ``level`` (:func:`~compliant.study.pruning.next_requests` at every configuration and
    axis).

    A configuration and axis that asks for nothing is added to ``finished`` and not asked
    again at this level: no unit of a later round changes its blocks, and its requests are a
    function of them only.
    """
    units = []
    for c in range(n_configurations):
        for a in spec.axes:
            if (c, a) in finished:
                continue
            keys = {
                s.name: [(k, s.name, c, a) for k in range(level + 1) if (k, s.name, c, a) in blocks]
                for s in spec.structures
            }
            groups = {s: [blocks[k][1] for k in ks] for s, ks in keys.items()}
            requests = next_requests(
                groups,
                spec.cost.weights,
                spec.cost.normalization,
                spec.margin.search,
                orders.setdefault((c, a), Orders()),
            )
            if not requests:
                finished.add((c, a))
            for kind, asked in (("screen", requests.screen), ("margin", requests.certify)):
                for (s, b), positions in sorted(asked.items()):
                    key = keys[s][b]
                    params = blocks[key][0]
                    chunk = counters.get(key, 0)
                    counters[key] = chunk + 1
                    units.append(
                        Unit(
                            level=key[0],
                            structure=s,
                            configuration=c,
                            axis=a,
                            chunk=chunk,
                            start=0,
                            parameters={k: v[positions] for k, v in params.items()},
                            kind=kind,  # type: ignore[arg-type]
                            indices=positions,
                        )
                    )
    return units


def _reusable(
    store: ResultsStore, units: list[Unit], report: Progress
) -> dict[str, dict[str, NDArray]]:
    """The stored results of the units the store holds intact; a unit whose file is damaged
    or altered is reported in one line, moved aside and left to be computed again."""
    finished = store.finished()
    stored: dict[str, dict[str, NDArray]] = {}
    for u in units:
        if u.key not in finished:
            continue
        try:
            stored[u.key] = store.load(u)
        except CorruptUnitError as err:
            aside = store.discard(u)
            report.message(f"{err}; moved to {aside.name}, computing it again")
    return stored


def run_study(
    spec: StudySpec,
    out: str | Path,
    *,
    executor: Executor | None = None,
    progress: TextIO | None = sys.stderr,
) -> StudyRun:
    """Run a study, resuming from what ``out`` already holds, and write its results there.

    Level by level (app. 2.9.2): the units of the level are planned (level 0 from the grids;
    level k from the stored results of the levels before), those not yet in the store are
    evaluated on ``executor`` and each is written to the store as soon as it finishes. With
    ``[margin] evaluation = "pruned"`` a level's units compute the costs (the maps' blocks
    everything), and rounds of margin units then decide the sets the optimum depends on
    (:func:`~compliant.study.pruning.next_requests`), each round planned from the stored
    results, so a resumed run plans the same units. A
    stored unit whose file is damaged or does not match its checksum is reported on
    ``progress`` in one line (its key, what is wrong), moved aside and computed again. Then
    the results are assembled and written to ``out/results`` (:meth:`StudyResults.save`).

    Parameters
    ----------
    spec : StudySpec
        The study.
    out : str or Path
        The results directory (:class:`~compliant.study.ResultsStore`).
    executor : Executor, optional
        :class:`LocalExecutor` (all cores of this machine) by default, or
        :class:`DaskExecutor`.
    progress : text stream, optional
        Where progress is written (units done, rate, ETA, units reused); None for silence.

    Returns
    -------
    StudyRun

    Raises
    ------
    StudyStoreError
        If ``out`` holds another study's results or another run is using it.
    """
    executor = executor or LocalExecutor()
    report = Progress(progress)
    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    levels: list[Grids] = []
    blocks: dict[tuple[int, str, int, str], tuple[dict[str, NDArray], Block]] = {}
    seconds: list[float] = []
    sizes: list[int] = []
    keys: list[str] = []
    n_units = n_reused = 0
    with ResultsStore.lock(out):
        store = ResultsStore.create(
            out, spec, lambda: spec.configurations.resolve(spec.robot.build())
        )
        configurations = store.configurations
        stages["configurations"] = time.perf_counter() - t0
        with executor:
            report.message(
                f"running {spec.name!r} on {executor.describe()}, results in {store.root}"
            )
            pruned = spec.margin.evaluation == "pruned"
            counters: dict[BlockKey, int] = {}
            orders: dict[tuple[int, str], Orders] = {}
            for level in range(spec.refinement.levels + 1):
                t_level = time.perf_counter()
                grids = _plan(spec, level, len(configurations), blocks)
                levels.append(grids)
                planned = {
                    key: chunk_grid(
                        spec,
                        spec.structure(key[0]),
                        values,
                        level=level,
                        configuration=key[1],
                        axis=key[2],
                        **(
                            {}
                            if not pruned or (level == 0 and key in spec.mapped)
                            else {"kind": "costs", "chunk_size": COST_UNIT_SETS}
                        ),
                    )
                    for key, values in grids.items()
                }
                units = [u for us in planned.values() for u in us]
                stored, reused = _evaluate_units(
                    units, spec, configurations, store, executor, report, f"level {level}"
                )
                n_units += len(units)
                n_reused += reused
                for (s, c, a), us in planned.items():
                    params, block, unit_seconds = _gather(us, stored)
                    blocks[(level, s, c, a)] = (params, block)
                    seconds += unit_seconds
                    sizes += [u.size for u in us]
                    keys += [u.key for u in us]
                stages[f"level {level}"] = time.perf_counter() - t_level
                if not pruned:
                    continue
                t_margins = time.perf_counter()
                finished: set[tuple[int, str]] = set()
                for round_ in count(1):
                    units = _margin_units(
                        spec, level, len(configurations), blocks, counters, orders, finished
                    )
                    if not units:
                        break
                    stored, reused = _evaluate_units(
                        units,
                        spec,
                        configurations,
                        store,
                        executor,
                        report,
                        f"level {level} margins, round {round_}",
                    )
                    n_units += len(units)
                    n_reused += reused
                    for u in units:
                        block = blocks[(u.level, u.structure, u.configuration, u.axis)][1]
                        result = stored[u.key]
                        for name in SCREEN_FIELDS if u.kind == "screen" else MARGIN_FIELDS:
                            block[name][u.positions] = result[name]
                        seconds.append(float(result["seconds"]))
                        sizes.append(u.size)
                        keys.append(u.key)
                stages[f"level {level} margins"] = time.perf_counter() - t_margins
        t_assembly = time.perf_counter()
        with single_threaded():
            results = assemble(spec, configurations, levels, blocks)
        results.save(store.root / "results")
        stages["assembly"] = time.perf_counter() - t_assembly
    report.message(
        f"done: {n_units} units, {n_reused} reused, {n_units - n_reused} computed in "
        f"{format_duration(time.perf_counter() - t0)}; results in {store.root / 'results'}"
    )
    return StudyRun(
        results=results,
        store=store.root,
        executor=executor.describe(),
        units=n_units,
        reused=n_reused,
        computed=n_units - n_reused,
        stage_seconds=stages,
        unit_seconds=np.array(seconds),
        unit_sizes=np.array(sizes),
        unit_keys=np.array(keys),
    )


def _plan(
    spec: StudySpec,
    level: int,
    n_configurations: int,
    blocks: dict[tuple[int, str, int, str], tuple[dict[str, NDArray], Block]],
) -> Grids:
    """The grids of a level: the structures' own (level 0) or refined from the levels before."""
    if level == 0:
        return level_zero_grids(spec, n_configurations)
    grids: Grids = {}
    for c in range(n_configurations):
        for a in spec.axes:
            groups = {
                s.name: [
                    blocks[(k, s.name, c, a)] for k in range(level) if (k, s.name, c, a) in blocks
                ]
                for s in spec.structures
            }
            for s, values in refined_grid(spec, level, groups).items():
                grids[(s, c, a)] = values
    return grids
