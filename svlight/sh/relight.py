"""Diffuse test objects relit by SH or by a full environment map (the paper's relighting metric).

Objects are orthographic normal maps seen by a camera at +z looking along −z **in the probe frame**
(x right, y up, as the scene camera sees the probe), so pixel row i runs down (−y) and every visible
normal has n_z > 0. A Lambertian object of albedo ρ shows radiance ρ/π · E(n):

- under SH lighting, E comes from ``svlight.sh.irradiance`` (Ramamoorthi & Hanrahan, every band);
- under an environment map, E(n) = Σ_texels L(ω) max(0, n·ω) Δω by brute force, the "ground
  truth environment map" render of the paper.

Neither includes self-shadowing: irradiance of the normal, as from a normal map.

Objects:

- ``sphere``: the unit sphere;
- ``bunny``: a procedurally deformed blob standing in for the Stanford bunny (no downloads): a
  star-shaped surface |p| = r(p/|p|) with r an ellipsoidal body plus Gaussian lobes (head, two ears,
  tail, haunches) and negative lobes (dents), so it has convex and concave regions and
  discontinuous silhouettes. It is ray-marched once along −z and its normals are the normalised
  gradient of |p| − r(p/|p|).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.sh.irradiance import shade_diffuse

DEFAULT_ALBEDO = 0.8
OBJECT_NAMES = ("sphere", "bunny")
_ENV_CHUNK = 1 << 22  # normals × texels per block of the brute-force irradiance

# Bunny lobes: (direction, amplitude, angular width in radians); negative amplitude = dent.
_BUNNY_BODY = (0.75, 0.62, 0.6)  # ellipsoid semi-axes x, y, z
_BUNNY_LOBES = (
    ((0.55, 0.45, 0.35), 0.30, 0.45),  # head
    ((0.20, 1.0, 0.40), 0.75, 0.12),  # ear
    ((0.65, 0.95, -0.15), 0.70, 0.12),  # ear
    ((-1.0, 0.1, 0.0), 0.12, 0.30),  # tail
    ((-0.4, -0.5, 0.75), 0.18, 0.35),  # haunch
    ((0.1, -0.2, 1.0), -0.14, 0.25),  # dent facing the camera
    ((-0.3, 0.45, 0.85), -0.10, 0.22),  # dent
)


@dataclass(frozen=True)
class NormalMap:
    """``normals [S, S, 3]`` (zero outside the object) and ``mask [S, S]`` bool."""

    normals: np.ndarray
    mask: np.ndarray

    @property
    def visible(self) -> np.ndarray:
        """Normals of the object's pixels, ``[P, 3]`` (row-major order of ``mask``)."""
        return self.normals[self.mask]


def _pixel_grid(size: int, half_extent: float) -> tuple[np.ndarray, np.ndarray]:
    c = ((np.arange(size) + 0.5) / size * 2.0 - 1.0) * half_extent
    return np.meshgrid(c, -c, indexing="xy")  # x right, y up (row 0 at the top)


def sphere_normals(size: int) -> NormalMap:
    """Orthographic normal map of the unit sphere filling the frame."""
    x, y = _pixel_grid(size, 1.0)
    r2 = x * x + y * y
    mask = r2 < 1.0
    z = np.sqrt(np.clip(1.0 - r2, 0.0, None))
    normals = np.where(mask[..., None], np.stack([x, y, z], axis=-1), 0.0)
    return NormalMap(normals, mask)


def bunny_radius(dirs: np.ndarray) -> np.ndarray:
    """r(ω) of the bunny stand-in at unit directions ``[..., 3]``."""
    a = np.asarray(_BUNNY_BODY)
    r = 1.0 / np.sqrt(np.sum((dirs / a) ** 2, axis=-1))
    for centre, amp, width in _BUNNY_LOBES:
        c = np.asarray(centre) / np.linalg.norm(centre)
        r = r + amp * np.exp((dirs @ c - 1.0) / (width * width))
    return r


def _implicit(p: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(p, axis=-1)
    return norm - bunny_radius(p / np.maximum(norm, 1e-12)[..., None])


def bunny_normals(size: int, steps: int = 192) -> NormalMap:
    """Orthographic normal map of the bunny stand-in (ray-marched along −z, then bisected)."""
    extent = 1.05 * float(np.max(bunny_radius(_fibonacci_dirs(4096))))
    x, y = _pixel_grid(size, extent)
    zs = np.linspace(extent, -extent, steps)
    pts = np.stack(np.broadcast_arrays(x[..., None], y[..., None], zs), axis=-1)  # [S, S, steps, 3]
    inside = _implicit(pts) < 0
    hit = inside.any(axis=-1)
    first = np.argmax(inside, axis=-1)
    hi = zs[np.maximum(first - 1, 0)]  # outside
    lo = zs[first]  # inside
    for _ in range(24):
        mid = 0.5 * (hi + lo)
        f = _implicit(np.stack([x, y, mid], axis=-1))
        hi, lo = np.where(f >= 0, mid, hi), np.where(f < 0, mid, lo)
    p = np.stack([x, y, 0.5 * (hi + lo)], axis=-1)
    eps = 1e-4 * extent
    grad = np.stack([_implicit(p + eps * e) - _implicit(p - eps * e) for e in np.eye(3)], axis=-1)
    n = grad / np.maximum(np.linalg.norm(grad, axis=-1, keepdims=True), 1e-12)
    # A grazing ray can hit where the normal points slightly away; it is still seen from +z.
    n[..., 2] = np.abs(n[..., 2])
    mask = hit & (first > 0)
    return NormalMap(np.where(mask[..., None], n, 0.0), mask)


def _fibonacci_dirs(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + 5**0.5) * i
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)


def object_normals(name: str, size: int) -> NormalMap:
    """The named test object (``OBJECT_NAMES``) at ``size``×``size`` pixels."""
    if name == "sphere":
        return sphere_normals(size)
    if name == "bunny":
        return bunny_normals(size)
    raise ValueError(f"unknown object {name!r}: choose one of {', '.join(OBJECT_NAMES)}")


def relight_sh(light_sh: np.ndarray, normals: np.ndarray, albedo: float = DEFAULT_ALBEDO) -> np.ndarray:
    """Radiance of a diffuse object under SH lighting: ``[..., 36, 3]`` × ``[P, 3]`` -> ``[..., P, 3]``."""
    return shade_diffuse(np.asarray(light_sh, np.float64), np.asarray(normals, np.float64), albedo)


def relight_envmap(radiance: np.ndarray, dirs: np.ndarray, solid_angles: np.ndarray, normals: np.ndarray,
                   albedo: float = DEFAULT_ALBEDO) -> np.ndarray:
    """Radiance of a diffuse object under an environment map given per texel: ``[P, 3]``.

    ``radiance [T, 3]``, unit ``dirs [T, 3]`` and ``solid_angles [T]`` (exact, summing to 4π).
    """
    weighted = np.asarray(radiance, np.float64) * np.asarray(solid_angles, np.float64)[:, None]
    dirs = np.asarray(dirs, np.float64)
    normals = np.asarray(normals, np.float64)
    out = np.empty((len(normals), weighted.shape[1]))
    step = max(1, _ENV_CHUNK // max(len(dirs), 1))
    for s in range(0, len(normals), step):
        cos = np.clip(normals[s:s + step] @ dirs.T, 0.0, None)
        out[s:s + step] = cos @ weighted
    return albedo / np.pi * out


def to_image(values: np.ndarray, nmap: NormalMap, background: float = 0.0) -> np.ndarray:
    """Scatter per-pixel values ``[..., P, C]`` back into images ``[..., S, S, C]``."""
    values = np.asarray(values)
    out = np.full(values.shape[:-2] + nmap.mask.shape + values.shape[-1:], background, values.dtype)
    out[..., nmap.mask, :] = values
    return out
