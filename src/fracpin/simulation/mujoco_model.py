"""A robot's URDF made ready for MuJoCo's compiler, and MuJoCo bodies as fracpin parameters.

MuJoCo compiles a URDF directly once three things are done (checked on UR5
and Panda with mujoco 4): its ``<gazebo>``, ``<transmission>`` and (unless the
geometry is kept) visual and collision elements are dropped, a
``<mujoco><compiler .../></mujoco>`` block keeps the inertias exactly as
written (no balancing, no bounds, none from geometry) and merges the links of
fixed joints into their parents like Pinocchio does, and the joints that
:func:`~fracpin.load_robot` locked become fixed joints at their locked value.
Mesh paths are the absolute ones fracpin resolved (``package://`` included).

:func:`mujoco_urdf` does this; :func:`body_parameters` and
:func:`set_body_parameters` read and write a MuJoCo body's inertia as the 10
standard parameters of Pinocchio (about the body frame's origin).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Any

import defusedxml.ElementTree as SafeET
import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..robots.robot import Robot
from ..types import FloatArray

#: Compiler settings that keep the URDF's inertias exactly (see the module docstring).
COMPILER = {
    "angle": "radian",
    "balanceinertia": "false",
    "boundinertia": "0",
    "boundmass": "0",
    "discardvisual": "true",
    "fusestatic": "true",
    "inertiafromgeom": "false",
    "strippath": "false",
}


def mujoco_urdf(robot: Robot, geometry: bool = False) -> str:
    """The robot's URDF as text MuJoCo compiles into the same dynamics.

    Args:
        robot: A robot built from a URDF (:meth:`~fracpin.Robot.from_urdf`).
        geometry: Keep the collision geometry (meshes at absolute paths);
            ``False`` drops every visual and collision element.

    Returns:
        URDF text with a ``<mujoco>`` compiler block.

    Raises:
        ParameterError: The robot has no URDF text.
    """
    text = robot.urdf_xml
    if text is None:
        raise ParameterError(
            f"robot {robot.name!r} was not built from a URDF; MujocoPlant compiles the URDF",
            name="robot", value=robot.name, expected="a Robot from Robot.from_urdf/load_robot",
        )  # fmt: skip
    root = SafeET.fromstring(text)
    for tag in ("gazebo", "transmission", "mujoco"):
        for element in root.findall(tag):
            root.remove(element)
    dropped = ("visual", "collision") if not geometry else ("visual",)
    for link in root.findall("link"):
        for tag in dropped:
            for element in link.findall(tag):
                link.remove(element)
    locked = robot.locked_joints
    for joint in root.findall("joint"):
        name = joint.get("name", "")
        if name in locked:
            _fix_joint(joint, locked[name])
    block = ET.SubElement(root, "mujoco")
    ET.SubElement(block, "compiler", COMPILER)
    return ET.tostring(root, encoding="unicode")


def _fix_joint(joint: ET.Element, value: float) -> None:
    """Turn a moving URDF joint into a fixed one at ``value`` [rad or m]."""
    kind = joint.get("type", "fixed")
    origin = joint.find("origin")
    xyz = _floats(origin.get("xyz") if origin is not None else None)
    rpy = _floats(origin.get("rpy") if origin is not None else None)
    axis_element = joint.find("axis")
    axis = _floats(axis_element.get("xyz") if axis_element is not None else None, (1.0, 0.0, 0.0))
    axis = axis / np.linalg.norm(axis)
    placement = pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)
    if kind in ("revolute", "continuous"):
        motion = pin.SE3(pin.exp3(axis * value), np.zeros(3))
    else:  # prismatic
        motion = pin.SE3(np.eye(3), axis * value)
    fixed = placement * motion
    for element in list(joint):
        if element.tag in ("origin", "axis", "limit", "mimic", "dynamics", "safety_controller"):
            joint.remove(element)
    joint.set("type", "fixed")
    ET.SubElement(
        joint,
        "origin",
        xyz=" ".join(repr(float(x)) for x in fixed.translation),
        rpy=" ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(fixed.rotation)),
    )


def _floats(text: str | None, default: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> FloatArray:
    return np.array([float(x) for x in text.split()] if text else default, dtype=float)


def body_parameters(model: Any, body: int) -> FloatArray:
    """A MuJoCo body's inertia as Pinocchio's 10 standard parameters.

    Args:
        model: A ``mujoco.MjModel``.
        body: Body index.

    Returns:
        ``[m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` about the
        body frame's origin [kg, kg·m, kg·m²].
    """
    mass = float(model.body_mass[body])
    com = np.array(model.body_ipos[body], dtype=float)
    rotation = _quaternion_matrix(np.array(model.body_iquat[body], dtype=float))
    inertia = rotation @ np.diag(model.body_inertia[body]) @ rotation.T
    inertia += mass * (com @ com * np.eye(3) - np.outer(com, com))
    return np.array(
        [mass, *(mass * com), inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2],
         inertia[1, 2], inertia[2, 2]]
    )  # fmt: skip


def set_body_parameters(model: Any, body: int, pi: FloatArray) -> None:
    """Write Pinocchio's 10 standard parameters ``pi`` into a MuJoCo body (principal axes)."""
    inertia = pin.Inertia.FromDynamicParameters(np.asarray(pi, dtype=float))
    values, vectors = np.linalg.eigh(inertia.inertia)
    if np.linalg.det(vectors) < 0.0:
        vectors[:, 0] = -vectors[:, 0]
    model.body_mass[body] = inertia.mass
    model.body_ipos[body] = inertia.lever
    model.body_inertia[body] = values
    model.body_iquat[body] = _matrix_quaternion(vectors)


def _quaternion_matrix(quat: FloatArray) -> FloatArray:
    w, x, y, z = quat / np.linalg.norm(quat)
    return np.array(pin.Quaternion(w, x, y, z).toRotationMatrix())


def _matrix_quaternion(rotation: FloatArray) -> FloatArray:
    quat = pin.Quaternion(rotation)
    return np.array([quat.w, quat.x, quat.y, quat.z])


__all__ = ["COMPILER", "body_parameters", "mujoco_urdf", "set_body_parameters"]
