"""A small 3D-FRONT house written by the tests, following what real house files hold (nothing downloaded).

Real house files (the 3D-FRONT toolbox's reader, BlenderProc's Front3DLoader, ATISS, and the
houses measured for issue 17) differ from the published schema in ways this fixture reproduces:
- furniture entries of doors and windows with no ``valid`` key at all (uids like ``"2395/model"``,
  no category; their models were never released), placed by the rooms;
- ``normal`` arrays that are not normals: vectors of length 5 that disagree with the faces;
  floors wound downwards, ceilings upwards, every other ``WallInner`` quad wound backwards;
- openings: the walls are cut around them, a ``Window`` / ``Door`` mesh holds the reveals
  (sides, sill, head through the wall's thickness), a ``BayWindow`` mesh holds the glass *and*
  its sill / seat board, header and frames (a mullion and a transom crossing in front of the glass);
- a 3D-FUTURE model in centimetres (shaped like the real ``598194f0-...`` frame: 80 x 58 x 4 cm,
  two ``solid_00N`` groups) whose furniture entry's ``bbox`` is in metres;
- numeric strings in one mesh's ``xyz`` / ``uv`` / ``faces`` (BlenderProc parses them);
- a floor material whose ``UVTransform`` tiles its texture twice, found by the material's ``jid``
  in the 3D-FRONT-texture folder; a wall material with a ``normaltexture``;
- a glass coffee table with ``glass_001`` / ``solid_002`` groups (like the real ``d3eb636c-...``);
- a ceiling lamp whose shade reaches 0.5 m above the ceiling;
- a door placed by its room whose furniture entry the release left out altogether (real houses
  place ~45 such entries each, doors and windows that ``extension.door`` still names), and a mesh
  entry with empty ``xyz`` / ``faces`` (a customised feature model's ``<bottomFace>``).

Measured on 12 published houses (issue 17), the fixture is harsher than they are in one respect:
their floors are already wound up and their ceilings down, and their ``normal`` arrays (unit
length on most meshes, up to 5-9 on some) disagree with the winding on half of the Ceiling, 42%
of the CustomizedCeiling and 9% of the WallInner faces; the fixture winds floors and ceilings
the wrong way too, so that orientation is tested, not assumed.

``write_front_dataset(folder)`` writes ``3D-FRONT/<uid>.json``: two rooms side by side
(LivingRoom x 0..4, Bedroom x 4..7; z 0..3, 2.6 m high), the living room's window in its z = 0
wall (exterior, 0.2 m thick), the doorway in the shared x = 4 wall, the bedroom's bay window in
its x = 7 wall; ``3D-FUTURE-model/`` with ``model_info.json`` and the models (``raw_model.obj``
+ ``texture.png`` + a ``model.mtl`` whose ``Ke`` must be ignored): a textured sofa (placed
twice, once turned 90 degrees about +Y), a floor lamp of one unnamed part, a pendant lamp with
a named ``lampshade``, the ceiling lamp, the framed picture in centimetres and the glass table;
``3D-FRONT-texture/<jid>/texture.png`` for the floor.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

HOUSE_UID = "0a1b2c3d-front-fixture"
SOFA, LAMP, PENDANT, CEILING_LAMP = "sofa-0001", "lamp-0002", "pendant-0003", "ceiling-0005"
PICTURE, TABLE = "598194f0-cm-0006", "d3eb636c-glass-0007"
UNRESOLVED = "5143/model"  # placed, but no furniture entry (as in real house 0a17c68b-...)
EMPTY_MESH = "18073/customizedfeaturemodel_1/18105/customized_feature_model_18105<bottomFace>/16"
UNPUBLISHED = ("2395/model", "2396/model")  # a door and a window entry without "valid"
SOFA_TEXTURE = np.array([[[180, 30, 30], [30, 180, 30]], [[30, 30, 180], [200, 200, 40]]], np.uint8)
FLOOR_TEXTURE = np.full((2, 2, 3), 150, np.uint8)
FLOOR_JID = "5f1e0c9a-floor-texture"
H = 2.6
WALL_T = 0.2  # exterior wall thickness
WINDOW = (1.5, 2.5, 0.9, 2.0)  # x0, x1, y0, y1 in the living room's z = 0 wall
DOOR = (1.0, 1.9, 0.0, 2.1)  # z0, z1, y0, y1 in the x = 4 wall
BAY = (1.0, 2.0, 0.5, 2.2, 0.5)  # z0, z1, y0 (seat top), y1 (header), depth beyond x = 7
BOGUS_NORMAL = [3.0, -4.0, 0.0]  # length 5, agrees with no face


def _quad(p0, u, v) -> tuple[list[list[float]], list[list[int]], list[list[float]]]:
    p0, u, v = (np.asarray(a, float) for a in (p0, u, v))
    verts = [p0, p0 + u, p0 + u + v, p0 + v]
    return [list(map(float, x)) for x in verts], [[0, 1, 2], [0, 2, 3]], [[0, 0], [1, 0], [1, 1], [0, 1]]


def _mesh_entry(uid: str, kind: str, material: str, quads, backwards=()) -> dict:
    """A mesh entry as real files write it: flat arrays, and a ``normal`` array that is no normal."""
    xyz, faces, uv = [], [], []
    for k, (p0, u, v) in enumerate(quads):
        q, f, t = _quad(p0, u, v)
        base = len(xyz)
        xyz += q
        tris = [[base + i for i in tri] for tri in f]
        faces += [tri[::-1] for tri in tris] if k in backwards else tris
        uv += t
    return {"uid": uid, "jid": "", "type": kind, "material": material, "xyz": sum(xyz, []),
            "normal": BOGUS_NORMAL * len(xyz), "uv": sum(uv, []), "faces": sum(faces, [])}


def _down(quads) -> list:
    """The same quads wound the other way (u and v swapped)."""
    return [(p0, v, u) for p0, u, v in quads]


def _wall_with_hole(x0, x1, z, hole) -> list:
    """Quads of a z = const wall from x0 to x1 with a rectangular hole (hx0, hx1, hy0, hy1)."""
    hx0, hx1, hy0, hy1 = hole
    quads = [((x0, 0, z), (hx0 - x0, 0, 0), (0, H, 0)), ((hx1, 0, z), (x1 - hx1, 0, 0), (0, H, 0)),
             ((hx0, hy1, z), (hx1 - hx0, 0, 0), (0, H - hy1, 0))]
    if hy0 > 0:
        quads.append(((hx0, 0, z), (hx1 - hx0, 0, 0), (0, hy0, 0)))
    return quads


def _x_wall_with_hole(x, z0, z1, hole) -> list:
    hz0, hz1, hy0, hy1 = hole
    quads = [((x, 0, z0), (0, 0, hz0 - z0), (0, H, 0)), ((x, 0, hz1), (0, 0, z1 - hz1), (0, H, 0)),
             ((x, hy1, hz0), (0, 0, hz1 - hz0), (0, H - hy1, 0))]
    if hy0 > 0:
        quads.append(((x, 0, hz0), (0, 0, hz1 - hz0), (0, hy0, 0)))
    return quads


def window_reveals() -> list:
    """Sill, head and sides of the living room's window, through the 0.2 m wall (z -0.2 .. 0)."""
    x0, x1, y0, y1 = WINDOW
    return [((x0, y0, -WALL_T), (x1 - x0, 0, 0), (0, 0, WALL_T)), ((x0, y1, -WALL_T), (0, 0, WALL_T), (x1 - x0, 0, 0)),
            ((x0, y0, -WALL_T), (0, y1 - y0, 0), (0, 0, WALL_T)), ((x1, y0, -WALL_T), (0, 0, WALL_T), (0, y1 - y0, 0))]


def door_reveals() -> list:
    z0, z1, _, y1 = DOOR
    return [((3.95, 0, z0), (0.1, 0, 0), (0, y1, 0)), ((3.95, 0, z1), (0, y1, 0), (0.1, 0, 0)),
            ((3.95, y1, z0), (0.1, 0, 0), (0, 0, z1 - z0))]


def bay_window() -> tuple[list, int]:
    """The bay's quads and how many of them are glass (the first ones): front and side panes,
    then the seat board's top, the header's underside and a mullion and a transom in front of the glass."""
    z0, z1, y0, y1, d = BAY
    x = 7.0
    glass = [((x + d, y0, z0), (0, 0, z1 - z0), (0, y1 - y0, 0)),  # front pane
             ((x, y0, z0), (d, 0, 0), (0, y1 - y0, 0)), ((x, y0, z1), (0, y1 - y0, 0), (d, 0, 0))]  # side panes
    solid = [((x, y0, z0), (0, 0, z1 - z0), (d, 0, 0)),  # seat board top
             ((x, y1, z0), (d, 0, 0), (0, 0, z1 - z0)),  # header underside
             ((x + d - 0.03, y0, 0.5 * (z0 + z1) - 0.025), (0, y1 - y0, 0), (0, 0, 0.05)),  # mullion
             ((x + d - 0.03, 1.45, z0), (0, 0, z1 - z0), (0, 0.05, 0))]  # transom
    return glass + solid, len(glass)


def _box(x0, y0, z0, x1, y1, z1) -> list:
    dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
    return [((x0, y0, z0), (dx, 0, 0), (0, dy, 0)), ((x0, y0, z1), (0, dy, 0), (dx, 0, 0)),
            ((x0, y0, z0), (0, dy, 0), (0, 0, dz)), ((x1, y0, z0), (0, 0, dz), (0, dy, 0)),
            ((x0, y1, z0), (dx, 0, 0), (0, 0, dz)), ((x0, y0, z0), (0, 0, dz), (dx, 0, 0))]


def write_obj(path: Path, groups: dict[str, list]) -> None:
    """An OBJ of named groups of quads, with ``vt`` UVs and an mtllib whose Ke must not light the model."""
    lines = ["# 3ds Max Wavefront OBJ Exporter v0.97b - (c)2007 guruware", "mtllib model.mtl"]
    nv = 0
    for name, quads in groups.items():
        lines += [f"o {name}", f"g {name}", "usemtl material_0"]
        for p0, u, v in quads:
            q, _, t = _quad(p0, u, v)
            lines += [f"v  {x:.4f} {y:.4f} {z:.4f}" for x, y, z in q]
            lines += [f"vt {a:g} {b:g}" for a, b in t]
            lines.append(" ".join(["f"] + [f"{nv + i}/{nv + i}" for i in (1, 2, 3, 4)]))
            nv += 4
    path.write_text("\n".join(lines) + "\n")
    (path.parent / "model.mtl").write_text("newmtl material_0\nKd 0.8 0.8 0.8\nKe 1 1 1\nmap_Kd texture.png\n")


def _model(future: Path, jid: str, groups: dict[str, list], texture: np.ndarray) -> None:
    (future / jid).mkdir(parents=True, exist_ok=True)
    write_obj(future / jid / "raw_model.obj", groups)
    Image.fromarray(texture).save(future / jid / "texture.png")


def _stringify(entry: dict) -> dict:
    """The same mesh with its numbers written as numeric strings."""
    return {**entry, **{k: [repr(float(x)) if k != "faces" else str(int(x)) for x in entry[k]]
                        for k in ("xyz", "uv", "faces")}}


def house_json(uid: str = HOUSE_UID, sofa_jid: str = SOFA) -> dict:
    s45 = float(np.sin(np.pi / 4))
    materials = [
        {"uid": "mat-floor", "jid": FLOOR_JID, "texture": f"https://example.invalid/i/{FLOOR_JID}/wallfloor.jpg",
         "normaltexture": "", "color": [255, 255, 255, 255], "colorMode": "texture",
         "UVTransform": [2, 0, 0, 0, 2, 0, 0, 0, 1]},
        {"uid": "mat-wall", "jid": "", "texture": "", "color": [230, 225, 215, 255], "UVTransform": [1, 0, 0, 0, 1, 0, 0, 0, 1],
         "normaltexture": "https://example.invalid/i/9a8b-wall-normal/normal.jpg"},
        {"uid": "mat-ceiling", "jid": "", "texture": "", "normaltexture": "", "color": [250, 250, 250, 255]},
        {"uid": "mat-door", "jid": "", "texture": "", "normaltexture": "", "color": [120, 80, 40, 255]},
        {"uid": "mat-bay", "jid": "", "texture": "", "normaltexture": "", "color": [200, 200, 200, 255]},
    ]
    bay, _ = bay_window()
    meshes = [
        _mesh_entry("m-floor-lr", "Floor", "mat-floor", [((0, 0, 0), (4, 0, 0), (0, 0, 3))]),  # wound down
        _mesh_entry("m-ceil-lr", "Ceiling", "mat-ceiling", [((0, H, 0), (0, 0, 3), (4, 0, 0))]),  # wound up
        _mesh_entry("m-wall-lr", "WallInner", "mat-wall",
                    _wall_with_hole(0, 4, 0.0, WINDOW) + [((0, 0, 3), (4, 0, 0), (0, H, 0)),
                                                          ((0, 0, 0), (0, 0, 3), (0, H, 0))], backwards=(1, 3, 5)),
        _mesh_entry("m-window", "Window", "mat-wall", window_reveals(), backwards=(0, 2)),
        _mesh_entry("m-wall-shared", "WallInner", "mat-wall", _x_wall_with_hole(4.0, 0, 3, DOOR), backwards=(0,)),
        _mesh_entry("m-door", "Door", "mat-door", door_reveals()),
        _mesh_entry("m-floor-br", "Floor", "mat-floor", [((4, 0, 0), (3, 0, 0), (0, 0, 3))]),
        _stringify(_mesh_entry("m-ceil-br", "Ceiling", "mat-ceiling", [((4, H, 0), (3, 0, 0), (0, 0, 3))])),
        _mesh_entry("m-wall-br", "WallInner", "mat-wall",
                    [((4, 0, 0), (3, 0, 0), (0, H, 0)), ((4, 0, 3), (3, 0, 0), (0, H, 0))]
                    + _x_wall_with_hole(7.0, 0, 3, (BAY[0], BAY[1], BAY[2], BAY[3])), backwards=(0, 2, 4)),
        _mesh_entry("m-bay", "BayWindow", "mat-bay", bay),
        # As in real house 0a482eb4-...: a customised feature model's face with no geometry.
        {"aid": [], "jid": "", "uid": EMPTY_MESH, "xyz": [], "normal": [], "uv": [], "faces": [],
         "material": "mat-wall", "type": "CustomizedFeatureWall"},
    ]
    furniture = [
        {"uid": "f-sofa", "jid": sofa_jid, "title": "sofa", "valid": True},
        {"uid": "f-lamp", "jid": LAMP, "title": "floor lamp", "valid": True},
        {"uid": "f-pendant", "jid": PENDANT, "valid": True},
        {"uid": "f-ceiling-lamp", "jid": CEILING_LAMP, "valid": True},
        {"uid": "f-picture", "jid": PICTURE, "category": "Picture Frame", "bbox": [0.8, 0.58, 0.04], "valid": True},
        {"uid": "f-table", "jid": TABLE, "valid": True, "bbox": [0.9, 0.76, 0.9]},
        # Doors and windows whose models were never published: no "valid", no category.
        {"uid": UNPUBLISHED[0], "jid": "4d8a3c2e-door", "title": ""},
        {"uid": UNPUBLISHED[1], "jid": "7b1e0f9d-window", "title": ""},
    ]
    ident = {"pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1]}

    def child(ref, instance, **t):
        return {"ref": ref, "instanceid": instance, **{**ident, **t}}

    living = [child(m, f"mesh/{i}") for i, m in enumerate(("m-floor-lr", "m-ceil-lr", "m-wall-lr", "m-window",
                                                           "m-wall-shared", "m-door"))]
    living += [child("f-sofa", "furniture/0", pos=[2.0, 0.0, 2.4]),
               child("f-lamp", "furniture/1", pos=[3.5, 0.0, 2.6]),
               child("f-ceiling-lamp", "furniture/5", pos=[1.0, 2.4, 1.0]),
               child("f-table", "furniture/6", pos=[2.0, 0.0, 1.2]),
               child(UNPUBLISHED[0], "furniture/7", pos=[4.0, 0.0, 1.45]),
               child(UNPUBLISHED[1], "furniture/8", pos=[2.0, 0.9, -0.1]),
               # A door whose entry the release left out of "furniture" (extension.door still names it).
               child(UNRESOLVED, "furniture/9", pos=[4.0, 0.0, 1.45], rot=[0, 1, 0, 0])]
    bedroom = [child(m, f"mesh/{i}") for i, m in enumerate(("m-floor-br", "m-ceil-br", "m-wall-br", "m-bay",
                                                            meshes[-1]["uid"]))]
    bedroom += [child("f-sofa", "furniture/2", pos=[6.5, 0.0, 1.5], rot=[0, s45, 0, s45], scale=[0.8, 1, 1]),
                child("f-pendant", "furniture/3", pos=[5.5, 2.6, 1.5]),
                child("f-picture", "furniture/4", pos=[5.5, 1.2, 2.98])]
    return {"uid": uid, "jobid": "fixture", "design_version": "1.0", "code_version": "0.11",
            "north_vector": [0, 1, 0], "furniture": furniture, "mesh": meshes, "material": materials,
            "extension": {"door": [{"type": "interiorDoor", "roomId": "LivingRoom-101", "dir": "outerLeft",
                                    "ref": [UNRESOLVED]}]}, "scene": {"ref": "-1", "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1],
                                       "room": [{"type": "LivingRoom", "instanceid": "LivingRoom-101", "size": 12.0,
                                                 "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1],
                                                 "children": living},
                                                {"type": "Bedroom", "instanceid": "Bedroom-102", "size": 9.0,
                                                 "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1],
                                                 "children": bedroom}]}}


def write_front_dataset(folder: Path, houses: dict[str, dict] | None = None) -> dict[str, Path]:
    """The three downloads of a tiny 3D-FRONT; returns their folders (``front``, ``future``, ``textures``)."""
    front, future, textures = folder / "3D-FRONT", folder / "3D-FUTURE-model", folder / "3D-FRONT-texture"
    front.mkdir(parents=True, exist_ok=True)
    for uid, data in (houses or {HOUSE_UID: house_json()}).items():
        (front / f"{uid}.json").write_text(json.dumps(data))
    # Sofa: seat and back, 2.0 m wide (x), 0.9 m deep (z), origin at the bottom centre.
    _model(future, SOFA, {"seat": _box(-1.0, 0.0, -0.45, 1.0, 0.45, 0.45),
                          "back": _box(-1.0, 0.45, 0.25, 1.0, 0.9, 0.45)}, SOFA_TEXTURE)
    # Floor lamp in one unnamed part: base, pole, shade (1.2 .. 1.6 m).
    _model(future, LAMP, {"mesh0": _box(-0.15, 0.0, -0.15, 0.15, 0.03, 0.15) + _box(-0.02, 0.03, -0.02, 0.02, 1.2, 0.02)
                          + _box(-0.2, 1.2, -0.2, 0.2, 1.6, 0.2)}, np.full((2, 2, 3), 60, np.uint8))
    # Pendant: a cord from the ceiling (origin) down to a named shade.
    _model(future, PENDANT, {"cord": _box(-0.01, -0.6, -0.01, 0.01, 0.0, 0.01),
                             "lampshade": _box(-0.25, -0.9, -0.25, 0.25, -0.6, 0.25)},
           np.full((2, 2, 3), 220, np.uint8))
    # Ceiling lamp: origin at its bottom, 0.7 m tall; placed at 2.4 m its top is 0.5 m above the ceiling.
    _model(future, CEILING_LAMP, {"lampshade": _box(-0.3, 0.0, -0.3, 0.3, 0.7, 0.3)}, np.full((2, 2, 3), 240, np.uint8))
    # A framed picture in centimetres (80 x 58 x 4 cm), origin at its bottom centre.
    _model(future, PICTURE, {"solid_001": _box(-40.0, 0.0, -2.0, 40.0, 58.0, 2.0),
                             "solid_002": _box(-36.0, 4.0, 2.0, 36.0, 54.0, 2.0)}, np.full((2, 2, 3), 90, np.uint8))
    # A glass coffee table: a glass top on a solid frame.
    _model(future, TABLE, {"glass_001": _box(-0.45, 0.74, -0.45, 0.45, 0.76, 0.45),
                           "solid_002": _box(-0.4, 0.0, -0.4, 0.4, 0.74, 0.4)}, np.full((2, 2, 3), 70, np.uint8))
    (future / "model_info.json").write_text(json.dumps([
        {"model_id": SOFA, "style": "Modern", "theme": None, "material": "Cloth",
         "super-category": "Sofa", "category": "Three-seat / Multi-seat Sofa"},
        {"model_id": LAMP, "style": "Modern", "theme": None, "material": "Metal",
         "super-category": "Lighting", "category": "Floor Lamp"},
        {"model_id": PENDANT, "style": "Nordic", "theme": None, "material": "Glass",
         "super-category": "Lighting", "category": "Pendant Lamp"},
        {"model_id": CEILING_LAMP, "style": "Modern", "theme": None, "material": None,
         "super-category": "Lighting", "category": "Ceiling Lamp"},
        {"model_id": TABLE, "style": "Modern", "theme": None, "material": "Glass",
         "super-category": "Table", "category": "Coffee Table"},
    ]))
    (textures / FLOOR_JID).mkdir(parents=True, exist_ok=True)
    Image.fromarray(FLOOR_TEXTURE).save(textures / FLOOR_JID / "texture.png")
    return {"front": front, "future": future, "textures": textures}


def _entry_size(entry: dict, table: dict) -> tuple[float, float, float]:
    """A furniture entry's model size (x across, y up, z deep), metres.

    The toolbox's model table first (centimetres; xLen across, zLen up, yLen deep), then the entry:
    real files write ``size`` as (across, deep, up) and ``bbox`` as (across, up, deep), ``bbox``
    sometimes nested one level (``[[x, y, z]]``)."""
    box = (table.get(entry["jid"]) or {}).get("boundingBox")
    if box:
        return box["xLen"] / 100.0, box["zLen"] / 100.0, box["yLen"] / 100.0
    if entry.get("size"):
        w, d, h = np.asarray(entry["size"], float).reshape(-1)[:3]
        return float(w), float(h), float(d)
    w, h, d = np.asarray(entry["bbox"], float).reshape(-1)[:3]
    return float(w), float(h), float(d)


def write_standin_models(houses: Path, real_models: Path | None, out: Path) -> dict[str, int]:
    """A 3D-FUTURE-shaped model folder for real house files whose models are not public.

    For every published furniture entry (``valid: true``) of the house files in ``houses``: the
    real ``raw_model.obj`` where ``real_models`` has it, else a closed box of the entry's size
    standing on its origin (x, z centred, y from 0 up, as 3D-FUTURE models stand); a grey
    ``texture.png``; and a ``model_info.json`` giving each model the category its entries give
    (``category``, else the ``title``'s first part, else the category another entry with the same
    ``sourceCategoryId`` gives, else "unknown"). Returns counts: real, boxes, unknown categories."""
    table_file = real_models / "model_info_toolbox.json" if real_models else None
    table = json.loads(table_file.read_text()) if table_file and table_file.is_file() else {}
    entries = []
    for f in sorted(houses.glob("*.json")):
        for e in json.loads(f.read_text())["furniture"]:
            entries.append((e, e.get("category") or str(e.get("title") or "").split("/")[0]))
    by_source = {e["sourceCategoryId"]: cat for e, cat in entries if cat and e.get("sourceCategoryId")}
    out.mkdir(parents=True, exist_ok=True)
    info: dict[str, dict] = {}
    counts = {"real": 0, "boxes": 0, "unknown": 0}
    grey = np.full((4, 4, 3), 160, np.uint8)
    for e, cat in entries:
        jid = e["jid"]
        if e.get("valid") is not True or jid in info:
            continue
        folder = out / jid
        folder.mkdir(exist_ok=True)
        real = real_models / jid / "raw_model.obj" if real_models else None
        if real is not None and real.is_file():
            (folder / "raw_model.obj").write_bytes(real.read_bytes())
            counts["real"] += 1
        else:
            w, h, d = _entry_size(e, table)
            write_obj(folder / "raw_model.obj", {"standin": _box(-w / 2, 0.0, -d / 2, w / 2, h, d / 2)})
            counts["boxes"] += 1
        Image.fromarray(grey).save(folder / "texture.png")
        cid = e.get("sourceCategoryId") or (table.get(jid) or {}).get("category_id")
        category = cat or by_source.get(cid) or "unknown"
        counts["unknown"] += category == "unknown"
        info[jid] = {"model_id": jid, "super-category": "", "category": category, "style": None}
    (out / "model_info.json").write_text(json.dumps(list(info.values())))
    return counts
