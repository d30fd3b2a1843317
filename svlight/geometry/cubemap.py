"""Cubemap and latlong geometry shared by rendering and SH fitting (docs/conventions.md).

Cubemaps are arrays ``[6, N, N, C]`` with faces +X, -X, +Y, -Y, +Z, -Z of the probe
frame (x = image right, y = image up, z = backward). Each face is what a 90° pinhole
camera at the probe sees looking along the face axis; row index grows downwards.
"""

from __future__ import annotations

import numpy as np

FACE_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")

# (looks along, image right, image down) per face, in the probe frame.
_FACE_AXES = np.array(
    [
        [[1, 0, 0], [0, 0, 1], [0, -1, 0]],
        [[-1, 0, 0], [0, 0, -1], [0, -1, 0]],
        [[0, 1, 0], [1, 0, 0], [0, 0, -1]],
        [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
        [[0, 0, 1], [-1, 0, 0], [0, -1, 0]],
        [[0, 0, -1], [1, 0, 0], [0, -1, 0]],
    ],
    dtype=np.float64,
)


def face_axes(face: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, down) unit vectors of one face in the probe frame."""
    f, r, d = _FACE_AXES[face]
    return f.copy(), r.copy(), d.copy()


def texel_directions(n: int) -> np.ndarray:
    """Unit directions through texel centres, float64 ``[6, n, n, 3]``."""
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0  # texel centres in [-1, 1]
    b, a = np.meshgrid(c, c, indexing="ij")  # b: down (rows), a: right (cols)
    f, r, d = _FACE_AXES[:, 0], _FACE_AXES[:, 1], _FACE_AXES[:, 2]
    v = f[:, None, None, :] + a[None, ..., None] * r[:, None, None, :] + b[None, ..., None] * d[:, None, None, :]
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _face_solid_angle_cdf(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    # Solid angle subtended by the rectangle [0,x]x[0,y] on the plane z=1.
    return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))


def texel_solid_angles(n: int) -> np.ndarray:
    """Exact per-texel solid angles, float64 ``[6, n, n]``; they sum to 4π."""
    e = np.arange(n + 1) / n * 2.0 - 1.0
    y0, x0 = np.meshgrid(e[:-1], e[:-1], indexing="ij")
    y1, x1 = np.meshgrid(e[1:], e[1:], indexing="ij")
    w = (
        _face_solid_angle_cdf(x1, y1)
        - _face_solid_angle_cdf(x0, y1)
        - _face_solid_angle_cdf(x1, y0)
        + _face_solid_angle_cdf(x0, y0)
    )
    return np.broadcast_to(w, (6, n, n)).copy()


def mean_intensity(cube: np.ndarray) -> float:
    """Solid-angle-weighted mean over the sphere of the texels' mean of R, G and B (``[6, N, N, 3]``)."""
    w = texel_solid_angles(cube.shape[1])
    return float((np.asarray(cube).mean(axis=-1) * w).sum() / w.sum())


def latlong_directions(height: int, width: int) -> np.ndarray:
    """Unit directions through latlong pixel centres, float64 ``[H, W, 3]``, +Y up.

    The azimuth follows Mitsuba 3's ``envmap`` in its local frame. Mitsuba pins its first
    and last rows to the poles, so ``svlight.mitsuba.envmap.mitsuba_rows`` re-grids a
    pixel-centred panorama before loading it. Row 0 is nearest the zenith (+Y); with
    θ = π (v + 0.5)/H and φ = 2π (u + 0.5)/W the direction is
    (sin θ sin φ, cos θ, −sin θ cos φ): column 0 looks along −Z, W/4 along +X.
    """
    theta = (np.arange(height) + 0.5) / height * np.pi
    phi = (np.arange(width) + 0.5) / width * 2.0 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    st = np.sin(t)
    return np.stack([st * np.sin(p), np.cos(t), -st * np.cos(p)], axis=-1)


def latlong_solid_angles(height: int, width: int) -> np.ndarray:
    """Exact per-pixel solid angles of a latlong map, float64 ``[H, W]``; they sum to 4π."""
    edges = np.arange(height + 1) / height * np.pi
    band = (np.cos(edges[:-1]) - np.cos(edges[1:])) * (2.0 * np.pi / width)
    return np.repeat(band[:, None], width, axis=1)
