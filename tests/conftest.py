"""Shared fixtures: a small generic elastic-joint arm from a URDF."""

import numpy as np
import pytest

from tests.arm4 import four_dof_robot


@pytest.fixture(scope="session")
def arm4():
    return four_dof_robot()


@pytest.fixture(scope="session")
def arm4_q():
    return np.array([0.3, 0.6, -0.9, 0.2])
