"""A small 3D-FRONT house written by the tests in the published schema (nothing downloaded).

``write_front_dataset(folder)`` writes
- ``3D-FRONT/<uid>.json``: two rooms side by side (LivingRoom x 0..4, Bedroom x 4..7; z 0..3,
  2.6 m high), Floor / Ceiling / WallInner meshes in flat ``xyz`` / ``normal`` / ``uv`` / ``faces``,
  a window hole with its Window pane (living room, z = 0 wall), a doorway with an open Door leaf
  (x = 4 wall), materials with sRGB colours, a textured floor, and ``scene.room[]`` children
  placing furniture by ``ref`` with ``pos`` / ``rot`` (x, y, z, w) / ``scale``;
- ``3D-FUTURE-model/model_info.json`` and three models (``raw_model.obj`` + ``texture.png`` +
  a ``model.mtl`` whose ``Ke`` must be ignored): a textured sofa (placed twice, once turned
  90° about +Y), a floor lamp of one unnamed part, a pendant lamp with a named ``lampshade``;
- ``3D-FRONT-texture/<hash>/texture.png`` for the floor;
plus a furniture entry marked ``valid: false`` (unpublished) that the bedroom places.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

HOUSE_UID = "0a1b2c3d-front-fixture"
SOFA, LAMP, PENDANT, GHOST = "sofa-0001", "lamp-0002", "pendant-0003", "ghost-0004"
SOFA_TEXTURE = np.array([[[180, 30, 30], [30, 180, 30]], [[30, 30, 180], [200, 200, 40]]], np.uint8)
FLOOR_TEXTURE = np.full((2, 2, 3), 150, np.uint8)
FLOOR_HASH = "5f1e0c9a-floor-texture"
H = 2.6
WINDOW = (1.5, 2.5, 0.9, 2.0)  # x0, x1, y0, y1 in the living room's z = 0 wall
DOOR = (1.0, 1.9, 0.0, 2.1)  # z0, z1, y0, y1 in the x = 4 wall


def _quad(p0, u, v) -> tuple[list[list[float]], list[list[int]], list[list[float]]]:
    p0, u, v = (np.asarray(a, float) for a in (p0, u, v))
    verts = [p0, p0 + u, p0 + u + v, p0 + v]
    return [list(map(float, x)) for x in verts], [[0, 1, 2], [0, 2, 3]], [[0, 0], [1, 0], [1, 1], [0, 1]]


def _mesh_entry(uid: str, kind: str, material: str, quads) -> dict:
    xyz, faces, uv, normal = [], [], [], []
    for p0, u, v in quads:
        q, f, t = _quad(p0, u, v)
        n = np.cross(np.subtract(q[1], q[0]), np.subtract(q[3], q[0]))
        n = n / np.linalg.norm(n)
        base = len(xyz)
        xyz += q
        faces += [[base + i for i in tri] for tri in f]
        uv += t
        normal += [list(map(float, n))] * 4
    return {"uid": uid, "jid": "", "type": kind, "material": material, "xyz": sum(xyz, []),
            "normal": sum(normal, []), "uv": sum(uv, []), "faces": sum(faces, [])}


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
    return [((x, 0, z0), (0, 0, hz0 - z0), (0, H, 0)), ((x, 0, hz1), (0, 0, z1 - hz1), (0, H, 0)),
            ((x, hy1, hz0), (0, 0, hz1 - hz0), (0, H - hy1, 0))]


def _box(x0, y0, z0, x1, y1, z1) -> list:
    dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
    return [((x0, y0, z0), (dx, 0, 0), (0, dy, 0)), ((x0, y0, z1), (0, dy, 0), (dx, 0, 0)),
            ((x0, y0, z0), (0, dy, 0), (0, 0, dz)), ((x1, y0, z0), (0, 0, dz), (0, dy, 0)),
            ((x0, y1, z0), (dx, 0, 0), (0, 0, dz)), ((x0, y0, z0), (0, 0, dz), (dx, 0, 0))]


def write_obj(path: Path, groups: dict[str, list]) -> None:
    """An OBJ of named groups of quads, with ``vt`` UVs and an mtllib whose Ke must not light the model."""
    lines = ["# 3D-FUTURE style raw_model.obj", "mtllib model.mtl"]
    nv = 0
    for name, quads in groups.items():
        lines += [f"g {name}", "usemtl material_0"]
        for p0, u, v in quads:
            q, _, t = _quad(p0, u, v)
            lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in q]
            lines += [f"vt {a:g} {b:g}" for a, b in t]
            lines.append(" ".join(["f"] + [f"{nv + i}/{nv + i}" for i in (1, 2, 3, 4)]))
            nv += 4
    path.write_text("\n".join(lines) + "\n")
    (path.parent / "model.mtl").write_text("newmtl material_0\nKd 0.8 0.8 0.8\nKe 1 1 1\nmap_Kd texture.png\n")


def _model(future: Path, jid: str, groups: dict[str, list], texture: np.ndarray) -> None:
    (future / jid).mkdir(parents=True, exist_ok=True)
    write_obj(future / jid / "raw_model.obj", groups)
    Image.fromarray(texture).save(future / jid / "texture.png")


def house_json(uid: str = HOUSE_UID, sofa_jid: str = SOFA) -> dict:
    s45 = float(np.sin(np.pi / 4))
    materials = [
        {"uid": "mat-floor", "jid": "", "texture": f"https://example.invalid/i/{FLOOR_HASH}/wallfloor.jpg",
         "normaltexture": "", "color": [255, 255, 255, 255], "colorMode": "texture"},
        {"uid": "mat-wall", "jid": "", "texture": "", "normaltexture": "", "color": [230, 225, 215, 255]},
        {"uid": "mat-ceiling", "jid": "", "texture": "", "normaltexture": "", "color": [250, 250, 250, 255]},
        {"uid": "mat-door", "jid": "", "texture": "", "normaltexture": "", "color": [120, 80, 40, 255]},
        {"uid": "mat-glass", "jid": "", "texture": "", "normaltexture": "", "color": [200, 220, 255, 60]},
    ]
    wx0, wx1, wy0, wy1 = WINDOW
    dz0, dz1, dy0, dy1 = DOOR
    meshes = [
        _mesh_entry("m-floor-lr", "Floor", "mat-floor", [((0, 0, 0), (0, 0, 3), (4, 0, 0))]),
        _mesh_entry("m-ceil-lr", "Ceiling", "mat-ceiling", [((0, H, 0), (4, 0, 0), (0, 0, 3))]),
        _mesh_entry("m-wall-lr", "WallInner", "mat-wall",
                    _wall_with_hole(0, 4, 0.0, WINDOW) + [((0, 0, 3), (4, 0, 0), (0, H, 0)),
                                                          ((0, 0, 0), (0, 0, 3), (0, H, 0))]),
        _mesh_entry("m-window", "Window", "mat-glass", [((wx0, wy0, 0.0), (wx1 - wx0, 0, 0), (0, wy1 - wy0, 0))]),
        _mesh_entry("m-wall-shared", "WallInner", "mat-wall", _x_wall_with_hole(4.0, 0, 3, DOOR)),
        _mesh_entry("m-door", "Door", "mat-door", [((4.0, 0, dz0), (0.9, 0, 0), (0, dy1 - dy0, 0))]),
        _mesh_entry("m-floor-br", "Floor", "mat-floor", [((4, 0, 0), (0, 0, 3), (3, 0, 0))]),
        _mesh_entry("m-ceil-br", "Ceiling", "mat-ceiling", [((4, H, 0), (3, 0, 0), (0, 0, 3))]),
        _mesh_entry("m-wall-br", "WallInner", "mat-wall",
                    [((4, 0, 0), (3, 0, 0), (0, H, 0)), ((4, 0, 3), (3, 0, 0), (0, H, 0)),
                     ((7, 0, 0), (0, 0, 3), (0, H, 0))]),
    ]
    furniture = [
        {"uid": "f-sofa", "jid": sofa_jid, "title": "sofa", "valid": True},
        {"uid": "f-lamp", "jid": LAMP, "title": "floor lamp", "valid": True},
        {"uid": "f-pendant", "jid": PENDANT, "valid": True},
        {"uid": "f-ghost", "jid": GHOST, "title": "chair", "valid": False},
    ]
    ident = {"pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1]}

    def child(ref, instance, **t):
        return {"ref": ref, "instanceid": instance, **{**ident, **t}}

    living = [child(m, f"mesh/{i}") for i, m in enumerate(("m-floor-lr", "m-ceil-lr", "m-wall-lr", "m-window",
                                                           "m-wall-shared", "m-door"))]
    living += [child("f-sofa", "furniture/0", pos=[2.0, 0.0, 2.4]),
               child("f-lamp", "furniture/1", pos=[3.5, 0.0, 2.6])]
    bedroom = [child(m, f"mesh/{i}") for i, m in enumerate(("m-floor-br", "m-ceil-br", "m-wall-br"))]
    bedroom += [child("f-sofa", "furniture/2", pos=[6.5, 0.0, 1.5], rot=[0, s45, 0, s45], scale=[0.8, 1, 1]),
                child("f-pendant", "furniture/3", pos=[5.5, 2.6, 1.5]),
                child("f-ghost", "furniture/4", pos=[5.0, 0.0, 0.5])]
    return {"uid": uid, "jobid": "fixture", "design_version": "1.0", "code_version": "0.11",
            "north_vector": [0, 1, 0], "furniture": furniture, "mesh": meshes, "material": materials,
            "extension": {}, "scene": {"ref": "-1", "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1],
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
    (future / "model_info.json").write_text(json.dumps([
        {"model_id": SOFA, "style": "Modern", "theme": None, "material": "Cloth",
         "super-category": "Sofa", "category": "Three-seat / Multi-seat Sofa"},
        {"model_id": LAMP, "style": "Modern", "theme": None, "material": "Metal",
         "super-category": "Lighting", "category": "Floor Lamp"},
        {"model_id": PENDANT, "style": "Nordic", "theme": None, "material": "Glass",
         "super-category": "Lighting", "category": "Pendant Lamp"},
    ]))
    (textures / FLOOR_HASH).mkdir(parents=True, exist_ok=True)
    Image.fromarray(FLOOR_TEXTURE).save(textures / FLOOR_HASH / "texture.png")
    return {"front": front, "future": future, "textures": textures}
