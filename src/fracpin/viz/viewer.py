"""Meshcat viewer: the robot in a browser, its recorded motion, and an HTML export.

:class:`MeshcatViewer` draws a robot from its Pinocchio geometry models (the
URDF's meshes, ``package://`` already resolved by :class:`~fracpin.robots.robot.Robot`;
``.dae``, ``.stl`` and ``.obj`` files and the URDF primitives). Every command
is both sent to a meshcat server, when there is one, and recorded, so
:meth:`MeshcatViewer.to_html` writes one self-contained HTML file (meshcat's
JavaScript viewer, the meshes and the animation inlined) that any browser
opens with no server. Both show the floor grid under the robot and a camera
that sees its whole reach (:mod:`.framing`).

The server the viewer starts listens on 127.0.0.1 only (web page and ZeroMQ
socket), belongs to the viewer, and stops when the viewer is closed, when the
viewer is garbage-collected, or when the Python process that started it ends.

Example:
    >>> import fracpin as fp
    >>> robot = fp.load_robot("panda")
    >>> with fp.viz.MeshcatViewer(robot) as viewer:   # doctest: +SKIP
    ...     viewer.play(result)                         # actual motion + ghost of q_d
    ...     viewer.to_html("run.html")
"""

from __future__ import annotations

import os
import warnings
import weakref
import webbrowser
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation, AnimationFrameVisualizer
from meshcat.commands import SetAnimation
from meshcat.path import Path as NodePath

from ..errors import DimensionError, FracpinWarning, ParameterError, ViewerError
from ..validation import as_array, as_vector, positive_scalar
from .framing import frame_robot, transform_command
from .geometry import Node, robot_nodes
from .html import CommandRecorder, html_commands, write_html
from .server import LOOPBACK, connect, shutdown

__all__ = ["LOOPBACK", "MeshcatViewer", "html_commands"]

_ROOT = NodePath(("meshcat", "fracpin"))
_GHOST_COLOR = 0x3B82F6
_GHOST_OPACITY = 0.35


@dataclass
class _Scene:
    """The drawn nodes of one robot copy (actual robot or ghost) under one root."""

    root: NodePath
    nodes: list[Node] = field(default_factory=list)

    def path(self, node: Node) -> NodePath:
        return self.root.append(node.name)


class MeshcatViewer:
    """Show a robot in meshcat, animate a recorded run, export it as one HTML file.

    Args:
        robot: A :class:`~fracpin.robots.robot.Robot` (uses ``model``, ``visual_model``,
            ``collision_model`` and ``name``).
        zmq_url: ZeroMQ address of a running meshcat server (for example
            ``"tcp://127.0.0.1:6000"`` from ``meshcat-server``; note that
            meshcat's own server serves its page on every interface). ``None``
            starts a private server on 127.0.0.1 only, that :meth:`close` stops.
        open: Open the viewer's page in the default web browser (never when
            the environment variable ``FRACPIN_NO_BROWSER=1`` is set).
        server: With ``zmq_url=None``, ``False`` starts no server: commands are
            only recorded, for :meth:`to_html`.
        timeout: How long to wait for a server to start or answer [s].

    Attributes:
        framing: The robot's reach and where the floor grid and the camera are
            put to frame it (:func:`~fracpin.viz.framing.frame_robot`).

    Raises:
        ViewerError: The server did not start or does not answer within ``timeout``.

    A visual mesh that is missing or unreadable is replaced by the collision
    geometry of the same body, or by simple shapes (a sphere at each joint and
    a cylinder to each child joint), with a :class:`~fracpin.errors.FracpinWarning`.
    """

    def __init__(
        self,
        robot: Any,
        zmq_url: str | None = None,
        open: bool = False,
        *,
        server: bool = True,
        timeout: float = 5.0,
    ) -> None:
        model = getattr(robot, "model", None)
        if not isinstance(model, pin.Model):
            raise ParameterError(
                f"robot must be a fracpin Robot, not {type(robot).__name__}",
                name="robot",
                value=type(robot).__name__,
                expected="fracpin.Robot",
            )
        self.robot = robot
        self.model: pin.Model = model
        self._data = self.model.createData()
        self.timeout = positive_scalar(timeout, "timeout")
        self._recorder = CommandRecorder()
        self._connection, self._server = connect(zmq_url, server, self.timeout)
        self._finalizer = weakref.finalize(self, shutdown, self._connection, self._server)
        try:
            nodes, problems = robot_nodes(robot, prefer="visual")
            missing = list(getattr(robot, "missing_meshes", []) or [])
            if problems and missing:
                problems.insert(0, f"mesh file(s) not found: {', '.join(missing[:3])}")
            if problems:
                warnings.warn(
                    f"robot {getattr(robot, 'name', '?')!r}: " + "; ".join(problems),
                    FracpinWarning,
                    stacklevel=2,
                )
            self._robot = _Scene(_ROOT.append("robot"), nodes)
            self._ghost: _Scene | None = None
            self._send_scene(self._robot)
            self.framing = frame_robot(robot)
            for command in self.framing.commands():
                self._send(command)
            self.display(pin.neutral(self.model))
        except BaseException:
            self.close()
            raise
        if open:
            self.open()

    # -- lifecycle ---------------------------------------------------------------
    def close(self) -> None:
        """Disconnect and stop the private server (idempotent)."""
        self._finalizer()

    def __enter__(self) -> MeshcatViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def url(self) -> str:
        """The viewer page (``http://127.0.0.1:PORT/static/``) of the connected server."""
        if self._connection is None or not self._finalizer.alive:
            raise ViewerError("this viewer has no meshcat server (server=False or closed)")
        return self._connection.web_url

    @property
    def server_pid(self) -> int | None:
        """Process id of the private server, or ``None`` when this viewer started none."""
        return None if self._server is None else self._server.pid

    @property
    def server_start_time(self) -> float | None:
        """Seconds the private server took to start, or ``None``."""
        return None if self._server is None else self._server.start_time

    def open(self) -> None:
        """Open the viewer page in the web browser, unless ``FRACPIN_NO_BROWSER=1``."""
        if os.environ.get("FRACPIN_NO_BROWSER", "") not in ("", "0"):
            return
        webbrowser.open(self.url, new=2)

    # -- drawing -------------------------------------------------------------------
    def _send(self, data: dict[str, Any]) -> None:
        packed = umsgpack.packb(data)
        self._recorder.record(data, packed)
        if self._connection is not None and self._finalizer.alive:
            self._connection.request(
                [data["type"].encode(), data["path"].encode(), packed], max(self.timeout, 10.0)
            )

    def _send_scene(self, scene: _Scene) -> None:
        for node in scene.nodes:
            for index, part in enumerate(node.parts):
                path = scene.path(node).append(f"part{index}")
                self._send({"type": "set_object", "path": path.lower(), "object": part})

    def _poses(self, q: np.ndarray, nodes: list[Node]) -> list[np.ndarray]:
        pin.forwardKinematics(self.model, self._data, q)
        return [self._data.oMi[node.joint].homogeneous @ node.placement for node in nodes]

    def display(self, q: Any) -> None:
        """Draw the robot at configuration ``q`` (shape ``(nq,)``)."""
        q = as_vector(q, self.model.nq, "q")
        for node, pose in zip(self._robot.nodes, self._poses(q, self._robot.nodes), strict=True):
            self._send(transform_command(self._robot.path(node).lower(), pose))

    def play(
        self,
        result: Any,
        speed: float = 1.0,
        *,
        fps: float = 30.0,
        ghost: bool = True,
        repetitions: int = 1,
    ) -> float:
        """Animate a run: the actual motion ``result.q``, and ``result.q_d`` as a ghost.

        The animation is sent to the browser, which plays it on its own (this
        call does not block), and is kept for :meth:`to_html`.

        Args:
            result: A :class:`~fracpin.simulation.result.SimulationResult` (``t``, ``q`` and
                optionally ``q_d``), or anything with those arrays.
            speed: Playback speed (2.0 plays twice as fast as real time).
            fps: Frames per second of the animation [1/s].
            ghost: Draw the desired trajectory as a translucent robot.
            repetitions: How many times the browser plays the animation.

        Returns:
            The duration of the animation [s].
        """
        speed = positive_scalar(speed, "speed")
        fps = positive_scalar(fps, "fps")
        t = as_array(getattr(result, "t", ()), (None,), "result.t")
        if t.size == 0 or np.any(np.diff(t) <= 0.0):
            raise ParameterError(
                "result.t must be a non-empty, strictly increasing time vector [s]",
                name="result.t",
                value=t[:5],
                expected="increasing",
            )
        q = as_array(getattr(result, "q", ()), (t.size, None), "result.q")
        if q.shape[1] != self.model.nq:
            raise DimensionError(
                f"result.q has {q.shape[1]} coordinates per sample but robot "
                f"{getattr(self.robot, 'name', '?')!r} has nq = {self.model.nq}: "
                "was the run recorded with another robot?",
                name="result.q",
                expected=(t.size, self.model.nq),
                got=q.shape,
            )
        scenes: list[tuple[_Scene, np.ndarray]] = [(self._robot, q)]
        q_d = getattr(result, "q_d", None)
        if ghost and q_d is not None:
            scenes.append((self._ghost_scene(), as_array(q_d, q.shape, "result.q_d")))
        frames = int(np.floor((t[-1] - t[0]) / speed * fps + 1e-9)) + 1
        samples = np.searchsorted(t, t[0] + np.arange(frames) * speed / fps)
        samples = np.clip(samples, 0, t.size - 1)
        animation = Animation(default_framerate=fps)
        for scene, configurations in scenes:
            for frame, sample in enumerate(samples):
                poses = self._poses(configurations[sample], scene.nodes)
                for node, pose in zip(scene.nodes, poses, strict=True):
                    AnimationFrameVisualizer(animation, scene.path(node), frame).set_transform(pose)
            for node, pose in zip(
                scene.nodes, self._poses(configurations[0], scene.nodes), strict=True
            ):
                self._send(transform_command(scene.path(node).lower(), pose))
        command = SetAnimation(animation, play=True, repetitions=int(repetitions)).lower()
        self._send(command)
        return (frames - 1) / fps

    def set_visible(self, robot: bool | None = None, ghost: bool | None = None) -> None:
        """Show or hide the robot and the ghost of the desired motion (None: unchanged)."""
        for scene, flag in ((self._robot, robot), (self._ghost, ghost)):
            if flag is not None and scene is not None:
                self._send(
                    {
                        "type": "set_property",
                        "path": scene.root.lower(),
                        "property": "visible",
                        "value": bool(flag),
                    }
                )

    def _ghost_scene(self) -> _Scene:
        if self._ghost is None:
            material = mg.MeshPhongMaterial(
                color=_GHOST_COLOR, transparent=True, opacity=_GHOST_OPACITY, depthWrite=False
            )
            nodes, _ = robot_nodes(self.robot, prefer="collision", material=material)
            self._ghost = _Scene(_ROOT.append("ghost"), nodes)
            self._send_scene(self._ghost)
        return self._ghost

    # -- export ---------------------------------------------------------------------
    def to_html(self, path: str | os.PathLike[str]) -> Path:
        """Write the scene and its animation as one self-contained HTML file.

        The file inlines meshcat's viewer script, every mesh and the animation
        of the last :meth:`play`; it opens in a browser with no server.

        Args:
            path: Output file (written to a temporary file, then renamed).

        Returns:
            The path written.
        """
        title = f"fracpin: {getattr(self.robot, 'name', 'robot')}"
        return write_html(path, self._recorder.ordered(), title)
