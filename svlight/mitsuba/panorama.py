"""Outdoor HDR panoramas for the window pool: Mitsuba ``sunsky`` skies and user EXR/HDR files.

Panoramas are latlong ``[H, W, 3]`` float32 in the ``latlong_directions`` convention
(+Y up, row 0 at the zenith, column 0 looking along -Z, W/4 along +X).

Sky and sun are built separately because the sun (0.536° across) is smaller than a pool
pixel (0.7° at 512 wide) and would be missed or aliased by evaluating pixel centres:
  * the sky (``sun_scale = 0``) is evaluated at every pixel centre;
  * the sun's irradiance at normal incidence E_sun is integrated on a fine grid over its
    disc and splatted bilinearly into the (up to) 4 pixels around its direction so that
    Σ L Ω over them equals E_sun exactly;
  * below the horizon, where ``sunsky`` is black, the ground is a Lambertian plane of the
    drawn albedo lit by that sky and sun: L_ground = albedo · (E_sky + E_sun sin h) / π.
Sun versus sky balance: both keep Mitsuba's physical ratio at ``sun_scale = sky_scale = 1``
(the sun's radiance is ~10^5 x the sky's, but on a horizontal plane its irradiance is only a
few times the sky's: e.g. 2.3x at 30° elevation, turbidity 3); the scales in ``params`` let a
caller tilt it, and every panorama records its irradiances.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from svlight.mitsuba.variant import is_jit_variant
from svlight.geometry.cubemap import latlong_directions, latlong_solid_angles
from svlight.mitsuba.errors import HDRFileError
from svlight.imaging.tonemap import median_exposure, tonemap

SUN_APERTURE_DEG = 0.5358  # Mitsuba's default solar disc diameter
_SUN_GRID = 96  # samples per side of the integration patch around the sun
_HDR_TYPES = ("Float16", "Float32", "Float64")


def sun_direction(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """World direction (+Y up) toward the sun; azimuth as the latlong φ: 0° = -Z, 90° = +X."""
    h, a = np.radians(elevation_deg), np.radians(azimuth_deg)
    return np.array([np.cos(h) * np.sin(a), np.sin(h), -np.cos(h) * np.cos(a)])


def _eval_emitter(emitter: mi.Emitter, directions: np.ndarray) -> np.ndarray:
    """Radiance an environment emitter sends toward the origin from each direction, ``[N, 3]``."""
    d = np.asarray(directions, np.float64).reshape(-1, 3)
    if not is_jit_variant():  # scalar_rgb: one direction per call (its types hold one value)
        si = mi.SurfaceInteraction3f()
        out = np.empty((len(d), 3), np.float64)
        for i, (x, y, z) in enumerate(-d):
            si.wi = mi.Vector3f(float(x), float(y), float(z))
            out[i] = np.asarray(emitter.eval(si), np.float64)
        return out
    si = dr.zeros(mi.SurfaceInteraction3f, len(d))
    si.wi = mi.Vector3f(*(mi.Float(-c) for c in d.T))  # eval looks along -wi
    return np.asarray(emitter.eval(si), np.float64).reshape(3, -1).T


def _sunsky(direction: np.ndarray, turbidity: float, albedo: float, sun_scale: float, sky_scale: float) -> mi.Emitter:
    return mi.load_dict(
        {
            "type": "sunsky",
            "sun_direction": [float(c) for c in direction],  # world space (measured)
            "to_world": mi.ScalarTransform4f().rotate([1.0, 0.0, 0.0], -90.0),  # sunsky is Z-up
            "turbidity": float(turbidity),
            "albedo": float(albedo),
            "sun_scale": float(sun_scale),
            "sky_scale": float(sky_scale),
        }
    )


def sun_irradiance(emitter: mi.Emitter, direction: np.ndarray) -> np.ndarray:
    """∫ L dω over a patch twice the solar disc around ``direction`` (normal-incidence irradiance)."""
    d = np.asarray(direction, np.float64)
    t1 = np.cross(d, [0.0, 0.0, 1.0] if abs(d[1]) > 0.9 else [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(d, t1)
    half = np.tan(np.radians(SUN_APERTURE_DEG))  # patch half-width = one full disc diameter
    c = (np.arange(_SUN_GRID) + 0.5) / _SUN_GRID * 2.0 - 1.0
    a, b = np.meshgrid(c * half, c * half, indexing="ij")
    v = d + a[..., None] * t1 + b[..., None] * t2
    r2 = 1.0 + a**2 + b**2
    d_omega = (2.0 * half / _SUN_GRID) ** 2 / r2**1.5  # solid angle of a tangent-plane cell
    radiance = _eval_emitter(emitter, (v / np.sqrt(r2)[..., None]).reshape(-1, 3))
    return (radiance * d_omega.reshape(-1, 1)).sum(axis=0)


def splat_direction(latlong: np.ndarray, direction: np.ndarray, energy: np.ndarray) -> None:
    """Add ``energy`` (∫ L dω, per channel) at ``direction`` bilinearly, preserving Σ L Ω."""
    h, w = latlong.shape[:2]
    omega = latlong_solid_angles(h, w)[:, 0]
    x, y, z = direction / np.linalg.norm(direction)
    px = (np.arctan2(x, -z) % (2 * np.pi)) / (2 * np.pi) * w - 0.5
    py = np.arccos(np.clip(y, -1.0, 1.0)) / np.pi * h - 0.5
    x0, y0 = int(np.floor(px)), int(np.floor(py))
    fx, fy = px - x0, py - y0
    for dy, wy in ((0, 1.0 - fy), (1, fy)):
        row = min(max(y0 + dy, 0), h - 1)
        for dx, wx in ((0, 1.0 - fx), (1, fx)):
            latlong[row, (x0 + dx) % w] += energy * (wx * wy / omega[row])


def sunsky_panorama(
    rng: np.random.Generator,
    height: int = 256,
    width: int = 512,
    sun_elevation_deg: tuple[float, float] = (5.0, 70.0),
    turbidity: tuple[float, float] = (2.0, 6.0),
    ground_albedo: tuple[float, float] = (0.1, 0.4),
    sun_scale: float = 1.0,
    sky_scale: float = 1.0,
) -> tuple[np.ndarray, dict[str, Any]]:
    """A random clear-sky panorama ``[H, W, 3]`` float32 and the parameters that made it.

    Elevation, turbidity (Mitsuba allows 1-10) and ground albedo are uniform in their
    ranges; the sun azimuth is uniform in [0°, 360°).
    """
    elevation = float(rng.uniform(*sun_elevation_deg))
    azimuth = float(rng.uniform(0.0, 360.0))
    turb = float(rng.uniform(*turbidity))
    albedo = float(rng.uniform(*ground_albedo))
    if not 1.0 <= turb <= 10.0:
        raise ValueError(f"turbidity {turb} outside Mitsuba's sunsky range [1, 10]")
    sun_dir = sun_direction(elevation, azimuth)
    dirs = latlong_directions(height, width)
    omega = latlong_solid_angles(height, width)

    sky = _eval_emitter(_sunsky(sun_dir, turb, albedo, 0.0, sky_scale), dirs.reshape(-1, 3)).reshape(height, width, 3)
    up = dirs[..., 1]
    sky = np.where((up > 0.0)[..., None], sky, 0.0)
    e_sky = (sky * (up * omega * (up > 0.0))[..., None]).sum(axis=(0, 1))
    e_sun = sun_irradiance(_sunsky(sun_dir, turb, albedo, sun_scale, 0.0), sun_dir) if elevation > 0.0 else np.zeros(3)
    e_ground = e_sky + e_sun * max(np.sin(np.radians(elevation)), 0.0)
    ground = albedo * e_ground / np.pi
    pano = np.where((up > 0.0)[..., None], sky, ground)
    splat_direction(pano, sun_dir, e_sun)
    params = {
        "generator": "mitsuba-sunsky",
        "sun_elevation_deg": elevation,
        "sun_azimuth_deg": azimuth,
        "sun_direction": sun_dir.tolist(),
        "turbidity": turb,
        "ground_albedo": albedo,
        "sun_scale": float(sun_scale),
        "sky_scale": float(sky_scale),
        "sun_irradiance_rgb": e_sun.tolist(),
        "sky_irradiance_rgb": e_sky.tolist(),
        "ground_radiance_rgb": ground.tolist(),
    }
    return pano.astype(np.float32), params


def _box_resample_matrix(n_in: int, n_out: int) -> np.ndarray:
    """``[n_out, n_in]`` weights averaging the input cells each output cell overlaps."""
    edges_in = np.arange(n_in + 1) / n_in
    edges_out = np.arange(n_out + 1) / n_out
    lo = np.maximum(edges_out[:-1, None], edges_in[None, :-1])
    hi = np.minimum(edges_out[1:, None], edges_in[None, 1:])
    return np.maximum(hi - lo, 0.0) * n_out


def resample_latlong(latlong: np.ndarray, height: int, width: int) -> np.ndarray:
    """Area-averaging resample of a latlong to ``[height, width, C]`` (preserves the mean)."""
    a = np.asarray(latlong, np.float64)
    if a.shape[:2] == (height, width):
        return a.astype(np.float32)
    rows = _box_resample_matrix(a.shape[0], height)
    cols = _box_resample_matrix(a.shape[1], width)
    # Two separable matmuls: a single three-operand einsum would loop over every index at once.
    tmp = np.tensordot(rows, a, axes=(1, 0))  # [height, W, C]
    return np.tensordot(tmp, cols, axes=(1, 1)).transpose(0, 2, 1).astype(np.float32)


def read_hdr(path: str | Path, height: int | None = None, width: int | None = None) -> np.ndarray:
    """Read an EXR or Radiance .hdr latlong as float32 ``[H, W, 3]``, resampled when a size is given.

    Raises ``HDRFileError`` (a ValueError) naming the file when it is unreadable, not
    floating point (PNG, JPEG...) or holds non-finite or negative values.
    """
    path = Path(path)
    try:
        bitmap = mi.Bitmap(str(path))
    except Exception as exc:  # Mitsuba raises RuntimeError for unknown formats and I/O errors
        raise HDRFileError(f"{path}: not a readable EXR/HDR image ({exc})") from exc
    if bitmap.component_format().name not in _HDR_TYPES:
        raise HDRFileError(f"{path}: not an HDR image ({bitmap.component_format().name} pixels)")
    rgb = bitmap.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, srgb_gamma=False)
    data = np.array(rgb, np.float32)
    if not np.all(np.isfinite(data)) or data.min() < 0.0:
        raise HDRFileError(f"{path}: HDR image holds negative or non-finite values")
    if height is not None and width is not None:
        data = resample_latlong(data, height, width)
    return data


def panorama_preview_png(latlong: np.ndarray, path: str | Path, gamma: float = 2.2) -> Path:
    """Write an 8-bit preview: exposure puts the median luminance at 0.18, then gamma."""
    import matplotlib.image  # imported here: only previews need it

    path = Path(path)
    matplotlib.image.imsave(path, tonemap(latlong, median_exposure(latlong), gamma))
    return path
