"""A 3D-FRONT house file + the 3D-FUTURE models it places -> SceneRecord (not yet validated).

Every mesh entry a room places becomes one shape in that room (entries no room places are
kept with room -1); every furniture placement becomes one shape per model part (a lamp's
emitting faces a shape of their own, label "light"). Rooms: the house's ``scene.room[]`` in
order, named by their ``instanceid``, typed by ``type`` (in ``meta["room_types"]``), boxed by
their Floor meshes across and up to their Ceiling meshes (their other meshes where these are
absent). A furniture entry the house marks ``valid: false`` (not published) is left out and
counted (``meta["unpublished"]``).

What is missing or unreadable — a model folder, ``raw_model.obj``, ``texture.png``, a category,
a mesh texture, a child whose ``ref`` resolves to nothing — fails the house with a one-line reason
naming the file (``missing = "fail"``), or with ``missing = "skip"`` drops the object (a mesh
texture: keeps the mesh's colour) and records the reason in ``meta["skipped"]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.meshfile.source_materials import load_texture
from svlight.scenes.record import Material, Room, SceneError, SceneRecord, Shape, Texture, srgb_to_linear
from svlight.scenes.threedfront.catalogue import (
    Category, ModelPart, model_texture, read_model, read_model_info)
from svlight.scenes.threedfront.house_json import FrontChild, FrontHouse, FrontMesh, FrontRoom, parse_house
from svlight.scenes.threedfront.labels import furniture_label, mesh_label
from svlight.scenes.threedfront.lamps import emitting_faces, is_lamp
from svlight.scenes.threedfront.transform import flips_winding, place_normals, place_points
from svlight.scenes.validate import scene_error

# Bump when the same files give another record.
LOADER_VERSION = 1
MISSING_POLICIES = ("fail", "skip")
TEXTURE_NAMES = ("texture.png", "texture.jpg")
_MESH_GREY = (0.5, 0.5, 0.5)  # a mesh without a material


@dataclass(frozen=True)
class FrontOptions:
    """The ``[scenes.threedfront]`` section, as the loader reads it."""

    future_path: str
    texture_path: str = ""
    missing: str = "fail"
    lamp_radiance: float = 0.12

    @classmethod
    def of(cls, section: Any) -> "FrontOptions":
        get = section.get if isinstance(section, dict) else (lambda k, d=None: getattr(section, k, d))
        opts = cls(str(get("future_path", "") or ""), str(get("texture_path", "") or ""),
                   str(get("missing", "fail")), float(get("lamp_radiance", 0.12)))
        if opts.missing not in MISSING_POLICIES:
            raise ValueError(f"scenes.threedfront.missing must be one of {MISSING_POLICIES}, got {opts.missing!r}")
        return opts


@dataclass
class _Build:
    house: FrontHouse
    opts: FrontOptions
    categories: dict[str, Category]
    shapes: list[Shape] = field(default_factory=list)
    textures: dict[str, Texture] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    lamps: list[dict[str, Any]] = field(default_factory=list)
    notes: set[str] = field(default_factory=set)
    models: dict[str, tuple[list[ModelPart], str | None]] = field(default_factory=dict)
    failed: dict[str, tuple[str, str]] = field(default_factory=dict)  # jid -> (file, reason)
    mesh_textures: dict[str, str] = field(default_factory=dict)  # file -> texture key
    names: set[str] = field(default_factory=set)

    def missing(self, path: str, reason: str) -> None:
        """Fail the house, or record the skip, per the missing policy."""
        if self.opts.missing == "fail":
            raise scene_error(path, f"{reason} (scenes.threedfront.missing = \"skip\" drops such objects)")
        self.skipped.append(f"{path}: {reason}")

    def unique(self, name: str) -> str:
        base, k = name, 1
        while name in self.names:
            name, k = f"{base}_{k}", k + 1
        self.names.add(name)
        return name


def future_folder(opts: FrontOptions, house_path: Path) -> Path:
    """The 3D-FUTURE model folder; SceneError when unset or absent (every house needs it)."""
    if not opts.future_path:
        raise scene_error(str(house_path), "scenes.threedfront.future_path is empty: point it at the 3D-FUTURE-model "
                                           "folder")
    future = Path(opts.future_path)
    if not future.is_dir():
        raise scene_error(str(future), "3D-FUTURE model folder not found (scenes.threedfront.future_path)")
    return future


def load_front_house(path: str | Path, section: Any, house_id: str | None = None,
                     categories: dict[str, Category] | None = None) -> SceneRecord:
    """Read one house file and the models it places; raises SceneError naming the file at fault."""
    opts = FrontOptions.of(section)
    house = parse_house(path)
    future = future_folder(opts, house.path)
    b = _Build(house, opts, read_model_info(future) if categories is None else categories)
    placed: set[str] = set()
    unpublished = 0
    for room in house.rooms:
        for child in room.children:
            if child.ref in house.meshes:
                placed.add(child.ref)
                _add_mesh(b, house.meshes[child.ref], child, room.index, room.name)
            elif child.ref in house.furniture:
                f = house.furniture[child.ref]
                if not f.valid:
                    unpublished += 1
                    continue
                _add_furniture(b, future, f.jid, f.category, child, room)
            else:
                b.missing(str(house.path), f"{room.name} child {child.instance}: ref {child.ref} names no furniture "
                                           "or mesh entry")
    for uid, mesh in house.meshes.items():
        if uid not in placed:
            _add_mesh(b, mesh, None, -1, "house")
    rooms, types = _rooms(house.rooms, b.shapes)
    meta: dict[str, Any] = {
        "house_file": str(house.path), "future_path": str(future), "loader_version": LOADER_VERSION,
        "room_types": types, "lamps": b.lamps, "skipped": b.skipped,
        "skipped_count": len(b.skipped), "unpublished": unpublished, "missing_policy": opts.missing,
        "unit_hint": "3D-FRONT files are in metres: check the house file",
    }
    if b.notes:
        meta["notes"] = sorted(b.notes)
    used = {s.material.base_color_texture for s in b.shapes if s.material and s.material.base_color_texture}
    return SceneRecord(house_id=house_id or house.uid, source="3dfront", shapes=b.shapes,
                       rooms=rooms, meta=meta,
                       textures={k: b.textures[k] for k in sorted(used)})


# -- meshes of the house file -------------------------------------------------------------
def mesh_texture_file(texture_path: str, url: str) -> Path | None:
    """``<texture_path>/<the URL's last folder>/texture.png`` (or .jpg); None when ``texture_path`` is empty."""
    if not texture_path:
        return None
    parts = [p for p in url.replace("\\", "/").split("/") if p]
    folder = Path(texture_path) / (parts[-2] if len(parts) >= 2 else (parts[0] if parts else "_"))
    for name in TEXTURE_NAMES:
        if (folder / name).is_file():
            return folder / name
    return folder / TEXTURE_NAMES[0]


def _mesh_material(b: _Build, mesh: FrontMesh) -> Material:
    m = b.house.materials.get(mesh.material or "")
    if m is None:
        return Material(kind="diffuse", base_color=_MESH_GREY, name=mesh.type)
    colour = tuple(float(x) for x in srgb_to_linear(np.clip(np.asarray(m.color) / 255.0, 0.0, 1.0))) \
        if m.color is not None else _MESH_GREY
    texture = None
    if m.texture_url:
        file = mesh_texture_file(b.opts.texture_path, m.texture_url)
        if file is None:
            b.notes.add("mesh textures not read: scenes.threedfront.texture_path is empty (colours only)")
        elif not file.is_file():
            b.missing(str(file), f"3D-FRONT texture of material {m.uid} not found")
        else:
            try:
                if str(file) not in b.mesh_textures:  # floors and walls share a few textures: decode once
                    b.mesh_textures[str(file)] = load_texture(file, b.textures).key
                texture, colour = b.mesh_textures[str(file)], (1.0, 1.0, 1.0)
            except SceneError as exc:
                b.missing(*str(exc).split(": ", 1))
    return Material(kind="diffuse", base_color=colour, base_color_texture=texture, name=f"{mesh.type}:{m.uid}")


def _add_mesh(b: _Build, mesh: FrontMesh, child: FrontChild | None, room: int, room_name: str) -> None:
    pos, rot, scale = (child.pos, child.rot, child.scale) if child else (np.zeros(3), np.array([0, 0, 0, 1.0]),
                                                                         np.ones(3))
    label = mesh_label(mesh.type)
    material = _mesh_material(b, mesh)
    uvs = mesh.uvs
    if material.base_color_texture is not None and uvs is None:
        mean = b.textures[material.base_color_texture].linear_mean()
        material = Material(kind="diffuse", base_color=mean, name=material.name)
    emission = (b.opts.lamp_radiance,) * 3 if label == "light" else (0.0, 0.0, 0.0)
    _append(b, f"{room_name}/{mesh.type or 'mesh'}/{mesh.uid}", label, room, mesh.vertices, mesh.faces, mesh.normals,
            uvs, material, emission, pos, rot, scale)


# -- furniture ----------------------------------------------------------------------------
def _category(b: _Build, jid: str, own: str | None) -> str | None:
    c = b.categories.get(jid)
    return c.text if c is not None else own


def _model(b: _Build, future: Path, jid: str) -> tuple[list[ModelPart], str | None] | None:
    """Parts and texture key of a model (read once per house); None when it is missing (each placement counts)."""
    if jid in b.failed:
        b.missing(*b.failed[jid])
        return None
    if jid in b.models:
        return b.models[jid]
    tex_path = model_texture(future, jid)
    try:
        parts = read_model(future, jid)
        if not tex_path.is_file():
            raise scene_error(str(tex_path), f"3D-FUTURE model texture not found (furniture jid {jid})")
        key = load_texture(tex_path, b.textures).key
    except SceneError as exc:
        path, reason = str(exc).split(": ", 1)
        b.failed[jid] = (path, reason)
        b.missing(path, reason)
        return None
    b.models[jid] = (parts, key)
    return b.models[jid]


def _add_furniture(b: _Build, future: Path, jid: str, own_category: str | None, child: FrontChild,
                   room: FrontRoom) -> None:
    category = _category(b, jid, own_category)
    if category is None:
        b.missing(str(future / "model_info.json"), f"no category for model {jid} (not in model_info.json, none in "
                                                  "the house file)")
        return
    model = _model(b, future, jid)
    if model is None:
        return
    parts, tex = model
    lamp = is_lamp(category)
    masks, rule = emitting_faces(parts, category) if lamp else ([np.zeros(len(p.faces), bool) for p in parts], "")
    base = furniture_label(category)
    name = f"{room.name}/{child.instance}"
    material = Material(kind="diffuse", base_color=(1.0, 1.0, 1.0), base_color_texture=tex, name=f"{jid}:texture")
    n_emit = 0
    for part, mask in zip(parts, masks):
        for emits, faces in ((True, part.faces[mask]), (False, part.faces[~mask])):
            if len(faces) == 0:
                continue
            used = np.unique(faces)
            remap = np.full(len(part.vertices), -1, np.int64)
            remap[used] = np.arange(len(used))
            uvs = part.uvs[used] if part.uvs is not None else None
            mat = material
            if uvs is None:
                mat = Material(kind="diffuse", base_color=b.textures[tex].linear_mean(), name=material.name)
            emission = (b.opts.lamp_radiance,) * 3 if emits else (0.0, 0.0, 0.0)
            shape = _append(b, f"{name}/{part.name}" + ("/light" if emits else ""), "light" if emits else base,
                            room.index, part.vertices[used], remap[faces],
                            part.normals[used] if part.normals is not None else None, uvs, mat, emission,
                            child.pos, child.rot, child.scale, category=category)
            n_emit += int(emits and shape is not None)
    if lamp:
        b.lamps.append({"name": name, "jid": jid, "category": category, "rule": rule, "emitters": n_emit})


def _append(b: _Build, name: str, label: str, room: int, vertices: np.ndarray, faces: np.ndarray,
            normals: np.ndarray | None, uvs: np.ndarray | None, material: Material,
            emission: tuple[float, float, float], pos: np.ndarray, rot: np.ndarray, scale: np.ndarray,
            category: str | None = None) -> Shape | None:
    v = place_points(vertices, pos, rot, scale)
    f = np.asarray(faces, np.int64)
    if flips_winding(scale):
        f = f[:, ::-1]
    n = place_normals(normals, rot, scale) if normals is not None else None
    reflectance = np.asarray(material.base_color, np.float64)
    if material.base_color_texture is not None:
        reflectance = reflectance * np.asarray(b.textures[material.base_color_texture].linear_mean())
    shape = Shape(name=b.unique(name), label=label, vertices=v.astype(np.float32), faces=f.astype(np.int32),
                  reflectance=tuple(float(x) for x in np.clip(reflectance, 0.0, 1.0)),  # type: ignore[arg-type]
                  emission=tuple(float(x) for x in emission),  # type: ignore[arg-type]
                  room=room, normals=None if n is None else n.astype(np.float32),
                  uvs=None if uvs is None else np.asarray(uvs, np.float32), material=material,
                  emitter_two_sided=max(emission) > 0)
    b.shapes.append(shape)
    return shape


# -- rooms --------------------------------------------------------------------------------
def _rooms(front: list[FrontRoom], shapes: list[Shape]) -> tuple[list[Room], list[str]]:
    """The rooms that hold a floor, ceiling, wall, window or door, renumbered; shapes follow (others -> -1)."""
    boxes = [_room_box(r, shapes) for r in front]
    index = {}
    rooms, types = [], []
    for r, box in zip(front, boxes):
        if box is not None:
            index[r.index] = len(rooms)
            rooms.append(Room(len(rooms), box.name, box.bbox_min, box.bbox_max))
            types.append(r.type)
    for s in shapes:
        s.room = index.get(s.room, -1)
    return rooms, types


def _room_box(room: FrontRoom, shapes: list[Shape]) -> Room | None:
    """Floors across, floor to ceiling up; the room's other meshes where those are absent; None if it has none."""
    mine = [s for s in shapes if s.room == room.index and s.label in ("floor", "ceiling", "wall", "window", "door")]
    if not mine:
        return None
    floors = [s.vertices for s in mine if s.label == "floor"] or [s.vertices for s in mine]
    ceilings = [s.vertices for s in mine if s.label == "ceiling"] or [s.vertices for s in mine]
    f, c = np.concatenate(floors), np.concatenate(ceilings)
    lo = (float(f[:, 0].min()), float(f[:, 1].min()), float(f[:, 2].min()))
    hi = (float(f[:, 0].max()), float(max(c[:, 1].max(), f[:, 1].max())), float(f[:, 2].max()))
    return Room(room.index, room.name, lo, hi)
