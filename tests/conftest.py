"""Shared fixtures: a small generic elastic-joint arm from a URDF, the tiny study."""

import io
from pathlib import Path

import numpy as np
import pytest

from tests.arm4 import four_dof_robot
from tests.tiny_study import TINY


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
