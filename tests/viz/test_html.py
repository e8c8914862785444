"""The HTML export: command order, node bookkeeping, round trip, refusal of other files."""

from __future__ import annotations

from pathlib import Path

import pytest
import umsgpack

import fracpin as fp
from fracpin.viz.html import CommandRecorder, html_commands, write_html


def _record(recorder: CommandRecorder, **data: object) -> None:
    recorder.record(data, umsgpack.packb(data))


def test_replay_order_and_latest_command_per_node(tmp_path: Path) -> None:
    """Objects, then properties, transforms, animation; one (the latest) per node and kind."""
    recorder = CommandRecorder()
    _record(recorder, type="set_animation", path="", animations=[])
    _record(recorder, type="set_transform", path="/a", matrix=[1])
    _record(recorder, type="set_object", path="/a/p", object={"n": 1})
    _record(recorder, type="set_property", path="/a", property="visible", value=False)
    _record(recorder, type="set_transform", path="/a", matrix=[2])
    path = write_html(tmp_path / "x.html", recorder.ordered(), "t <&>")
    commands = html_commands(path)
    assert [c["type"] for c in commands] == [
        "set_object",
        "set_property",
        "set_transform",
        "set_animation",
    ]
    assert commands[2]["matrix"] == [2]
    assert "<title>t &lt;&amp;&gt;</title>" in path.read_text(encoding="utf-8")


def test_delete_and_new_object_forget_old_commands() -> None:
    """Deleting a node drops its subtree; a new object drops the node's old properties."""
    recorder = CommandRecorder()
    _record(recorder, type="set_object", path="/a/p", object={})
    _record(recorder, type="set_property", path="/a/p", property="visible", value=False)
    _record(recorder, type="set_object", path="/a/p", object={"new": True})
    assert [k[0] for k in recorder.commands] == ["set_object"]
    _record(recorder, type="set_object", path="/ab", object={})
    _record(recorder, type="delete", path="/a")
    assert [k[1] for k in recorder.commands] == ["/ab"]


def test_other_html_is_refused(tmp_path: Path) -> None:
    """Reading back a file that is not an export raises a FracpinError."""
    page = tmp_path / "page.html"
    page.write_text("<html><body>hello</body></html>")
    with pytest.raises(fp.FracpinError, match="not an HTML export"):
        html_commands(page)
    page.write_text('<script id="fracpin-scene">AAAA</script>')  # not gzip
    with pytest.raises(fp.FracpinError, match="not an HTML export"):
        html_commands(page)
    with pytest.raises(fp.FracpinError, match="not an HTML export"):
        html_commands(tmp_path / "missing.html")


def test_unwritable_target_is_a_fracpin_error(tmp_path: Path) -> None:
    """A path that cannot be written raises a FracpinError and leaves no partial file."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(fp.FracpinError, match="cannot write"):
        write_html(blocker / "x.html", [], "t")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
