"""Cubemaps ``[6, N, N, ...]`` laid out as a horizontal cross image ``[3N, 4N, ...]``.

With the face orientations of docs/conventions.md the faces join without rotation or flips in
this cross (the camera's own view, −Z, in the middle of the band)::

            +Y
    -X  -Z  +X  +Z
            -Y

Every shared edge in it is a true seam of the cube: −X|−Z|+X|+Z left to right, +Y
above −Z and −Y below it; the band also wraps around (+Z's right edge meets −X's left).
"""

from __future__ import annotations

import numpy as np

from svlight.geometry.cubemap import FACE_NAMES

CROSS_ROWS, CROSS_COLS = 3, 4

# (row, column) of each face's cell, in FACE_NAMES order (+X, -X, +Y, -Y, +Z, -Z).
CROSS_CELLS: tuple[tuple[int, int], ...] = ((1, 2), (1, 0), (0, 1), (2, 1), (1, 3), (1, 1))


def cross_shape(n: int) -> tuple[int, int]:
    """(height, width) in texels of the cross of faces of size ``n``."""
    return CROSS_ROWS * n, CROSS_COLS * n


def cubemap_to_cross(cube: np.ndarray, fill: float = np.nan) -> np.ndarray:
    """Lay a cubemap ``[6, N, N, *C]`` out as a cross ``[3N, 4N, *C]``; empty cells hold ``fill``."""
    cube = np.asarray(cube)
    if cube.ndim < 3 or cube.shape[0] != 6 or cube.shape[1] != cube.shape[2]:
        raise ValueError(f"expected a cubemap [6, N, N, ...], got shape {cube.shape}")
    n = cube.shape[1]
    dtype = np.result_type(cube.dtype, np.float32) if np.isnan(fill) else cube.dtype
    out = np.full(cross_shape(n) + cube.shape[3:], fill, dtype=dtype)
    for face, (row, col) in enumerate(CROSS_CELLS):
        out[row * n : (row + 1) * n, col * n : (col + 1) * n] = cube[face]
    return out


def cross_mask(n: int) -> np.ndarray:
    """Boolean ``[3N, 4N]``: True where a face texel lies in the cross."""
    return cubemap_to_cross(np.ones((6, n, n), bool), fill=False)


def face_label_positions(n: int) -> list[tuple[str, float, float]]:
    """(face name, x, y) at each face's cell centre, in image pixel coordinates of the cross."""
    return [(FACE_NAMES[f], (col + 0.5) * n - 0.5, (row + 0.5) * n - 0.5)
            for f, (row, col) in enumerate(CROSS_CELLS)]
