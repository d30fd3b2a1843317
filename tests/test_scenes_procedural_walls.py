"""Geometry helpers: boxes, rectangles, walls with holes (areas, orientation, watertight cells)."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from svlight.scenes.procedural.walls import (
    box_mesh,
    face_normals,
    merge_meshes,
    mesh_area,
    opening_mesh,
    rectangle,
    wall_cells,
    wall_mesh,
)


def _signed_volume(verts: np.ndarray, faces: np.ndarray) -> float:
    v = verts.astype(np.float64)[faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def _edge_counts(verts: np.ndarray, faces: np.ndarray) -> Counter:
    key = [tuple(np.round(p, 6)) for p in verts.astype(np.float64)]
    edges = Counter()
    for f in faces:
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            edges[frozenset((key[a], key[b]))] += 1
    return edges


def test_rectangle_faces_along_u_cross_v() -> None:
    v, f = rectangle((1, 2, 3), (2, 0, 0), (0, 0, 3))
    assert mesh_area(v, f) == pytest.approx(6.0)
    np.testing.assert_allclose(face_normals(v, f), [[0, -1, 0], [0, -1, 0]], atol=1e-12)


def test_box_is_closed_outward_with_exact_area_and_volume() -> None:
    lo, hi = np.array([0.5, -1.0, 2.0]), np.array([1.5, 1.0, 5.0])
    v, f = box_mesh(lo, hi)
    a, b, c = hi - lo
    assert len(f) == 12
    assert mesh_area(v, f) == pytest.approx(2 * (a * b + b * c + c * a))
    # Outward winding gives a positive signed volume equal to the box volume.
    assert _signed_volume(v, f) == pytest.approx(a * b * c)
    centroids = v[f].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", centroids - (lo + hi) / 2, face_normals(v, f)) > 0)
    assert all(n == 2 for n in _edge_counts(v, f).values() if n != 1)  # no boundary on a closed box
    with pytest.raises(ValueError):
        box_mesh((0, 0, 0), (1, 0, 1))


def test_wall_cells_cover_wall_minus_holes_exactly() -> None:
    length, height = 5.0, 2.7
    holes = [(0.4, 0.0, 1.3, 2.1), (2.5, 0.9, 4.2, 2.2)]  # a door on the floor line and a window
    cells = wall_cells(length, height, holes)
    area = sum((u1 - u0) * (v1 - v0) for u0, v0, u1, v1 in cells)
    assert area == pytest.approx(length * height - 0.9 * 2.1 - 1.7 * 1.3)

    def overlap(a, b) -> float:
        du = min(a[2], b[2]) - max(a[0], b[0])
        dv = min(a[3], b[3]) - max(a[1], b[1])
        return max(du, 0.0) * max(dv, 0.0)

    # Disjoint cells + the right total area = the wall minus the holes, covered once.
    assert all(overlap(c, h) == 0 for c in cells for h in holes)
    assert all(overlap(a, b) == 0 for i, a in enumerate(cells) for b in cells[i + 1 :])


@pytest.mark.parametrize(
    "holes", [[(1.0, 0.5, 2.0, 1.5), (1.5, 1.0, 2.5, 2.0)], [(4.5, 0.5, 5.5, 1.5)], [(1.0, 1.0, 1.0, 2.0)]]
)
def test_wall_cells_reject_overlapping_outside_or_empty_holes(holes) -> None:
    with pytest.raises(ValueError):
        wall_cells(5.0, 2.5, holes)


@pytest.mark.parametrize("facing", [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0)])
def test_wall_mesh_faces_the_requested_side_and_lies_in_its_plane(facing) -> None:
    holes = [(1.0, 0.8, 2.0, 2.0)]
    v, f = wall_mesh((0.0, 3.0), (4.0, 3.0), 0.0, 2.5, holes, facing)
    assert mesh_area(v, f) == pytest.approx(4.0 * 2.5 - 1.0 * 1.2)
    np.testing.assert_allclose(face_normals(v, f), np.tile(facing, (len(f), 1)), atol=1e-9)
    np.testing.assert_allclose(v[:, 2], 3.0)
    assert v[:, 0].min() == pytest.approx(0.0) and v[:, 0].max() == pytest.approx(4.0)
    assert v[:, 1].min() == pytest.approx(0.0) and v[:, 1].max() == pytest.approx(2.5)


def test_wall_plus_opening_patches_is_watertight_without_t_junctions() -> None:
    start, end, height, facing = (2.0, 0.0), (2.0, 6.0), 3.0, (1.0, 0.0, 0.0)
    holes = [(0.5, 0.0, 1.4, 2.1), (3.0, 0.9, 5.0, 2.3)]
    wall = wall_mesh(start, end, 0.0, height, holes, facing)
    quads = [opening_mesh(start, end, 0.0, height, holes, k, facing) for k in range(len(holes))]
    v, f = merge_meshes([wall, *quads])
    assert mesh_area(v, f) == pytest.approx(6.0 * 3.0)
    assert mesh_area(*quads[0]) == pytest.approx(0.9 * 2.1) and mesh_area(*quads[1]) == pytest.approx(2.0 * 1.4)
    np.testing.assert_allclose(face_normals(*quads[1]), np.tile(facing, (len(quads[1][1]), 1)), atol=1e-12)
    # Every edge inside the rectangle is shared by exactly two triangles: a T-junction or
    # a gap would leave an edge used once away from the outer boundary.
    sides = [(1, 0.0), (1, height), (2, 0.0), (2, 6.0)]
    for edge, n in _edge_counts(v, f).items():
        pts = np.array(sorted(edge))
        on_boundary = any(np.allclose(pts[:, axis], bound) for axis, bound in sides)
        assert n == (1 if on_boundary else 2), (edge, n)
