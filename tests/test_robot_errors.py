"""Typed errors for bad robot descriptions (URDF) and unknown pose names."""

import pytest

from compliant.errors import CompliantError, UnknownPoseError, URDFNotFoundError, URDFParseError
from compliant.robots import ElasticJointRobot, NamedPoses
from tests.arm4 import FOUR_DOF_FRAMES, four_dof_robot, four_dof_urdf

NO_LIMITS = (
    '<robot name="bad"><link name="a"/><link name="b"/>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/></joint></robot>'
)


def build(urdf):
    robot = four_dof_robot()
    return ElasticJointRobot.from_urdf(
        urdf,
        stiffness=robot.stiffness,
        damping=robot.damping,
        rotor_inertia=robot.rotor_inertia,
        gains=robot.gains,
        frames=FOUR_DOF_FRAMES,
    )


def test_missing_urdf_file(tmp_path):
    path = tmp_path / "missing.urdf"
    with pytest.raises(URDFNotFoundError, match=r"missing\.urdf.*expected the path of an existing"):
        build(path)
    assert issubclass(URDFNotFoundError, CompliantError)
    assert issubclass(URDFNotFoundError, FileNotFoundError)


def test_malformed_xml_text(capfd):
    text = four_dof_urdf().replace("</robot>", "")
    with pytest.raises(URDFParseError, match=r"not well-formed XML \(line \d+, column \d+\)"):
        build(text)
    assert capfd.readouterr().err == ""


def test_malformed_xml_file(tmp_path, capfd):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(URDFParseError, match=r"broken\.urdf.*line 1"):
        build(path)
    assert capfd.readouterr().err == ""


def test_wrong_root_element():
    with pytest.raises(URDFParseError, match=r"root element <sdf>, expected <robot>"):
        build("<sdf><model/></sdf>")


@pytest.mark.parametrize("as_file", [False, True], ids=["text", "file"])
def test_invalid_urdf_reports_the_parser_diagnostics_without_stderr_noise(tmp_path, capfd, as_file):
    source = NO_LIMITS
    if as_file:
        source = tmp_path / "no_limits.urdf"
        source.write_text(NO_LIMITS)
    with pytest.raises(URDFParseError, match=r"Joint \[j\] is of type REVOLUTE but it does not"):
        build(source)
    captured = capfd.readouterr()
    assert "REVOLUTE" not in captured.err and "urdf_parser" not in captured.err
    assert captured.err == ""


def test_valid_urdf_still_builds(tmp_path, capfd):
    path = tmp_path / "arm4.urdf"
    path.write_text(four_dof_urdf())
    assert build(path).n == build(four_dof_urdf()).n == 4
    assert capfd.readouterr().err == ""


def test_named_poses_mapping():
    poses = NamedPoses({"a": [0.0, 1.0], "b": [1.0, 2.0]}, robot="toy")
    with pytest.raises(
        UnknownPoseError, match=r"unknown pose 'c' of toy; expected one of \['a', 'b'\]"
    ):
        poses["c"]
    with pytest.raises(UnknownPoseError, match="unknown pose 3"):
        poses[3]
    assert list(poses) == ["a", "b"] and not poses["a"].flags.writeable
    assert str(UnknownPoseError("plain text")) == "plain text"  # not repr-quoted like KeyError
