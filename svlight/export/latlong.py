"""OpenEXR latitude-longitude maps [H, 2H] resampled from cubemaps.

OpenEXR's ``LatLongMap`` (ImfEnvmap) maps pixel (x, y) of a W x H image to latitude
lat = -pi (y / (H - 1) - 0.5) and longitude lon = -2 pi (x / (W - 1) - 0.5), direction
(sin lon cos lat, sin lat, cos lon cos lat): row 0 is the zenith (+Y), the centre column looks
along +Z (behind the scene camera), the left and right edges along -Z (the camera's view), the
quarter column x = (W - 1) / 4 along +X. Directions are in the probe frame.
"""

from __future__ import annotations

import numpy as np

from svlight.geometry.cubemap import face_axes


def latlong_directions(height: int, width: int | None = None) -> np.ndarray:
    """Unit directions of OpenEXR latlong pixels, float64 ``[H, W, 3]`` (W defaults to 2H)."""
    width = width or 2 * height
    if height < 2 or width < 2:
        raise ValueError(f"a latlong map needs at least 2x2 pixels, got {width}x{height}")
    lat = -np.pi * (np.arange(height) / (height - 1) - 0.5)
    lon = -2.0 * np.pi * (np.arange(width) / (width - 1) - 0.5)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    return np.stack([np.sin(lo) * np.cos(la), np.sin(la), np.cos(lo) * np.cos(la)], axis=-1)


def sample_cube(cube: np.ndarray, dirs: np.ndarray, linear: bool = True) -> np.ndarray:
    """Values of a cubemap ``[6, N, N, ...]`` at directions ``[..., 3]``.

    Bilinear between texel centres within the face the direction falls in (clamped at the
    face's edge texels), or the nearest texel with ``linear=False`` (for depth, where blending a
    near wall with the far value would invent distances).
    """
    cube = np.asarray(cube)
    n = cube.shape[1]
    d = np.asarray(dirs, np.float64).reshape(-1, 3)
    axes = np.stack([np.stack(face_axes(f)) for f in range(6)])  # [6, 3 (fwd, right, down), 3]
    major = np.abs(d).argmax(axis=1)
    face = 2 * major + (d[np.arange(len(d)), major] < 0)  # +X=0, -X=1, +Y=2, ...
    fwd, right, down = axes[face, 0], axes[face, 1], axes[face, 2]
    depth = np.sum(d * fwd, axis=1)
    a = np.sum(d * right, axis=1) / depth  # [-1, 1] across the face
    b = np.sum(d * down, axis=1) / depth
    col = np.clip((a + 1.0) / 2.0 * n - 0.5, 0.0, n - 1.0)
    row = np.clip((b + 1.0) / 2.0 * n - 0.5, 0.0, n - 1.0)
    if not linear:
        out = cube[face, np.rint(row).astype(np.int64), np.rint(col).astype(np.int64)]
        return out.reshape(*np.shape(dirs)[:-1], *cube.shape[3:])
    r0, c0 = np.floor(row).astype(np.int64), np.floor(col).astype(np.int64)
    r1, c1 = np.minimum(r0 + 1, n - 1), np.minimum(c0 + 1, n - 1)
    fr, fc = row - r0, col - c0
    extra = (slice(None),) + (None,) * (cube.ndim - 3)
    fr, fc = fr[extra], fc[extra]
    c = cube.astype(np.float64)
    out = ((1 - fr) * ((1 - fc) * c[face, r0, c0] + fc * c[face, r0, c1])
           + fr * ((1 - fc) * c[face, r1, c0] + fc * c[face, r1, c1]))
    return out.reshape(*np.shape(dirs)[:-1], *cube.shape[3:])


def cube_to_latlong(cube: np.ndarray, height: int, linear: bool = True) -> np.ndarray:
    """OpenEXR latlong ``[height, 2 height, ...]`` (float32) of a cubemap ``[6, N, N, ...]``."""
    return sample_cube(cube, latlong_directions(height), linear=linear).astype(np.float32)
