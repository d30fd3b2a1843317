"""GLB / glTF (and PLY, STL, OFF) through trimesh: one shape per scene-graph node.

Node transforms are applied (a mirroring transform flips the winding, normals follow the
inverse transpose). Shapes are named after their node (the file stem for single-mesh
PLY/STL/OFF files). glTF materials become record materials (``materials.pbr_material``),
matched to the file's JSON by name for the exact factors and the extensions trimesh
drops; normals and UVs are kept when the file has them. PLY/STL/OFF carry no material:
face colours, when present, give the reflectance.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator

import numpy as np
import trimesh

from svlight.scenes.meshfile.source_materials import pbr_material
from svlight.scenes.meshfile.raw import RawShape
from svlight.scenes.meshfile.sidecar import gltf_json, rgb
from svlight.scenes.record import Texture
from svlight.scenes.validate import scene_error

REFLECTANCE_EXTRA = "svlight_reflectance"  # exact diffuse colour svlight's writer stores per mesh


def read_trimesh_file(path: Path, textures: dict[str, Texture], default_reflectance: tuple[float, float, float],
                      allow_outside: bool = False) -> tuple[list[RawShape], list[str]]:
    """Shapes of a GLB/glTF/PLY/STL/OFF file and notes on what was approximated."""
    scene = _load_scene(path, allow_outside)
    by_name = _json_materials(path)
    notes: list[str] = []
    shapes: list[RawShape] = []
    converted_cache: dict[int, Any] = {}
    used: set[str] = set()
    for node, gname, transform in _nodes(scene):
        geom = scene.geometry[gname]
        verts = np.asarray(geom.vertices, np.float64) @ transform[:3, :3].T + transform[:3, 3]
        faces = np.asarray(geom.faces, np.int64)
        linear = transform[:3, :3]
        if np.linalg.det(linear) < 0:  # mirroring flips the winding
            faces = faces[:, ::-1]
        name = path.stem if node == path.name else str(node)
        base, k = name, 1
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        normals = None
        cache = getattr(getattr(geom, "_cache", None), "cache", {})
        if "vertex_normals" in cache:  # the file had normals (trimesh would otherwise compute them)
            n = np.asarray(geom.vertex_normals, np.float64) @ np.linalg.inv(linear)
            length = np.linalg.norm(n, axis=1, keepdims=True)
            normals = n / np.where(length > 0, length, 1.0) if np.all(length > 0) else None
        uvs = None
        visual = geom.visual
        if isinstance(visual, trimesh.visual.TextureVisuals) and visual.uv is not None \
                and len(visual.uv) == len(verts):
            uvs = np.asarray(visual.uv, np.float64)[:, :2]
        material = getattr(visual, "material", None)
        exact = geom.metadata.get(REFLECTANCE_EXTRA)
        converted, exact_reflectance = None, None
        if exact is not None:
            exact_reflectance = rgb(exact)
        elif isinstance(material, trimesh.visual.material.PBRMaterial):
            key = id(material)
            if key not in converted_cache:
                converted_cache[key] = pbr_material(by_name.get(str(material.name)), material, textures,
                                                    default_reflectance)
                notes += converted_cache[key].notes
            converted = converted_cache[key]
        elif material is not None and getattr(material, "diffuse", None) is not None:
            exact_reflectance = rgb(np.clip(np.asarray(material.diffuse, np.float64)[:3] / 255.0, 0, 1))
        elif isinstance(visual, trimesh.visual.ColorVisuals) and visual.defined:
            exact_reflectance = rgb(np.clip(np.asarray(visual.face_colors, np.float64)[:, :3].mean(0) / 255.0, 0, 1))
        shapes.append(RawShape(name, getattr(material, "name", None), verts, faces, converted, normals, uvs,
                               exact_reflectance))
    return shapes, notes


def _load_scene(path: Path, allow_outside: bool) -> trimesh.Scene:
    where = str(path)
    kwargs: dict[str, Any] = {}
    if allow_outside:  # the caller checked the references; trimesh's resolver would refuse them again
        kwargs["resolver"] = trimesh.resolvers.FilePathResolver(str(path), allow_anywhere=True)
    # process=False keeps vertices as stored (no merging/reordering): round trips stay exact.
    try:
        scene = trimesh.load(str(path), force="scene", process=False, **kwargs)
    except Exception as exc:  # trimesh raises whatever its parsers raise on bad bytes
        raise scene_error(where, f"corrupt mesh ({type(exc).__name__}: {exc})") from None
    if not any(isinstance(g, trimesh.Trimesh) for g in scene.geometry.values()):
        raise scene_error(where, "corrupt mesh: no triangle geometry could be read")
    return scene


def _nodes(scene: trimesh.Scene) -> Iterator[tuple[str, str, np.ndarray]]:
    """(node name, geometry name, world transform) per triangle-mesh node, geometries in file order."""
    for gname, geom in scene.geometry.items():
        if not isinstance(geom, trimesh.Trimesh):
            continue
        for node in sorted(scene.graph.geometry_nodes.get(gname, [])):
            transform, _ = scene.graph[node]
            yield node, gname, np.asarray(transform, np.float64)


def _json_materials(path: Path) -> dict[str, dict[str, Any]]:
    """glTF material entries by name (names used twice are left out: no exact match).

    Each entry gains ``"_image_names"``: the uri or name of the images its textures use
    (labels read their stems: "oak_floor_basecolor.png" says floor).
    """
    if path.suffix.lower() not in (".glb", ".gltf"):
        return {}
    try:
        doc = gltf_json(path)
        materials = [dict(m) for m in doc.get("materials", [])]
        textures, images = doc.get("textures", []), doc.get("images", [])
        for m in materials:
            refs = [m.get("pbrMetallicRoughness", {}).get("baseColorTexture"), m.get("emissiveTexture")]
            sources = [textures[r["index"]].get("source") for r in refs if isinstance(r, dict) and "index" in r]
            m["_image_names"] = tuple(str(images[i].get("uri") or images[i].get("name") or "")
                                      for i in sources if isinstance(i, int))
    except (ValueError, OSError, KeyError, IndexError, TypeError, AttributeError):
        return {}  # trimesh reports a broken file; a malformed table only loses the exact factors
    names = [str(m.get("name", "")) for m in materials]
    return {n: m for n, m in zip(names, materials) if n and names.count(n) == 1}
