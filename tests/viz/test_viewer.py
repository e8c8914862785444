"""MeshcatViewer without a browser: server lifecycle, loopback binding, export, fallbacks."""

from __future__ import annotations

import subprocess
import sys
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import fracpin as fp
from _viz_helpers import free_port, listening_addresses, running
from fracpin.viz import MeshcatViewer, html_commands

SHARE = Path(pin.__file__).resolve().parents[4] / "share"
PANDA_URDF = SHARE / "example-robot-data/robots/panda_description/urdf/panda.urdf"
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="module")
def planar() -> fp.Robot:
    return fp.load_robot("planar_2link")


@pytest.fixture(scope="module")
def panda() -> fp.Robot:
    return fp.load_robot("panda")


def motion(robot: fp.Robot, duration: float = 1.0, dt: float = 0.01) -> SimpleNamespace:
    t = np.arange(0.0, duration + dt / 2, dt)
    q = np.tile(robot.neutral(), (t.size, 1))
    q[:, 0] += np.sin(3.0 * t)
    return SimpleNamespace(t=t, q=q, q_d=q + 0.2)


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_server_listens_on_loopback_only_and_stops_on_close(planar: fp.Robot) -> None:
    """The private server listens (web page and zmq) on 127.0.0.1 only and is gone after close."""
    with MeshcatViewer(planar) as viewer:
        pid = viewer.server_pid
        assert pid is not None
        assert running(pid)
        addresses = listening_addresses(pid)
        assert len(addresses) == 2, addresses  # zmq + http/websocket
        assert set(addresses) == {"127.0.0.1"}
        assert viewer.url.startswith("http://127.0.0.1:")
    assert not running(pid)
    viewer.close()  # idempotent


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs Linux /proc")
def test_server_does_not_outlive_its_python_process(planar: fp.Robot) -> None:
    """A process killed without closing its viewer leaves no meshcat server behind."""
    code = (
        "import os, fracpin as fp\n"
        "v = fp.viz.MeshcatViewer(fp.load_robot('planar_2link'))\n"
        "print(v.server_pid, flush=True)\n"
        "os._exit(0)\n"  # no close, no atexit, no finalizer
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    pid = int(out.stdout.split()[-1])
    deadline = time.monotonic() + 10.0
    while running(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not running(pid)


def test_unreachable_server_raises_viewer_error_quickly(planar: fp.Robot) -> None:
    """A zmq_url with no server behind it raises ViewerError within about the timeout."""
    start = time.perf_counter()
    with pytest.raises(fp.ViewerError, match="no meshcat server answered"):
        MeshcatViewer(planar, zmq_url=f"tcp://127.0.0.1:{free_port()}", timeout=0.5)
    assert time.perf_counter() - start < 3.0
    with pytest.raises(fp.ViewerError, match="zmq_url"):
        MeshcatViewer(planar, zmq_url="not a url", timeout=0.5)


def test_server_gone_mid_session_raises_viewer_error_at_once(planar: fp.Robot) -> None:
    """If the private server dies, the next call raises ViewerError instead of hanging."""
    with MeshcatViewer(planar, timeout=5.0) as viewer:
        viewer._server.process.kill()
        viewer._server.process.wait()
        start = time.perf_counter()
        with pytest.raises(fp.ViewerError, match="no meshcat server answered"):
            viewer.display(planar.neutral())
        assert time.perf_counter() - start < 2.0
        viewer.to_html  # noqa: B018 - the recorded scene is still there


def test_viewer_connects_to_an_existing_server(planar: fp.Robot) -> None:
    """A second viewer given the first one's zmq_url draws into the same server."""
    with MeshcatViewer(planar) as owner:
        zmq_url = owner._connection.zmq_url  # the server it started
        with MeshcatViewer(planar, zmq_url=zmq_url) as guest:
            assert guest.server_pid is None
            assert guest.url == owner.url
            guest.display(planar.neutral())


def test_display_places_nodes_at_forward_kinematics(planar: fp.Robot) -> None:
    """display(q) sends each node the pose oMi(q) * placement that Pinocchio computes."""
    viewer = MeshcatViewer(planar, server=False)
    q = np.array([0.3, -1.1])
    viewer.display(q)
    data = planar.model.createData()
    pin.forwardKinematics(planar.model, data, q)
    sent = {
        key[1]: umsgpack.unpackb(packed)
        for key, packed in viewer._recorder.commands.items()
        if key[0] == "set_transform"
    }
    checked = 0
    for node in viewer._robot.nodes:
        expected = data.oMi[node.joint].homogeneous @ node.placement
        matrix = np.array(sent[viewer._robot.path(node).lower()]["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(matrix, expected, atol=1e-12)
        checked += 1
    assert checked == 3  # two cylinders and the tip sphere of the bundled URDF


def test_display_rejects_bad_configuration(planar: fp.Robot) -> None:
    """Wrong robot, q of the wrong size or with NaN, bad speed or run: a FracpinError naming it."""
    viewer = MeshcatViewer(planar, server=False)
    with pytest.raises(fp.DimensionError, match="q"):
        viewer.display(np.zeros(3))
    with pytest.raises(fp.NonFiniteError):
        viewer.display([np.nan, 0.0])
    with pytest.raises(fp.ParameterError, match="robot must be"):
        MeshcatViewer("panda", server=False)
    with pytest.raises(fp.ParameterError, match="speed"):
        viewer.play(motion(planar), speed=0.0)
    with pytest.raises(fp.DimensionError, match=r"result\.q"):
        viewer.play(SimpleNamespace(t=np.arange(3.0), q=np.zeros((4, 2))))


def test_html_export_holds_meshes_and_animation(panda: fp.Robot, tmp_path: Path) -> None:
    """The HTML inlines the viewer script, every Panda mesh, the ghost and a full animation."""
    viewer = MeshcatViewer(panda, server=False)
    result = motion(panda, duration=2.0)
    duration = viewer.play(result, speed=2.0, fps=20.0)
    assert duration == pytest.approx(1.0)
    path = viewer.to_html(tmp_path / "run.html")
    text = path.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text  # the viewer script is inlined...
    assert "<script src" not in text  # ...and nothing is loaded from elsewhere
    assert path.stat().st_size < 8e6  # gzip: 15 MB before compression
    commands = html_commands(path)
    objects = [c for c in commands if c["type"] == "set_object"]
    dae = [c for c in objects if c["object"]["object"].get("format") == "dae"]
    link0 = SHARE / "example-robot-data/robots/panda_description/meshes/visual/link0.dae"
    assert any(c["object"]["object"]["data"] == link0.read_text() for c in dae)
    assert len(dae) == len(panda.visual_model.geometryObjects)
    ghosts = [c for c in objects if c["path"].startswith("/meshcat/fracpin/ghost/")]
    assert len(ghosts) == len(panda.collision_model.geometryObjects)
    assert ghosts[0]["object"]["materials"][0]["opacity"] < 1.0
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"]["play"] is True
    clips = animation["animations"]
    assert len(clips) == len(viewer._robot.nodes) + len(viewer._ghost.nodes)
    for clip in clips:
        times = [key["time"] for key in clip["clip"]["tracks"][0]["keys"]]
        assert times == list(range(21))  # 1 s of playback at 20 frames per second
        assert clip["clip"]["fps"] == 20.0
    assert commands.index(animation) == len(commands) - 1  # replayed after every object


def test_html_export_frames_the_reach(planar: fp.Robot, tmp_path: Path) -> None:
    """The export replays the viewer's framing: its grid, the scene's shift and the camera."""
    viewer = MeshcatViewer(planar, server=False)
    framed = {(c["type"], c["path"]): c for c in viewer.framing.commands()}
    exported = {
        (c["type"], c["path"]): c for c in html_commands(viewer.to_html(tmp_path / "a.html"))
    }
    for key in (
        ("set_transform", "/meshcat"),
        ("set_transform", "/Grid"),
        ("set_property", "/Cameras/default/rotated/<object>"),
    ):
        assert exported[key] == framed[key]
    assert exported["set_object", "/Grid"]["object"]["object"]["type"] == "LineSegments"
    assert viewer.framing.floor < -0.08  # under the tip ball (radius 8 cm) of the horizontal arm


def test_animation_frames_follow_the_motion(planar: fp.Robot) -> None:
    """Frame k of the animation shows the sample nearest to t0 + k speed / fps."""
    viewer = MeshcatViewer(planar, server=False)
    result = motion(planar, duration=1.0, dt=0.001)
    viewer.play(result, speed=0.5, fps=10.0, ghost=False)
    (packed,) = [p for k, p in viewer._recorder.commands.items() if k[0] == "set_animation"]
    clips = umsgpack.unpackb(packed)["animations"]
    node = viewer._robot.nodes[-1]
    (clip,) = [c for c in clips if c["path"] == viewer._robot.path(node).lower()]
    position = next(t for t in clip["clip"]["tracks"] if t["name"] == ".position")
    assert len(position["keys"]) == 21  # 1 s of motion at half speed, 10 frames per second
    data = planar.model.createData()
    for key in position["keys"]:
        pin.forwardKinematics(planar.model, data, result.q[round(key["time"] * 0.05 / 0.001)])
        expected = (data.oMi[node.joint].homogeneous @ node.placement)[:3, 3]
        np.testing.assert_allclose(key["value"], expected, atol=1e-12)


def _panda_copy(tmp_path: Path, drop: str) -> Path:
    text = PANDA_URDF.read_text().replace(f"{drop}/link3.", f"{drop}/missing3.")
    assert "missing3" in text
    path = tmp_path / "panda_missing.urdf"
    path.write_text(text)
    return path


def test_missing_visual_mesh_warns_and_uses_collision_geometry(tmp_path: Path) -> None:
    """A missing visual mesh of link 3 is drawn with link 3's collision mesh, with a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fp.FracpinWarning)  # the robot's own warning
        robot = fp.Robot.from_urdf(
            _panda_copy(tmp_path, "visual"), package_dirs=[str(SHARE)], locked_joints=FINGERS
        )
        robot.visual_model  # noqa: B018 - built (and warned about) here
    with pytest.warns(fp.FracpinWarning, match="collision geometry instead") as caught:
        viewer = MeshcatViewer(robot, server=False)
    assert "missing3.dae" in str(caught[0].message)  # the warning names the missing file
    joint3 = robot.model.getJointId("panda_joint3")
    names = [n.name for n in viewer._robot.nodes if n.joint == joint3]
    assert names
    assert all(name.startswith("collision_") for name in names)
    assert all(n.name.startswith("visual_") for n in viewer._robot.nodes if n.joint != joint3)


def test_missing_visual_and_collision_meshes_fall_back_to_simple_shapes(tmp_path: Path) -> None:
    """With both meshes of link 3 missing, joint 3 is drawn as a sphere and a cylinder."""
    text = _panda_copy(tmp_path, "visual").read_text().replace("collision/link3.", "collision/x3.")
    path = tmp_path / "panda_missing_both.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fp.FracpinWarning)
        robot = fp.Robot.from_urdf(path, package_dirs=[str(SHARE)], locked_joints=FINGERS)
        robot.visual_model, robot.collision_model  # noqa: B018
    with pytest.warns(fp.FracpinWarning, match="simple shapes"):
        viewer = MeshcatViewer(robot, server=False)
    joint3 = robot.model.getJointId("panda_joint3")
    (node,) = [n for n in viewer._robot.nodes if n.joint == joint3]
    kinds = [part["geometries"][0]["type"] for part in node.parts]
    assert kinds == ["SphereGeometry", "CylinderGeometry"]


def test_robot_without_geometry_is_drawn_as_sticks(planar: fp.Robot) -> None:
    """No geometry model at all: every moving joint still gets a shape, with a warning."""
    bare = SimpleNamespace(name="bare", model=planar.model, visual_model=None, collision_model=None)
    with pytest.warns(fp.FracpinWarning, match="no visual geometry"):
        viewer = MeshcatViewer(bare, server=False)
    assert {n.joint for n in viewer._robot.nodes} >= {1, 2}
