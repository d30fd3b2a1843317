"""OpenEXR cube-map layout: the 6 faces stacked top to bottom, [6N, N], in the order +X, -X, +Y, -Y, +Z, -Z.

svlight's face orientations (docs/conventions.md) are the ones OpenEXR's ``CubeMap`` functions
define (ImfEnvmap: e.g. +X has image right +Z and image down -Y), so faces are copied as they
are. OpenEXR maps pixel indices 0..N-1 to the face's edges [-1, 1]; svlight's texel centres
sit half a texel inside them: the same pixels, a half-texel difference in the stated mapping.
"""

from __future__ import annotations

import numpy as np


def cube_to_strip(cube: np.ndarray) -> np.ndarray:
    """Cubemap ``[6, N, N, ...]`` -> vertical strip ``[6N, N, ...]``."""
    cube = np.asarray(cube)
    if cube.ndim < 3 or cube.shape[0] != 6 or cube.shape[1] != cube.shape[2]:
        raise ValueError(f"expected a cubemap [6, N, N, ...], got shape {cube.shape}")
    return cube.reshape(6 * cube.shape[1], *cube.shape[2:])


def strip_to_cube(strip: np.ndarray) -> np.ndarray:
    """Inverse of ``cube_to_strip``."""
    strip = np.asarray(strip)
    n = strip.shape[1]
    if strip.shape[0] != 6 * n:
        raise ValueError(f"a cube strip is [6N, N, ...], got shape {strip.shape}")
    return strip.reshape(6, n, n, *strip.shape[2:])
