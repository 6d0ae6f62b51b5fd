"""A study you can trust: the same bits on every executor and BLAS thread setting, a real CLI
process killed with SIGKILL and resumed at once, and unit files damaged in five ways.

Every comparison is against ``reference``, an uninterrupted run of the tiny study
(``tests/tiny_study.py``) in this process on the default executor, with the environment's
thread settings as they are.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from compliant.errors import CorruptUnitError
from compliant.study import (
    DaskExecutor,
    LocalExecutor,
    ResultsStore,
    StudyResults,
    StudySpec,
    run_study,
)
from compliant.study.store import _with_file_checksum, unit_checksum
from compliant.study.units import chunk_grid
from tests.tiny_study import PLANNED_UNITS, assert_same_results

#: Environment of the command-line runs: this one without any thread variable.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
BASE_ENV = {k: v for k, v in os.environ.items() if k not in _THREAD_VARIABLES}
BASE_ENV["MPLBACKEND"] = "Agg"


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "compliant.cli", *args]


# -- same bits on every executor and thread setting -------------------------------------------


def test_a_unit_runs_with_one_blas_thread_whatever_the_environment():
    """The limit is effective: BLAS has two threads outside a unit and one inside."""
    script = (
        "import json, numpy\n"
        "from compliant._threads import numerical_threads, single_threaded\n"
        "outside = numerical_threads()\n"
        "with single_threaded():\n"
        "    inside = numerical_threads()\n"
        "print(json.dumps([outside, inside, numerical_threads()]))\n"
    )
    env = {**BASE_ENV, "OPENBLAS_NUM_THREADS": "2"}
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    outside, inside, after = json.loads(out.stdout)
    assert outside and max(outside.values()) == 2
    # Inside: every pool at one thread, scipy's BLAS (loaded for the limit) included.
    assert set(inside.values()) == {1} and set(outside) <= set(inside)
    assert any("scipy" in name for name in inside)
    assert {k: after[k] for k in outside} == outside


@pytest.mark.parametrize("threads", ["1", "2"], ids=["OPENBLAS_NUM_THREADS=1", "=2"])
def test_every_blas_thread_setting_gives_the_same_bits(reference, spec_path, tmp_path, threads):
    run, _ = reference
    out = tmp_path / "store"
    env = {**BASE_ENV, "OPENBLAS_NUM_THREADS": threads}
    done = subprocess.run(
        _cli("study", "run", str(spec_path), "--out", str(out)),
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert_same_results(StudyResults.load(out), run.results)


def test_a_dask_local_cluster_gives_identical_results(reference, spec_path, tmp_path):
    run, _ = reference
    executor = DaskExecutor(workers=2)
    dask_run = run_study(
        StudySpec.from_toml(spec_path), tmp_path / "dask", executor=executor, progress=None
    )
    assert dask_run.executor == "Dask LocalCluster, 2 workers"
    assert dask_run.computed == run.units
    assert_same_results(dask_run.results, run.results)


def _wait_for(condition, seconds: float, what: str) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.05)


def test_a_dask_scheduler_and_two_worker_processes_give_identical_results(
    reference, spec_path, tmp_path
):
    """``dask scheduler`` and ``dask worker --nworkers 2`` as separate processes, their BLAS
    left at two threads (the nanny's default of one overridden), the run from the command
    line with two BLAS threads too."""
    from distributed import Client

    run, _ = reference
    env = {
        **BASE_ENV,
        "OPENBLAS_NUM_THREADS": "2",
        "DASK_DISTRIBUTED__NANNY__PRE_SPAWN_ENVIRON__OPENBLAS_NUM_THREADS": "2",
    }
    dask = str(Path(sys.executable).with_name("dask"))
    address_file = tmp_path / "scheduler.json"
    logs = open(tmp_path / "cluster.log", "wb")
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--scheduler-file", str(address_file), "--host", "127.0.0.1",
         "--port", "0", "--no-dashboard"],
        env=env, stdout=logs, stderr=logs,
    )  # fmt: skip
    worker = None
    try:
        _wait_for(address_file.exists, 60, "the scheduler's address file")
        worker = subprocess.Popen(
            [dask, "worker", "--scheduler-file", str(address_file), "--nworkers", "2",
             "--nthreads", "1", "--no-dashboard"],
            env=env, stdout=logs, stderr=logs,
        )  # fmt: skip
        address = json.loads(address_file.read_text())["address"]
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            from compliant._threads import numerical_threads

            threads = client.run(numerical_threads)
        assert len(threads) == 2
        assert all(max(t.values()) == 2 for t in threads.values())  # two threads outside units
        out = tmp_path / "store"
        done = subprocess.run(
            _cli("study", "run", str(spec_path), "--out", str(out), "--scheduler", address),
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        assert f"Dask scheduler {address}" in done.stderr
        assert_same_results(StudyResults.load(out), run.results)
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.send_signal(signal.SIGINT)
        for process in (worker, scheduler):
            if process is not None:
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        logs.close()


# -- kill -9 and resume -----------------------------------------------------------------------


def _alive(processes: list[psutil.Process]) -> list[psutil.Process]:
    alive = []
    for p in processes:
        try:
            if p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except psutil.NoSuchProcess:
            pass
    return alive


@pytest.mark.parametrize("level", [0, 1], ids=["killed in level 0", "killed in level 1"])
def test_a_run_killed_with_sigkill_resumes_at_once(reference, spec_path, tmp_path, level):
    """SIGKILL to the command's own PID (not its process group): its pool workers end with it,
    nothing holds the store, and the same command run at once reuses every finished unit and
    ends with the results of an uninterrupted run."""
    run, _ = reference
    out = tmp_path / "killed"
    command = _cli("study", "run", str(spec_path), "--out", str(out))
    log = open(tmp_path / "first.log", "wb")
    first = subprocess.Popen(command, env=BASE_ENV, stdout=subprocess.DEVNULL, stderr=log)
    needed = 2 if level == 0 else 1

    def started() -> bool:
        return len(list((out / "units").glob(f"L{level}-*.npz"))) >= needed

    try:
        _wait_for(lambda: started() or first.poll() is not None, 120, f"level {level} units")
        assert first.poll() is None, "the run ended before it could be killed"
        workers = psutil.Process(first.pid).children(recursive=True)
        first.send_signal(signal.SIGKILL)
    finally:
        first.wait(timeout=30)
        log.close()
    assert workers, "the run had no worker processes to orphan"
    deadline = time.monotonic() + 10
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(workers), "worker processes outlived the killed run"
    finished = len(list((out / "units").glob("*.npz")))
    assert finished < run.units, "the run finished every unit before it was killed"
    assert not (out / "results" / "optimum.csv").exists()

    second = subprocess.run(command, env=BASE_ENV, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    reused = sum(int(n) for n in re.findall(r"units, (\d+) reused from the store", second.stderr))
    assert reused == finished >= (2 if level == 0 else PLANNED_UNITS[0] + 1)
    assert re.search(rf"done: {run.units} units, {reused} reused", second.stderr)
    assert not list((out / "units").glob(".*.tmp"))
    assert_same_results(StudyResults.load(out), run.results)


# -- damaged unit files -----------------------------------------------------------------------


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _empty(path: Path) -> None:
    path.write_bytes(b"")


def _flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def _random_bytes(path: Path) -> None:
    size = path.stat().st_size
    path.write_bytes(np.random.default_rng(7).bytes(size))


def _alter_results(path: Path) -> None:
    """Double the margins and keep everything else, the content checksum included; the archive
    is sealed again with a valid file checksum, so only the content checksum can tell."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["margin"] = arrays["margin"] * 2.0
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(_with_file_checksum(buffer.getvalue()))


CORRUPTIONS = {
    "truncated to half": (_truncate, "has no file checksum at its end"),
    "emptied": (_empty, "is empty (0 bytes)"),
    "one bit flipped": (_flip_a_byte, "does not match its file checksum (a byte changed"),
    "random bytes": (_random_bytes, "is not an .npz archive"),
    "results altered": (_alter_results, "does not match its checksum (its content was altered)"),
}


@pytest.mark.parametrize("corruption", list(CORRUPTIONS), ids=list(CORRUPTIONS))
def test_a_damaged_unit_is_reported_and_recomputed(reference, spec_path, tmp_path, corruption):
    run, _ = reference
    store = tmp_path / "copy"
    shutil.copytree(run.store, store)
    key = "L0-admittance-c000-z-k0002"
    damage, reason = CORRUPTIONS[corruption]
    damage(store / "units" / f"{key}.npz")
    stream = io.StringIO()
    again = run_study(
        StudySpec.from_toml(spec_path), store, executor=LocalExecutor(1), progress=stream
    )
    lines = [s for s in stream.getvalue().splitlines() if s.startswith(f"unit {key}:")]
    assert len(lines) == 1, stream.getvalue()
    assert reason in lines[0] and "computing it again" in lines[0]
    assert "Traceback" not in stream.getvalue()
    assert (again.reused, again.computed) == (run.units - 1, 1)
    assert (store / "units" / f"{key}.npz.corrupt").is_file()
    assert_same_results(again.results, run.results)


def test_a_change_of_any_byte_or_a_rewrite_is_refused(reference, tmp_path):
    """Every 13th byte of a unit file flipped in turn (zip headers, array headers and data,
    the central directory, the checksum itself), and the file rewritten by ``numpy.savez``
    with its arrays unchanged: each is refused, and the intact file reads."""
    run, _ = reference
    spec = run.results.spec
    structure = spec.structure("admittance")
    values = {k: g.values() for k, g in structure.grids.items()}
    unit = chunk_grid(spec, structure, values, level=0, configuration=0, axis="z")[2]
    store = ResultsStore.open(run.store)
    source = store.unit_path(unit)
    intact = source.read_bytes()
    copy = ResultsStore(tmp_path, store.manifest)
    (tmp_path / "units").mkdir()
    target = copy.unit_path(unit)
    target.write_bytes(intact)
    assert copy.load(unit).keys() == store.load(unit).keys()
    for position in range(0, len(intact), 13):
        damaged = bytearray(intact)
        damaged[position] ^= 0x10
        target.write_bytes(bytes(damaged))
        with pytest.raises(CorruptUnitError):
            copy.load(unit)
    with np.load(source) as data:
        np.savez(target, **{k: data[k] for k in data.files})
    with pytest.raises(CorruptUnitError, match="has no file checksum"):
        copy.load(unit)


def test_the_checksum_covers_the_key_and_every_array():
    arrays = {"margin": np.array([0.5, 1.05]), "parameter:gain": np.array([1e-3, 2e-3])}
    reference = unit_checksum("L0-a-c000-z-k0000", arrays)
    assert unit_checksum("L0-a-c000-z-k0001", arrays) != reference
    for name in arrays:
        changed = {**arrays, name: arrays[name].copy()}
        changed[name][0] = np.nextafter(changed[name][0], 1.0)
        assert unit_checksum("L0-a-c000-z-k0000", changed) != reference
    big_endian = {**arrays, "margin": arrays["margin"].astype(">f8")}
    assert unit_checksum("L0-a-c000-z-k0000", big_endian) != reference
    assert unit_checksum("L0-a-c000-z-k0000", dict(reversed(arrays.items()))) == reference


def test_a_run_killed_while_creating_its_store_starts_again(reference, spec_path, tmp_path):
    """The spec file and an empty ``units/`` without a manifest are what a run killed while
    creating the store leaves; the next run takes the directory."""
    run, _ = reference
    store = tmp_path / "new"
    (store / "units").mkdir(parents=True)
    (store / "spec.toml").write_text(spec_path.read_text())
    again = run_study(StudySpec.from_toml(spec_path), store, progress=None)
    assert again.computed == run.units
    assert_same_results(again.results, run.results)


def test_a_child_forked_while_the_store_is_locked_does_not_hold_the_lock(tmp_path):
    """The run dies without unlocking (``os._exit``) and leaves a forked child alive: the store
    is free at once."""
    script = (
        "import os, sys, time\n"
        "from compliant.study import ResultsStore\n"
        "with ResultsStore.lock(sys.argv[1]):\n"
        "    child = os.fork()\n"
        "    if child == 0:\n"
        "        null = os.open(os.devnull, os.O_RDWR)\n"
        "        os.dup2(null, 1), os.dup2(null, 2)\n"
        "        time.sleep(60)\n"
        "        os._exit(0)\n"
        "    print(child, flush=True)\n"
        "    os._exit(0)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, check=True
    )
    child = psutil.Process(int(done.stdout))
    try:
        assert _alive([child])
        with ResultsStore.lock(tmp_path):
            pass
    finally:
        child.kill()
