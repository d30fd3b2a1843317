"""OpenEXR cube-map strip: faces in OpenEXR's order and orientation (ImfEnvmap's CubeMap mapping)."""

from __future__ import annotations

import numpy as np

from svlight.export.cube import cube_to_strip, strip_to_cube
from svlight.geometry.cubemap import texel_directions


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1, 1)))


def openexr_cube_direction(n: int, row: int, col: int) -> np.ndarray:
    """Direction of strip pixel (row, col) by OpenEXR's CubeMap::direction / pixelPosition (ImfEnvmap.cpp)."""
    face, r = divmod(row, n)
    # Invert pixelPosition: the position in face (px, py) each face stores at (col, r).
    px, py = {0: (n - 1 - r, col), 1: (n - 1 - r, n - 1 - col), 2: (col, n - 1 - r), 3: (col, r),
              4: (n - 1 - col, n - 1 - r), 5: (col, n - 1 - r)}[face]
    x, y = px / (n - 1) * 2 - 1, py / (n - 1) * 2 - 1
    return np.array([(1, x, y), (-1, x, y), (x, 1, y), (x, -1, y), (x, y, 1), (x, y, -1)][face], float)


def test_cube_strip_matches_openexr_cube_map_directions() -> None:
    n = 16
    strip = cube_to_strip(texel_directions(n))  # each texel's colour = its own direction
    worst = max(_angles_deg(strip[r, c], openexr_cube_direction(n, r, c)) for r in range(6 * n) for c in range(n))
    # OpenEXR puts pixel indices on the face edges, svlight texel centres half a texel inside:
    # at most atan-level few degrees at N = 16; any flipped axis would be tens of degrees off.
    assert worst < 3.0
    assert np.array_equal(strip_to_cube(strip), texel_directions(n))
