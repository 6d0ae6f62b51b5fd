"""The package as a user installs it: a wheel in a virtual environment of its own.

The wheel is built from the repository and installed without dependencies into a new
virtual environment that sees the dependencies (not the repository's source) through a path
file; `compliant reproduce kazerooni` must then run from the installed files alone, package
data included.
"""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_installs_and_runs_a_reproduction(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(ROOT)],
        check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    (wheel,) = dist.glob("compliant-*.whl")
    env = tmp_path / "env"
    venv.create(env, with_pip=True)
    python = env / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    # The dependencies of this environment (and what their path files do, e.g. the prefix of
    # pinocchio's build), without its editable install of the source.
    deps = sysconfig.get_paths()["purelib"]
    lines = [deps]
    for pth in sorted(Path(deps).glob("*.pth")):
        if not pth.name.startswith("__editable__"):
            lines += pth.read_text(encoding="utf-8").splitlines()
    Path(site, "dependencies.pth").write_text("\n".join(lines) + "\n", encoding="utf-8")
    subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "-q", str(wheel)],
        check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    where = subprocess.run(
        [str(python), "-c", "import compliant; print(compliant.__file__)"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    assert where.startswith(site), f"compliant was imported from {where}, not the wheel"
    out = tmp_path / "out"
    result = subprocess.run(
        [str(env / "bin" / "compliant"), "reproduce", "kazerooni", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
        env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = (out / "kazerooni" / "summary.md").read_text(encoding="utf-8")
    assert "| 6.1 case 1 | G_d (eq. 5.37) |" in summary
    assert len(list((out / "kazerooni").glob("*.png"))) == 10
    robot = subprocess.run(
        [str(python), "-c", "from compliant.robots import kuka_lwr4; print(kuka_lwr4().n)"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert robot.stdout.strip() == "7"  # the robot's data file is in the wheel
    version = subprocess.run(
        [str(env / "bin" / "compliant"), "--version"], capture_output=True, text=True, check=True
    )
    assert version.stdout.startswith("compliant ")
