"""Robots: any fixed-base URDF as a Pinocchio model, its checks, the catalogue of names.

- :class:`Robot` (:mod:`.robot`): dynamics, parameters, joint manifold.
- :mod:`.urdf` and :mod:`.urdf_checks`: the URDF read with defusedxml and
  checked before Pinocchio sees it.
- :func:`load_robot`, :func:`available_robots` (:mod:`.catalog`): bundled
  URDFs and example-robot-data by name.
- :func:`chain_robot` (:mod:`.chain`): serial chains of any length.
- :class:`JointLimits` (:mod:`.limits`): per-joint bounds in angle coordinates.
"""

from .catalog import available_robots, load_robot
from .chain import chain_robot
from .limits import JointLimits, angle_limits
from .robot import Robot

__all__ = ["JointLimits", "Robot", "angle_limits", "available_robots", "chain_robot", "load_robot"]
