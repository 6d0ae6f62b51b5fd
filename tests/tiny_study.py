"""The tiny study the study tests share: two poses, the z axis, the admittance on a 6 × 6 grid
and the lead/lag on 2 × 2 × 2, one refinement level, 60 frequencies, chunks of 6 sets, pruned
evaluation (a few seconds on two cores). The fixtures ``spec_path`` and ``reference`` (an
uninterrupted run on the default executor) are in ``conftest.py``."""

from __future__ import annotations

import pandas as pd
import xarray as xr

from compliant.study import StudyResults

TINY = """\
# A tiny study for the tests.
[study]
name = "tiny"
axes = ["z"]

[robot]
model = "kuka_lwr4"

[configurations]
poses = ["fig_2_13", "stiff"]

[[structures]]
type = "admittance"
gain = {min = 1e-3, max = 0.3, points = 6}
time_constant = {min = 0.005, max = 0.2, points = 6}

[[structures]]
type = "lead_lag"
gain = {min = 1e-3, max = 0.03, points = 2}
zero = {min = 1, max = 10, points = 2}
pole = {min = 1, max = 10, points = 2}

[refinement]
levels = 1
zoom = 4.0

[cost]
normalization = "across"
frequency = {min = 1e-2, max = 1e2, points = 60}

[execution]
chunk_size = 6
"""
#: Units each level plans before its margins: level 0 the mapped admittance block in full
#: (6 units of 6 sets) and three costs units; level 1 four costs units.
PLANNED_UNITS = (6 + 3, 4)


def assert_same_results(a: StudyResults, b: StudyResults) -> None:
    assert a.datasets.keys() == b.datasets.keys()
    for name in a.datasets:
        assert len(a.datasets[name]) == len(b.datasets[name])
        for da, db in zip(a.datasets[name], b.datasets[name], strict=True):
            xr.testing.assert_identical(da, db)
    pd.testing.assert_frame_equal(a.optimum, b.optimum)
