"""Shared fixtures: a small generic elastic-joint arm from a URDF, the tiny study; the compiled
kernels built once per session."""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.arm4 import four_dof_robot
from tests.tiny_study import TINY

#: Test modules that run the compiled simulation loop, in their process or in processes they
#: start: they wait for the session's compilation (``tests/compile_kernels.py``).
COMPILED_USERS = ("test_simulate", "test_cli", "test_report", "test_docs_examples")


def pytest_sessionstart(session):
    """Compile the kernels in a process of their own while the first tests run."""
    script = Path(__file__).with_name("compile_kernels.py")
    process = subprocess.Popen(
        [sys.executable, str(script)],
        cwd=script.parents[1],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    session.config.stash[_COMPILING] = {"process": process}


_COMPILING = pytest.StashKey[dict]()


def _uses_compiled(module_name: str) -> bool:
    return module_name.rsplit(".", 1)[-1].startswith(COMPILED_USERS)


def pytest_collection_modifyitems(session, config, items):
    """Run the tests of :data:`COMPILED_USERS` last (in their order), so that the other
    tests run while the kernels compile: from a cold cache the main process would otherwise
    wait minutes at the first of them."""
    items.sort(key=lambda item: _uses_compiled(item.path.stem))


@pytest.fixture(autouse=True)
def _compiled_kernels(request):
    """Tests of :data:`COMPILED_USERS` start once the kernels are compiled."""
    if _uses_compiled(request.module.__name__):
        state = request.config.stash[_COMPILING]
        if "errors" not in state:
            state["errors"] = state["process"].communicate()[1]
        assert state["process"].returncode == 0, f"compiling the kernels failed:\n{state['errors']}"


@pytest.fixture(scope="session")
def arm4():
    return four_dof_robot()


@pytest.fixture(scope="session")
def arm4_q():
    return np.array([0.3, 0.6, -0.9, 0.2])


@pytest.fixture(scope="session")
def spec_path(tmp_path_factory) -> Path:
    """The tiny study's file (``tests/tiny_study.py``)."""
    path = tmp_path_factory.mktemp("spec") / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def reference(spec_path, tmp_path_factory):
    """An uninterrupted run of the tiny study on this machine's default executor, and its
    progress output."""
    from compliant.study import StudySpec, run_study

    out = tmp_path_factory.mktemp("reference") / "store"
    stream = io.StringIO()
    run = run_study(StudySpec.from_toml(spec_path), out, progress=stream)
    return run, stream.getvalue()
