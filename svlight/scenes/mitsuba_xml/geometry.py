"""Triangle meshes of loaded Mitsuba shapes, with shading normals, UVs and the side they face.

Meshes (``obj``, ``ply``, ``serialized``, ``rectangle``, ``cube``...) come from their
buffers, already in world space. ``sphere``, ``disk`` and ``cylinder`` are tessellated
through their ``to_world`` (with smooth analytic normals, no UVs); any other non-mesh shape
is refused.

Orientation: Mitsuba shades and emits on the side of the shading normal (the vertex normal
when the mesh has one, else the winding's), negated by ``flip_normals``. A mirroring
``to_world`` turns the winding but not the normals, so the winding alone would put the
emitting side of a mirrored rectangle into the wall. Here normals are negated where
Mitsuba flips them and each face is rewound to agree with its normals: the record's
winding then names the side Mitsuba lights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TESSELLATED = ("Sphere", "Disk", "Cylinder")


@dataclass
class MeshData:
    vertices: np.ndarray  # float64 [V, 3], file frame
    faces: np.ndarray  # int64 [F, 3]
    normals: np.ndarray | None  # float64 [V, 3] unit, facing the shaded side
    uvs: np.ndarray | None  # float64 [V, 2] Mitsuba's texture coordinates (v down)


def mesh_of(mi, shape) -> MeshData | None:
    """The shape's triangles, or None when it is neither a mesh nor tessellable."""
    kind = shape.class_name()
    if shape.is_mesh():
        verts = np.array(shape.vertex_positions_buffer(), np.float64).reshape(-1, 3)
        faces = np.array(shape.faces_buffer(), np.int64).reshape(-1, 3)
        normals = (np.array(shape.vertex_normals_buffer(), np.float64).reshape(-1, 3)
                   if shape.has_vertex_normals() else None)
        uvs = (np.array(shape.vertex_texcoords_buffer(), np.float64).reshape(-1, 2)
               if shape.has_vertex_texcoords() else None)
    elif kind in TESSELLATED:
        to_world = np.array(mi.traverse(shape)["to_world"].matrix, np.float64)
        verts, faces, normals = tessellate(kind, to_world)
        uvs = None
    else:
        return None
    return orient(MeshData(verts, faces, normals, uvs), bool(shape.has_flipped_normals()))


def orient(mesh: MeshData, flipped: bool) -> MeshData:
    """Normals negated when Mitsuba flips them; faces rewound to agree with the shaded side."""
    faces, normals = mesh.faces, mesh.normals
    v = mesh.vertices
    winding = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    if normals is None:
        if flipped:
            faces = faces[:, ::-1]
    else:
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.where(length > 0, normals / np.maximum(length, 1e-30), 0.0)
        if flipped:
            normals = -normals
        shaded = normals[faces].sum(axis=1)
        turn = np.einsum("ij,ij->i", winding, shaded) < 0
        faces = np.where(turn[:, None], faces[:, ::-1], faces)
    return MeshData(v, faces, normals, mesh.uvs)


def tessellate(kind: str, to_world: np.ndarray, n: int = 32) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles and normals of Mitsuba's unit sphere / disk (z = 0, facing +z) / cylinder (z in [0, 1])."""
    if kind == "Sphere":
        verts, faces = _unit_sphere(n // 2, n)
        normals = verts.copy()
    elif kind == "Disk":
        verts, faces = _unit_disk(n)
        normals = np.tile([0.0, 0.0, 1.0], (len(verts), 1))
    else:
        verts, faces = _unit_cylinder(n)
        normals = verts * [1.0, 1.0, 0.0]
    lin = to_world[:3, :3]
    verts = verts @ lin.T + to_world[:3, 3]
    normals = normals @ np.linalg.inv(lin)  # normals transform with the inverse transpose
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return verts, faces, normals


def _unit_sphere(n_theta: int, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0.0, np.pi, n_theta + 1)
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    verts = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    faces = []
    for i in range(n_theta):
        for j in range(n_phi):
            a, b = i * n_phi + j, i * n_phi + (j + 1) % n_phi
            c, d = a + n_phi, b + n_phi
            # Rows run from the +z pole down; (a, c, d) winds counter-clockwise seen from outside.
            faces += [(a, c, d), (a, d, b)]
    faces = np.array(faces, np.int64)
    tri = verts[faces]
    keep = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1) > 1e-12
    return verts, faces[keep]  # drop the zero-area slivers at the poles


def _unit_disk(n: int) -> tuple[np.ndarray, np.ndarray]:
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    verts = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], -1)])
    faces = np.array([(0, 1 + j, 1 + (j + 1) % n) for j in range(n)], np.int64)
    return verts, faces


def _unit_cylinder(n: int) -> tuple[np.ndarray, np.ndarray]:
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], -1)
    verts = np.concatenate([ring, ring + [0.0, 0.0, 1.0]])
    faces = []
    for j in range(n):
        a, b = j, (j + 1) % n
        faces += [(a, b, b + n), (a, b + n, a + n)]
    return verts, np.array(faces, np.int64)
