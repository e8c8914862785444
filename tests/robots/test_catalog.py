"""Tests for fracpin.robots.catalog: robots by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fracpin as fp
from fracpin.errors import UnknownRobotError
from fracpin.robots.catalog import bundled_robots, robot_urdf_path

REQUIRED = ["panda", "ur3", "ur5", "ur10", "xarm7", "kinova", "z1", "so100", "double_pendulum"]


def test_required_names_are_available():
    """Every arm the issue names is listed, and the bundled URDFs come first."""
    names = fp.available_robots()
    assert set(REQUIRED) <= set(names)
    assert names[:3] == ["planar_2link", "planar_2link_vertical", "rrp_3dof"]
    assert len(names) == len(set(names))


@pytest.mark.parametrize("name", fp.available_robots())
def test_every_available_robot_loads_as_a_fixed_base_arm(name):
    """Each listed name loads with finite, positive definite M and no free-flyer joint."""
    robot = fp.load_robot(name)
    assert robot.name == name
    assert robot.nv >= 1
    assert all(
        j.shortname() not in ("JointModelFreeFlyer", "JointModelPlanar")
        for j in robot.model.joints[1:]
    )
    M = robot.mass_matrix(robot.random_configuration(0))
    assert np.linalg.eigvalsh(M).min() > 0


def test_every_bundled_urdf_has_complete_limits():
    """Every bundled URDF gives finite position, velocity and effort limits."""
    for name in bundled_robots():
        robot = fp.load_robot(name)
        for values in (robot.lower_limits, robot.upper_limits):
            assert np.all(np.isfinite(values)), name
        assert np.all(np.isfinite(robot.velocity_limits)), name
        assert np.all(np.isfinite(robot.effort_limits)), name


def test_bundled_urdfs_are_package_data():
    """Bundled URDFs are found inside the installed package, not the repository root."""
    paths = bundled_robots()
    assert set(paths) == {"planar_2link", "planar_2link_vertical", "rrp_3dof"}
    package = Path(fp.__file__).parent
    assert all(path.parent.resolve() == (package / "urdf").resolve() for path in paths.values())


def test_panda_is_the_7_joint_arm_by_default():
    """Panda has 7 joints (fingers locked) unless locked_joints says otherwise."""
    arm = fp.load_robot("panda")
    assert arm.nv == 7
    assert all("finger" not in joint for joint in arm.joint_names)


def test_panda_keeps_fingers_or_locks_other_joints():
    """locked_joints=[] keeps both fingers; a list locks exactly those joints."""
    assert fp.load_robot("panda", locked_joints=[]).nv == 9
    fingers = ["panda_finger_joint1", "panda_finger_joint2"]
    six = fp.load_robot("panda", locked_joints=[*fingers, "panda_joint7"])
    assert six.nv == 6
    assert "panda_joint7" not in six.joint_names


def test_unknown_name_lists_known_robots():
    """An unknown name gives UnknownRobotError listing the known names."""
    with pytest.raises(UnknownRobotError) as info:
        fp.load_robot("pandaa")
    assert info.value.name == "pandaa"
    assert "panda" in info.value.available
    assert "planar_2link" in str(info.value)


def test_urdf_path_of_example_robot_data_arm():
    """robot_urdf_path points into example-robot-data's share folder."""
    path = robot_urdf_path("ur5")
    assert path.is_file()
    assert "example-robot-data" in str(path)


def test_options_are_passed_to_from_urdf():
    """Keyword arguments reach Robot.from_urdf (here name= and armature=)."""
    robot = fp.load_robot("planar_2link", name="arm", armature=[0.1, 0.1])
    assert robot.name == "arm"
    np.testing.assert_allclose(robot.armature, 0.1)


@pytest.mark.parametrize(
    ("typed", "suggested"),
    [("pnada", ["panda"]), ("UR5", ["ur5"]), ("ur55", ["ur5"]), ("Planar_2Link", ["planar_2link"])],
)
def test_unknown_name_suggests_the_closest(typed, suggested):
    """A misspelt or wrongly-cased name is answered with the closest names, case-insensitively."""
    with pytest.raises(UnknownRobotError) as info:
        fp.load_robot(typed)
    assert info.value.suggestions[: len(suggested)] == suggested
    assert f"did you mean {suggested[0]!r}" in str(info.value)


def test_far_name_suggests_nothing():
    """A name close to none of the robots gets no "did you mean"."""
    with pytest.raises(UnknownRobotError) as info:
        fp.load_robot("zzzzzzzz")
    assert info.value.suggestions == []
    assert "did you mean" not in str(info.value)
