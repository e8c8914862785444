"""A generated serial chain of N revolute joints, for scaling studies.

:func:`chain_urdf` writes the URDF text of an arm with ``N`` revolute
joints whose axes alternate between z (vertical, about the link) and y
(horizontal, lifting the rest of the chain against gravity), links of
decreasing mass stacked along z, centres of mass slightly off the link axis
(so that every body has first moments in two directions) and full joint
limits. :func:`chain_robot` loads it as a :class:`~fracpin.robots.robot.Robot`.

Example:
    >>> robot = chain_robot(8)
    >>> robot.nv, robot.name
    (8, 'chain_8')
"""

from __future__ import annotations

from ..errors import ParameterError
from ..validation import positive_scalar
from .robot import Robot

__all__ = ["chain_robot", "chain_urdf"]


def _check_joints(n: int) -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ParameterError(
            f"the chain needs an integer number of joints >= 1, got {n!r}",
            name="n",
            value=n,
            expected="integer >= 1",
        )
    return int(n)


def chain_urdf(
    n: int,
    *,
    link_length: float = 0.3,
    mass: float = 2.0,
    mass_decay: float = 0.85,
    position_limit: float = 2.8,
    velocity_limit: float = 2.5,
    effort_limit: float = 200.0,
) -> str:
    """URDF text of a serial chain of ``n`` revolute joints.

    Args:
        n: Number of joints (>= 1).
        link_length: Distance between consecutive joints [m].
        mass: Mass of the first link [kg].
        mass_decay: Ratio of each link's mass to the previous one's, in (0, 1].
        position_limit: Symmetric joint position limit [rad].
        velocity_limit: Joint velocity limit [rad/s].
        effort_limit: Joint torque limit [N·m].

    Returns:
        The URDF as a string (robot name ``chain_<n>``).
    """
    n = _check_joints(n)
    length = positive_scalar(link_length, "link_length")
    m0 = positive_scalar(mass, "mass")
    decay = positive_scalar(mass_decay, "mass_decay")
    lim = positive_scalar(position_limit, "position_limit")
    vel = positive_scalar(velocity_limit, "velocity_limit")
    eff = positive_scalar(effort_limit, "effort_limit")
    radius = 0.04
    lines = [f'<robot name="chain_{n}">', '  <link name="base_link"/>']
    parent = "base_link"
    for i in range(n):
        m = m0 * decay**i
        # solid cylinder of radius r and length L along z, about its centre
        ixx = m * (3 * radius**2 + length**2) / 12.0
        izz = m * radius**2 / 2.0
        cx, cy = 0.02 * (1 + i % 3), 0.01 * (1 + (i + 1) % 2)
        axis = "0 0 1" if i % 2 == 0 else "0 1 0"
        origin_z = 0.1 if i == 0 else length
        link = f"link_{i + 1}"
        lines += [
            f'  <joint name="joint_{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="0 0 {origin_z:.6g}" rpy="0 0 0"/>',
            f'    <axis xyz="{axis}"/>',
            f'    <limit lower="{-lim:.6g}" upper="{lim:.6g}" velocity="{vel:.6g}"'
            f' effort="{eff:.6g}"/>',
            "  </joint>",
            f'  <link name="{link}">',
            "    <inertial>",
            f'      <origin xyz="{cx:.6g} {cy:.6g} {length / 2:.6g}" rpy="0 0 0"/>',
            f'      <mass value="{m:.6g}"/>',
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{1.1 * ixx:.6g}" iyz="0"'
            f' izz="{izz:.6g}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="0 0 {length / 2:.6g}" rpy="0 0 0"/>',
            f'      <geometry><cylinder radius="{radius}" length="{length:.6g}"/></geometry>',
            "    </visual>",
            "  </link>",
        ]
        parent = link
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def chain_robot(n: int, **kwargs: float) -> Robot:
    """Load the serial chain of :func:`chain_urdf` as a :class:`~fracpin.robots.robot.Robot`.

    Args:
        n: Number of joints (>= 1).
        **kwargs: Passed to :func:`chain_urdf` (``link_length``, ``mass``, ...).

    Returns:
        The robot, named ``chain_<n>``, with gravity along -z.
    """
    n = _check_joints(n)
    return Robot.from_urdf(chain_urdf(n, **kwargs), name=f"chain_{n}")
