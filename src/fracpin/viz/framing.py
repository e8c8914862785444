"""Framing a robot in meshcat: its reach, a floor grid under it, a camera that sees it all.

:func:`frame_robot` draws configurations within the joint limits and collects
the world positions of every frame and of the corners of every geometry's
bounding box: the robot's reach. The :class:`Framing` it returns puts

- the floor grid perpendicular to gravity, under the robot: at the bottom of
  the geometry fixed to the world when there is some (a base standing on the
  floor: the UR5's, the Panda's), otherwise just below the lowest point the
  links reach (the paper's planar arms, which have no base geometry; a robot
  with a base does not count what it would reach below the floor). The grid is
  sized to the reach (18 to 44 cells of 1, 2 or 5 times a power of ten metres
  on a side) instead of meshcat's fixed 20 m one;
- meshcat's camera on the centre of the reach's bounding box, far enough that
  the bounding sphere fits meshcat's default field of view (75° vertically, so
  for any page at least as wide as it is tall) and that every grid line lies
  wholly in front of the camera (Chromium's WebGL on SwiftShader, with no GPU,
  draws no line with an end behind the camera: the old grid showed as a sliver).

Meshcat's orbit camera always turns about the world origin, so
:meth:`Framing.commands` shifts the drawn scene (``/meshcat``, grid and axes) by
minus the centre instead of moving the camera's target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from ..types import FloatArray
from ..validation import check_count

#: Vertical field of view of meshcat's default camera [deg] (``PerspectiveCamera(75, ...)``).
FIELD_OF_VIEW = 75.0
#: The bounding sphere's radius is enlarged by this factor before it is fitted to the view.
MARGIN = 1.1
#: Direction from the centre to the camera: azimuth from +x and elevation above the floor [deg].
AZIMUTH, ELEVATION = 37.0, 30.0
#: Gap between the lowest point and the grid [m] (no flicker where a base sits on it).
CLEARANCE = 1e-3
_REFINE = 32  # configurations tried near the lowest one, at each of three scales
_CAMERA = "/Cameras/default/rotated/<object>"
_LINE, _AXIS = 0.533, 0.267  # grey of meshcat's grid lines, and of its two central lines


@dataclass(frozen=True)
class Framing:
    """Where a robot's reach lies, and where the viewer puts its floor grid and camera.

    Positions are in the world frame of the robot's model.

    Attributes:
        center: Centre of the reach's axis-aligned bounding box [m], shape ``(3,)``:
            the point the camera looks at.
        radius: Radius of the sphere about ``center`` that holds the whole reach [m].
        up: Unit vector against gravity (``+z`` for a model without gravity).
        floor: Height of the grid along ``up`` [m]: ``p @ up == floor`` for its points ``p``.
        cell: Side of one square of the grid [m].
        half_size: Half the side of the square grid [m], a whole number of cells.
        eye: Position of the camera [m], shape ``(3,)``.
    """

    center: FloatArray
    radius: float
    up: FloatArray
    floor: float
    cell: float
    half_size: float
    eye: FloatArray

    def grid_corners(self) -> FloatArray:
        """The grid's corners [m], shape ``(4, 3)``, around ``center`` dropped onto the floor."""
        return _grid_corners(self.center, self.up, self.floor, self.half_size)

    def commands(self) -> list[dict[str, Any]]:
        """The meshcat commands that draw the grid and place the scene and the camera."""
        shift = np.eye(4)
        shift[:3, 3] = -self.center
        grid = np.eye(4)
        grid[:3, :3] = np.column_stack([*_basis(self.up), self.up])
        grid[:3, 3] = self.grid_corners().mean(axis=0)
        eye = self.eye - self.center  # three.js, and the camera's node, are y-up
        return [
            transform_command("/meshcat", shift),
            transform_command("/Axes", shift),
            {"type": "set_object", "path": "/Grid", "object": _grid(self.cell, self.half_size)},
            transform_command("/Grid", shift @ grid),
            {
                "type": "set_property",
                "path": _CAMERA,
                "property": "position",
                "value": [float(eye[0]), float(eye[2]), float(-eye[1])],
            },
        ]


def frame_robot(robot: Any, samples: int = 256, seed: int = 0) -> Framing:
    """The reach of a robot over its joint limits, and the grid and camera that frame it.

    Args:
        robot: A :class:`~fracpin.robots.robot.Robot` (uses ``model``, and
            ``visual_model``, else ``collision_model``, for the bounding boxes).
        samples: Configurations drawn uniformly within the joint limits (an
            infinite limit is taken as ±π), besides the neutral one. For a robot
            with no base, 96 more near the one that reaches lowest refine the floor.
        seed: Seed of the draw: the same robot and seed give the same framing.

    Returns:
        The :class:`Framing` (reach, floor grid and camera).
    """
    samples = check_count(samples, "samples")
    gravity = np.asarray(robot.model.gravity.linear, dtype=float)
    up = -gravity / np.linalg.norm(gravity) if np.linalg.norm(gravity) > 0 else np.eye(3)[2]
    cloud, floor = _reach(robot, up, samples, seed)
    center = 0.5 * (cloud.min(axis=0) + cloud.max(axis=0))
    radius = max(float(np.max(np.linalg.norm(cloud - center, axis=1))), 1e-2)
    cell = _nice(radius / 8.0)
    half_size = cell * math.ceil(MARGIN * radius / cell)
    across, along = _basis(up)
    azimuth, elevation = np.radians(AZIMUTH), np.radians(ELEVATION)
    view = np.cos(elevation) * (np.cos(azimuth) * across + np.sin(azimuth) * along)
    view = view + np.sin(elevation) * up
    sees_sphere = MARGIN * radius / math.sin(math.radians(FIELD_OF_VIEW) / 2.0)
    corners = _grid_corners(center, up, floor, half_size)
    grid_ahead = float(np.max((corners - center) @ view)) + 0.05 * radius
    distance = max(sees_sphere, grid_ahead)
    return Framing(center, radius, up, floor, cell, half_size, center + distance * view)


def transform_command(path: str, matrix: FloatArray) -> dict[str, Any]:
    """The meshcat ``set_transform`` command that puts node ``path`` at pose ``matrix`` (4×4)."""
    return {"type": "set_transform", "path": path, "matrix": matrix.T.ravel().tolist()}


def _reach(robot: Any, up: FloatArray, samples: int, seed: int) -> tuple[FloatArray, float]:
    """Points the robot reaches [m], shape ``(n, 3)``, and the floor's height along ``up`` [m]."""
    model: pin.Model = robot.model
    local: dict[int, list[FloatArray]] = {}
    for frame in model.frames:
        local.setdefault(int(frame.parentJoint), []).append(np.asarray(frame.placement.translation))
    fixed = [np.zeros((0, 3))]
    for geom in _geometries(robot):
        placement = np.asarray(geom.placement.homogeneous, dtype=float)
        points = _corners(geom) @ placement[:3, :3].T + placement[:3, 3]
        local.setdefault(int(geom.parentJoint), []).append(points)
        if int(geom.parentJoint) == 0:
            fixed.append(points)
    grouped = {j: np.vstack(p).reshape(-1, 3) for j, p in local.items()}
    data = model.createData()

    def points_at(q: FloatArray) -> FloatArray:
        pin.forwardKinematics(model, data, q)
        poses = [(np.asarray(data.oMi[j].rotation), data.oMi[j].translation) for j in grouped]
        return np.vstack([p @ r.T + t for p, (r, t) in zip(grouped.values(), poses, strict=True)])

    rng = np.random.default_rng(seed)
    low, high = _limits(model)
    drawn = [pin.normalize(model, q) for q in low + (high - low) * rng.random((samples, model.nq))]
    drawn.insert(0, pin.neutral(model))
    clouds = [points_at(q) for q in drawn]
    standing = np.vstack(fixed)
    if standing.size:  # a base stands on the floor; what would reach below it is left out
        floor = float(np.min(standing @ up)) - CLEARANCE
        cloud = np.vstack(clouds)
        return cloud[cloud @ up >= floor], floor
    best = int(np.argmin([np.min(c @ up) for c in clouds]))
    q_low, lowest = drawn[best], float(np.min(clouds[best] @ up))
    for scale in (0.1, 0.03, 0.01):  # no base: a local search for the lowest point
        for step in scale * (high - low) * rng.standard_normal((_REFINE, model.nq)):
            q = pin.normalize(model, np.clip(q_low + step, low, high))
            clouds.append(points_at(q))
            if float(np.min(clouds[-1] @ up)) < lowest:
                q_low, lowest = q, float(np.min(clouds[-1] @ up))
    return np.vstack(clouds), lowest - CLEARANCE


def _geometries(robot: Any) -> list[Any]:
    """The geometry objects drawn: the visual model's, else the collision model's."""
    for name in ("visual_model", "collision_model"):
        objects = list(getattr(getattr(robot, name, None), "geometryObjects", []) or [])
        if objects:
            return objects
    return []


def _corners(geom: Any) -> FloatArray:
    """Corners of a geometry's bounding box in its own frame [m] (its origin if it has none)."""
    shape: Any = getattr(geom, "geometry", None)
    try:
        shape.computeLocalAABB()
        low, high = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    except (AttributeError, RuntimeError, TypeError):
        return np.zeros((1, 3))
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        return np.zeros((1, 3))
    pick = np.array([[(k >> axis) & 1 for axis in range(3)] for k in range(8)], dtype=bool)
    return np.where(pick, high, low)


def _limits(model: pin.Model) -> tuple[FloatArray, FloatArray]:
    """Lower and upper joint limits, infinite ones taken as ±π."""
    low = np.clip(np.asarray(model.lowerPositionLimit, dtype=float), -np.pi, np.pi)
    high = np.clip(np.asarray(model.upperPositionLimit, dtype=float), -np.pi, np.pi)
    return low, np.maximum(high, low)


def _nice(length: float) -> float:
    """The largest of 1, 2 or 5 times a power of ten that is at most ``length``."""
    power = 10.0 ** math.floor(math.log10(length))
    return max(step * power for step in (1.0, 2.0, 5.0) if step * power <= length * (1 + 1e-12))


def _grid_corners(center: FloatArray, up: FloatArray, floor: float, half: float) -> FloatArray:
    middle = center - (float(center @ up) - floor) * up
    across, along = _basis(up)
    signs = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]])
    return middle + half * (signs[:, :1] * across + signs[:, 1:] * along)


def _basis(up: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors that, with ``up``, make a right-handed frame (the first near +x)."""
    seed = np.eye(3)[0] if abs(up[0]) < 0.9 else np.eye(3)[1]
    across = seed - (seed @ up) * up
    across /= np.linalg.norm(across)
    return across, np.cross(up, across)


def _grid(cell: float, half_size: float) -> dict[str, Any]:
    """Meshcat object of a square grid in the xy plane, ``half_size`` from its centre [m]."""
    count = round(half_size / cell)
    ticks = cell * np.arange(-count, count + 1)
    ends = np.full_like(ticks, half_size)
    along_x = np.stack([-ends, ticks, ticks * 0, ends, ticks, ticks * 0], axis=1)
    along_y = np.stack([ticks, -ends, ticks * 0, ticks, ends, ticks * 0], axis=1)
    position = np.vstack([along_x, along_y]).reshape(-1, 3)
    grey = np.where(np.abs(np.tile(np.repeat(ticks, 2), 2)) < 0.5 * cell, _AXIS, _LINE)
    color = np.repeat(grey[:, None], 3, axis=1)
    lines = mg.LineSegments(
        mg.PointsGeometry(position.T.astype(np.float32), color.T.astype(np.float32)),
        mg.LineBasicMaterial(vertexColors=True),
    )
    data: dict[str, Any] = lines.lower()
    return data
