"""skylibs' cube format: a vertical cross [4N, 3N] (``envmap.EnvironmentMap(..., "cube")``)::

        +Y
    -X  -Z  +X
        -Y
        +Z

Same frame as svlight (x right, y up, z backward). Five faces land unchanged; skylibs stores the
backward face (+Z) with image right +X and image down +Y, i.e. svlight's +Z face turned 180°.
Cells outside the cross are 0 (skylibs' default background).
"""

from __future__ import annotations

import numpy as np

# (row, col) of each face's cell in svlight face order (+X, -X, +Y, -Y, +Z, -Z), and whether it is turned 180°.
CROSS_CELLS = ((1, 2), (1, 0), (0, 1), (2, 1), (3, 1), (1, 1))
TURNED = (False, False, False, False, True, False)


def cube_to_cross(cube: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """Cubemap ``[6, N, N, ...]`` -> skylibs cross ``[4N, 3N, ...]``."""
    cube = np.asarray(cube)
    if cube.ndim < 3 or cube.shape[0] != 6 or cube.shape[1] != cube.shape[2]:
        raise ValueError(f"expected a cubemap [6, N, N, ...], got shape {cube.shape}")
    n = cube.shape[1]
    out = np.full((4 * n, 3 * n, *cube.shape[3:]), fill, dtype=cube.dtype)
    for face, ((row, col), turned) in enumerate(zip(CROSS_CELLS, TURNED)):
        out[row * n : (row + 1) * n, col * n : (col + 1) * n] = cube[face, ::-1, ::-1] if turned else cube[face]
    return out


def cross_to_cube(cross: np.ndarray) -> np.ndarray:
    """Inverse of ``cube_to_cross``."""
    cross = np.asarray(cross)
    n = cross.shape[1] // 3
    if cross.shape[0] != 4 * n or cross.shape[1] != 3 * n:
        raise ValueError(f"a skylibs cross is [4N, 3N, ...], got shape {cross.shape}")
    faces = []
    for (row, col), turned in zip(CROSS_CELLS, TURNED):
        cell = cross[row * n : (row + 1) * n, col * n : (col + 1) * n]
        faces.append(cell[::-1, ::-1] if turned else cell)
    return np.stack(faces)
