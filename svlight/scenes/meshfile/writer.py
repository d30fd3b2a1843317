"""Writing a record as a mesh file (GLB or OBJ+MTL, one named geometry per shape) and its sidecar.

What is written: geometry, names, labels, the summary diffuse ``reflectance`` (exact), emitters,
windows, rooms and viewpoints. Richer materials, textures, normals and UVs are not written:
a record read from a textured source comes back as diffuse shapes of its mean colours.
"""

from __future__ import annotations

import glob
import json
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from svlight.scenes.meshfile.gltf import REFLECTANCE_EXTRA
from svlight.scenes.record import SceneRecord

WRITE_FORMATS = (".glb", ".obj")  # one named geometry per shape; PLY/STL hold a single unnamed mesh



def write_mesh_house(record: SceneRecord, mesh_path: str) -> str:
    """Write the mesh file (one named geometry per shape) and its sidecar; returns the sidecar path."""
    path = Path(mesh_path)
    suffix = path.suffix.lower()
    if suffix not in WRITE_FORMATS:
        raise ValueError(f"{path}: can only write {', '.join(WRITE_FORMATS)} (one named geometry per shape)")
    if record.environment:
        raise ValueError(f"{path}: a sidecar cannot carry the record's environment emitter")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".glb":
        path.write_bytes(_glb_bytes(record))
    else:
        obj, mtl = _obj_text(record, path.with_suffix(".mtl").name)
        path.write_text(obj, encoding="utf-8")
        path.with_suffix(".mtl").write_text(mtl, encoding="utf-8")
    sidecar = path.with_suffix(".toml")
    sidecar.write_text(_sidecar_text(record, path.name), encoding="utf-8")
    return str(sidecar)


def _glb_bytes(record: SceneRecord) -> bytes:
    scene = trimesh.Scene()
    for shape in record.shapes:
        mesh = trimesh.Trimesh(np.asarray(shape.vertices, np.float64), np.asarray(shape.faces), process=False)
        material = trimesh.visual.material.PBRMaterial(
            name=shape.name, baseColorFactor=[*shape.reflectance, 1.0], doubleSided=True,
            metallicFactor=0.0, roughnessFactor=1.0,
        )
        mesh.visual = trimesh.visual.TextureVisuals(material=material)
        # glTF stores the colour exactly but trimesh rounds it to 8 bits: keep the exact value as an extra.
        mesh.metadata[REFLECTANCE_EXTRA] = [float(c) for c in shape.reflectance]
        scene.add_geometry(mesh, geom_name=shape.name, node_name=shape.name)
    return scene.export(file_type="glb")


def _obj_text(record: SceneRecord, mtl_name: str) -> tuple[str, str]:
    """OBJ + MTL text: one object and one material per shape, both named after the shape.

    Written by hand because trimesh's OBJ exporter merges equal materials, which would
    give shapes another shape's material name.
    """
    obj = ["# written by svlight.scenes.meshfile.write_mesh_house", f"mtllib {mtl_name}"]
    mtl = ["# written by svlight.scenes.meshfile.write_mesh_house"]
    offset = 1
    for shape in record.shapes:
        obj += ["", f"o {shape.name}", f"usemtl {shape.name}"]
        obj += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in np.asarray(shape.vertices, np.float64)]
        obj += [f"f {a} {b} {c}" for a, b, c in (np.asarray(shape.faces, np.int64) + offset)]
        offset += len(shape.vertices)
        r, g, b = shape.reflectance
        mtl += ["", f"newmtl {shape.name}", f"Kd {r:.9g} {g:.9g} {b:.9g}", "Ka 0 0 0", "Ks 0 0 0", "illum 1"]
    return "\n".join(obj) + "\n", "\n".join(mtl) + "\n"


def _sidecar_text(record: SceneRecord, mesh_name: str) -> str:
    exact = glob.escape  # shape names become literal patterns
    lines = [
        "# written by svlight.scenes.meshfile.write_mesh_house",
        f"house_id = {_toml(record.house_id)}",
        f"mesh = {_toml(mesh_name)}",
        'up = "y"',
        "unit = 1.0",
        "default_reflectance = [0.5, 0.5, 0.5]",
        "",
        "[labels]",
    ]
    lines += [f"{_toml(exact(s.name))} = {_toml(s.label)}" for s in record.shapes]
    for s in record.shapes:
        if s.is_emitter:
            lines += ["", "[[emitters]]", f"match = {_toml(exact(s.name))}", f"radiance = {_toml(list(s.emission))}"]
    for s in record.shapes:
        if s.is_window:
            lines += ["", "[[windows]]", f"match = {_toml(exact(s.name))}"]
    for room in record.rooms:
        members = [exact(s.name) for s in record.shapes if s.room == room.index]
        lines += ["", "[[rooms]]", f"name = {_toml(room.name)}", f"bbox_min = {_toml(list(room.bbox_min))}",
                  f"bbox_max = {_toml(list(room.bbox_max))}", f"shapes = {_toml(members)}"]
    for v in record.viewpoints:
        lines += ["", "[[viewpoints]]", f"origin = {_toml(list(v.origin))}", f"target = {_toml(list(v.target))}",
                  f"up = {_toml(list(v.up))}", f"fov_deg = {_toml(float(v.fov_deg))}"]
    return "\n".join(lines) + "\n"


def _toml(value: Any) -> str:
    """A TOML literal for the few value types a sidecar holds."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            raise ValueError(f"cannot write non-finite number {value!r} to a sidecar")
        return repr(float(value))
    if isinstance(value, str):
        return json.dumps(value)  # JSON basic strings are valid TOML basic strings
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to a sidecar")
