"""A gain schedule exported for a controller: the ROS 2 parameter file reads back to the schedule,
and the C99 code, compiled with the system's C compiler, gives the library's discrete regulator's
output on a recorded force sequence and refuses what the Python side refuses.

The reference is :class:`~compliant.simulate.DiscreteSystem` (scipy's bilinear transform of the
state-space regulators G_o and G_e = G_o/β, as the simulated controller runs them), not the
exported difference equation.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from compliant.cli import main
from compliant.controllers import Admittance
from compliant.errors import ScheduleError
from compliant.simulate import DiscreteSystem
from compliant.study import GainSchedule
from compliant.study.export import RANGE_SLACK, export_schedule
from compliant.study.spec import RobotSpec

CC = shutil.which("cc") or shutil.which("gcc")
REQUIRE_CC = os.environ.get("COMPLIANT_REQUIRE_CC") == "1"  # .ci/run installs one
SAMPLE_TIME = 1e-3

SCHEDULE = GainSchedule(
    robot=RobotSpec(model="kuka_lwr4"),
    axis="z",
    slope=-0.035,
    intercept=0.022,
    time_constant=0.03,
    time_constant_slope=0.05,
    min_time_constant=0.005,
    compliance_range=(0.2, 0.4467),
    r_squared=1.0,
    backoff=0.9,
    amplification=5.0,
)

HARNESS = r"""
#include <stdio.h>
#include "compliant_schedule.h"
/* Lines "compliance F_o F_e" in, lines "status velocity" out; "reset" zeroes the state. */
int main(void)
{
    compliant_admittance state;
    char word[64];
    double c, fo, fe, v = 0.0;
    int status;
    compliant_admittance_reset(&state);
    while (scanf("%63s", word) == 1) {
        if (word[0] == 'r') {
            compliant_admittance_reset(&state);
            continue;
        }
        if (sscanf(word, "%lf", &c) != 1 || scanf("%lf %lf", &fo, &fe) != 2) {
            return 2;
        }
        v = -1.0;
        status = (int)compliant_admittance_step(&state, c, fo, fe, &v);
        printf("%d %.17g\n", status, v);
    }
    return 0;
}
"""


def _recorded_forces(n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """An operator push (ramp, hold with tremor, release) and the contact force of a stiff
    surface answering it five times amplified after a lag."""
    rng = np.random.default_rng(11)
    t = np.arange(n) * SAMPLE_TIME
    push = 10.0 * np.clip(t / 0.5, 0.0, 1.0) * (t < 2.2)
    f_o = push + 0.3 * np.sin(2 * np.pi * 8.0 * t) * (push > 0) + 0.05 * rng.normal(size=n)
    contact = np.convolve(5.0 * push, np.exp(-np.arange(200) / 40.0) / 40.0)[:n]
    f_e = contact * (t > 0.3) + 0.2 * rng.normal(size=n)
    return f_o, f_e


def _reference(compliance: float, f_o: np.ndarray, f_e: np.ndarray) -> np.ndarray:
    g = float(SCHEDULE.gain(compliance))
    tau = float(SCHEDULE.time_constant_at(compliance))
    beta = SCHEDULE.amplification
    bank = DiscreteSystem(
        [
            Admittance(gain=g, time_constant=tau).state_space(),
            Admittance(gain=g / beta, time_constant=tau).state_space(),
        ],
        SAMPLE_TIME,
    )
    return np.array([bank.step([a, -b]).sum() for a, b in zip(f_o, f_e, strict=True)])


@pytest.fixture(scope="module")
def program(tmp_path_factory) -> Path:
    if CC is None:
        if REQUIRE_CC:
            pytest.fail("no C compiler (cc): .ci/run installs one")
        pytest.skip("no C compiler (cc) on this machine")
    folder = tmp_path_factory.mktemp("c")
    written = export_schedule(SCHEDULE, folder, "c", sample_time=SAMPLE_TIME, source="test")
    assert sorted(p.name for p in written) == ["compliant_schedule.c", "compliant_schedule.h"]
    (folder / "harness.c").write_text(HARNESS)
    exe = folder / "harness"
    subprocess.run(
        [CC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2",
         "compliant_schedule.c", "harness.c", "-o", str(exe), "-lm"],
        cwd=folder, check=True, capture_output=True, text=True,
    )  # fmt: skip
    return exe


def _run(program: Path, lines: list[str]) -> list[tuple[int, float]]:
    done = subprocess.run(
        [str(program)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True
    )
    return [(int(a), float(b)) for a, b in (line.split() for line in done.stdout.splitlines())]


@pytest.mark.parametrize("compliance", [0.2, 0.31, 0.4467], ids=["low end", "inside", "high end"])
def test_the_c_code_gives_the_library_s_discrete_regulator(program, compliance):
    f_o, f_e = _recorded_forces()
    lines = [f"{compliance!r} {float(a)!r} {float(b)!r}" for a, b in zip(f_o, f_e, strict=True)]
    out = _run(program, lines)
    status = np.array([s for s, _ in out])
    v = np.array([x for _, x in out])
    assert np.all(status == 0)
    expected = _reference(compliance, f_o, f_e)
    assert np.max(np.abs(v - expected)) <= 1e-12 * np.max(np.abs(expected))
    # The velocity command tracks the amplified force balance at low frequency (DC gain g).
    assert np.max(np.abs(expected)) > 0.01


def test_the_c_code_refuses_what_the_python_side_refuses(program):
    lo, hi = SCHEDULE.compliance_range
    slack = RANGE_SLACK * hi
    cases = [lo - 2 * slack, hi + 2 * slack, lo - 0.5 * slack, hi + 0.5 * slack, lo, hi,
             0.0, 1.0, math.nan, math.inf]  # fmt: skip
    out = _run(program, [f"{c!r} 1.0 2.0" if math.isfinite(c) else f"{c} 1.0 2.0" for c in cases])
    for c, (status, velocity) in zip(cases, out, strict=True):
        try:
            SCHEDULE.gain(c)
            refused = False
        except ScheduleError:
            refused = True
        assert status == int(refused), c
        if refused:
            assert velocity == -1.0  # the output is left untouched
    # A gain that the law makes non-positive inside the range is refused too.
    negative = GainSchedule(**{**vars(SCHEDULE), "intercept": 0.01})
    with pytest.raises(ScheduleError, match="not positive"):
        negative.gain(0.4)


def test_the_ros2_file_reads_back_to_the_schedule(tmp_path):
    (path,) = export_schedule(SCHEDULE, tmp_path, "ros2", sample_time=SAMPLE_TIME)
    data = yaml.safe_load(path.read_text())
    params = data["compliant_admittance_schedule"]["ros__parameters"]
    for name in ("backoff", "intercept", "slope", "time_constant", "time_constant_slope",
                 "min_time_constant", "amplification"):  # fmt: skip
        assert params[name] == getattr(SCHEDULE, name)  # bit for bit
    assert (params["compliance_min"], params["compliance_max"]) == SCHEDULE.compliance_range
    assert params["sample_time"] == SAMPLE_TIME and params["axis"] == "z"
    assert params["units"]["intercept"] == "m/(N*s)" and params["units"]["force"] == "N"
    assert "Tustin at sample_time" in params["law"]


def test_the_command_line_exports_a_saved_schedule(tmp_path, capsys):
    saved = SCHEDULE.save(tmp_path / "schedule.json")
    assert main(["study", "export", str(saved), "--format", "ros2", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "compliant_schedule.yaml").is_file()
    old = GainSchedule(**{**vars(SCHEDULE), "amplification": None}).save(tmp_path / "old.json")
    assert main(["study", "export", str(old), "--format", "c", "--out", str(tmp_path)]) == 2
    assert "does not state its amplification" in capsys.readouterr().err
    args = ["study", "export", str(old), "--format", "c", "--out", str(tmp_path)]
    assert main([*args, "--amplification", "5", "--sample-time", "0.002"]) == 0
    header = (tmp_path / "compliant_schedule.h").read_text()
    assert "#define COMPLIANT_SAMPLE_TIME 0.002" in header
    assert "#define COMPLIANT_AMPLIFICATION 5.0" in header
    with pytest.raises(ScheduleError, match="sample_time"):
        export_schedule(SCHEDULE, tmp_path, "c", sample_time=0.0)
