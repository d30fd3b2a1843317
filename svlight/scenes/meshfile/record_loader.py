"""A mesh-file house: sidecar + mesh file (+ materials, textures) -> SceneRecord (not yet validated)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from svlight.scenes.meshfile.gltf import read_trimesh_file
from svlight.scenes.meshfile.labelling import apply_glass_rules, first_match, glob, shape_label
from svlight.scenes.meshfile.source_materials import Converted, mean_albedo, mtl_material
from svlight.scenes.meshfile.mtl import MtlMaterial, parse_mtl
from svlight.scenes.meshfile.obj import parse_obj
from svlight.scenes.meshfile.raw import RawShape
from svlight.scenes.meshfile.sidecar import READ_FORMATS, Sidecar, check_inside, read_sidecar, referenced_files
from svlight.scenes.record import Room, SceneRecord, Shape, Texture, Viewpoint
from svlight.scenes.validate import scene_error

# Bump when the same files give another record (2: own OBJ parser, materials, textures, UVs, normals;
# 3: labels from more of the names authors write, svlight.scenes.labels).
# 4: same records, re-keyed because a window-labelled thin-glass pane (upright glass in a wall) is now
# rendered; it was left out as an opening
LOADER_VERSION = 4


def load_mesh_house(sidecar_path: str | Path, allow_outside: bool = False) -> SceneRecord:
    """Read a sidecar (or a bare mesh file) and what it names into a SceneRecord; raises SceneError."""
    sc = read_sidecar(sidecar_path)
    mesh = sc.mesh
    if not mesh.is_file():
        raise scene_error(str(mesh), "file not found")
    suffix = mesh.suffix.lower()
    if suffix not in READ_FORMATS:
        raise scene_error(str(mesh), f"unsupported mesh format '{suffix}' (one of {', '.join(READ_FORMATS)})")
    check_inside(sc, referenced_files(sc), allow_outside)
    textures: dict[str, Texture] = {}
    if suffix == ".obj":
        raws, notes = read_obj_file(sc, textures)
    else:
        raws, notes = read_trimesh_file(mesh, textures, sc.default_reflectance, allow_outside)
    shapes, explicit = [], set()
    single = len(raws) == 1
    for raw in raws:
        shape, from_rule = _shape(sc, raw, textures, mesh.stem if single else None)
        shapes.append(shape)
        if from_rule:
            explicit.add(shape.name)
    glass_windows = apply_glass_rules(shapes, {s.name for s in shapes} - explicit)
    if not any(s.is_emitter or s.is_window for s in shapes):
        for raw in raws:
            ka = raw.converted.ambient_light if raw.converted else None
            if ka is not None:
                raise scene_error(
                    str(mesh), f"no light: material '{raw.material_name}' has Ka {' '.join(f'{x:g}' for x in ka)} "
                    "(ambient above 1, an old way to mark a light) but no Ke emission: add "
                    f"'Ke {' '.join(f'{x:g}' for x in ka)}' to it or a sidecar [[emitters]] entry")
    used = {s.material.base_color_texture for s in shapes if s.material and s.material.base_color_texture}
    rooms = []
    for i, r in enumerate(sc.rooms):
        corners = np.array(np.meshgrid(*zip(r["bbox_min"], r["bbox_max"]), indexing="ij")).reshape(3, -1).T
        world = to_world(corners, sc.up, sc.unit)
        rooms.append(Room(i, r["name"], tuple(map(float, world.min(0))), tuple(map(float, world.max(0)))))
    for shape in shapes:
        shape.room = _room_of(shape.name, sc.rooms)
    viewpoints = [
        Viewpoint(
            origin=tuple(map(float, to_world(np.array([v["origin"]]), sc.up, sc.unit)[0])),
            target=tuple(map(float, to_world(np.array([v["target"]]), sc.up, sc.unit)[0])),
            up=tuple(map(float, to_world(np.array([v["up"]]), sc.up, 1.0)[0])),
            fov_deg=float(v["fov_deg"]),
        )
        for v in sc.viewpoints
    ]
    meta = {"sidecar": None if sc.implicit else str(sc.path), "mesh": str(mesh), "up": sc.up, "unit": sc.unit}
    if notes:
        meta["approximations"] = sorted(set(notes))
    if glass_windows:
        meta["windows_from_glass"] = glass_windows
    return SceneRecord(house_id=sc.house_id, source="mesh", shapes=shapes, rooms=rooms, viewpoints=viewpoints,
                       meta=meta, textures={k: textures[k] for k in sorted(used)})


def read_obj_file(sc: Sidecar, textures: dict[str, Texture]) -> tuple[list[RawShape], list[str]]:
    """Shapes of an OBJ file with their MTL materials, and notes on what was approximated."""
    obj = parse_obj(sc.mesh)
    library: dict[str, MtlMaterial] = {}
    for lib in obj.mtllibs:
        path = sc.mesh.parent / lib
        if not path.is_file():
            raise scene_error(str(sc.mesh), f"material library '{lib}' (mtllib) not found next to it")
        library.update(parse_mtl(path))
    notes: list[str] = []
    converted: dict[str, Converted] = {}
    materials_of: dict[str | None, set[str | None]] = {}
    for s in obj.shapes:
        materials_of.setdefault(s.group, set()).add(s.material)
    raws, used = [], set()
    for s in obj.shapes:
        c = None
        if s.material is not None and s.material in library:
            if s.material not in converted:
                m = library[s.material]
                converted[s.material] = mtl_material(m, _mtl_folder(sc, obj.mtllibs, m), textures,
                                                     sc.default_reflectance)
                notes += converted[s.material].notes
            c = converted[s.material]
        elif s.material is not None and obj.mtllibs:
            notes.append(f"material '{s.material}' is not defined in {', '.join(obj.mtllibs)}: default reflectance")
        if s.group is None:
            name = s.material or sc.mesh.stem
        elif len(materials_of[s.group]) > 1 and s.material:
            name = f"{s.group}_{s.material}"
        else:
            name = s.group
        base, k = name, 1
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        raws.append(RawShape(name, s.material, s.vertices, s.faces, c, s.normals, s.uvs))
    return raws, notes


def to_world(points: np.ndarray, up: str, unit: float) -> np.ndarray:
    """File coordinates -> metres, +Y up (z-up: rotate -90° about x, (x, y, z) -> (x, z, -y))."""
    p = np.asarray(points, np.float64) * unit
    if up == "z":
        p = np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1)
    return p


def _mtl_folder(sc: Sidecar, mtllibs: list[str], m: MtlMaterial) -> Path:
    """Texture names in an MTL are relative to the MTL's folder (usually the OBJ's)."""
    for lib in mtllibs:
        path = sc.mesh.parent / lib
        if path.parent != sc.mesh.parent and m.name in parse_mtl(path):
            return path.parent
    return sc.mesh.parent


def _shape(sc: Sidecar, raw: RawShape, textures: dict[str, Texture], file_stem: str | None) -> tuple[Shape, bool]:
    """The record shape of one raw shape, and whether a sidecar rule gave its label."""
    entry = first_match(tuple((e.match, e) for e in sc.emitters), raw.name, raw.material_name)
    c = raw.converted
    if entry is not None:
        emission, two_sided = entry.radiance, entry.two_sided
    elif c is not None:
        emission, two_sided = c.emission, c.emitter_two_sided
    else:
        emission, two_sided = (0.0, 0.0, 0.0), False
    material = c.material if c is not None else None
    if raw.exact_reflectance is not None:
        reflectance = raw.exact_reflectance
    elif material is not None:
        reflectance = mean_albedo(material, textures)
    else:
        reflectance = sc.default_reflectance
    rule = bool(first_match(tuple((g, True) for g in sc.windows), raw.name, raw.material_name)
                or first_match(sc.labels, raw.name, raw.material_name))
    label = shape_label(raw.name, raw.material_name, c.texture_names if c else (), max(emission) > 0,
                        sc.windows, sc.labels, file_stem)
    normals = None
    if raw.normals is not None:
        n = to_world(raw.normals, sc.up, 1.0)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        if np.all(length > 0) and np.all(np.isfinite(n)):  # else dropped: Mitsuba would see NaN shading
            normals = (n / length).astype(np.float32)
    uvs = None if raw.uvs is None or not np.all(np.isfinite(raw.uvs)) else raw.uvs.astype(np.float32)
    if material is not None and material.base_color_texture is not None and uvs is None:
        # A texture without UVs cannot be sampled: keep its mean colour.
        material = replace(material, base_color=reflectance, base_color_texture=None)
    shape = Shape(
        name=raw.name,
        label=label,
        vertices=to_world(raw.vertices, sc.up, sc.unit).astype(np.float32),
        faces=np.asarray(raw.faces).astype(np.int32),
        reflectance=tuple(float(x) for x in reflectance),  # type: ignore[arg-type]
        emission=tuple(float(x) for x in emission),  # type: ignore[arg-type]
        normals=normals,
        uvs=uvs,
        material=material,
        emitter_two_sided=bool(two_sided) and max(emission) > 0,
    )
    return shape, rule


def _room_of(name: str, rooms: tuple[dict, ...]) -> int:
    for i, r in enumerate(rooms):
        if any(glob(g, name) for g in r.get("shapes", ())):
            return i
    for i, r in enumerate(rooms):
        if "shapes" not in r and name.lower().startswith(r["name"].lower() + "_"):
            return i
    return -1
