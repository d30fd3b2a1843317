"""Wavefront OBJ geometry, parsed here rather than by trimesh (which misreads negative indices
and tab-separated lines and does not split ``g`` groups).

What is read: ``v`` (extra vertex-colour / w values ignored), ``vt``, ``vn``, ``f`` with
``v``, ``v/vt``, ``v//vn``, ``v/vt/vn`` corners, 1-based or negative (relative) indices,
polygons fan-triangulated; ``o`` / ``g`` name the shape the following faces belong to,
``usemtl`` its material, ``mtllib`` the material files; any whitespace separates tokens,
``\\`` continues a line, ``#`` starts a comment. Points, lines, curves and smoothing groups
are ignored. Every face whose corners all carry ``vt`` (``vn``) gives its shape UVs
(normals); a shape that mixes faces with and without them keeps neither.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from svlight.scenes.validate import scene_error


@dataclass
class ObjShape:
    """One run of faces sharing a group / object name and a material (file coordinates)."""

    group: str | None
    material: str | None
    vertices: np.ndarray  # float64 [V, 3]
    faces: np.ndarray  # int64 [F, 3]
    uvs: np.ndarray | None = None  # float64 [V, 2]
    normals: np.ndarray | None = None  # float64 [V, 3], as written (not normalized)


@dataclass
class ObjFile:
    path: Path
    shapes: list[ObjShape]
    mtllibs: list[str] = field(default_factory=list)  # as written, relative to the OBJ's folder


@dataclass
class _Run:
    group: str | None
    material: str | None
    corners: list[tuple[int, int, int]] = field(default_factory=list)  # (v, vt, vn) 0-based, -1 = absent


def logical_lines(text: str) -> list[tuple[int, str]]:
    """(1-based line number, text) with ``\\``-continued lines joined and comments removed."""
    out: list[tuple[int, str]] = []
    pending, start = "", 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0] if "#" in raw else raw
        if not pending:
            start = number
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        out.append((start, pending + line))
        pending = ""
    if pending:
        out.append((start, pending))
    return out


def read_text(path: Path) -> str:
    """The file's text (UTF-8, a BOM dropped, undecodable bytes replaced)."""
    return path.read_bytes().decode("utf-8-sig", errors="replace")


def parse_obj(path: Path) -> ObjFile:
    """Parse an OBJ file; raises SceneError naming the file and line of the first bad statement."""
    where = str(path)
    positions: list[tuple[float, float, float]] = []
    texcoords: list[tuple[float, float]] = []
    normals: list[tuple[float, float, float]] = []
    runs: dict[tuple[str | None, str | None], _Run] = {}
    mtllibs: list[str] = []
    group: str | None = None
    material: str | None = None
    for number, line in logical_lines(read_text(path)):
        parts = line.split()
        if not parts:
            continue
        keyword = parts[0]
        try:
            if keyword == "v":
                positions.append(_floats(parts, 3, "v") if len(parts) < 4 else _xyz(parts))
            elif keyword == "vt":
                uv = _floats(parts, 1, "vt")
                texcoords.append((uv[0], uv[1] if len(uv) > 1 else 0.0))
            elif keyword == "vn":
                normals.append(_floats(parts, 3, "vn"))
            elif keyword == "f":
                run = runs.setdefault((group, material), _Run(group, material))
                nv = len(positions)
                corners = [_plain(tok, nv) if "/" not in tok else _corner(tok, nv, len(texcoords), len(normals))
                           for tok in parts[1:]]
                if len(corners) < 3:
                    raise ValueError(f"face with {len(corners)} vertices (at least 3 needed)")
                for i in range(1, len(corners) - 1):  # fan: exact for convex polygons
                    run.corners += [corners[0], corners[i], corners[i + 1]]
            elif keyword in ("o", "g"):
                name = line.split(None, 1)[1].strip() if len(parts) > 1 else ""
                group = name or None
            elif keyword == "usemtl":
                material = line.split(None, 1)[1].strip() if len(parts) > 1 else None
            elif keyword == "mtllib" and len(parts) > 1:
                whole = line.split(None, 1)[1].strip()
                # A name with spaces is one file when it exists as written; else several names.
                mtllibs += [whole] if (path.parent / whole).is_file() or len(parts) == 2 else parts[1:]
        except ValueError as exc:
            raise scene_error(where, f"corrupt mesh: line {number}: {exc}") from None
    if not positions:
        raise scene_error(where, "corrupt mesh: not an OBJ (no 'v' vertex lines)")
    if not runs:
        raise scene_error(where, "corrupt mesh: OBJ has vertices but no 'f' faces")
    pos = np.asarray(positions, np.float64)
    tex = np.asarray(texcoords, np.float64).reshape(-1, 2)
    nrm = np.asarray(normals, np.float64).reshape(-1, 3)
    return ObjFile(path, [_build(run, pos, tex, nrm) for run in runs.values()], mtllibs)


def _floats(parts: list[str], need: int, keyword: str) -> tuple[float, ...]:
    try:
        values = tuple(float(p) for p in parts[1 : 1 + max(need, 3 if keyword != "vt" else 2)])
    except ValueError:
        raise ValueError(f"'{keyword}' line with a non-number: {' '.join(parts)!r}") from None
    if len(values) < need:
        raise ValueError(f"'{keyword}' line needs {need} numbers: {' '.join(parts)!r}")
    return values[:3] if keyword != "vt" else values[:2]


def _xyz(parts: list[str]) -> tuple[float, float, float]:
    try:
        return float(parts[1]), float(parts[2]), float(parts[3])
    except ValueError:
        return _floats(parts, 3, "v")  # raises with the message


def _plain(token: str, nv: int) -> tuple[int, int, int]:
    """A corner with a vertex index only (the common case, kept fast)."""
    try:
        i = int(token)
    except ValueError:
        raise ValueError(f"bad face corner {token!r} (not an integer index)") from None
    j = i - 1 if i > 0 else nv + i
    if i == 0 or not 0 <= j < nv:
        _index(token, nv, "vertex")  # raises with the message
    return j, -1, -1


def _index(token: str, count: int, what: str) -> int:
    """A 1-based or negative OBJ index -> 0-based; -1 for an empty field."""
    if token == "":
        return -1
    i = int(token)
    if i == 0:
        raise ValueError(f"{what} index 0 (OBJ indices start at 1; negative ones count back)")
    j = i - 1 if i > 0 else count + i
    if not 0 <= j < count:
        raise ValueError(f"{what} index {i} is out of range: {count} {what}s defined before this face")
    return j


def _corner(token: str, nv: int, nt: int, nn: int) -> tuple[int, int, int]:
    fields = token.split("/")
    if len(fields) > 3 or fields[0] == "":
        raise ValueError(f"bad face corner {token!r} (expected v, v/vt, v//vn or v/vt/vn)")
    try:
        v = _index(fields[0], nv, "vertex")
        t = _index(fields[1], nt, "texture coordinate") if len(fields) > 1 else -1
        n = _index(fields[2], nn, "normal") if len(fields) > 2 else -1
    except ValueError as exc:
        if "index" in str(exc):
            raise
        raise ValueError(f"bad face corner {token!r} (not an integer index)") from None
    return v, t, n


def _build(run: _Run, pos: np.ndarray, tex: np.ndarray, nrm: np.ndarray) -> ObjShape:
    corners = np.asarray(run.corners, np.int64).reshape(-1, 3)
    has_uv = bool(np.all(corners[:, 1] >= 0))
    has_n = bool(np.all(corners[:, 2] >= 0))
    # One output vertex per distinct (v, vt, vn) the faces use, in first-use order.
    key = corners * np.array([1, int(has_uv), int(has_n)])
    unique, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    unique = unique[order]
    faces = rank[inverse.reshape(-1)].reshape(-1, 3)
    return ObjShape(
        group=run.group,
        material=run.material,
        vertices=pos[unique[:, 0]],
        faces=faces,
        uvs=tex[unique[:, 1]] if has_uv else None,
        normals=nrm[unique[:, 2]] if has_n else None,
    )
