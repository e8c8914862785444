"""Meshcat views of robots and recorded runs, live in the browser or as one HTML file.

- :class:`MeshcatViewer` (:mod:`.viewer`): ``display(q)``, ``play(result)``
  with the desired motion as a translucent ghost, ``to_html(path)``.
- :mod:`.server`: the private meshcat server, bound to 127.0.0.1 only.
- :mod:`.geometry`: URDF geometry (meshes and primitives) as meshcat objects.
- :mod:`.html`: the self-contained HTML export.
- :mod:`.framing`: the robot's reach, the floor grid under it and a camera that sees it all.
"""

from .viewer import LOOPBACK, MeshcatViewer, html_commands

__all__ = ["LOOPBACK", "MeshcatViewer", "html_commands"]
