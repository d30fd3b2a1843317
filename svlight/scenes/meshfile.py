"""Houses from mesh files (OBJ, PLY, GLB/glTF via trimesh) described by a TOML sidecar.

Sidecar (``<name>.toml``; every key but ``mesh`` optional)::

    house_id = "two_room_house"          # default: the sidecar's file stem
    mesh = "two_room_house.glb"          # relative to the sidecar
    up = "y"                             # "y" or "z": z-up files are turned to +Y up
    unit = 1.0                           # metres per file unit (0.01 for centimetres)
    default_reflectance = [0.5, 0.5, 0.5]

    [labels]                             # glob -> label (first match wins)
    "*_table_*" = "furniture"

    [[emitters]]                         # glob on geometry name (or material name)
    match = "*light*"
    radiance = [0.05, 0.05, 0.05]        # first matching entry wins

    [[windows]]                          # matching geometry becomes label "window"
    match = "window*"

    [[rooms]]                            # optional
    name = "room0"
    bbox_min = [0.0, 0.0, 0.0]           # file coordinates (same up/unit as the mesh)
    bbox_max = [4.0, 2.6, 3.0]
    shapes = ["room0_*"]                 # optional globs; default: names starting "room0_"

    [[viewpoints]]                       # optional, file coordinates
    origin = [1.0, 1.5, 1.0]
    target = [2.0, 1.4, 2.0]
    up = [0.0, 1.0, 0.0]
    fov_deg = 60.0                       # horizontal field of view

Globs are ``fnmatch`` patterns, matched case-insensitively against the geometry name, then
(when no entry matches the name) its material name. A shape's label is, in order:
"window" when a [[windows]] entry matches; the first matching [labels] glob; the label
named by a token of its name (``svlight.scenes.labels``); "light" for an emitter; "other".
Every scene-graph node becomes one shape (node transform applied), named after the node
(the file stem for single-mesh PLY/STL files). Reflectance comes from the glTF extra
``svlight_reflectance`` or the OBJ material's ``Kd`` (both exact), else the material
colour trimesh read (8 bits per channel), else ``default_reflectance``.
"""

from __future__ import annotations

import fnmatch
import glob
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from svlight.scenes.labels import infer_label
from svlight.scenes.record import LABELS, Room, SceneRecord, Shape, Viewpoint
from svlight.scenes.validate import scene_error

READ_FORMATS = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
WRITE_FORMATS = (".glb", ".obj")  # one named geometry per shape; PLY/STL hold a single unnamed mesh
REFLECTANCE_EXTRA = "svlight_reflectance"


@dataclass(frozen=True)
class Sidecar:
    path: Path
    house_id: str
    mesh: Path
    up: str = "y"
    unit: float = 1.0
    default_reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)
    labels: tuple[tuple[str, str], ...] = ()
    emitters: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    windows: tuple[str, ...] = ()
    rooms: tuple[dict[str, Any], ...] = ()
    viewpoints: tuple[dict[str, Any], ...] = ()


# -- reading ----------------------------------------------------------------------


def read_sidecar(sidecar_path: str | Path) -> Sidecar:
    """Parse and check a sidecar; raises SceneError naming the file."""
    path = Path(sidecar_path)
    if not path.is_file():
        raise scene_error(str(path), "file not found")
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise scene_error(str(path), f"invalid TOML sidecar: {exc}") from None
    where = str(path)
    if "mesh" not in doc:
        raise scene_error(where, "sidecar has no 'mesh' key")
    up = str(doc.get("up", "y")).lower()
    if up not in ("y", "z"):
        raise scene_error(where, f"up = {doc.get('up')!r}: expected \"y\" or \"z\"")
    unit = doc.get("unit", 1.0)
    if not isinstance(unit, (int, float)) or not np.isfinite(unit) or unit <= 0:
        raise scene_error(where, f"unit = {unit!r}: expected a positive number of metres per file unit")
    labels = tuple((str(k), str(v)) for k, v in doc.get("labels", {}).items())
    for glob_, label in labels:
        if label not in LABELS:
            raise scene_error(where, f"[labels] {glob_!r} = {label!r}: unknown label (one of {', '.join(LABELS)})")
    try:
        emitters = tuple((str(e["match"]), _rgb(e["radiance"])) for e in doc.get("emitters", []))
        windows = tuple(str(w["match"]) for w in doc.get("windows", []))
        default = _rgb(doc.get("default_reflectance", (0.5, 0.5, 0.5)))
        rooms = tuple(_room_entry(r) for r in doc.get("rooms", []))
        viewpoints = tuple(_viewpoint_entry(v) for v in doc.get("viewpoints", []))
    except (KeyError, TypeError, ValueError) as exc:
        raise scene_error(where, f"malformed sidecar entry ({type(exc).__name__}: {exc})") from None
    return Sidecar(
        path=path,
        house_id=str(doc.get("house_id", path.stem)),
        mesh=(path.parent / str(doc["mesh"])),
        up=up,
        unit=float(unit),
        default_reflectance=default,
        labels=labels,
        emitters=emitters,
        windows=windows,
        rooms=rooms,
        viewpoints=viewpoints,
    )


def mesh_files(sidecar: Sidecar) -> list[Path]:
    """The mesh file and the files it references (OBJ materials, glTF buffers/images) that exist."""
    files = [sidecar.mesh]
    if not sidecar.mesh.is_file():
        return files
    suffix = sidecar.mesh.suffix.lower()
    refs: list[str] = []
    try:
        if suffix == ".obj":
            text = sidecar.mesh.read_text(encoding="utf-8", errors="replace")
            refs = [m.strip() for m in re.findall(r"^\s*mtllib\s+(.+)$", text, flags=re.M)]
        elif suffix == ".gltf":
            doc = json.loads(sidecar.mesh.read_text(encoding="utf-8"))
            refs = [e["uri"] for key in ("buffers", "images") for e in doc.get(key, []) if "uri" in e]
    except (ValueError, OSError):
        refs = []  # unreadable: the loader reports it; the digest still covers the main file
    for ref in refs:
        if not ref.startswith("data:") and (sidecar.mesh.parent / ref).is_file():
            files.append(sidecar.mesh.parent / ref)
    return files


def load_mesh_house(sidecar_path: str) -> SceneRecord:
    """Read a sidecar and its mesh file into a SceneRecord (not yet validated)."""
    sc = read_sidecar(sidecar_path)
    scene = _load_scene(sc.mesh)
    kd = _mtl_diffuse(sc)
    shapes = []
    for name, material, verts, faces, refl in _in_file_order(list(_scene_meshes(scene, sc.mesh)), sc.mesh):
        verts = _to_world(verts, sc.up, sc.unit)
        refl = kd.get(material, refl)
        emission = _first_match(sc.emitters, name, material) or (0.0, 0.0, 0.0)
        shapes.append(
            Shape(
                name=name,
                label=_label(sc, name, material, max(emission) > 0),
                vertices=verts.astype(np.float32),
                faces=faces.astype(np.int32),
                reflectance=refl if refl is not None else sc.default_reflectance,
                emission=emission,
            )
        )
    rooms = []
    for i, r in enumerate(sc.rooms):
        corners = np.array(np.meshgrid(*zip(r["bbox_min"], r["bbox_max"]), indexing="ij")).reshape(3, -1).T
        world = _to_world(corners, sc.up, sc.unit)
        rooms.append(Room(i, r["name"], tuple(map(float, world.min(0))), tuple(map(float, world.max(0)))))
    for shape in shapes:
        shape.room = _room_of(shape.name, sc.rooms)
    viewpoints = [
        Viewpoint(
            origin=tuple(map(float, _to_world(np.array([v["origin"]]), sc.up, sc.unit)[0])),
            target=tuple(map(float, _to_world(np.array([v["target"]]), sc.up, sc.unit)[0])),
            up=tuple(map(float, _to_world(np.array([v["up"]]), sc.up, 1.0)[0])),
            fov_deg=float(v["fov_deg"]),
        )
        for v in sc.viewpoints
    ]
    meta = {"sidecar": str(sc.path), "mesh": str(sc.mesh), "up": sc.up, "unit": sc.unit}
    return SceneRecord(house_id=sc.house_id, source="mesh", shapes=shapes, rooms=rooms, viewpoints=viewpoints,
                       meta=meta)


def _load_scene(mesh_path: Path) -> trimesh.Scene:
    where = str(mesh_path)
    if not mesh_path.is_file():
        raise scene_error(where, "file not found")
    suffix = mesh_path.suffix.lower()
    if suffix not in READ_FORMATS:
        raise scene_error(where, f"unsupported mesh format '{suffix}' (one of {', '.join(READ_FORMATS)})")
    # process=False keeps vertices as stored (no merging/reordering): round trips stay exact.
    kwargs: dict[str, Any] = {"process": False}
    if suffix == ".obj":
        kwargs.update(split_objects=True, group_material=False)
    try:
        scene = trimesh.load(str(mesh_path), force="scene", **kwargs)
    except Exception as exc:  # trimesh raises whatever its parsers raise on bad bytes
        raise scene_error(where, f"corrupt mesh ({type(exc).__name__}: {exc})") from None
    if not any(isinstance(g, trimesh.Trimesh) for g in scene.geometry.values()):
        raise scene_error(where, "corrupt mesh: no triangle geometry could be read")
    return scene


def _scene_meshes(scene: trimesh.Scene, mesh_path: Path):
    """(name, material name, world vertices, faces, reflectance or None) per scene-graph node, in file order."""
    used: set[str] = set()
    for gname, geom in scene.geometry.items():
        if not isinstance(geom, trimesh.Trimesh):
            continue
        for node in sorted(scene.graph.geometry_nodes.get(gname, [])):
            transform, _ = scene.graph[node]
            verts = np.asarray(geom.vertices, np.float64)
            faces = np.asarray(geom.faces, np.int64)
            verts = verts @ transform[:3, :3].T + transform[:3, 3]
            if np.linalg.det(transform[:3, :3]) < 0:  # mirroring flips the winding
                faces = faces[:, ::-1]
            name = mesh_path.stem if node == mesh_path.name else str(node)
            base, k = name, 1
            while name in used:
                name, k = f"{base}_{k}", k + 1
            used.add(name)
            material = getattr(getattr(geom.visual, "material", None), "name", None)
            yield name, material, verts, faces, _reflectance(geom)


def _in_file_order(meshes: list, mesh_path: Path) -> list:
    """OBJ objects in the order the file lists them (trimesh's OBJ reader does not keep it)."""
    if mesh_path.suffix.lower() != ".obj":
        return meshes
    text = mesh_path.read_text(encoding="utf-8", errors="replace")
    order = {n: i for i, n in reversed(list(enumerate(re.findall(r"^o[ \t]+(.*?)[ \t]*$", text, flags=re.M))))}
    return sorted(meshes, key=lambda m: order.get(m[0], len(order)))


def _mtl_diffuse(sc: Sidecar) -> dict[str, tuple[float, float, float]]:
    """Kd per material of an OBJ's MTL files, read at full precision (trimesh keeps 8 bits)."""
    colours: dict[str, tuple[float, float, float]] = {}
    if sc.mesh.suffix.lower() != ".obj":
        return colours
    for mtl in mesh_files(sc)[1:]:
        current = None
        for line in mtl.read_text(encoding="utf-8", errors="replace").splitlines():
            parts = line.split()
            if len(parts) >= 2 and parts[0] == "newmtl":
                current = line.split(None, 1)[1].strip()
            elif len(parts) == 4 and parts[0] == "Kd" and current is not None:
                try:
                    colours[current] = _rgb([float(c) for c in parts[1:]])
                except ValueError:
                    pass  # a malformed Kd falls back to what trimesh read
    return colours


def _reflectance(geom: trimesh.Trimesh) -> tuple[float, float, float] | None:
    exact = geom.metadata.get(REFLECTANCE_EXTRA)
    if exact is not None:
        return _rgb(exact)
    visual = geom.visual
    material = getattr(visual, "material", None)
    if material is not None:
        factor = getattr(material, "baseColorFactor", None)
        if factor is None:
            factor = getattr(material, "diffuse", None)
        colour = np.ones(3) if factor is None else np.asarray(factor, np.float64)[:3] / 255.0
        texture = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        if texture is not None:
            srgb = np.asarray(texture.convert("RGB"), np.float64).reshape(-1, 3).mean(axis=0) / 255.0
            colour = colour * np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
        if factor is not None or texture is not None:
            return _rgb(np.clip(colour, 0.0, 1.0))
    if isinstance(visual, trimesh.visual.ColorVisuals) and visual.defined:
        return _rgb(np.clip(np.asarray(visual.face_colors, np.float64)[:, :3].mean(axis=0) / 255.0, 0.0, 1.0))
    return None


def _to_world(points: np.ndarray, up: str, unit: float) -> np.ndarray:
    """File coordinates -> metres, +Y up (z-up: rotate -90° about x, (x, y, z) -> (x, z, -y))."""
    p = np.asarray(points, np.float64) * unit
    if up == "z":
        p = np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1)
    return p


def _glob(pattern: str, text: str | None) -> bool:
    return text is not None and fnmatch.fnmatchcase(text.lower(), pattern.lower())


def _first_match(entries: tuple[tuple[str, Any], ...], name: str, material: str | None) -> Any:
    """Value of the first (glob, value) entry matching the name, else the first matching the material."""
    for text in (name, material):
        for pattern, value in entries:
            if _glob(pattern, text):
                return value
    return None


def _label(sc: Sidecar, name: str, material: str | None, emissive: bool) -> str:
    if _first_match(tuple((g, True) for g in sc.windows), name, material):
        return "window"
    return (
        _first_match(sc.labels, name, material)
        or infer_label(name)
        or (infer_label(material) if material else None)
        or ("light" if emissive else "other")
    )


def _room_of(name: str, rooms: tuple[dict[str, Any], ...]) -> int:
    for i, r in enumerate(rooms):
        if any(_glob(g, name) for g in r.get("shapes", ())):
            return i
    for i, r in enumerate(rooms):
        if "shapes" not in r and name.lower().startswith(r["name"].lower() + "_"):
            return i
    return -1


def _rgb(value: Any) -> tuple[float, float, float]:
    arr = np.asarray(value, np.float64).reshape(-1)
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if arr.size != 3:
        raise ValueError(f"expected an RGB triple, got {value!r}")
    return tuple(float(c) for c in arr)


def _room_entry(r: dict[str, Any]) -> dict[str, Any]:
    entry = {"name": str(r["name"]), "bbox_min": _rgb(r["bbox_min"]), "bbox_max": _rgb(r["bbox_max"])}
    if "shapes" in r:
        entry["shapes"] = tuple(str(s) for s in r["shapes"])
    return entry


def _viewpoint_entry(v: dict[str, Any]) -> dict[str, Any]:
    return {"origin": _rgb(v["origin"]), "target": _rgb(v["target"]), "up": _rgb(v.get("up", (0.0, 1.0, 0.0))),
            "fov_deg": float(v.get("fov_deg", 60.0))}


# -- writing ----------------------------------------------------------------------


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
            name=shape.name, baseColorFactor=[*shape.reflectance, 1.0], doubleSided=True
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
