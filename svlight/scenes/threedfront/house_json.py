"""The 3D-FRONT house file (one JSON per house), read into plain records; errors name the file and key.

What is read (the published schema, as the 3D-FRONT toolbox, BlenderProc and ATISS read it):
- ``uid``: the house id (else the file stem);
- ``furniture[]``: ``uid``, ``jid`` (the 3D-FUTURE model folder), optional ``category``,
  ``title`` (``<category>/<product name>``) and ``valid`` (false: the model was not published);
- ``mesh[]``: ``uid``, ``type`` (Floor, Ceiling, WallInner, Window, Door, ...), ``material``
  (a material uid), flat ``xyz``, ``normal``, ``uv`` and ``faces`` (triangles);
- ``material[]``: ``uid``, ``color`` (RGBA, 0-255, sRGB), ``texture`` (a URL whose last folder
  names the texture in the 3D-FRONT-texture download; empty = none);
- ``scene.room[]``: ``type``, ``instanceid`` and ``children[]`` placing a furniture or mesh uid
  (``ref``) with ``pos``, ``rot`` (quaternion x, y, z, w) and ``scale``.
Room-level transforms are not applied (the children's are world placements, as the toolbox reads them).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.validate import scene_error


@dataclass
class FrontFurniture:
    uid: str
    jid: str
    category: str | None  # the house file's own category / title (model_info.json comes first)
    valid: bool = True


@dataclass
class FrontMesh:
    uid: str
    type: str
    material: str | None
    vertices: np.ndarray  # float64 [V, 3], metres, +Y up
    faces: np.ndarray  # int64 [F, 3]
    normals: np.ndarray | None
    uvs: np.ndarray | None


@dataclass
class FrontMaterial:
    uid: str
    color: tuple[float, float, float] | None  # 0-255 sRGB
    texture_url: str


@dataclass
class FrontChild:
    ref: str
    instance: str
    pos: np.ndarray
    rot: np.ndarray
    scale: np.ndarray


@dataclass
class FrontRoom:
    index: int
    name: str  # instanceid ("LivingRoom-1234")
    type: str  # "LivingRoom"
    children: list[FrontChild] = field(default_factory=list)


@dataclass
class FrontHouse:
    path: Path
    uid: str
    furniture: dict[str, FrontFurniture]
    meshes: dict[str, FrontMesh]
    materials: dict[str, FrontMaterial]
    rooms: list[FrontRoom]


def read_house_json(path: str | Path) -> dict[str, Any]:
    """The parsed JSON of a house file; SceneError naming it when absent or malformed."""
    p = Path(path)
    try:
        data = json.loads(p.read_bytes().decode("utf-8-sig"))
    except FileNotFoundError:
        raise scene_error(str(p), "house file not found") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise scene_error(str(p), f"not a 3D-FRONT house file: invalid JSON ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("scene"), dict):
        raise scene_error(str(p), "not a 3D-FRONT house file: no 'scene' object")
    return data


def house_uid(data: dict[str, Any], path: Path) -> str:
    uid = data.get("uid")
    return str(uid) if isinstance(uid, str) and uid.strip() else path.stem


def parse_house(path: str | Path, data: dict[str, Any] | None = None) -> FrontHouse:
    """Every entry of a house file as records; SceneError naming the file and the bad key."""
    p = Path(path)
    data = read_house_json(p) if data is None else data
    where = str(p)
    furniture = {}
    for i, f in enumerate(_list(data, "furniture", where)):
        uid, jid = _str(f, "uid", f"furniture[{i}]", where), _str(f, "jid", f"furniture[{i}]", where)
        cat, title = f.get("category"), f.get("title")
        if not (isinstance(cat, str) and cat.strip()):  # a title reads "<category>/<product name>"
            cat = title.split("/")[0] if isinstance(title, str) else None
        cat = cat.strip() if isinstance(cat, str) and cat.strip() else None
        furniture[uid] = FrontFurniture(uid, jid, cat, bool(f.get("valid", True)))
    meshes = {}
    for i, m in enumerate(_list(data, "mesh", where)):
        mesh = _mesh(m, f"mesh[{i}]", where)
        meshes[mesh.uid] = mesh
    materials = {}
    for i, m in enumerate(_list(data, "material", where)):
        uid = _str(m, "uid", f"material[{i}]", where)
        color = m.get("color")
        rgb = tuple(float(c) for c in color[:3]) if isinstance(color, list) and len(color) >= 3 else None
        materials[uid] = FrontMaterial(uid, rgb, str(m.get("texture") or ""))  # type: ignore[arg-type]
    rooms = []
    for r_i, r in enumerate(_list(data["scene"], "room", where, "scene.room")):
        key = f"scene.room[{r_i}]"
        name = str(r.get("instanceid") or f"room{r_i}")
        room = FrontRoom(r_i, name, str(r.get("type") or "Room"))
        for c_i, c in enumerate(_list(r, "children", where, f"{key}.children")):
            ck = f"{key}.children[{c_i}]"
            room.children.append(FrontChild(
                ref=_str(c, "ref", ck, where), instance=str(c.get("instanceid") or f"child{c_i}"),
                pos=_vector(c, "pos", 3, (0.0, 0.0, 0.0), ck, where),
                rot=_vector(c, "rot", 4, (0.0, 0.0, 0.0, 1.0), ck, where),
                scale=_vector(c, "scale", 3, (1.0, 1.0, 1.0), ck, where)))
        rooms.append(room)
    return FrontHouse(p, house_uid(data, p), furniture, meshes, materials, rooms)


def _list(obj: dict[str, Any], key: str, where: str, name: str | None = None) -> list[dict[str, Any]]:
    value = obj.get(key, [])
    if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
        raise scene_error(where, f"'{name or key}' must be a list of objects")
    return value


def _str(obj: dict[str, Any], key: str, at: str, where: str) -> str:
    value = obj.get(key)
    if not isinstance(value, str) or not value:
        raise scene_error(where, f"{at}: '{key}' missing or not a string")
    return value


def _vector(obj: dict[str, Any], key: str, n: int, default: tuple[float, ...], at: str, where: str) -> np.ndarray:
    value = obj.get(key, list(default))
    try:
        arr = np.asarray(value, np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise scene_error(where, f"{at}: '{key}' must be {n} finite numbers, got {value!r}")
    return arr


def _numbers(m: dict[str, Any], key: str, at: str, where: str) -> np.ndarray:
    try:
        return np.asarray(m.get(key) or [], np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise scene_error(where, f"{at}: '{key}' holds non-numbers") from None


def _mesh(m: dict[str, Any], at: str, where: str) -> FrontMesh:
    uid = _str(m, "uid", at, where)
    at = f"{at} (uid {uid})"
    xyz = _numbers(m, "xyz", at, where)
    if xyz.size == 0 or xyz.size % 3:
        raise scene_error(where, f"{at}: 'xyz' holds {xyz.size} numbers, expected a positive multiple of 3")
    v = xyz.reshape(-1, 3)
    try:
        faces = np.asarray(m.get("faces") or [], np.int64).reshape(-1)
    except (TypeError, ValueError):
        raise scene_error(where, f"{at}: 'faces' must be integer vertex indices") from None
    if faces.size == 0 or faces.size % 3:
        raise scene_error(where, f"{at}: 'faces' holds {faces.size} indices, expected triangles (a multiple of 3)")
    if faces.min() < 0 or faces.max() >= len(v):
        raise scene_error(where, f"{at}: face index out of range [{faces.min()}, {faces.max()}] for {len(v)} vertices")
    normals = uvs = None
    raw_n = m.get("normal")
    if isinstance(raw_n, list) and len(raw_n) == v.size and all(isinstance(x, (int, float)) for x in raw_n):
        normals = np.asarray(raw_n, np.float64).reshape(-1, 3)
    raw_uv = m.get("uv")
    # Some published meshes carry no UVs or nulls in them: such a mesh keeps its colour only.
    if isinstance(raw_uv, list) and len(raw_uv) == 2 * len(v) and all(isinstance(x, (int, float)) for x in raw_uv):
        uvs = np.asarray(raw_uv, np.float64).reshape(-1, 2)
    material = m.get("material")
    return FrontMesh(uid, str(m.get("type") or "").strip(), str(material) if material else None, v,
                     faces.reshape(-1, 3), normals, uvs)
