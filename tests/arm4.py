"""A small generic elastic-joint arm built from a URDF string (not the KUKA)."""

from compliant.robots import ElasticJointRobot, InteractionFrames, JointControllerGains

_LINK = """
  <link name="{name}">
    <inertial><origin xyz="0 0 {cz}"/><mass value="{m}"/>
      <inertia ixx="{i}" iyy="{i}" izz="{iz}" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>"""
_JOINT = """
  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="0 0 {z}"/><axis xyz="{axis}"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="2"/></joint>"""
_FIXED = """
  <joint name="{name}_joint" type="fixed"><parent link="{parent}"/><child link="{name}"/>
    <origin xyz="0 0 {z}"/></joint>
  <link name="{name}"/>"""


def four_dof_urdf() -> str:
    """A 4-joint arm (z, y, y, z axes); operator sensor on link 2, wrist centre on link 4."""
    parts = ['<robot name="arm4">', '<link name="base"/>']
    axes = ["0 0 1", "0 1 0", "0 1 0", "0 0 1"]
    lengths = [0.3, 0.4, 0.35, 0.1]
    parent = "base"
    for i, (axis, length) in enumerate(zip(axes, lengths, strict=True)):
        child = f"link{i + 1}"
        z = 0.1 if i == 0 else lengths[i - 1]
        parts.append(_JOINT.format(name=f"j{i + 1}", parent=parent, child=child, z=z, axis=axis))
        m = 3.0 - 0.5 * i
        parts.append(
            _LINK.format(name=child, cz=length / 2, m=m, i=m * length**2 / 12 + 0.01, iz=0.01)
        )
        parent = child
    parts.append(_FIXED.format(name="operator_sensor", parent="link2", z=0.3))
    parts.append(_FIXED.format(name="ee_sensor", parent="link4", z=0.1))
    parts.append(_FIXED.format(name="wrist", parent="link4", z=0.0))
    parts.append("</robot>")
    return "\n".join(parts)


FOUR_DOF_FRAMES = InteractionFrames(
    operator="operator_sensor", end_effector="ee_sensor", wrist_center="wrist"
)


def four_dof_robot(stiffness=2000.0, **overrides) -> ElasticJointRobot:
    """The 4-joint arm with elastic joints and a damped motor-position loop."""
    kwargs = dict(
        stiffness=stiffness,
        damping=2.0,
        rotor_inertia=[0.5, 0.5, 0.3, 0.1],
        gains=JointControllerGains(
            KP=[400.0, 400.0, 300.0, 100.0], KD=[40.0, 40.0, 30.0, 10.0], KT=0.5, KS=0.002
        ),
        frames=FOUR_DOF_FRAMES,
        name="arm4",
    )
    kwargs.update(overrides)
    return ElasticJointRobot.from_urdf(four_dof_urdf(), **kwargs)
