"""skylibs' vertical cross: every face placed and oriented as skylibs' cube2world reads it."""

from __future__ import annotations

import numpy as np

from svlight.export.cross import cross_to_cube, cube_to_cross
from svlight.geometry.cubemap import texel_directions


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1, 1)))


def skylibs_cross_direction(n: int, row: int, col: int) -> np.ndarray | None:
    """Direction of cross pixel (row, col) by skylibs' cube2world (pixel centres), None off the cross."""
    u, v = (col + 0.5) / n, (row + 0.5) / n  # in face units: u in [0, 3), v in [0, 4)
    if 1 <= u < 2 and v < 1:
        return np.array([(u - 1.5) * 2, 1.0, (v - 0.5) * -2])
    if u < 1 and 1 <= v < 2:
        return np.array([-1.0, (v - 1.5) * -2, (u - 0.5) * -2])
    if 1 <= u < 2 and 1 <= v < 2:
        return np.array([(u - 1.5) * 2, (v - 1.5) * -2, -1.0])
    if u >= 2 and 1 <= v < 2:
        return np.array([1.0, (v - 1.5) * -2, (u - 2.5) * 2])
    if 1 <= u < 2 and 2 <= v < 3:
        return np.array([(u - 1.5) * 2, -1.0, (v - 2.5) * 2])
    if 1 <= u < 2 and v >= 3:
        return np.array([(u - 1.5) * 2, (v - 3.5) * 2, 1.0])
    return None


def test_skylibs_cross_places_and_orients_every_face() -> None:
    n = 8
    cube = texel_directions(n)
    cross = cube_to_cross(cube)
    assert cross.shape == (4 * n, 3 * n, 3)
    on = 0
    for r in range(4 * n):
        for c in range(3 * n):
            d = skylibs_cross_direction(n, r, c)
            if d is None:
                assert np.all(cross[r, c] == 0)
            else:
                on += 1
                assert _angles_deg(cross[r, c], d) < 1e-6, (r, c)
    assert on == 6 * n * n
    assert np.array_equal(cross_to_cube(cross), cube)


def test_skylibs_cross_markers_land_in_skylibs_corners() -> None:
    # A marker in each face's top-left texel: five stay top-left of their cell, +Z's goes bottom-right.
    n = 4
    cube = np.zeros((6, n, n))
    cube[:, 0, 0] = np.arange(1, 7)
    cross = cube_to_cross(cube)
    assert cross[0, n] == 3 and cross[n, 0] == 2 and cross[n, n] == 6 and cross[n, 2 * n] == 1
    assert cross[2 * n, n] == 4 and cross[4 * n - 1, 2 * n - 1] == 5
