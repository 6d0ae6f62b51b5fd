"""Robots nobody on this project wrote, as published: the Franka Panda and the UR5 of
``example-robot-data`` (pinned in ``constraints.txt``), their URDFs unedited.

``compliant analyze`` runs on each (and on the Kinova Jaco², whose joints 1, 4 and 6 are
continuous) from the command lines of docs/own_robot.md, with the joint
data files of ``examples/robots/``. The numbers are checked against sources independent of the
URDF parser: the manufacturers' Denavit–Hartenberg parameters for the tool position, and the
admittance regulator's gain for the low-frequency two-port. Locked, continuous and mimic joints,
joint-count mismatches and a port frame on the fixed base are checked on small URDFs.
"""

from __future__ import annotations

import dataclasses
import re
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import numpy as np
import pytest

from compliant.analyze import analyze_robot, load_joint_data
from compliant.cli import main
from compliant.controllers import Admittance
from compliant.errors import ParameterError
from compliant.robots import (
    ElasticJointRobot,
    InteractionFrames,
    JointControllerGains,
    design_joint_gains,
)
from compliant.twoport import TwoPort
from tests.arm4 import four_dof_urdf

ROOT = Path(__file__).resolve().parents[1]


def _published(relative: str) -> Path:
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        pytest.fail("example-robot-data is a test dependency (pyproject.toml, dev)")
    path = Path(dist.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}"))
    assert path.is_file(), path
    return path


PANDA = ("panda_description/urdf/panda.urdf", "panda.toml", "-0.3,0.4,0.0,-2.0,0.0,2.4,0.8",
         "panda_hand", "panda_hand_tcp")  # fmt: skip
UR5 = ("ur_description/urdf/ur5_robot.urdf", "ur5.toml", "0.0,-1.2,1.5,-1.9,-1.57,0.0",
       "wrist_3_link", "tool0")  # fmt: skip
#: Joints 1, 4 and 6 of the Jaco² are continuous.
KINOVA = ("kinova_description/robots/kinova.urdf", "kinova.toml", "0.0,2.9,1.3,-2.07,1.4,0.0",
          "j2s6s200_link_6", "j2s6s200_end_effector")  # fmt: skip


def _unit_gains(n: int) -> JointControllerGains:
    return JointControllerGains(KP=np.ones(n), KD=np.ones(n), KT=0.0, KS=0.0)


def _built(urdf: str, joints: str, frames: InteractionFrames, n: int) -> ElasticJointRobot:
    """The published robot with the joint data of ``examples/robots/joints`` and unit gains."""
    data = load_joint_data(ROOT / "examples/robots" / joints)
    return ElasticJointRobot.from_urdf(
        _published(urdf),
        stiffness=data.stiffness,
        damping=data.damping,
        rotor_inertia=data.rotor_inertia,
        gains=_unit_gains(n),
        frames=frames,
        locked=data.locked,
    )


def _dh_position(q, a, d, alpha, flange=0.0):
    """Position of the last frame of a modified (Craig) DH chain, then ``flange`` along z."""
    T = np.eye(4)
    for qi, ai, di, al in zip(q, a, d, alpha, strict=True):
        ca, sa, cq, sq = np.cos(al), np.sin(al), np.cos(qi), np.sin(qi)
        T = T @ np.array(
            [
                [cq, -sq, 0, ai],
                [sq * ca, cq * ca, -sa, -di * sa],
                [sq * sa, cq * sa, ca, di * ca],
                [0, 0, 0, 1],
            ]
        )
    return (T @ np.array([0.0, 0.0, flange, 1.0]))[:3]


@pytest.mark.parametrize(
    "robot", [PANDA, UR5, KINOVA], ids=["Franka Panda", "UR5", "Kinova Jaco2 (continuous joints)"]
)
def test_compliant_analyze_runs_on_the_published_urdf(robot, tmp_path, capsys):
    urdf, joints, q, handle, tool = robot
    args = ["analyze", str(_published(urdf)), "--joints", str(ROOT / "examples/robots" / joints),
            "--q", q, "--handle", handle, "--tool", tool, "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "mass matrix M(q): symmetric" in out and "(positive definite)" in out
    if robot is PANDA:  # the rule's passive fallback, stated with the joints it applies to
        assert "panda_joint1, panda_joint2, panda_joint3: damping the joint mode" in out
        assert "left passive (K_T = K_S = 0" in out
    assert "each joint's own loop is asymptotically stable (checked)" in out
    assert re.search(r"margin [\d.]+, bounds", out)
    assert "Certified over every frequency of (0, ∞) rad/s" in out
    assert (tmp_path / "summary.md").is_file()
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "margin.png",
        "nyquist.png",
        "twoport.png",
    ]


def test_the_panda_fingers_are_locked_and_the_flange_is_where_franka_says():
    """Franka's published DH parameters (modified convention) put the flange (panda_link8)
    0.107 m beyond joint 7 (the URDF is not consulted)."""
    frames = InteractionFrames(
        operator="panda_hand", end_effector="panda_link8", wrist_center="panda_link7"
    )
    robot = _built(PANDA[0], PANDA[1], frames, 7)
    assert robot.n == 7 and "panda_finger_joint1" not in robot.joint_names
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
    rng = np.random.default_rng(5)
    lo, hi = robot.joint_limits
    for _ in range(5):
        q = rng.uniform(lo + 0.1, hi - 0.1)
        np.testing.assert_allclose(
            robot.frame_position(q, "panda_link8"), _dh_position(q, a, d, alpha, 0.107), atol=1e-9
        )


def test_the_ur5_tool_is_where_universal_robots_says_and_its_low_frequency_admittance_is_the_gain():
    """UR5 DH parameters: d1 = 0.089159, a2 = −0.425, a3 = −0.39225, d4 = 0.10915,
    d5 = 0.09465, d6 = 0.0823 m; at q = 0 the tool is at (a2 + a3, −(d4 + d6), d1 − d5) up to
    the base frame's half turn about z. At low frequency the joint controller tracks the
    admittance's velocity command, so Y_eo(jω) → β_o/c_v."""
    frames = InteractionFrames(operator="wrist_3_link", end_effector="tool0", wrist_center="tool0")
    robot = _built(UR5[0], UR5[1], frames, 6)
    data = load_joint_data(ROOT / "examples/robots/ur5.toml")
    tool = robot.frame_position(np.zeros(6), "tool0")
    np.testing.assert_allclose(
        np.abs(tool), [0.425 + 0.39225, 0.10915 + 0.0823, abs(0.089159 - 0.09465)], atol=1e-9
    )
    q = np.array([float(x) for x in UR5[2].split(",")])
    report = analyze_robot(
        _published(UR5[0]), data, q, handle="wrist_3_link", tool="tool0", gain=0.017
    )
    assert np.isfinite(report.costs["C_I"])
    design = design_joint_gains(robot, q, negative_gains="passive")
    assert np.all((design.mode_frequency_hz > 5) & (design.mode_frequency_hz < 200))
    built = dataclasses.replace(robot, gains=design.gains)
    tp = TwoPort.from_robot(built, q, regulator_o=Admittance(gain=0.017, time_constant=0.005))
    Y = tp.axis_response(np.array([1e-3]), "z")[0]
    assert abs(Y[1, 0]) == pytest.approx(0.017, rel=1e-3)


# -- URDF features, on the generic four-joint arm ---------------------------------------------


ARM_FRAMES = InteractionFrames(
    operator="operator_sensor", end_effector="ee_sensor", wrist_center="wrist"
)


def test_a_continuous_joint_is_an_unbounded_revolute_joint():
    text = four_dof_urdf()
    first = re.search(r'<joint name="(\w+)" type="revolute">', text).group(1)
    continuous = re.sub(
        rf'(<joint name="{first}" type=")revolute(">.*?)<limit[^>]*/>',
        r"\1continuous\2",
        text,
        count=1,
        flags=re.S,
    )
    assert 'type="continuous"' in continuous
    kw = dict(stiffness=1e4, damping=1.0, rotor_inertia=1.0, gains=_unit_gains(4))
    frames = ARM_FRAMES
    a = ElasticJointRobot.from_urdf(text, frames=frames, **kw)
    b = ElasticJointRobot.from_urdf(continuous, frames=frames, **kw)
    assert b.model.nq == b.model.nv == 4
    lo, hi = b.joint_limits
    assert lo[0] == -np.inf and hi[0] == np.inf
    q = np.array([2.0, 0.6, -0.9, 0.2])
    np.testing.assert_allclose(b.mass_matrix(q), a.mass_matrix(q), rtol=1e-12)
    b.check_configuration(q + np.array([20.0, 0, 0, 0]))  # no bound on the continuous joint


def test_locked_mimic_and_count_errors_name_the_joints():
    text = four_dof_urdf()
    names = re.findall(r'<joint name="(\w+)" type="revolute">', text)
    frames = ARM_FRAMES
    kw = dict(damping=1.0, rotor_inertia=1.0, gains=_unit_gains(3), frames=frames)
    locked = ElasticJointRobot.from_urdf(text, stiffness=[1e4] * 3, locked={names[1]: 0.3}, **kw)
    assert locked.joint_names == [names[0], names[2], names[3]]
    with pytest.raises(ParameterError, match=rf"one per joint: {names[0]}, {names[2]}, {names[3]}"):
        ElasticJointRobot.from_urdf(text, stiffness=[1e4] * 4, locked={names[1]: 0.3}, **kw)
    with pytest.raises(ParameterError, match=r"locked joints \['nope'\] are not in the model"):
        ElasticJointRobot.from_urdf(text, stiffness=[1e4] * 3, locked={"nope": 0.0}, **kw)
    with pytest.raises(ParameterError, match="outside its limits"):
        ElasticJointRobot.from_urdf(text, stiffness=[1e4] * 3, locked={names[1]: 99.0}, **kw)
    mimic = text.replace(
        f'<joint name="{names[3]}" type="revolute">',
        f'<joint name="{names[3]}" type="revolute"><mimic joint="{names[2]}"/>',
    )
    with pytest.raises(ParameterError, match=rf"{names[3]} \(mimics {names[2]}\)"):
        ElasticJointRobot.from_urdf(mimic, stiffness=[1e4] * 4, **{**kw, "gains": _unit_gains(4)})


def test_a_port_frame_on_the_fixed_base_is_refused():
    text = four_dof_urdf()
    base = re.search(r'<link name="(\w+)"', text).group(1)
    frames = InteractionFrames(operator=base, end_effector="ee_sensor", wrist_center="wrist")
    with pytest.raises(ParameterError, match=rf"operator frame '{base}' is fixed to the base"):
        ElasticJointRobot.from_urdf(
            text, stiffness=1e4, damping=1.0, rotor_inertia=1.0, gains=_unit_gains(4), frames=frames
        )


def test_the_command_line_takes_negative_angles_and_locks(tmp_path, capsys):
    urdf, joints, q, handle, tool = PANDA
    base = ["analyze", str(_published(urdf)), "--handle", handle, "--tool", tool, "--q", q]
    data = (ROOT / "examples/robots" / joints).read_text()
    unlocked = tmp_path / "unlocked.toml"
    unlocked.write_text(data[: data.index("[lock]")])
    # Without the lock the fingers count as joints, named in the error.
    assert main([*base, "--joints", str(unlocked)]) == 2
    err = capsys.readouterr().err
    assert "panda_finger_joint2 (mimics panda_finger_joint1)" in err
    locks = ["--lock", "panda_finger_joint1=0.01", "--lock", "panda_finger_joint2=0.01"]
    assert main([*base, "--joints", str(unlocked), *locks]) == 0
    out = capsys.readouterr().out
    assert "panda_finger_joint1 = 0.01, panda_finger_joint2 = 0.01" in out
    assert "q = [-0.3, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8] rad" in out
    assert main([*base, "--joints", str(unlocked), "--lock", "panda_finger_joint1"]) == 2
    assert "--lock must be JOINT=VALUE" in capsys.readouterr().err
