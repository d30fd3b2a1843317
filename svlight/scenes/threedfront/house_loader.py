"""A 3D-FRONT house file + the 3D-FUTURE models it places -> SceneRecord (not yet validated).

Every mesh entry a room places becomes one shape in that room (entries no room places are
kept with room -1); every furniture placement becomes one shape per model part (a lamp's
emitting faces a shape of their own, label "light"). Rooms: the house's ``scene.room[]`` in
order, named by their ``instanceid``, typed by ``type`` (in ``meta["room_types"]``), boxed by
their Floor meshes across and up to their Ceiling meshes (their other meshes where these are
absent).

What real files hold, and what the record makes of it (docs/scenes.md):
- furniture entries without ``valid: true`` are unpublished models: left out and counted
  (``meta["unpublished"]``: placements, ``meta["unpublished_entries"]``: entries), never an error;
  so are placements whose ``ref`` names no entry at all (real files place doors and windows their
  release left out of ``furniture``: ``meta["unresolved_refs"]`` lists them, room/child: ref) and
  mesh entries without vertices or triangles (``meta["empty_meshes"]``: nothing to draw);
- house meshes get no shading normals (the file's are not normals): their winding is set from
  what they are (``orient``: floors up, ceilings down, walls and ceiling steps into their room,
  reveals into their opening); ``meta["facing"]`` counts the faces turned and the file normals
  that disagreed; meshes mounted on the shell (baseboards, customised ceilings and feature walls)
  and reveals are lifted ``OVERLAY_M`` off the surface that real files lay them on (coplanar
  surfaces z-fight into speckle);
- openings (``openings``): Window / Door / Hole / Pocket meshes are solid reveals, a Window
  (and a Door or Hole that leads outdoors) also a portal across the opening; BayWindow meshes
  keep their frames, boards and header and leave only their panes open;
- models in centimetres are scaled to metres (``units``; ``meta["scaled_models"]``);
- materials: ``UVTransform`` scales the UVs, a texture is looked up by the material's ``jid``
  (then by its URL's folder), colours stand where there is none (as albedos no brighter
  than ``MAX_ALBEDO``), glass parts of furniture are thin glass, normal maps are dropped and
  listed (``meta["dropped_maps"]``);
- lamps: a lamp reaching above the ceiling over it is lowered to sit under it
  (``meta["lamps"]``: per lamp the rule that chose its emitting faces and how far it moved);
- a placement whose box leaves the house's envelope by more than ``ENVELOPE_M`` is dropped and
  listed (``meta["outside"]``).

What is missing or broken — a model folder, ``raw_model.obj``, ``texture.png``, a category,
a mesh texture, a mesh entry whose geometry is broken (out-of-range face indices, non-finite
coordinates) — fails the house with a one-line reason naming the house, the entry and the file
(``missing = "fail"``), or with ``missing = "skip"`` drops that object alone (a mesh texture:
keeps the mesh's colour) and records the reason in ``meta["skipped"]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.labels import name_tokens
from svlight.scenes.meshfile.source_materials import load_texture
from svlight.scenes.record import Material, Room, SceneError, SceneRecord, Shape, Texture, srgb_to_linear
from svlight.scenes.threedfront.catalogue import (
    Category, ModelPart, model_texture, read_model, read_model_info)
from svlight.scenes.threedfront.house_json import (
    FrontChild, FrontFurniture, FrontHouse, FrontMaterial, FrontMesh, FrontRoom, parse_house)
from svlight.scenes.threedfront.labels import furniture_label, mesh_label
from svlight.scenes.threedfront.lamps import emitting_faces, is_lamp
from svlight.scenes.threedfront.openings import (
    BAY_TYPE, EXTERIOR_TYPES, PORTAL_TYPES, REVEAL_TYPES, bay_panes, leads_outside, opening_portal)
from svlight.scenes.threedfront.orient import (
    OVERLAY_M, OVERLAY_TYPES, Footprint, ceiling_over, face_normals, lift, orient_faces)
from svlight.scenes.threedfront.transform import flips_winding, place_normals, place_points
from svlight.scenes.threedfront.units import model_scale
from svlight.scenes.validate import scene_error

# Bump when the same files give another record.
LOADER_VERSION = 3
MISSING_POLICIES = ("fail", "skip")
TEXTURE_NAMES = ("texture.png", "texture.jpg")
ENVELOPE_M = 0.5  # a placement may reach this far past the house's floors, walls and ceilings
LAMP_GAP_M = 0.01  # a lowered lamp's top sits this far under its ceiling
GLASS_WORDS = frozenset({"glass", "glazing", "transparent"})  # furniture parts rendered as thin glass
_MESH_GREY = (0.5, 0.5, 0.5)  # a mesh without a material
MAX_ALBEDO = 0.9  # a colour's brightest channel as albedo: white paint reflects 80-90%
_CLEAR = Material(kind="thin_dielectric", base_color=(1.0, 1.0, 1.0), roughness=0.0, name="glass")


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
class _Model:
    parts: list[ModelPart]
    texture: str | None
    scale: float  # to metres
    scale_reason: str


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
    models: dict[str, _Model] = field(default_factory=dict)
    failed: dict[str, tuple[str, str]] = field(default_factory=dict)  # jid -> (file, reason)
    mesh_textures: dict[str, str] = field(default_factory=dict)  # file -> texture key
    names: set[str] = field(default_factory=set)
    facing: dict[str, int] = field(default_factory=dict)
    dropped_maps: set[str] = field(default_factory=set)
    outside: list[str] = field(default_factory=list)
    glass_parts: int = 0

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

    def count(self, key: str, n: int) -> None:
        self.facing[key] = self.facing.get(key, 0) + int(n)


@dataclass
class _RoomGeometry:
    """What the furniture pass needs of a room: its floor seen from above, its floor and ceiling."""

    footprint: Footprint
    floor_y: float | None
    ceiling: list[tuple[np.ndarray, np.ndarray]]  # placed Ceiling meshes (vertices, faces)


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
    where = str(house.path)
    for reason in house.bad_meshes.values():  # each broken mesh fails or skips alone
        b.missing(where, f"house {house.uid}: {reason}")
    # Meshes first: the rooms' floors and ceilings decide where furniture and lamps may go.
    geometry = {r.index: _room_geometry(house, r) for r in house.rooms}
    everywhere = Footprint(np.concatenate([g.footprint.tris for g in geometry.values()])
                           if geometry else np.zeros((0, 3, 2)))
    placed: set[str] = set()
    furniture: list[tuple[FrontRoom, FrontChild, FrontFurniture]] = []
    unpublished = 0
    unresolved: list[str] = []
    empty = set(house.empty_meshes)
    for room in house.rooms:
        for child in room.children:
            if child.ref in house.meshes:
                placed.add(child.ref)
                _add_mesh(b, house.meshes[child.ref], child, room.index, room.name, geometry[room.index], everywhere)
            elif child.ref in house.bad_meshes or child.ref in empty:
                continue  # reported above / nothing to draw
            elif child.ref in house.furniture:
                f = house.furniture[child.ref]
                if not f.valid:
                    unpublished += 1
                    continue
                furniture.append((room, child, f))
            else:
                # Real files place models their release left out of ``furniture`` altogether (the
                # doors and windows that ``extension.door`` / ``extension.window`` still name):
                # unpublished placements like the entries without ``valid``, counted, never an error.
                unresolved.append(f"{room.name}/{child.instance}: {child.ref}")
    for uid, mesh in house.meshes.items():
        if uid not in placed:
            _add_mesh(b, mesh, None, -1, "house", _RoomGeometry(everywhere, None, []), everywhere)
    envelope = _envelope(b.shapes)
    # Lamps go under the ceilings as built (overlays lifted off the file's planes), not as read.
    built = {i: replace(g, ceiling=[(s.vertices, s.faces) for s in b.shapes if s.label == "ceiling" and s.room == i])
             for i, g in geometry.items()}
    for room, child, f in furniture:
        _add_furniture(b, future, f, child, room, built[room.index], envelope)
    rooms, types = _rooms(house.rooms, b.shapes)
    meta: dict[str, Any] = {
        "house_file": str(house.path), "future_path": str(future), "loader_version": LOADER_VERSION,
        "room_types": types, "lamps": b.lamps, "skipped": b.skipped,
        "skipped_count": len(b.skipped), "unpublished": unpublished + len(unresolved),
        "unresolved_refs": unresolved, "empty_meshes": list(house.empty_meshes), "missing_policy": opts.missing,
        "unpublished_entries": sum(not f.valid for f in house.furniture.values()),
        "unit_hint": "3D-FRONT files are in metres: check the house file",
        "facing": dict(sorted(b.facing.items())), "scaled_models": sorted(
            {jid: m.scale_reason for jid, m in b.models.items() if m.scale != 1.0}.items()),
        "dropped_maps": sorted(b.dropped_maps), "outside": b.outside, "glass_parts": b.glass_parts,
    }
    if b.notes:
        meta["notes"] = sorted(b.notes)
    used = {s.material.base_color_texture for s in b.shapes if s.material and s.material.base_color_texture}
    return SceneRecord(house_id=house_id or house.uid, source="3dfront", shapes=b.shapes,
                       rooms=rooms, meta=meta,
                       textures={k: b.textures[k] for k in sorted(used)})


# -- meshes of the house file -------------------------------------------------------------
def _child_transform(child: FrontChild | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if child is None:
        return np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.ones(3)
    return child.pos, child.rot, child.scale


def _room_geometry(house: FrontHouse, room: FrontRoom) -> _RoomGeometry:
    floors, ceilings = [], []
    for c in room.children:
        mesh = house.meshes.get(c.ref)
        if mesh is None:
            continue
        label = mesh_label(mesh.type)
        if label in ("floor", "ceiling"):
            v = place_points(mesh.vertices, *_child_transform(c))
            (floors if label == "floor" else ceilings).append((v, mesh.faces))
    floor_y = min(float(v[:, 1].min()) for v, _ in floors) if floors else None
    return _RoomGeometry(Footprint.of_floors(floors), floor_y, ceilings)


def mesh_texture_file(texture_path: str, url: str, jid: str = "") -> Path | None:
    """``<texture_path>/<material jid>/texture.png`` (or .jpg), else the URL's last folder; None without a folder.

    The toolbox names a mesh texture's folder by the material's ``jid``, BlenderProc by the
    folder of its URL; in the published download both are the same id where both are given.
    """
    if not texture_path:
        return None
    parts = [p for p in url.replace("\\", "/").split("/") if p]
    folders = [jid] if jid else []
    folders.append(parts[-2] if len(parts) >= 2 else (parts[0] if parts else "_"))
    for folder in folders:
        for name in TEXTURE_NAMES:
            if (Path(texture_path) / folder / name).is_file():
                return Path(texture_path) / folder / name
    return Path(texture_path) / folders[0] / TEXTURE_NAMES[0]


def _mesh_material(b: _Build, mesh: FrontMesh) -> tuple[Material, FrontMaterial | None]:
    m = b.house.materials.get(mesh.material or "")
    if m is None:
        return Material(kind="diffuse", base_color=_MESH_GREY, name=mesh.type), None
    colour = _albedo(m.color) if m.color is not None else _MESH_GREY
    if m.normal_texture:
        b.dropped_maps.add(f"material {m.uid}: normal map {m.normal_texture}")
    texture = None
    if m.texture_url:
        file = mesh_texture_file(b.opts.texture_path, m.texture_url, m.jid)
        if file is None:
            b.notes.add("mesh textures not read: scenes.threedfront.texture_path is empty (colours only)")
        elif not file.is_file():
            b.missing(str(file), f"house {b.house.uid}: 3D-FRONT texture of material {m.uid} not found "
                                 f"(mesh {mesh.uid})")
        else:
            try:
                if str(file) not in b.mesh_textures:  # floors and walls share a few textures: decode once
                    b.mesh_textures[str(file)] = load_texture(file, b.textures).key
                texture, colour = b.mesh_textures[str(file)], (1.0, 1.0, 1.0)
            except SceneError as exc:
                b.missing(*str(exc).split(": ", 1))
    return Material(kind="diffuse", base_color=colour, base_color_texture=texture, name=f"{mesh.type}:{m.uid}"), m


def _albedo(color: tuple[float, float, float]) -> tuple[float, float, float]:
    """A material colour (sRGB 0-255) as a diffuse albedo no brighter than ``MAX_ALBEDO``.

    Most meshes of real houses are ``[255, 255, 255]`` (white paint, or the white a missing texture
    is multiplied by): albedo 1.0 would reflect every photon forever, which no paint does."""
    rgb = srgb_to_linear(np.clip(np.asarray(color, np.float64) / 255.0, 0.0, 1.0))
    peak = float(np.max(rgb))
    if peak > MAX_ALBEDO:
        rgb = rgb * (MAX_ALBEDO / peak)  # keep the hue
    return tuple(float(x) for x in rgb)


def _mesh_uvs(mesh: FrontMesh, m: FrontMaterial | None) -> np.ndarray | None:
    """The mesh's UVs with its material's UVTransform applied (its 2x2 part, as the toolbox applies it)."""
    if mesh.uvs is None:
        return None
    if m is None or m.uv_transform is None:
        return mesh.uvs
    return mesh.uvs @ m.uv_transform[:2, :2].T


def _add_mesh(b: _Build, mesh: FrontMesh, child: FrontChild | None, room: int, room_name: str,
              geometry: _RoomGeometry, house_floor: Footprint) -> None:
    pos, rot, scale = _child_transform(child)
    label = mesh_label(mesh.type)
    material, front_material = _mesh_material(b, mesh)
    uvs = _mesh_uvs(mesh, front_material)
    if material.base_color_texture is not None and uvs is None:
        mean = b.textures[material.base_color_texture].linear_mean()
        material = Material(kind="diffuse", base_color=mean, name=material.name)
    emission = (b.opts.lamp_radiance,) * 3 if label == "light" else (0.0, 0.0, 0.0)
    v = place_points(mesh.vertices, pos, rot, scale)
    _count_file_normals(b, mesh, v)
    name = f"{room_name}/{mesh.type or 'mesh'}/{mesh.uid}"
    if mesh.type == BAY_TYPE:
        pane = bay_panes(v, mesh.faces)
        if pane.any():
            _append_placed(b, f"{name}/pane", "window", room, v, mesh.faces[pane], None, None, (0.0,) * 3)
            b.count("bay_pane_faces", int(pane.sum()))
        faces = mesh.faces[~pane]
        if len(faces):
            faces, flipped = orient_faces(v, faces, "into_room", geometry.footprint, _height(geometry, v))
            b.count("flipped_wall", flipped)
            _append_placed(b, name, "wall", room, v, faces, uvs, material, emission)
        return
    if mesh.type in REVEAL_TYPES:
        faces, flipped = orient_faces(v, mesh.faces, "inward")
        b.count("flipped_reveal", flipped)
        # Reveals lie on the faces of the wall's cut (a door's Pocket: 10 m² in one published
        # house): lifted into the opening, they are what is seen.
        _append_placed(b, name, label, room, lift(v, faces, OVERLAY_M), faces, uvs, material, emission)
        b.count("lifted_overlay", len(faces))
        portal = opening_portal(v, mesh.faces) if mesh.type in PORTAL_TYPES | EXTERIOR_TYPES else None
        if portal is not None and mesh.type not in PORTAL_TYPES and not leads_outside(portal[0], house_floor.contains):
            portal = None  # an inner door or passage: both sides are the house's
        if portal is not None:
            _append_placed(b, f"{name}/opening", "window", room, portal[0], portal[1], None, None, (0.0,) * 3)
        return
    rule = {"floor": "up", "ceiling": "down"}.get(label, "into_room")
    faces, flipped = orient_faces(v, mesh.faces, rule, geometry.footprint, _height(geometry, v),
                                  outward=mesh.type == "WallOuter")
    b.count(f"flipped_{label}", flipped)
    if mesh.type in OVERLAY_TYPES:  # off the wall / ceiling it lies on, towards where it is seen from
        v = lift(v, faces, OVERLAY_M)
        b.count("lifted_overlay", len(faces))
    _append_placed(b, name, label, room, v, faces, uvs, material, emission)


def _height(geometry: _RoomGeometry, v: np.ndarray) -> tuple[float, float]:
    lo = geometry.floor_y if geometry.floor_y is not None else float(v[:, 1].min())
    tops = [float(cv[:, 1].max()) for cv, _ in geometry.ceiling]
    return lo, max(tops) if tops else float(v[:, 1].max())


def _count_file_normals(b: _Build, mesh: FrontMesh, v: np.ndarray) -> None:
    """How many faces the file's normals contradict (its vertex normals averaged per face)."""
    if mesh.normals is None or mesh.type not in ("Floor", "Ceiling"):
        return
    n, area = face_normals(v, mesh.faces)
    want = 1.0 if mesh.type == "Floor" else -1.0
    given = mesh.normals[mesh.faces].mean(axis=1)
    ok = area > 0
    b.count(f"file_normals_{mesh.type.lower()}_faces", int(ok.sum()))
    b.count(f"file_normals_{mesh.type.lower()}_agree", int(np.sum(ok & (given[:, 1] * want > 0)
                                                                      & (np.einsum("ij,ij->i", given, n) > 0))))


def _append_placed(b: _Build, name: str, label: str, room: int, v: np.ndarray, faces: np.ndarray,
                   uvs: np.ndarray | None, material: Material | None, emission: tuple[float, ...],
                   normals: np.ndarray | None = None) -> Shape:
    """A shape of world-space vertices (the faces' own); shading normals only where given (models')."""
    f = np.asarray(faces, np.int64)
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    reflectance = np.asarray(material.base_color if material else _MESH_GREY, np.float64)
    if material is not None and material.base_color_texture is not None:
        reflectance = reflectance * np.asarray(b.textures[material.base_color_texture].linear_mean())
    shape = Shape(name=b.unique(name), label=label, vertices=np.asarray(v, np.float64)[used].astype(np.float32),
                  faces=remap[f].astype(np.int32),
                  reflectance=tuple(float(x) for x in np.clip(reflectance, 0.0, 1.0)),  # type: ignore[arg-type]
                  emission=tuple(float(x) for x in emission),  # type: ignore[arg-type]
                  room=room, normals=None if normals is None else np.asarray(normals, np.float32)[used],
                  uvs=None if uvs is None else np.asarray(uvs, np.float32)[used],
                  material=material, emitter_two_sided=max(emission) > 0)
    b.shapes.append(shape)
    return shape


def _envelope(shapes: list[Shape]) -> tuple[np.ndarray, np.ndarray] | None:
    pts = [s.vertices for s in shapes if s.label in ("floor", "ceiling", "wall") and len(s.vertices)]
    if not pts:
        return None
    allv = np.concatenate(pts).astype(np.float64)
    return allv.min(axis=0), allv.max(axis=0)


# -- furniture ----------------------------------------------------------------------------
def _category(b: _Build, jid: str, own: str | None) -> str | None:
    c = b.categories.get(jid)
    return c.text if c is not None else own


def _model(b: _Build, future: Path, f: FrontFurniture) -> _Model | None:
    """Parts (in metres), texture key and units of a model, read once per house; None when missing."""
    jid = f.jid
    if jid in b.failed:
        b.missing(*b.failed[jid])
        return None
    if jid in b.models:
        return b.models[jid]
    tex_path = model_texture(future, jid)
    try:
        parts = read_model(future, jid)
        bad = [p.name for p in parts if not np.all(np.isfinite(p.vertices))]
        if bad:
            raise scene_error(str(future / jid / "raw_model.obj"), f"non-finite vertices in part {bad[0]}")
        if not tex_path.is_file():
            raise scene_error(str(tex_path), "3D-FUTURE model texture not found")
        key = load_texture(tex_path, b.textures).key
    except SceneError as exc:
        path, reason = str(exc).split(": ", 1)
        reason = f"house {b.house.uid}: furniture {f.uid} (jid {jid}): {reason}"
        b.failed[jid] = (path, reason)
        b.missing(path, reason)
        return None
    allv = np.concatenate([p.vertices for p in parts]) if parts else np.zeros((0, 3))
    factor, why = model_scale(np.ptp(allv, axis=0) if len(allv) else np.zeros(3), f.bbox)
    if factor != 1.0:
        parts = [ModelPart(p.name, p.vertices * factor, p.faces, p.uvs, p.normals) for p in parts]
    b.models[jid] = _Model(parts, key, factor, why)
    return b.models[jid]


def _add_furniture(b: _Build, future: Path, f: FrontFurniture, child: FrontChild, room: FrontRoom,
                   geometry: _RoomGeometry, envelope: tuple[np.ndarray, np.ndarray] | None) -> None:
    jid = f.jid
    category = _category(b, jid, f.category)
    if category is None:
        b.missing(str(future / "model_info.json"), f"house {b.house.uid}: furniture {f.uid}: no category for model "
                                                  f"{jid} (not in model_info.json, none in the house file)")
        return
    model = _model(b, future, f)
    if model is None:
        return
    parts, tex = model.parts, model.texture
    name = f"{room.name}/{child.instance}"
    placed = [place_points(p.vertices, child.pos, child.rot, child.scale) for p in parts]
    # A model's own OBJ normals are kept (unlike the house file's): turned with it.
    turned = [place_normals(p.normals, child.rot, child.scale) if p.normals is not None else None for p in parts]
    allv = np.concatenate(placed) if placed else np.zeros((0, 3))
    lamp = is_lamp(category)
    lowered = 0.0
    if lamp and len(allv):  # real lamps reach up to 0.5 m through their ceiling: hang them under it
        ceiling = ceiling_over(geometry.ceiling, 0.5 * (allv.min(0) + allv.max(0))[[0, 2]])
        if ceiling is not None and allv[:, 1].max() > ceiling + 1e-6:  # touching it is fine
            lowered = float(allv[:, 1].max() - (ceiling - LAMP_GAP_M))
            placed = [v - np.array([0.0, lowered, 0.0]) for v in placed]
            allv = allv - np.array([0.0, lowered, 0.0])
    if envelope is not None and len(allv) and (np.any(allv.min(0) < envelope[0] - ENVELOPE_M)
                                               or np.any(allv.max(0) > envelope[1] + ENVELOPE_M)):
        b.outside.append(f"{name} (furniture {f.uid}, jid {jid}): box {np.round(allv.min(0), 2).tolist()}.."
                         f"{np.round(allv.max(0), 2).tolist()} leaves the house's envelope by over {ENVELOPE_M} m")
        return
    masks, rule = emitting_faces(parts, category) if lamp else ([np.zeros(len(p.faces), bool) for p in parts], "")
    base = furniture_label(category)
    material = Material(kind="diffuse", base_color=(1.0, 1.0, 1.0), base_color_texture=tex, name=f"{jid}:texture")
    flip = flips_winding(child.scale)
    n_emit = 0
    for part, world, normals, mask in zip(parts, placed, turned, masks):
        glass = not lamp and bool(GLASS_WORDS & set(name_tokens(part.name)))
        b.glass_parts += int(glass)
        for emits, faces in ((True, part.faces[mask]), (False, part.faces[~mask])):
            if len(faces) == 0:
                continue
            if flip:
                faces = faces[:, ::-1]
            mat = _CLEAR if glass else material
            uvs = None if glass else part.uvs
            if not glass and uvs is None:
                mat = Material(kind="diffuse", base_color=b.textures[tex].linear_mean(), name=material.name)
            emission = (b.opts.lamp_radiance,) * 3 if emits else (0.0, 0.0, 0.0)
            _append_placed(b, f"{name}/{part.name}" + ("/light" if emits else ""), "light" if emits else base,
                           room.index, world, faces, uvs, mat, emission, normals)
            n_emit += int(emits)
    if lamp:
        b.lamps.append({"name": name, "jid": jid, "category": category, "rule": rule, "emitters": n_emit,
                        "lowered_m": round(lowered, 4)})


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
