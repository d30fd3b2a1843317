"""Camera model and Mitsuba sensor dicts: the scene camera and cubemap probes (docs/conventions.md).

Camera frame = probe frame: a 3x3 matrix whose columns are the camera's x (image right),
y (image up) and z (backward; the camera looks along -z) axes in world coordinates.

Mitsuba's perspective camera looks along +Z of its ``to_world`` with +X_local = image
*left* and +Y_local = image up (measured; it is what ``look_at`` builds). A view with image
right ``r``, image down ``d`` and forward ``f`` therefore gets ``to_world`` columns
(-r, -d, f).

Field of view is horizontal (``fov_axis = "x"``): ``fov_deg`` spans the image width.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.geometry.cubemap import face_axes

NEAR_CLIP_M = 1e-3
FAR_CLIP_M = 1e5
SEED_MASK = 0xFFFFFFFF  # Mitsuba seeds are uint32


def mitsuba_seed(seed: int) -> int:
    """Fold any integer seed (e.g. a 64-bit unit-key hash) into Mitsuba's uint32 range."""
    return int(seed) & SEED_MASK


def expand_seeds(seed: int | Sequence[int], count: int) -> list[int]:
    """One seed per render: ``seed + i`` from an int, or the given sequence (checked for length)."""
    seeds = [int(seed) + i for i in range(count)] if isinstance(seed, (int, np.integer)) else [int(s) for s in seed]
    if len(seeds) != count:
        raise ValueError(f"{len(seeds)} seeds for {count} renders")
    return seeds


def camera_frame(origin: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 1.0, 0.0)) -> np.ndarray:
    """Camera frame, float64 3x3, columns = x right, y up, z backward (camera looks along -z)."""
    o, t, u = (np.asarray(a, np.float64) for a in (origin, target, up))
    z = o - t
    if not np.linalg.norm(z) > 0:
        raise ValueError("camera target coincides with its origin")
    z /= np.linalg.norm(z)
    x = np.cross(u, z)
    if not np.linalg.norm(x) > 1e-9:
        raise ValueError("camera up vector is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def pose_frame(pose: dict[str, Any]) -> np.ndarray:
    """Camera frame of a pose dict ``{"origin", "target", "up", "fov_deg"}``."""
    return camera_frame(pose["origin"], pose["target"], pose.get("up", (0.0, 1.0, 0.0)))


def view_to_world(
    position: np.ndarray, right: np.ndarray, down: np.ndarray, forward: np.ndarray
) -> mi.ScalarTransform4f:
    """``to_world`` of a Mitsuba perspective camera whose image has these world axes."""
    m = np.eye(4)
    m[:3, 0] = -np.asarray(right, np.float64)
    m[:3, 1] = -np.asarray(down, np.float64)
    m[:3, 2] = np.asarray(forward, np.float64)
    m[:3, 3] = np.asarray(position, np.float64)
    return mi.ScalarTransform4f(m)


def film_dict(width: int, height: int) -> dict[str, Any]:
    """HDR RGB film with a box filter: no leakage across pixels or batch faces: the default gaussian leaks across faces."""
    return {
        "type": "hdrfilm",
        "width": int(width),
        "height": int(height),
        "rfilter": {"type": "box"},
        "pixel_format": "rgb",
        "component_format": "float32",
    }


def sampler_dict(spp: int, seed: int) -> dict[str, Any]:
    return {"type": "independent", "sample_count": int(spp), "seed": mitsuba_seed(seed)}


def perspective_sensor(
    origin: np.ndarray,
    target: np.ndarray,
    up: np.ndarray,
    fov_deg: float,
    width: int,
    height: int,
    spp: int,
    seed: int = 0,
) -> dict[str, Any]:
    """The scene camera: pinhole, horizontal field of view ``fov_deg``, image right = frame x."""
    frame = camera_frame(origin, target, up)
    return {
        "type": "perspective",
        "fov": float(fov_deg),
        "fov_axis": "x",
        "near_clip": NEAR_CLIP_M,
        "far_clip": FAR_CLIP_M,
        "to_world": view_to_world(origin, frame[:, 0], -frame[:, 1], -frame[:, 2]),
        "film": film_dict(width, height),
        "sampler": sampler_dict(spp, seed),
    }


def pose_sensor(pose: dict[str, Any], width: int, height: int, spp: int, seed: int = 0) -> dict[str, Any]:
    """``perspective_sensor`` from a pose dict."""
    return perspective_sensor(
        pose["origin"], pose["target"], pose.get("up", (0.0, 1.0, 0.0)), pose["fov_deg"], width, height, spp, seed
    )


def pixel_directions(
    frame: np.ndarray, fov_deg: float, width: int, height: int, u: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """Unit world directions of camera rays through image points (u, v), float64 ``[..., 3]``.

    (u, v) are continuous pixel coordinates from the top-left corner (u right, v down):
    the centre of integer pixel (i, j) is (i + 0.5, j + 0.5). Matches ``perspective_sensor``.
    """
    tan_half = np.tan(np.radians(fov_deg) / 2.0)
    u, v = np.asarray(u, np.float64), np.asarray(v, np.float64)
    x = (2.0 * u / width - 1.0) * tan_half
    y = (1.0 - 2.0 * v / height) * tan_half * (height / width)
    d_cam = np.stack([x, y, -np.ones_like(x)], axis=-1)
    d = d_cam @ np.asarray(frame, np.float64).T
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def cubemap_sensor(position: np.ndarray, frame: np.ndarray, n: int, spp: int, seed: int = 0) -> dict[str, Any]:
    """A ``batch`` sensor of the 6 cube faces of a probe (90° pinholes, the face table of docs/conventions.md).

    Its film is ``n`` high and ``6n`` wide, faces side by side in the order +X, -X, +Y, -Y,
    +Z, -Z of the probe frame ``frame`` (columns = probe axes in world); see ``film_to_cubemap``.
    """
    frame = np.asarray(frame, np.float64)
    faces = {}
    for i in range(6):
        forward, right, down = (frame @ a for a in face_axes(i))
        faces[f"face_{i}"] = {
            "type": "perspective",
            "fov": 90.0,
            "fov_axis": "x",
            "near_clip": NEAR_CLIP_M,
            "far_clip": FAR_CLIP_M,
            "to_world": view_to_world(position, right, down, forward),
            "film": film_dict(n, n),  # ignored by batch, which uses its own film
        }
    return {"type": "batch", "film": film_dict(6 * n, n), "sampler": sampler_dict(spp, seed), **faces}


def film_to_cubemap(img: np.ndarray) -> np.ndarray:
    """Film ``[n, 6n, C]`` of ``cubemap_sensor`` -> cubemap ``[6, n, n, C]``."""
    img = np.asarray(img)
    n = img.shape[0]
    if img.shape[1] != 6 * n:
        raise ValueError(f"cubemap film must be n x 6n, got {img.shape[:2]}")
    return np.ascontiguousarray(img.reshape(n, 6, n, *img.shape[2:]).swapaxes(0, 1))
