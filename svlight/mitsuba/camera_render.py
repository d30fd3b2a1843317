"""The scene camera's HDR image with its albedo, depth and normal AOVs (the paper's 640×480 camera; AOV depth is the ray distance, 0 on a miss).

RGB and AOVs are two passes over the same scene and sensor: the chosen integrator at
``spp``, then Mitsuba's ``aov`` integrator on its own at ``aov_spp``. Wrapping the
integrator in ``aov`` gives the same result but doubles the cost of every RGB sample
(measured: 2.6 vs 1.3 µs CPU per sample), while the AOVs converge in a few dozen samples.
The albedo and normal AOVs also guide the denoiser (``svlight.mitsuba.denoise``), which the
render_camera stage runs on the RGB image.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.mitsuba.integrators import CAMERA_AOVS, DEFAULT_INTEGRATOR, integrator_dict, resolve_integrator
from svlight.mitsuba.errors import check_finite
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.scene_builder import NO_CHANGE, build_scene
from svlight.mitsuba.sensors import expand_seeds, mitsuba_seed, pixel_directions, pose_frame, pose_sensor
from svlight.scenes.record import SceneRecord

DEFAULT_AOV_SPP = 64
# RGB of the integrator's film, then the aov integrator's channels in CAMERA_AOVS order.
_CHANNELS = {"rgb": slice(0, 3), "albedo": slice(3, 6), "depth": slice(6, 7), "normal": slice(7, 10)}
_N_CHANNELS = 10


def split_camera_film(img: np.ndarray, pose: dict[str, Any]) -> dict[str, np.ndarray]:
    """Split ``[H, W, 10]`` (rgb, albedo, depth, normal) into outputs with a unit, camera-facing normal."""
    img = np.asarray(img, np.float32)
    if img.shape[-1] != _N_CHANNELS:
        raise ValueError(f"expected {_N_CHANNELS} film channels (rgb, albedo, depth, normal), got {img.shape[-1]}")
    out = {name: img[..., sl].copy() for name, sl in _CHANNELS.items()}
    out["depth"] = out["depth"][..., 0]
    h, w = out["depth"].shape
    v, u = np.meshgrid(np.arange(h) + 0.5, np.arange(w) + 0.5, indexing="ij")
    view = pixel_directions(pose_frame(pose), pose["fov_deg"], w, h, u, v)
    normal = out["normal"].astype(np.float64)
    normal = np.where((np.sum(normal * view, axis=-1) > 0.0)[..., None], -normal, normal)  # two-sided: face the camera
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    out["normal"] = np.where(length > 0.0, normal / np.maximum(length, 1e-12), 0.0).astype(np.float32)
    for name, array in out.items():
        check_finite(f"camera {name}", array)
    return out


def render_cameras(
    record: SceneRecord,
    poses: Sequence[dict[str, Any]],
    *,
    width: int = 640,
    height: int = 480,
    spp: int = 512,
    seed: int | Sequence[int] = 0,
    integrator: str = DEFAULT_INTEGRATOR,
    max_depth: int = -1,
    lighting: Lighting = NO_CHANGE,
    aov_spp: int = DEFAULT_AOV_SPP,
) -> list[dict[str, np.ndarray]]:
    """Render several poses of one scene (loaded once); see ``render_camera``."""
    seeds = expand_seeds(seed, len(poses))
    scene = build_scene(record, lighting,
                        integrator_dict(resolve_integrator(integrator, record, lighting), max_depth),
                        [pose_sensor(p, width, height, spp, s) for p, s in zip(poses, seeds)])
    aov = mi.load_dict({"type": "aov", "aovs": CAMERA_AOVS})
    results = []
    for i, (pose, s) in enumerate(zip(poses, seeds)):
        rgb = np.asarray(mi.render(scene, sensor=i, seed=mitsuba_seed(s), spp=int(spp)), np.float32)[..., :3]
        aovs = mi.render(scene, sensor=i, integrator=aov, seed=mitsuba_seed(s), spp=int(aov_spp))
        aovs = np.asarray(aovs, np.float32)
        results.append(split_camera_film(np.concatenate([rgb, aovs], axis=-1), pose))
    return results


def render_camera(
    record: SceneRecord,
    pose: dict[str, Any],
    *,
    width: int = 640,
    height: int = 480,
    spp: int = 512,
    seed: int = 0,
    integrator: str = DEFAULT_INTEGRATOR,
    max_depth: int = -1,
    lighting: Lighting = NO_CHANGE,
    aov_spp: int = DEFAULT_AOV_SPP,
) -> dict[str, np.ndarray]:
    """HDR render of one pose ``{"origin", "target", "up", "fov_deg" (horizontal)}`` lit by ``lighting``.

    Returns float32 ``rgb [H,W,3]``, ``albedo [H,W,3]``, ``depth [H,W]`` (ray distance in m,
    0 on a miss; a pixel average, so edges against windows blend), ``normal [H,W,3]``
    (world shading normal facing the camera, unit length, 0 where nothing was hit); the AOVs
    are averages of ``aov_spp`` samples per pixel (box filter).
    Raises ``RenderError("NaN/Inf in camera <output>")``.
    """
    return render_cameras(
        record,
        [pose],
        width=width,
        height=height,
        spp=spp,
        seed=seed,
        integrator=integrator,
        max_depth=max_depth,
        lighting=lighting,
        aov_spp=aov_spp,
    )[0]
