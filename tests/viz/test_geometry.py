"""Robot geometry to meshcat objects: meshes, primitives, textures kept local, limits."""

from __future__ import annotations

import base64
from pathlib import Path

import coal
import numpy as np
import pytest

from fracpin.viz import geometry as viz_geometry
from fracpin.viz.geometry import MeshUnavailableError, mesh_object, primitive_objects

DAE = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<library_images>
  <image id="a"><init_from>skin.png</init_from></image>
  <image id="b"><init_from>../../../outside.png</init_from></image>
</library_images>
</COLLADA>
"""


def _matrix(data: dict) -> np.ndarray:
    return np.array(data["object"]["matrix"]).reshape(4, 4).T  # three.js is column-major


def test_dae_keeps_its_materials_and_embeds_only_nearby_textures(tmp_path: Path) -> None:
    """A Collada mesh becomes a _meshfile_object; textures outside its package are not read."""
    meshes = tmp_path / "pkg" / "meshes"
    meshes.mkdir(parents=True)
    (meshes / "skin.png").write_bytes(b"\x89PNG fake")
    (tmp_path / "outside.png").write_bytes(b"secret")
    (meshes / "arm.dae").write_text(DAE)
    data = mesh_object(meshes / "arm.dae", scale=(2.0, 1.0, 1.0))
    obj = data["object"]
    assert obj["type"] == "_meshfile_object"
    assert obj["data"] == DAE
    assert set(obj["resources"]) == {"skin.png"}
    assert base64.b64decode(obj["resources"]["skin.png"].split(",", 1)[1]) == b"\x89PNG fake"
    np.testing.assert_allclose(_matrix(data), np.diag([2.0, 1.0, 1.0, 1.0]))


def test_stl_bytes_and_colour(tmp_path: Path) -> None:
    """An STL mesh is sent as its bytes, coloured with the URDF rgba."""
    stl = tmp_path / "part.stl"
    stl.write_bytes(b"solid x\nendsolid x\n")
    data = mesh_object(stl, rgba=(1.0, 0.0, 0.0, 0.5))
    assert data["geometries"][0]["format"] == "stl"
    assert data["geometries"][0]["data"].data == stl.read_bytes()
    material = data["materials"][0]
    assert material["color"] == 0xFF0000
    assert material["opacity"] == 0.5
    assert material["transparent"] is True


def test_missing_big_and_unknown_meshes_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Missing file, not a regular file, over the size limit or unknown format: refused."""
    with pytest.raises(MeshUnavailableError, match="not found"):
        mesh_object(tmp_path / "nope.stl")
    with pytest.raises(MeshUnavailableError, match="not found"):
        mesh_object(Path("/dev/null.stl"))
    big = tmp_path / "big.obj"
    big.write_text("v 0 0 0\n" * 100)
    monkeypatch.setattr(viz_geometry, "MAX_MESH_BYTES", 10)
    with pytest.raises(MeshUnavailableError, match="larger than"):
        mesh_object(big)
    with pytest.raises(MeshUnavailableError, match="format"):
        mesh_object(tmp_path / "part.ply")


def test_primitives_match_their_urdf_sizes() -> None:
    """Box, sphere, cylinder (turned from y to z) and capsule (cylinder + two spheres)."""
    material = viz_geometry._material((0.5, 0.5, 0.5, 1.0))
    (box,) = primitive_objects(coal.Box(0.1, 0.2, 0.3), material)
    assert [box["geometries"][0][k] for k in ("width", "height", "depth")] == pytest.approx(
        [0.1, 0.2, 0.3]
    )
    (cylinder,) = primitive_objects(coal.Cylinder(0.05, 0.4), material)
    assert cylinder["geometries"][0]["height"] == pytest.approx(0.4)
    axis = _matrix(cylinder)[:3, :3] @ np.array([0.0, 1.0, 0.0])  # three.js axis -> URDF z
    np.testing.assert_allclose(axis, [0.0, 0.0, 1.0], atol=1e-12)
    capsule = primitive_objects(coal.Capsule(0.05, 0.4), material)
    kinds = [part["geometries"][0]["type"] for part in capsule]
    assert kinds == ["CylinderGeometry", "SphereGeometry", "SphereGeometry"]
    ends = sorted(_matrix(part)[2, 3] for part in capsule[1:])
    assert ends == pytest.approx([-0.2, 0.2])
