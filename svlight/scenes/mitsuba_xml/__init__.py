"""Houses from Mitsuba 3 XML scenes as users lay them out (docs/scenes.md).

The file is reduced first (``tree``: ``$default`` parameters, includes, render settings and
sensor settings other than poses dropped, files outside the folder refused), then loaded
by Mitsuba itself and flattened:

- shapes -> meshes with their shading normals and UVs, wound to face where Mitsuba shades
  and emits (``geometry``); a shape whose every face has zero area is left out and listed in
  ``meta["dropped_shapes"]`` (it renders nothing; validation would refuse the house);
- BSDFs -> the file's own BSDF as a Mitsuba plugin description, ``Shape.source_bsdf``, which
  the renderer builds as it is (``plugin_description``: only plugins with a fixture test;
  the others are rendered from svlight's translation and listed in ``meta["replaced_bsdfs"]``),
  plus svlight's own ``Material`` of it for albedo targets, labels and glass detection
  (``bsdf_translation``; what it leaves out: ``meta["material_notes"]``); bitmap textures ->
  ``Texture``s by content hash;
- ``area`` emitters -> the shape's emission (one-sided, as in Mitsuba);
- an environment emitter (envmap, constant, sunsky...) -> ``record.environment``:
  ``{"type", "params": its scalar Mitsuba parameters, "to_world": 4x4 in the world frame}``
  plus ``"radiance"`` (constant) or ``"scale"``, ``"filename"`` and ``"rows": "mitsuba"`` (envmap,
  rendered from the file as Mitsuba reads it); point, spot,
  directional and projector lights are refused;
- perspective sensors -> ``record.viewpoints`` (``fov_deg`` horizontal);
- labels from the shape id, then its BSDF id, then its mesh file's stem
  (``svlight.scenes.labels``); emitters without one are "light", the rest "other";
- the override file beside the scene (``overrides``) sets house id, unit, up, labels,
  windows and emitters.

Loading switches Mitsuba to ``scalar_rgb`` and restores the caller's variant after (a
process with no variant yet is left in ``scalar_rgb``); Mitsuba's variant is process-wide,
so do not load XML while another thread of the same process renders.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.labels import infer_label
from svlight.scenes.mitsuba_xml.geometry import mesh_of
from svlight.scenes.mitsuba_xml.bsdf_translation import MaterialInfo, material_of
from svlight.scenes.mitsuba_xml.overrides import Overrides, override_path, read_overrides
from svlight.scenes.mitsuba_xml.plugin_description import Description, Refused, describe_bsdf, uses_uvs
from svlight.scenes.mitsuba_xml.tree import (AUTO_ID_PREFIX, SceneTree, read_tree, referenced_paths,
                                             replace_unknown_bsdfs)
from svlight.scenes.record import Material, SceneRecord, Shape, Texture, Viewpoint
from svlight.scenes.validate import ZERO_AREA_M2, scene_error

__all__ = ["load_xml_house", "referenced_files", "xml_house_id", "LOAD_VARIANT", "LOADER_VERSION"]

LOAD_VARIANT = "scalar_rgb"
# The XML loader's version, for content digests of XML houses: bump it when one file ingests differently.
LOADER_VERSION = 4  # 3: shapes carry the file's own BSDF (source_bsdf); envmaps load as Mitsuba loads them;
# 4: same records, re-keyed because a window-labelled thin-glass pane is now rendered (it was left out)
GENERIC_STEMS = ("scene",)  # <dir>/scene.xml is named after its folder
_ENVIRONMENT_TYPES = {
    "EnvironmentMapEmitter": "envmap",
    "ConstantBackgroundEmitter": "constant",
    "SunskyEmitter": "sunsky",
}
# Z-up file frame -> +Y up world: (x, y, z) -> (x, z, -y), a -90° turn about x.
_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def xml_house_id(xml_path: str | Path) -> str:
    """The house id of a scene file: the override's ``house_id``, else the folder of ``scene.xml``, else the stem."""
    path = Path(xml_path)
    try:
        explicit = read_overrides(path).house_id
    except ValueError:
        explicit = None  # a broken override file fails the unit when it loads, not the listing
    if explicit:
        return explicit
    if path.stem.lower() in GENERIC_STEMS and path.resolve().parent.name:
        return path.resolve().parent.name
    return path.stem


def referenced_files(xml_path: str | Path) -> list[Path]:
    """Existing files the scene depends on: includes, meshes, textures and its override file."""
    path = Path(xml_path)
    found = referenced_paths(path)
    if override_path(path).is_file():
        found.append(override_path(path))
    return found


def load_xml_house(xml_path: str, house_id: str | None = None, up: str | None = None,
                   allow_outside: bool = False) -> SceneRecord:
    """Load a Mitsuba 3 XML scene; ``up`` ("y" | "z") and ``house_id`` override the override file.

    ``allow_outside``: accept includes and files outside the scene's folder.
    """
    import mitsuba as mi  # imported here: scene sources that never touch XML need no Mitsuba

    path = Path(xml_path)
    where = str(path)
    if up not in (None, "y", "z"):
        raise ValueError(f"up must be 'y' or 'z', not {up!r}")
    if not path.is_file():
        raise scene_error(where, "file not found")
    over = read_overrides(path)
    up = up or over.up or "y"
    tree = read_tree(path, allow_outside)
    rot = _Z_TO_Y if up == "z" else np.eye(3)
    with _load_variant(mi):
        replace_unknown_bsdfs(tree, lambda name: is_mitsuba_plugin(mi, name))
        try:
            scene = mi.load_string(tree.text(), optimize=False)
        except Exception as exc:  # Mitsuba raises RuntimeError with its parser's message
            raise scene_error(where, f"Mitsuba could not load it: {exc}") from None
        shapes, textures, notes, material_notes, replaced, dropped = _shapes(mi, scene, tree, over, rot)
        environment = _environment(mi, scene, tree, rot)
        viewpoints = _viewpoints(mi, scene, rot, over.unit)
    meta: dict[str, Any] = {"xml": where, "up": up, "unit": over.unit, "variant": LOAD_VARIANT,
                            "unit_hint": f"set unit in {override_path(path).name} beside the XML"}
    if over.path is not None:
        meta["overrides"] = str(over.path)
    if tree.dropped:
        meta["ignored_settings"] = tree.dropped
    if tree.upgraded:
        meta["upgraded"] = tree.upgraded
    if notes:
        meta["approximated"] = notes
    if material_notes:
        meta["material_notes"] = material_notes
    if replaced:
        meta["replaced_bsdfs"] = replaced
    if dropped:
        meta["dropped_shapes"] = dropped
    record = SceneRecord(
        house_id=house_id or xml_house_id(path),
        source="mitsuba_xml",
        shapes=shapes,
        viewpoints=viewpoints,
        environment=environment,
        meta=meta,
    )
    for t in textures:
        record.add_texture(t)
    return record


def is_mitsuba_plugin(mi, name: str) -> bool:
    """Whether Mitsuba has a plugin of this name."""
    return mi.PluginManager.instance().plugin_type(name) != mi.ObjectType.Unknown


@contextmanager
def _load_variant(mi) -> Iterator[None]:
    """Switch to LOAD_VARIANT and back to the caller's variant.

    Not ``mi.variant_context``: it fails on exit when no variant was set before.
    """
    previous = mi.variant()
    mi.set_variant(LOAD_VARIANT)
    try:
        yield
    finally:
        if previous is not None:
            mi.set_variant(previous)


def _shapes(mi, scene, tree: SceneTree, over: Overrides, rot: np.ndarray
            ) -> tuple[list[Shape], list[Texture], list[dict[str, str]], list[dict[str, str]], list[dict[str, str]],
                       list[dict[str, str]]]:
    """Shapes, textures, notes on what renders approximate, on what svlight's own ``Material`` of a kept
    source BSDF leaves out (albedo targets, labels), the BSDFs svlight's translation replaces and the
    shapes left out (every face of zero area: Mitsuba renders nothing of them)."""
    where = str(tree.path)
    shapes: list[Shape] = []
    textures: list[Texture] = []
    notes: list[dict[str, str]] = []
    material_notes: list[dict[str, str]] = []
    replaced: list[dict[str, str]] = []
    dropped: list[dict[str, str]] = []
    used: set[str] = set()
    materials: dict[int, MaterialInfo] = {}
    described: dict[int, Description | Refused] = {}
    for i, s in enumerate(scene.shapes()):
        kind = s.class_name()
        element = tree.shapes.get(s.id())
        name = _shape_name(s.id(), element, kind, i, used)
        mesh = mesh_of(mi, s)
        if mesh is None:
            raise scene_error(where, f"shape '{name}' ({kind}) is not a mesh and cannot be tessellated")
        if not _has_area(over.unit * mesh.vertices, mesh.faces):  # (public scenes have such leftovers)
            dropped.append({"shape": name, "reason": f"all {len(mesh.faces)} faces have zero area"})
            continue
        bsdf_el = _bsdf_element(element, tree)
        shared = id(bsdf_el) if bsdf_el is not None else None  # shapes sharing a BSDF element share its reading
        info = materials.get(shared) if shared is not None else None
        if info is None:
            info = material_of(mi, s.bsdf(), bsdf_el, tree)
            if shared is not None:
                materials[shared] = info
        source = described.get(shared) if shared is not None else None
        if source is None:
            try:
                source = describe_bsdf(mi, bsdf_el, tree, info.to_uv)
            except Refused as exc:
                source = exc
            if shared is not None:
                described[shared] = source
        uvs = _record_uvs(mesh.uvs, info)
        if info.texture is not None and uvs is None:
            info = MaterialInfo(_untextured(info), None, None,
                                [*info.notes, "textured shape without UVs: its texture's mean colour is used"])
        if not isinstance(source, Refused) and uvs is None and uses_uvs(source.plugin):
            # A tessellated sphere has no UVs where Mitsuba's has its own: the lookup would differ.
            source = Refused("a textured BSDF on a shape without UVs")
        if isinstance(source, Refused):  # svlight's translation renders it: say so and what it dropped
            replaced.append({"shape": name, "bsdf": _bsdf_label(bsdf_el), "reason": str(source),
                             "replacement": info.material.kind})
            notes += [{"shape": name, "note": n} for n in info.notes]
        else:
            material_notes += [{"shape": name, "note": n} for n in info.notes]
            for t in source.textures:
                if all(t.key != x.key for x in textures):
                    textures.append(t)
        material = info.material
        if info.texture is not None:
            if all(t.key != info.texture.key for t in textures):
                textures.append(info.texture)
            material = _with_texture(material, info.texture.key)
        emission = _emitter_radiance(mi, s.emitter()) if s.emitter() is not None else (0.0, 0.0, 0.0)
        emission = over.emission_of(name, emission)
        label = _label(name, element, bsdf_el, tree, emission)
        shapes.append(Shape(
            name=name,
            label=over.label_of(name, label),
            vertices=(over.unit * mesh.vertices @ rot.T).astype(np.float32),
            faces=mesh.faces.astype(np.int32),
            reflectance=info.reflectance,
            emission=emission,
            normals=None if mesh.normals is None else (mesh.normals @ rot.T).astype(np.float32),
            uvs=uvs,
            material=material,
            source_bsdf=None if isinstance(source, Refused) else source.plugin,
        ))
    for e in scene.emitters():
        if not e.is_environment() and e.class_name() != "AreaLight":
            raise scene_error(
                where, f"emitter '{e.id() or e.class_name()}' ({e.class_name()}) is not an area light or environment: "
                "it cannot be represented (use an area emitter on a shape)"
            )
    return shapes, textures, notes, material_notes, replaced, dropped


def _has_area(vertices: np.ndarray, faces: np.ndarray) -> bool:
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return bool(np.any(area > ZERO_AREA_M2))


def _bsdf_label(bsdf_el) -> str:
    if bsdf_el is None:
        return "(default)"
    return f"{bsdf_el.get('type', '')}" + (f" '{bsdf_el.get('id')}'" if bsdf_el.get("id") else "")


def _shape_name(mitsuba_id: str, element, kind: str, index: int, used: set[str]) -> str:
    """The shape's id, else its mesh file's stem, else ``<class>_<i>``; made unique."""
    name = mitsuba_id if mitsuba_id and not mitsuba_id.startswith(AUTO_ID_PREFIX) else ""
    if not name and element is not None:
        stem = _file_stem(element)
        name = stem or ""
    name = name or f"{kind.lower()}_{index}"
    base, k = name, 1
    while name in used:
        name, k = f"{base}_{k}", k + 1
    used.add(name)
    return name


def _file_stem(element) -> str:
    for c in element:
        if c.tag == "string" and c.get("name") == "filename" and c.get("value"):
            return Path(c.get("value")).stem
    return ""


def _bsdf_element(element, tree: SceneTree):
    if element is None:
        return None
    for c in element:
        if c.tag == "bsdf":
            return c
        if c.tag == "ref":
            target = tree.ids.get(c.get("id", ""))
            if target is not None and target.tag == "bsdf":
                return target
    return None


def _label(name: str, element, bsdf_el, tree: SceneTree, emission) -> str:
    candidates = [name]
    if bsdf_el is not None:
        candidates.append(bsdf_el.get("id", ""))
        candidates += [tree.resolve(c).get("id", "") for c in bsdf_el if c.tag in ("bsdf", "ref")]
    if element is not None:
        candidates.append(_file_stem(element))
    for c in candidates:
        label = infer_label(c) if c else None
        if label:
            return label
    return "light" if max(emission) > 0 else "other"


def _record_uvs(uvs: np.ndarray | None, info: MaterialInfo) -> np.ndarray | None:
    """Mitsuba's UVs (v down) through the texture's ``to_uv``, in the record's convention (v up)."""
    if uvs is None:
        return None
    if info.to_uv is not None:
        uvs = uvs @ info.to_uv[:2, :2].T + info.to_uv[:2, 2]
    return np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=1).astype(np.float32)


def _with_texture(material: Material, key: str) -> Material:
    return replace(material, base_color_texture=key)


def _untextured(info: MaterialInfo) -> Material:
    return replace(info.material, base_color=info.reflectance)


def _emitter_radiance(mi, emitter) -> tuple[float, float, float]:
    params = mi.traverse(emitter)
    keys = list(params.keys())
    for key in keys:
        if key.endswith("radiance.value"):
            v = np.asarray(params[key], np.float64).reshape(-1)
            return tuple(float(c) for c in (np.repeat(v, 3) if v.size == 1 else v[:3]))
    for key in keys:
        if key.endswith("radiance.data"):  # a textured emitter: its mean radiance (8-bit data is sRGB)
            return Texture.from_pixels(np.asarray(params[key])).linear_mean()
    return (0.0, 0.0, 0.0)


def _environment(mi, scene, tree: SceneTree, rot: np.ndarray) -> dict[str, Any] | None:
    envs = [e for e in scene.emitters() if e.is_environment()]
    if not envs:
        return None
    if len(envs) > 1:
        raise scene_error(str(tree.path), f"{len(envs)} environment emitters: at most one is supported")
    e = envs[0]
    params = mi.traverse(e)
    env: dict[str, Any] = {"type": _ENVIRONMENT_TYPES.get(e.class_name(), e.class_name()), "params": {}}
    to_world = np.eye(4)
    for key in params.keys():
        value = params[key]
        if key == "to_world":
            to_world = np.array(value.matrix, np.float64)
        elif key == "sun_direction" or key.endswith(".data") or key == "data":
            continue  # derived or bulky: the renderer rebuilds them from the rest
        else:
            env["params"][key] = _json_number(value)
    to_world[:3, :] = rot @ to_world[:3, :]  # the emitter turns with the scene
    env["to_world"] = to_world.tolist()
    if env["type"] == "constant" and "radiance.value" in env["params"]:
        v = np.asarray(env["params"]["radiance.value"], np.float64).reshape(-1)
        env["radiance"] = [float(c) for c in (np.repeat(v, 3) if v.size == 1 else v[:3])]
    if env["type"] == "envmap":
        env["scale"] = float(env["params"].get("scale", 1.0))
        env["rows"] = "mitsuba"  # the author's file renders as Mitsuba reads it, not re-gridded
        for el in tree.root.iter("emitter"):
            if el.get("type") == "envmap":
                for s in el.iter("string"):
                    if s.get("name") == "filename" and s.get("value"):
                        env["filename"] = s.get("value")  # already absolute (tree)
    return env


def _json_number(value: Any) -> float | int | list[float]:
    arr = np.array(value)
    if arr.ndim == 0:
        return int(arr) if np.issubdtype(arr.dtype, np.integer) else float(arr)
    return [float(c) for c in arr.reshape(-1)]


def _viewpoints(mi, scene, rot: np.ndarray, unit: float) -> list[Viewpoint]:
    vps = []
    for sensor in scene.sensors():
        params = mi.traverse(sensor)
        if "x_fov" not in params.keys():
            continue  # not a perspective camera
        m = np.array(sensor.world_transform().matrix, np.float64)
        origin = m[:3, 3] * unit
        forward = m[:3, :3] @ [0.0, 0.0, 1.0]  # Mitsuba cameras look along local +z
        up = m[:3, :3] @ [0.0, 1.0, 0.0]
        forward, up = forward / np.linalg.norm(forward), up / np.linalg.norm(up)
        vps.append(
            Viewpoint(
                origin=tuple(float(c) for c in rot @ origin),
                target=tuple(float(c) for c in rot @ (origin + forward)),
                up=tuple(float(c) for c in rot @ up),
                fov_deg=float(params["x_fov"]),
            )
        )
    return vps
