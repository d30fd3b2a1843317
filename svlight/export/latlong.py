"""Latitude-longitude maps [H, 2H] resampled from cubemaps, in OpenEXR's or skylibs' layout.

OpenEXR's ``LatLongMap`` (ImfEnvmap) maps pixel (x, y) of a W x H image to latitude
lat = -pi (y / (H - 1) - 0.5) and longitude lon = -2 pi (x / (W - 1) - 0.5), direction
(sin lon cos lat, sin lat, cos lon cos lat): row 0 is the zenith (+Y), the centre column looks
along +Z (behind the scene camera), the left and right edges along -Z (the camera's view), the
quarter column x = (W - 1) / 4 along +X. Directions are in the probe frame.

skylibs' ``latlong`` (``envmap.projections.latlong2world``) samples pixel centres: u = (x + 0.5) / W,
v = (y + 0.5) / H, theta = pi (2u - 1), phi = pi v, direction (sin phi sin theta, cos phi,
-sin phi cos theta): row 0 nearest the zenith, the centre column along -Z (the camera's view), the
three-quarter column along +X, the edges along +Z. It is OpenEXR's map turned 180 degrees about +Y
with a half-pixel offset, so one cannot be read as the other.
"""

from __future__ import annotations

from functools import lru_cache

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


def skylibs_latlong_directions(height: int) -> np.ndarray:
    """Unit directions of skylibs ``latlong`` pixel centres, float64 ``[H, 2H, 3]``."""
    if height < 1:
        raise ValueError(f"a latlong map needs at least 1 row, got {height}")
    width = 2 * height
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    theta, phi = np.pi * (2.0 * u - 1.0), np.pi * v
    ph, th = np.meshgrid(phi, theta, indexing="ij")
    return np.stack([np.sin(ph) * np.sin(th), np.cos(ph), -np.sin(ph) * np.cos(th)], axis=-1)


LATLONG_CONVENTIONS = {"openexr": latlong_directions, "skylibs": skylibs_latlong_directions}


def _lookup(n: int, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(face, row, col) of directions ``[D, 3]`` on a cubemap of N x N faces, continuous texel coordinates."""
    axes = np.stack([np.stack(face_axes(f)) for f in range(6)])  # [6, 3 (fwd, right, down), 3]
    major = np.abs(dirs).argmax(axis=1)
    face = 2 * major + (dirs[np.arange(len(dirs)), major] < 0)  # +X=0, -X=1, +Y=2, ...
    fwd, right, down = axes[face, 0], axes[face, 1], axes[face, 2]
    depth = np.sum(dirs * fwd, axis=1)
    a = np.sum(dirs * right, axis=1) / depth  # [-1, 1] across the face
    b = np.sum(dirs * down, axis=1) / depth
    col = np.clip((a + 1.0) / 2.0 * n - 0.5, 0.0, n - 1.0)
    row = np.clip((b + 1.0) / 2.0 * n - 0.5, 0.0, n - 1.0)
    return face, row, col


def sample_cube(cube: np.ndarray, dirs: np.ndarray, linear: bool = True) -> np.ndarray:
    """Values of a cubemap ``[6, N, N, ...]`` at directions ``[..., 3]``.

    Bilinear between texel centres within the face the direction falls in (clamped at the
    face's edge texels), or the nearest texel with ``linear=False`` (for depth, where blending a
    near wall with the far value would invent distances).
    """
    cube = np.asarray(cube)
    face, row, col = _lookup(cube.shape[1], np.asarray(dirs, np.float64).reshape(-1, 3))
    return _gather(cube, face, row, col, linear).reshape(*np.shape(dirs)[:-1], *cube.shape[3:])


def _gather(cube: np.ndarray, face: np.ndarray, row: np.ndarray, col: np.ndarray, linear: bool) -> np.ndarray:
    n = cube.shape[1]
    if not linear:
        return cube[face, np.rint(row).astype(np.int64), np.rint(col).astype(np.int64)]
    r0, c0 = np.floor(row).astype(np.int64), np.floor(col).astype(np.int64)
    r1, c1 = np.minimum(r0 + 1, n - 1), np.minimum(c0 + 1, n - 1)
    extra = (slice(None),) + (None,) * (cube.ndim - 3)
    fr, fc = (row - r0)[extra], (col - c0)[extra]
    c = cube.astype(np.float64)
    return ((1 - fr) * ((1 - fc) * c[face, r0, c0] + fc * c[face, r0, c1])
            + fr * ((1 - fc) * c[face, r1, c0] + fc * c[face, r1, c1]))


@lru_cache(maxsize=8)
def _latlong_lookup(n: int, height: int, convention: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # the same grid for every probe of a dataset
    return _lookup(n, LATLONG_CONVENTIONS[convention](height).reshape(-1, 3))


def cube_to_latlong(cube: np.ndarray, height: int, linear: bool = True, convention: str = "openexr") -> np.ndarray:
    """Latlong ``[height, 2 height, ...]`` (float32) of a cubemap ``[6, N, N, ...]``.

    ``convention``: "openexr" (OpenEXR's ``LatLongMap``) or "skylibs" (skylibs' ``latlong``).
    """
    if convention not in LATLONG_CONVENTIONS:
        raise ValueError(f"unknown latlong convention {convention!r} (choose from {', '.join(LATLONG_CONVENTIONS)})")
    cube = np.asarray(cube)
    face, row, col = _latlong_lookup(cube.shape[1], height, convention)
    out = _gather(cube, face, row, col, linear)
    return out.reshape(height, 2 * height, *cube.shape[3:]).astype(np.float32)
