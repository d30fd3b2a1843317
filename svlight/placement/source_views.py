"""Which of a source's own cameras are kept (docs/pipeline.md, "Source cameras").

A source camera is kept when it is placed like a sampled one — over walkable floor (by the
scene's scaled floor rules) and inside the house (at least ``min_inside`` of the rays in all
directions hit geometry) — and its view mostly shows the house (at least ``min_hit_fraction`` of a
grid of its rays hit geometry). A camera that looks into an open-front box from outside it, or
from under the floor, is rejected with the reason; its composition (wall distance, one dominant
surface) is the author's and is not judged.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.placement.viewpoints import placement_reason, view_figures
from svlight.placement.floor import FloorRules, floor_under, inside_fraction, walkable_floors


def source_view_check(scene: mi.Scene, pose: dict[str, Any], rules: FloorRules, *, width: int = 64,
                      height: int = 48, min_hit_fraction: float = 0.5,
                      labels: Sequence[str] | None = None, objects: np.ndarray | None = None,
                      see_through: np.ndarray | None = None) -> tuple[str | None, dict[str, Any]]:
    """``(reason or None, figures)`` for a source's own camera ``pose``."""
    origin = np.asarray(pose["origin"], np.float64)
    y_start = float(np.asarray(scene.bbox().min)[1]) - 1.0
    floors, ceilings = walkable_floors(scene, origin[[0, 2]][None], y_start, min_headroom=rules.min_headroom,
                                       min_inside=rules.min_inside)
    floor = floor_under(floors[0], ceilings[0], -np.inf, float(origin[1]))
    inside = float(inside_fraction(scene, origin[None])[0])
    figures: dict[str, Any] = {"floor_y": floor[0] if floor else None, "inside_fraction": inside,
                               **view_figures(scene, pose, width, height, labels=labels, objects=objects,
                                              see_through=see_through)}
    reason = placement_reason(floor, inside, rules.min_inside)
    if reason is None and figures["hit_fraction"] < min_hit_fraction:
        reason = (f"the view is mostly outside ({figures['hit_fraction']:.0%} of rays hit geometry "
                  f"< {min_hit_fraction:.0%})")
    return (f"source camera: {reason}" if reason else None), figures
