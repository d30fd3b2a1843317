"""The 3D-FRONT house file (one JSON per house), read into plain records; errors name the file and key.

What is read (the published schema, as the 3D-FRONT toolbox, BlenderProc and ATISS read it):
- ``uid``: the house id (else the file stem);
- ``furniture[]``: ``uid``, ``jid`` (the 3D-FUTURE model folder), optional ``category``,
  ``title`` (``<category>/<product name>``), ``bbox`` / ``size`` (the model's size in metres:
  three extents or eight corners) and ``valid``.
  Only entries whose ``valid`` is present and true are published models (the toolbox's rule):
  real files leave the key out on about one entry in six (doors and windows with uids like
  ``"2395/model"``, no category, no model released);
- ``mesh[]``: ``uid``, ``type`` (Floor, Ceiling, WallInner, Window, Door, BayWindow, ...),
  ``material`` (a material uid), flat ``xyz``, ``uv`` and ``faces`` (triangles); numbers may be
  written as numeric strings (accepted, as BlenderProc does). ``normal`` is read only to count
  how often it disagrees with the faces: real files carry vectors of length 4-6 that do not
  match their geometry, so normals are derived from the faces (``orient``);
- ``material[]``: ``uid``, ``jid`` (the texture's folder in the 3D-FRONT-texture download),
  ``color`` (RGBA, 0-255, sRGB), ``texture`` (a URL whose last folder also names the texture;
  empty = none), ``normaltexture`` (not rendered: counted) and ``UVTransform`` (9 numbers, a
  3x3 matrix read row by row as the toolbox reads it: its upper-left 2x2 scales the UVs);
- ``scene.room[]``: ``type``, ``instanceid`` and ``children[]`` placing a furniture or mesh uid
  (``ref``) with ``pos``, ``rot`` (quaternion x, y, z, w) and ``scale``.
Room-level transforms are not applied (the children's are world placements, as the toolbox reads them).
A mesh entry without vertices or triangles draws nothing: ``FrontHouse.empty_meshes`` lists it
(real houses hold such entries, e.g. the empty ``<bottomFace>`` of a customised feature model) and
nothing is lost by leaving it out. A mesh entry that cannot be used (a face index out of range, a
non-finite or non-numeric coordinate, counts that are not triangles) is not an error of the house:
``FrontHouse.bad_meshes`` holds its reason and the loader applies the ``missing`` policy to that
mesh alone.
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
    valid: bool = True  # "valid" present and true: a published model
    bbox: tuple[float, float, float] | None = None  # the entry's model size, metres (units check)


@dataclass
class FrontMesh:
    uid: str
    type: str
    material: str | None
    vertices: np.ndarray  # float64 [V, 3], metres, +Y up
    faces: np.ndarray  # int64 [F, 3]
    normals: np.ndarray | None  # the file's, untrusted: only counted against the faces
    uvs: np.ndarray | None


@dataclass
class FrontMaterial:
    uid: str
    color: tuple[float, float, float] | None  # 0-255 sRGB
    texture_url: str
    jid: str = ""  # the 3D-FRONT-texture folder of its texture
    uv_transform: np.ndarray | None = None  # 3x3, row by row; None = identity
    normal_texture: str = ""  # a normal map's URL (not rendered)
    alpha: float = 255.0  # colour alpha, 0-255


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
    bad_meshes: dict[str, str] = field(default_factory=dict)  # mesh uid -> why it cannot be used
    empty_meshes: list[str] = field(default_factory=list)  # uids of mesh entries without geometry


class EmptyMesh(ValueError):
    """A mesh entry with no vertices or no triangles: nothing to draw."""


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
        # The toolbox keeps an entry only when "valid" is present and true: absent means unpublished.
        # The units check compares the model with the entry's size ("bbox", else "size": some
        # writers put half extents there, which the check's tolerance allows for).
        size = _bbox(f.get("bbox")) or _bbox(f.get("size"))
        furniture[uid] = FrontFurniture(uid, jid, cat, f.get("valid") is True, size)
    meshes, bad, empty = {}, {}, []
    for i, m in enumerate(_list(data, "mesh", where)):
        uid = _str(m, "uid", f"mesh[{i}]", where)
        try:
            meshes[uid] = _mesh(m, uid)
        except EmptyMesh:
            empty.append(uid)
        except ValueError as exc:  # this mesh only: the loader applies the missing policy to it
            bad[uid] = f"mesh[{i}] (uid {uid}, type {str(m.get('type') or '?').strip()}): {exc}"
    materials = {}
    for i, m in enumerate(_list(data, "material", where)):
        uid = _str(m, "uid", f"material[{i}]", where)
        materials[uid] = _material(m, uid)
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
    return FrontHouse(p, house_uid(data, p), furniture, meshes, materials, rooms, bad, empty)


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


def _floats(value: Any, key: str) -> np.ndarray:
    """A flat list of numbers or numeric strings -> float64; ValueError naming the key otherwise."""
    if value is None:
        return np.zeros(0)
    if not isinstance(value, list):
        raise ValueError(f"'{key}' is not a list")
    try:
        return np.asarray(value, np.float64).reshape(-1)  # numeric strings ("1.25") parse too
    except (TypeError, ValueError):
        raise ValueError(f"'{key}' holds non-numbers") from None


def _bbox(value: Any) -> tuple[float, float, float] | None:
    """A model size: 3 extents, or the extents of 8 box corners (both are written); None otherwise."""
    try:
        arr = np.asarray(value, np.float64).reshape(-1)
    except (TypeError, ValueError):
        return None
    if arr.size == 24 and np.all(np.isfinite(arr)):
        arr = np.ptp(arr.reshape(8, 3), axis=0)
    if arr.size != 3 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        return None
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _material(m: dict[str, Any], uid: str) -> FrontMaterial:
    color = m.get("color")
    rgb, alpha = None, 255.0
    try:
        c = _floats(color, "color") if isinstance(color, list) else np.zeros(0)
    except ValueError:
        c = np.zeros(0)
    if c.size >= 3 and np.all(np.isfinite(c)):
        rgb = (float(c[0]), float(c[1]), float(c[2]))
        alpha = float(c[3]) if c.size >= 4 else 255.0
    uvt = None
    try:
        t = _floats(m.get("UVTransform"), "UVTransform")
        if t.size == 9 and np.all(np.isfinite(t)):
            uvt = t.reshape(3, 3)
    except ValueError:
        pass  # an unreadable UVTransform tiles nothing: the UVs are used as written
    return FrontMaterial(uid, rgb, str(m.get("texture") or ""), str(m.get("jid") or ""), uvt,
                         str(m.get("normaltexture") or ""), alpha)


def _mesh(m: dict[str, Any], uid: str) -> FrontMesh:
    """One mesh entry; ValueError saying what makes it unusable."""
    xyz = _floats(m.get("xyz"), "xyz")
    f = _floats(m.get("faces"), "faces")
    if xyz.size == 0 or f.size == 0:
        raise EmptyMesh(f"'xyz' holds {xyz.size} numbers, 'faces' {f.size} indices")
    if xyz.size % 3:
        raise ValueError(f"'xyz' holds {xyz.size} numbers, expected a positive multiple of 3")
    if not np.all(np.isfinite(xyz)):
        raise ValueError(f"'xyz' holds {int(np.sum(~np.isfinite(xyz)))} non-finite coordinates")
    v = xyz.reshape(-1, 3)
    if f.size % 3:
        raise ValueError(f"'faces' holds {f.size} indices, expected triangles (a multiple of 3)")
    if not np.all(np.isfinite(f)) or not np.all(f == np.round(f)):
        raise ValueError("'faces' must be integer vertex indices")
    faces = f.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(v):
        raise ValueError(f"face index out of range [{faces.min()}, {faces.max()}] for {len(v)} vertices")
    normals = uvs = None
    try:
        n = _floats(m.get("normal"), "normal")
        if n.size == v.size and np.all(np.isfinite(n)):
            normals = n.reshape(-1, 3)
    except ValueError:
        pass  # untrusted anyway
    raw_uv = m.get("uv")
    # Some published meshes carry no UVs or nulls in them: such a mesh keeps its colour only.
    if isinstance(raw_uv, list) and len(raw_uv) == 2 * len(v) and all(x is not None for x in raw_uv):
        try:
            uv = _floats(raw_uv, "uv")
            uvs = uv.reshape(-1, 2) if np.all(np.isfinite(uv)) else None
        except ValueError:
            uvs = None
    material = m.get("material")
    return FrontMesh(uid, str(m.get("type") or "").strip(), str(material) if material else None, v,
                     faces.reshape(-1, 3), normals, uvs)
