"""frame_robot: the floor grid under the robot, a camera that sees its whole reach."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import fracpin as fp
from fracpin.viz.framing import FIELD_OF_VIEW, Framing, frame_robot

ROBOTS = ["planar_2link", "planar_2link_vertical", "ur5", "panda"]


@pytest.fixture(scope="module", params=ROBOTS)
def framed(request: pytest.FixtureRequest) -> tuple[fp.Robot, Framing]:
    robot = fp.load_robot(request.param)
    return robot, frame_robot(robot)


def reach(robot: fp.Robot, count: int = 300, seed: int = 12345) -> np.ndarray:
    """Frame origins and geometry-box corners over configurations of another seed (pin's FK).

    For a robot with a base (geometry fixed to the world) the points under the
    base's bottom are left out: the floor is there.
    """
    model, geometry = robot.model, robot.visual_model
    data, geometry_data = model.createData(), geometry.createData()
    rng = np.random.default_rng(seed)
    low = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    high = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    corners = []
    for geom in geometry.geometryObjects:
        geom.geometry.computeLocalAABB()
        box = geom.geometry.aabb_local
        corners.append(
            np.array(
                [[(box.max_ if k >> a & 1 else box.min_)[a] for a in range(3)] for k in range(8)]
            )
        )
    points, base = [], []
    for q in low + (high - low) * rng.random((count, model.nq)):
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        points += [frame.translation for frame in data.oMf]
        for box, pose, geom in zip(
            corners, geometry_data.oMg, geometry.geometryObjects, strict=True
        ):
            points += list(box @ pose.rotation.T + pose.translation)
            if geom.parentJoint == 0:
                base += list(box @ pose.rotation.T + pose.translation)
    points = np.array(points)
    return points[points[:, 2] >= np.min(np.array(base)[:, 2])] if base else points


def camera(framing: Framing) -> tuple[np.ndarray, np.ndarray]:
    """The target and the eye the meshcat commands set, in the robot's world frame [m]."""
    commands = {(c["type"], c["path"]): c for c in framing.commands()}
    shift = np.array(commands["set_transform", "/meshcat"]["matrix"]).reshape(4, 4).T
    x, y, z = commands["set_property", "/Cameras/default/rotated/<object>"]["value"]
    target = -shift[:3, 3]  # meshcat's orbit camera looks at the origin of the shifted scene
    return target, target + np.array([x, -z, y])


def test_planar_arms_grid_is_below_their_lowest_point() -> None:
    """The grid lies below the lowest point of the planar arms (l1 + l2 + tip ball), within 5 cm."""
    lowest = {"planar_2link": -0.08, "planar_2link_vertical": -(1.0 + 0.6 + 0.08)}
    for name, bottom in lowest.items():
        framing = frame_robot(fp.load_robot(name))
        np.testing.assert_allclose(framing.up, [0.0, 0.0, 1.0])
        assert bottom - 0.05 < framing.floor <= bottom


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_robot_with_a_base_stands_on_the_grid(name: str) -> None:
    """A robot with geometry fixed to the world stands on the grid: 0 to 5 mm under its base."""
    robot = fp.load_robot(name)
    framing = frame_robot(robot)
    bases = [g for g in robot.visual_model.geometryObjects if g.parentJoint == 0]
    assert bases
    bottom = min(
        float(np.min(g.geometry.vertices() @ g.placement.rotation[2] + g.placement.translation[2]))
        for g in bases
    )
    assert bottom - 5e-3 <= framing.floor <= bottom


def test_grid_lies_under_the_whole_reach(framed: tuple[fp.Robot, Framing]) -> None:
    """The grid's square covers where the robot reaches, seen from above, and is flat."""
    robot, framing = framed
    corners = framing.grid_corners()
    np.testing.assert_allclose(corners @ framing.up, framing.floor, atol=1e-12)
    middle = corners.mean(axis=0)
    points = reach(robot) - middle
    across, along = corners[0] - corners[3], corners[0] - corners[1]
    for side in (across, along):
        assert np.max(np.abs(points @ side / np.linalg.norm(side))) <= framing.half_size
    cells = framing.half_size / framing.cell
    assert cells == pytest.approx(round(cells), abs=1e-9)
    mantissa = framing.cell / 10 ** math.floor(math.log10(framing.cell))
    assert round(mantissa, 9) in (1.0, 2.0, 5.0)


def test_camera_looks_at_the_reach_centre_and_sees_it_all(framed: tuple[fp.Robot, Framing]) -> None:
    """The camera aims at the reach's centre; its bounding sphere and every point are in view."""
    robot, framing = framed
    target, eye = camera(framing)
    np.testing.assert_allclose(target, framing.center, atol=1e-12)
    np.testing.assert_allclose(eye, framing.eye, atol=1e-12)
    points = reach(robot)
    box_centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    assert np.linalg.norm(box_centre - framing.center) < 0.05 * framing.radius
    half = math.radians(FIELD_OF_VIEW) / 2.0
    distance = float(np.linalg.norm(eye - target))
    assert framing.radius <= distance * math.sin(half)  # the whole bounding sphere is in view
    rays = points - eye
    cosine = rays @ (target - eye) / (np.linalg.norm(rays, axis=1) * distance)
    assert np.degrees(np.arccos(np.clip(cosine.min(), -1, 1))) < FIELD_OF_VIEW / 2.0


def test_every_grid_line_is_in_front_of_the_camera(framed: tuple[fp.Robot, Framing]) -> None:
    """All four grid corners lie in front of the camera (WebGL drops lines that pass behind it)."""
    _, framing = framed
    forward = (framing.center - framing.eye) / np.linalg.norm(framing.center - framing.eye)
    assert np.min((framing.grid_corners() - framing.eye) @ forward) > 0.01


def test_grid_object_is_a_square_of_cells_in_the_floor_plane() -> None:
    """The /Grid object: 2 (2n + 1) segments, z = 0, |x|, |y| <= half_size, cell apart."""
    framing = frame_robot(fp.load_robot("planar_2link"))
    grid = next(c for c in framing.commands() if c["type"] == "set_object")
    assert grid["path"] == "/Grid"
    packed = grid["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    position = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    count = round(framing.half_size / framing.cell)
    assert position.shape == (2 * 2 * (2 * count + 1), 3)
    np.testing.assert_allclose(position[:, 2], 0.0)
    assert np.abs(position[:, :2]).max() == pytest.approx(framing.half_size, rel=1e-6)
    ticks = np.unique(np.round(position[0::2, 1] / framing.cell, 4))
    np.testing.assert_allclose(ticks, np.arange(-count, count + 1))


def test_floor_is_perpendicular_to_gravity() -> None:
    """With gravity along -y the grid lies in a plane y = const, below every point reached."""
    robot = fp.load_robot("planar_2link")
    model = pin.Model(robot.model)
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0, 0.0, 0.0, 0.0]))
    turned = SimpleNamespace(model=model, visual_model=robot.visual_model, collision_model=None)
    framing = frame_robot(turned)
    np.testing.assert_allclose(framing.up, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(framing.grid_corners()[:, 1], framing.floor)
    assert framing.floor <= np.min(reach(robot)[:, 1])
    assert framing.eye[1] > framing.center[1]  # the camera looks down on the floor


def test_robot_without_geometry_is_framed_by_its_frames() -> None:
    """With no geometry the reach is the frames' positions; the same seed, the same framing."""
    robot = fp.load_robot("planar_2link")
    bare = SimpleNamespace(model=robot.model, visual_model=None, collision_model=None)
    framing = frame_robot(bare, samples=64, seed=3)
    assert 0.9 < framing.radius < 1.1  # joint2 1 m from the base; no frame on link 2
    assert framing.floor == pytest.approx(-1e-3)
    again = frame_robot(bare, samples=64, seed=3)
    np.testing.assert_array_equal(again.eye, framing.eye)
