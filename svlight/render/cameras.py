"""Camera viewpoints per room, with the figures that decide whether a view is usable.

A candidate stands at a uniform point of the room's floor plan (kept ``min_wall_distance``
from the bounding box sides where the room is wide enough), ``height_range`` above the
room's floor, with uniform yaw, pitch in ``pitch_range`` and a horizontal field of view in
``fov_range``. A low-resolution grid of camera rays decides validity: the view is rejected
when the ray through the image centre hits a surface closer than ``min_wall_distance``, or
when one shape takes more than ``max_single_surface_fraction`` of the grid, or when fewer
than ``min_hit_fraction`` of the grid rays hit anything (a view mostly out of a window).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.render.raycast import cast_rays
from svlight.render.sensors import pixel_directions, pose_frame

UP = (0.0, 1.0, 0.0)
_CEILING_MARGIN_M = 0.05


def view_direction(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """Unit forward vector: yaw about +Y from -Z (yaw 90° looks along -X), pitch up from the horizon."""
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    return np.array([-np.cos(pitch) * np.sin(yaw), np.sin(pitch), -np.cos(pitch) * np.cos(yaw)])


def view_figures(
    scene: mi.Scene, pose: dict[str, Any], width: int, height: int, grid: int = 16, labels: Sequence[str] | None = None
) -> dict[str, Any]:
    """Centre-ray wall distance and the largest single-shape share of a ``grid``-wide ray grid."""
    rows = max(1, int(round(grid * height / width)))
    v, u = np.meshgrid((np.arange(rows) + 0.5) / rows * height, (np.arange(grid) + 0.5) / grid * width, indexing="ij")
    u = np.append(u.ravel(), width / 2.0)
    v = np.append(v.ravel(), height / 2.0)
    dirs = pixel_directions(pose_frame(pose), pose["fov_deg"], width, height, u, v)
    hits = cast_rays(scene, np.asarray(pose["origin"], np.float64)[None], dirs)
    grid_idx = hits.shape_index[:-1]
    total = len(grid_idx)
    shapes, counts = np.unique(grid_idx[grid_idx >= 0], return_counts=True)
    top = int(np.argmax(counts)) if len(counts) else -1
    dominant = int(shapes[top]) if top >= 0 else -1
    return {
        "wall_distance_m": float(hits.t[-1]),  # inf when the centre ray escapes (window)
        "max_surface_fraction": float(counts[top] / total) if top >= 0 else 0.0,
        "hit_fraction": float(np.mean(grid_idx >= 0)),
        "dominant_shape": dominant,
        "dominant_label": labels[dominant] if labels is not None and 0 <= dominant < len(labels) else None,
    }


def rejection_reason(
    figures: dict[str, Any], min_wall_distance: float, max_single_surface_fraction: float, min_hit_fraction: float = 0.5
) -> str | None:
    """Why a view is unusable, or None."""
    if figures["hit_fraction"] < min_hit_fraction:
        share = f"{figures['hit_fraction']:.0%}"
        return f"the view is mostly outside ({share} of rays hit geometry < {min_hit_fraction:.0%})"
    if figures["wall_distance_m"] < min_wall_distance:
        return f"too close to a wall ({round(figures['wall_distance_m'], 2):g} m < {min_wall_distance:g} m)"
    if figures["max_surface_fraction"] > max_single_surface_fraction:
        return (
            f"one surface fills {figures['max_surface_fraction']:.0%} of the view "
            f"(> {max_single_surface_fraction:.0%})"
        )
    return None


def _axis_range(lo: float, hi: float, margin: float) -> tuple[float, float]:
    # A room narrower than two margins still gets candidates (on its centre line); the
    # validity checks then record why they fail.
    return (lo + margin, hi - margin) if hi - lo > 2 * margin else ((lo + hi) / 2, (lo + hi) / 2)


def sample_viewpoints(
    scene: mi.Scene,
    room_bbox: tuple[Sequence[float], Sequence[float]],
    rng: np.random.Generator,
    count: int,
    *,
    width: int = 640,
    height: int = 480,
    height_range: tuple[float, float] = (1.2, 1.8),
    pitch_range: tuple[float, float] = (-15.0, 10.0),
    fov_range: tuple[float, float] = (50.0, 70.0),
    min_wall_distance: float = 0.5,
    max_single_surface_fraction: float = 0.7,
    min_hit_fraction: float = 0.5,
    probe_res: int = 16,
    labels: Sequence[str] | None = None,
) -> list[tuple[dict[str, Any] | None, dict[str, Any]]]:
    """``count`` candidate views of a room: ``(pose or None if rejected, validity)`` each.

    A pose is ``{"origin", "target", "up", "fov_deg"}`` (horizontal fov, target 1 m ahead).
    ``validity`` holds ``valid``, ``reason``, the ``view_figures`` and the ``candidate`` pose.
    """
    lo, hi = np.asarray(room_bbox[0], np.float64), np.asarray(room_bbox[1], np.float64)
    xr, zr = _axis_range(lo[0], hi[0], min_wall_distance), _axis_range(lo[2], hi[2], min_wall_distance)
    out: list[tuple[dict[str, Any] | None, dict[str, Any]]] = []
    for _ in range(count):
        y = min(lo[1] + rng.uniform(*height_range), hi[1] - _CEILING_MARGIN_M)
        origin = np.array([rng.uniform(*xr), y, rng.uniform(*zr)])
        forward = view_direction(rng.uniform(0.0, 360.0), rng.uniform(*pitch_range))
        pose = {
            "origin": origin.tolist(),
            "target": (origin + forward).tolist(),
            "up": list(UP),
            "fov_deg": float(rng.uniform(*fov_range)),
        }
        figures = view_figures(scene, pose, width, height, probe_res, labels)
        reason = rejection_reason(figures, min_wall_distance, max_single_surface_fraction, min_hit_fraction)
        validity = {"valid": reason is None, "reason": reason, **figures, "candidate": pose}
        out.append((pose if reason is None else None, validity))
    return out
