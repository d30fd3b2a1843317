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
class _Faces:
    """Face statements as read, resolved in bulk after the file is read (the slow part of OBJ files)."""

    lines: list[int] = field(default_factory=list)  # line number of each face
    runs: list[int] = field(default_factory=list)  # index of the (group, material) run of each face
    tokens: list[list[str]] = field(default_factory=list)  # its corner tokens
    counts: list[tuple[int, int, int]] = field(default_factory=list)  # v / vt / vn defined before it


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
    runs: dict[tuple[str | None, str | None], int] = {}
    faces = _Faces()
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
                if len(parts) >= 3:
                    texcoords.append(_uv(parts))
                else:
                    texcoords.append((_floats(parts, 1, "vt")[0], 0.0))
            elif keyword == "vn":
                normals.append(_floats(parts, 3, "vn"))
            elif keyword == "f":
                if len(parts) < 4:
                    raise ValueError(f"face with {len(parts) - 1} vertices (at least 3 needed)")
                faces.lines.append(number)
                faces.runs.append(runs.setdefault((group, material), len(runs)))
                faces.tokens.append(parts[1:])
                faces.counts.append((len(positions), len(texcoords), len(normals)))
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
    try:
        corners, line_of_corner = _resolve(faces)
    except _BadFace as bad:
        raise scene_error(where, f"corrupt mesh: line {bad.line}: {bad.message}") from None
    triangles, run_of_triangle = _fan(faces)
    pos = np.asarray(positions, np.float64)
    tex = np.asarray(texcoords, np.float64).reshape(-1, 2)
    nrm = np.asarray(normals, np.float64).reshape(-1, 3)
    shapes = []
    for (grp, mat), r in runs.items():
        tri = triangles[run_of_triangle == r]
        shapes.append(_build(grp, mat, corners[tri.reshape(-1)], pos, tex, nrm))
    return ObjFile(path, shapes, mtllibs)


class _BadFace(Exception):
    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line, self.message = line, message


def _resolve(faces: _Faces) -> tuple[np.ndarray, np.ndarray]:
    """Every face corner as 0-based (v, vt, vn), -1 where absent: ``[C, 3]``, and its face index."""
    sizes = np.array([len(t) for t in faces.tokens], np.int64)
    face_of_corner = np.repeat(np.arange(len(sizes)), sizes)
    flat = " ".join(" ".join(t) for t in faces.tokens)
    n_corners = int(sizes.sum())
    slashes, doubles = flat.count("/"), flat.count("//")
    width = {0: 1, n_corners: 2, 2 * n_corners: 3}.get(slashes)
    if width is None or doubles not in (0, n_corners) or (doubles and width != 3):
        return _resolve_slowly(faces), face_of_corner  # corners of mixed forms: one at a time
    try:
        values = np.array(flat.replace("//", " 0 ").replace("/", " ").split(), dtype=np.int64)
    except ValueError:
        return _resolve_slowly(faces), face_of_corner  # a non-integer: the slow path names it
    if len(values) != n_corners * width:
        return _resolve_slowly(faces), face_of_corner
    raw = np.zeros((n_corners, 3), np.int64)
    raw[:, :width] = values.reshape(n_corners, width)
    counts = np.asarray(faces.counts, np.int64)[face_of_corner]
    present = np.ones((n_corners, 3), bool)
    present[:, width:] = False
    if doubles:
        present[:, 1] = False
    resolved = np.where(raw > 0, raw - 1, counts + raw)
    bad = present & ((raw == 0) | (resolved < 0) | (resolved >= counts))
    if bad.any():
        _resolve_slowly(faces, only=int(face_of_corner[np.argmax(bad.any(axis=1))]))
    return np.where(present, resolved, -1), face_of_corner


def _resolve_slowly(faces: _Faces, only: int | None = None) -> np.ndarray:
    """Corner by corner (raises _BadFace naming the first bad one); ``only``: check one face."""
    out: list[tuple[int, int, int]] = []
    for k in range(len(faces.tokens)) if only is None else [only]:
        nv, nt, nn = faces.counts[k]
        try:
            out += [_plain(tok, nv) if "/" not in tok else _corner(tok, nv, nt, nn) for tok in faces.tokens[k]]
        except ValueError as exc:
            raise _BadFace(faces.lines[k], str(exc)) from None
    if only is not None:
        raise AssertionError("bulk check found a bad corner the slow check accepts")  # pragma: no cover
    return np.asarray(out, np.int64).reshape(-1, 3)


def _fan(faces: _Faces) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles ``[T, 3]`` of corner indices (exact for convex polygons) and each one's run."""
    sizes = np.array([len(t) for t in faces.tokens], np.int64)
    start = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    per_face = sizes - 2
    face = np.repeat(np.arange(len(sizes)), per_face)
    k = np.arange(int(per_face.sum())) - np.repeat(np.cumsum(per_face) - per_face, per_face)
    first = start[face]
    triangles = np.stack([first, first + k + 1, first + k + 2], axis=1)
    return triangles, np.asarray(faces.runs, np.int64)[face]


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


def _uv(parts: list[str]) -> tuple[float, float]:
    try:
        return float(parts[1]), float(parts[2])
    except ValueError:
        raise ValueError(f"'vt' line with a non-number: {' '.join(parts)!r}") from None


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


def _build(group: str | None, material: str | None, corners: np.ndarray, pos: np.ndarray, tex: np.ndarray,
           nrm: np.ndarray) -> ObjShape:
    corners = np.asarray(corners, np.int64).reshape(-1, 3)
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
        group=group,
        material=material,
        vertices=pos[unique[:, 0]],
        faces=faces,
        uvs=tex[unique[:, 1]] if has_uv else None,
        normals=nrm[unique[:, 2]] if has_n else None,
    )
