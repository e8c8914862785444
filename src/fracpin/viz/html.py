"""One self-contained HTML file from recorded meshcat commands, and back.

The file inlines meshcat's viewer script (``meshcat/viewer/dist/main.min.js``)
and the scene: every command a :class:`CommandRecorder` kept (objects, properties,
transforms, the animation last), each prefixed by its length, the whole
gzip-compressed and base64-encoded. The page decompresses it with the
browser's ``DecompressionStream`` and replays it, with no server and no
network access.
"""

from __future__ import annotations

import base64
import gzip
import os
import re
import struct
from pathlib import Path
from typing import Any

import meshcat
import umsgpack

from ..errors import FracpinError
from ..files import atomic_write

VIEWER_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"


class CommandRecorder:
    """The last meshcat command sent to each node, in the order an export replays them."""

    _ORDER = ("set_object", "set_property", "set_transform", "set_animation")

    def __init__(self) -> None:
        self.commands: dict[tuple[str, ...], bytes] = {}

    def record(self, data: dict[str, Any], packed: bytes) -> None:
        """Keep ``packed`` (the msgpack of ``data``) as the node's latest command of its kind."""
        kind, path = str(data["type"]), str(data["path"])
        if kind == "delete":
            self.commands = {
                key: value
                for key, value in self.commands.items()
                if not (key[1] == path or key[1].startswith(path.rstrip("/") + "/"))
            }
            return
        if kind == "set_object":  # a new object drops the node's old properties
            self.commands = {
                k: v for k, v in self.commands.items() if (k[0], k[1]) != ("set_property", path)
            }
        key = (kind, path, str(data.get("property", "")))
        self.commands.pop(key, None)
        self.commands[key] = packed

    def ordered(self) -> list[bytes]:
        """Objects first, then properties, transforms and the animation last."""
        return [
            packed
            for kind in self._ORDER
            for key, packed in self.commands.items()
            if key[0] == kind
        ]


def write_html(path: str | os.PathLike[str], commands: list[bytes], title: str) -> Path:
    """Write ``commands`` (packed meshcat commands) as one HTML file, atomically.

    Args:
        path: Output file (written to a temporary file beside it, then renamed).
        commands: Packed (msgpack) meshcat commands, replayed in this order.
        title: Page title.

    Returns:
        The path written.

    Raises:
        FracpinError: The file cannot be written.
    """
    if not isinstance(path, str | os.PathLike):
        raise FracpinError(f"an HTML path must be a str or os.PathLike, got {path!r}", path=path)
    target = Path(path)
    frames = b"".join(struct.pack("<I", len(packed)) + packed for packed in commands)
    scene = base64.b64encode(gzip.compress(frames, compresslevel=6, mtime=0)).decode("ascii")
    try:
        viewer_js = VIEWER_JS.read_text(encoding="utf-8")
        page = _HTML.format(title=_escape(title), viewer_js=viewer_js, scene=scene)
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FracpinError(f"cannot write {target}: {exc}", path=str(target)) from exc
    data = page.encode("utf-8")
    # temporary file beside the target, renamed; removed on any error or Ctrl-C
    return atomic_write(target, lambda handle: handle.write(data))


def html_commands(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The meshcat commands that an HTML file written by :meth:`MeshcatViewer.to_html` replays.

    For checks and tests: each command is a dict such as
    ``{"type": "set_object", "path": "/meshcat/fracpin/robot/...", "object": {...}}``.

    Raises:
        FracpinError: The file is not such an export.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
        match = re.search(r'id="fracpin-scene">([A-Za-z0-9+/=\s]*)</script>', text)
        if match is None:
            raise ValueError("no fracpin-scene block")
        data = gzip.decompress(base64.b64decode(match.group(1)))
        commands, at = [], 0
        while at < len(data):
            (size,) = struct.unpack_from("<I", data, at)
            commands.append(umsgpack.unpackb(data[at + 4 : at + 4 + size]))
            at += 4 + size
    except (OSError, ValueError, EOFError, struct.error, umsgpack.UnpackException) as exc:
        raise FracpinError(
            f"{path} is not an HTML export of fracpin.viz ({exc})", path=str(path)
        ) from exc
    return commands


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


_HTML = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta name="generator" content="fracpin">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{viewer_js}</script>
<script type="application/octet-stream" id="fracpin-scene">{scene}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(async function () {{
  // the scene: meshcat commands, each prefixed by its length (uint32 LE), gzip, base64
  var text = atob(document.getElementById("fracpin-scene").textContent.trim());
  var packed = new Uint8Array(text.length);
  for (var i = 0; i < text.length; i++) {{ packed[i] = text.charCodeAt(i); }}
  var stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("gzip"));
  var data = new Uint8Array(await new Response(stream).arrayBuffer());
  var view = new DataView(data.buffer);
  for (var at = 0; at < data.length; ) {{
    var size = view.getUint32(at, true);
    viewer.handle_command_bytearray(data.subarray(at + 4, at + 4 + size));
    at += 4 + size;
  }}
  document.body.dataset.fracpinLoaded = "true";
}})();
</script>
</body>
</html>
"""
