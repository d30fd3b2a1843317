"""The TOML sidecar that describes a mesh-file house, and the files a house reads.

A mesh file listed without a sidecar gets the defaults (``implicit_sidecar``). Every file a
house reads — the mesh, OBJ ``mtllib`` files, MTL texture maps, glTF buffers and images —
must lie inside the sidecar's folder (symlinks resolved) unless the caller allows paths
outside it (config ``scenes.allow_outside_files``): a scene file must not make svlight
read ``/etc/passwd`` or ``../secret``.
"""

from __future__ import annotations

import json
import re
import tomllib
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.house_ids import default_house_id
from svlight.scenes.meshfile.mtl import parse_mtl
from svlight.scenes.record import LABELS, SceneError
from svlight.scenes.validate import scene_error

READ_FORMATS = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
SIDECAR_KEYS = ("house_id", "mesh", "up", "unit", "default_reflectance", "labels", "emitters", "windows", "rooms",
                "viewpoints")


@dataclass(frozen=True)
class Emitter:
    match: str  # glob on the geometry name, else the material name
    radiance: tuple[float, float, float]
    two_sided: bool = False


@dataclass(frozen=True)
class Sidecar:
    path: Path  # the sidecar (or, for an implicit sidecar, the mesh file itself)
    house_id: str
    mesh: Path
    up: str = "y"
    unit: float = 1.0
    default_reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)
    labels: tuple[tuple[str, str], ...] = ()
    emitters: tuple[Emitter, ...] = ()
    windows: tuple[str, ...] = ()
    rooms: tuple[dict[str, Any], ...] = ()
    viewpoints: tuple[dict[str, Any], ...] = ()
    implicit: bool = False  # no sidecar file: all defaults

    @property
    def folder(self) -> Path:
        return self.path.parent


def read_sidecar(sidecar_path: str | Path) -> Sidecar:
    """Parse and check a sidecar (or the defaults for a bare mesh file); raises SceneError naming the file."""
    path = Path(sidecar_path)
    if path.suffix.lower() in READ_FORMATS:
        return implicit_sidecar(path)
    if not path.is_file():
        raise scene_error(str(path), "file not found")
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise scene_error(str(path), f"invalid TOML sidecar: {exc}") from None
    where = str(path)
    if "mesh" not in doc:
        raise scene_error(where, "sidecar has no 'mesh' key")
    unknown = sorted(set(doc) - set(SIDECAR_KEYS))
    if unknown:
        raise scene_error(where, f"unknown sidecar key(s) {', '.join(unknown)} (known: {', '.join(SIDECAR_KEYS)})")
    up = str(doc.get("up", "y")).lower()
    if up not in ("y", "z"):
        raise scene_error(where, f"up = {doc.get('up')!r}: expected \"y\" or \"z\"")
    unit = doc.get("unit", 1.0)
    if isinstance(unit, bool) or not isinstance(unit, (int, float)) or not np.isfinite(unit) or unit <= 0:
        raise scene_error(where, f"unit = {unit!r}: expected a positive number of metres per file unit")
    labels = tuple((str(k), str(v)) for k, v in doc.get("labels", {}).items())
    for glob_, label in labels:
        if label not in LABELS:
            raise scene_error(where, f"[labels] {glob_!r} = {label!r}: unknown label (one of {', '.join(LABELS)})")
    try:
        emitters = tuple(Emitter(str(e["match"]), rgb(e["radiance"]), _bool(e.get("two_sided", False)))
                         for e in doc.get("emitters", []))
        windows = tuple(str(w["match"]) for w in doc.get("windows", []))
        default = rgb(doc.get("default_reflectance", (0.5, 0.5, 0.5)))
        rooms = tuple(_room_entry(r) for r in doc.get("rooms", []))
        viewpoints = tuple(_viewpoint_entry(v) for v in doc.get("viewpoints", []))
    except (KeyError, TypeError, ValueError) as exc:
        raise scene_error(where, f"malformed sidecar entry ({type(exc).__name__}: {exc})") from None
    if any(min(e.radiance) < 0 for e in emitters):
        raise scene_error(where, "[[emitters]] radiance must not be negative")
    return Sidecar(
        path=path,
        house_id=str(doc.get("house_id", default_house_id(path))),
        mesh=path.parent / str(doc["mesh"]),
        up=up,
        unit=float(unit),
        default_reflectance=default,
        labels=labels,
        emitters=emitters,
        windows=windows,
        rooms=rooms,
        viewpoints=viewpoints,
    )


def implicit_sidecar(mesh_path: Path) -> Sidecar:
    """The defaults for a mesh file listed without a sidecar."""
    return Sidecar(path=mesh_path, house_id=default_house_id(mesh_path), mesh=mesh_path, implicit=True)


def referenced_files(sidecar: Sidecar) -> list[Path]:
    """The mesh file and every file it names (existing or not), in a stable order, not yet checked."""
    files = [sidecar.mesh]
    mesh = sidecar.mesh
    if not mesh.is_file():
        return files
    suffix = mesh.suffix.lower()
    try:
        if suffix == ".obj":
            text = mesh.read_bytes().decode("utf-8-sig", errors="replace")
            for line in re.findall(r"^[ \t]*mtllib[ \t]+(.+?)[ \t]*\r?$", text, flags=re.M):
                whole = (mesh.parent / line.split("#", 1)[0].strip())
                names = [whole] if whole.is_file() else [mesh.parent / n for n in line.split("#", 1)[0].split()]
                for mtl in names:
                    files.append(mtl)
                    if mtl.is_file() and _inside(sidecar.folder, mtl):
                        for m in parse_mtl(mtl).values():
                            files += [mtl.parent / name for name in m.maps.values()]
        elif suffix in (".gltf", ".glb"):
            doc = gltf_json(mesh)
            uris = [e["uri"] for key in ("buffers", "images") for e in doc.get(key, []) if "uri" in e]
            files += [mesh.parent / urllib.parse.unquote(u) for u in uris if not u.startswith("data:")]
    except (ValueError, OSError, SceneError):
        pass  # unreadable: the loader reports it; the digest still covers the mesh file
    unique: dict[str, Path] = {}
    for f in files:
        unique.setdefault(str(f), f)
    return list(unique.values())


def check_inside(sidecar: Sidecar, files: list[Path], allow_outside: bool) -> None:
    """Raise SceneError for the first file outside the sidecar's folder (unless allowed)."""
    if allow_outside:
        return
    for f in files:
        if not _inside(sidecar.folder, f):
            raise scene_error(
                str(sidecar.path),
                f"'{f}' is outside the scene folder {sidecar.folder.resolve()}: refused "
                "(set scenes.allow_outside_files = true to read files elsewhere)",
            )


def mesh_files(sidecar: Sidecar, allow_outside: bool = False) -> list[Path]:
    """The files the house reads that exist (and are allowed): what its content digest covers."""
    return [f for f in referenced_files(sidecar) if f.is_file() and (allow_outside or _inside(sidecar.folder, f))]


def gltf_json(path: Path) -> dict[str, Any]:
    """The JSON document of a .gltf file or the JSON chunk of a .glb (ValueError when malformed)."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise ValueError("truncated GLB header")
        length = int.from_bytes(data[12:16], "little")
        if data[16:20] != b"JSON" or 20 + length > len(data):
            raise ValueError("GLB without a JSON chunk")
        return json.loads(data[20 : 20 + length].decode("utf-8"))
    doc = json.loads(data.decode("utf-8-sig"))
    if not isinstance(doc, dict):
        raise ValueError("glTF JSON is not an object")
    return doc


def _inside(folder: Path, f: Path) -> bool:
    try:
        f.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def rgb(value: Any) -> tuple[float, float, float]:
    arr = np.asarray(value, np.float64).reshape(-1)
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if arr.size != 3 or not np.all(np.isfinite(arr)):
        raise ValueError(f"expected an RGB triple, got {value!r}")
    return tuple(float(c) for c in arr)  # type: ignore[return-value]


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"expected true or false, got {value!r}")
    return value


def _room_entry(r: dict[str, Any]) -> dict[str, Any]:
    entry = {"name": str(r["name"]), "bbox_min": rgb(r["bbox_min"]), "bbox_max": rgb(r["bbox_max"])}
    if "shapes" in r:
        entry["shapes"] = tuple(str(s) for s in r["shapes"])
    return entry


def _viewpoint_entry(v: dict[str, Any]) -> dict[str, Any]:
    return {"origin": rgb(v["origin"]), "target": rgb(v["target"]), "up": rgb(v.get("up", (0.0, 1.0, 0.0))),
            "fov_deg": float(v.get("fov_deg", 60.0))}
