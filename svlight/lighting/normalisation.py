"""Per-scene light normalisation: bring any source to the procedural houses' exposure reference.

The procedural houses are the reference (docs/render_calibration.md): with every light at scale
e = 300 their camera images have a median linear luminance of about 0.18 (middle grey), i.e.
``REFERENCE_MEDIAN`` = 0.18 / 300 = 6e-4 at scale 1. A foreign scene's emitters and sky come in
whatever units its author chose, so before e ~ U[100, 500] is applied a cheap *pilot* measures the
scene with its final sky: a few low-resolution, low-spp path-traced views (the source's own
viewpoints that the cameras stage keeps first, then views sampled on the walkable floor by the same
scaled floor rules), lit by its emitters at scale 1 and by its final sky (``pilot_lighting``): its
own sky at scale 1, or the pool panorama drawn for it at ``lights.window_scale / REFERENCE_E`` (the
panorama's weight against emitters at the reference e; ``svlight.lighting.value.window_sky_scale``).
The median over views of each view's median luminance, M, gives the factor ``REFERENCE_MEDIAN / M``
applied to emitters and sky alike (the panorama's ``window_scale`` included), so that at
e = REFERENCE_E the median image is middle grey whatever lights it.

The sky: an opening is where rays from the pilot views leave the scene. An own sky is replaced by
a pool panorama (random rotation, as behind procedural windows) when the scene has windows or
openings the panorama could shine through (``lights.source_sky = "replace"``), and kept otherwise
or always (``"keep"``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.placement.viewpoints import house_rooms, sample_viewpoints
from svlight.placement.floor import FloorRules, sphere_directions
from svlight.mitsuba.raycast import cast_rays
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import mitsuba_seed, pose_sensor
from svlight.imaging.tonemap import MIDDLE_GREY, luminance
from svlight.lighting.value import Environment, Lighting
from svlight.scenes.record import SceneRecord

REFERENCE_E = 300.0
REFERENCE_MEDIAN = MIDDLE_GREY / REFERENCE_E
OPENING_DIRECTIONS = 256
SKY_POLICIES = ("replace", "keep")


@dataclass
class Pilot:
    """What the pilot found: per-view medians at scale 1 and the share of rays leaving the scene."""

    poses: list[dict[str, Any]]
    per_view_median: list[float] = field(default_factory=list)
    openings_fraction: float = 0.0

    @property
    def median_luminance(self) -> float:
        return float(np.median(self.per_view_median)) if self.per_view_median else 0.0


def pilot_poses(scene: mi.Scene, record: SceneRecord, rng: np.random.Generator, count: int,
                tries_per_view: int = 10, rules: FloorRules | None = None,
                height_range: tuple[float, float] = (1.2, 1.8), **view_rules: Any) -> list[dict[str, Any]]:
    """Up to ``count`` views: the source's own viewpoints that would be kept first, then valid sampled
    views, rooms in turn (``rules``: the scene's floor rules, the defaults when None; ``view_rules``: the
    cameras' ``pitch_range``, ``fov_range``, ``min_hit_fraction``, ... so the pilot sees what cameras will)."""
    from svlight.placement.source_views import source_view_check

    rules = rules or FloorRules()
    own = [{"origin": list(v.origin), "target": list(v.target), "up": list(v.up), "fov_deg": float(v.fov_deg)}
           for v in record.viewpoints]
    min_hit = float(view_rules.get("min_hit_fraction", 0.5))
    poses = [p for p in own if source_view_check(scene, p, rules, min_hit_fraction=min_hit)[0] is None][:count]
    rooms = house_rooms(scene, record, min_headroom=rules.min_headroom, min_inside=rules.min_inside,
                        min_wall_distance=rules.min_wall_distance, min_room_area=rules.min_room_area,
                        cell_size=rules.cell_size)
    height_range = (height_range[0] * rules.height_scale, height_range[1] * rules.height_scale)
    # Rooms in turn, one valid view each per round (as the cameras stage draws per_room views per room):
    # a room where views often fail is not under-represented, nor one where they succeed over-represented.
    tries = np.zeros(len(rooms), int)
    budget = 2 * count * tries_per_view  # candidates in all: a house whose views all fail stays cheap
    while rooms and len(poses) < count and (tries < tries_per_view * count).any() and tries.sum() < budget:
        for k, (_, region) in enumerate(rooms):
            for _ in range(tries_per_view):
                if len(poses) >= count or tries[k] >= tries_per_view * count:
                    break
                tries[k] += 1
                (pose, _), = sample_viewpoints(scene, region, rng, 1, width=64, height=48, height_range=height_range,
                                               min_wall_distance=rules.min_wall_distance,
                                               min_headroom=rules.min_headroom, min_inside=rules.min_inside,
                                               **view_rules)
                if pose is not None:
                    poses.append(pose)
                    break
    return poses


def openings_fraction(scene: mi.Scene, points: np.ndarray, directions: int = OPENING_DIRECTIONS) -> float:
    """Mean share of rays in all directions from ``points`` that leave the scene (0 with no points)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return 0.0
    d = sphere_directions(directions)
    hits = cast_rays(scene, np.repeat(p, len(d), axis=0), np.tile(d, (len(p), 1)))
    return float(1.0 - hits.hit.mean())


def survey(record: SceneRecord, rng: np.random.Generator, views: int = 4, rules: FloorRules | None = None,
           height_range: tuple[float, float] = (1.2, 1.8), **view_rules: Any) -> Pilot:
    """The pilot's views and the share of rays leaving the scene from them (geometry only, no render)."""
    geometry = build_scene(record)
    poses = pilot_poses(geometry, record, rng, views, rules=rules, height_range=height_range, **view_rules)
    return Pilot(poses, openings_fraction=openings_fraction(geometry, [p["origin"] for p in poses]))


def pilot_lighting(removed_emitters: Iterable[int] = (), sky: Environment | None = None) -> Lighting:
    """What the pilot renders with: every emitter at scale 1 but the removed ones, and the final ``sky``
    (a pool panorama at ``window_sky_scale(window_scale, emitters_at=REFERENCE_E)``, or the source's own)."""
    return Lighting(removed_emitters=frozenset(removed_emitters), environment=sky)


def render_pilot(record: SceneRecord, pilot: Pilot, lighting: Lighting = Lighting(), *, width: int = 64,
                 spp: int = 16, seed: int = 0) -> Pilot:
    """Fill ``pilot.per_view_median``: its views lit by ``lighting`` (``pilot_lighting``)."""
    pilot.per_view_median = []
    if not pilot.poses:
        return pilot
    height = max(1, width * 3 // 4)
    scene = build_scene(record, lighting,
                        sensors=[pose_sensor(p, width, height, spp, seed + i) for i, p in enumerate(pilot.poses)])
    for i in range(len(pilot.poses)):
        rgb = np.asarray(mi.render(scene, sensor=i, seed=mitsuba_seed(seed + i), spp=spp), np.float64)[..., :3]
        pilot.per_view_median.append(float(np.median(luminance(rgb))))
    return pilot


def normalisation_factor(median_luminance: float, reference: float = REFERENCE_MEDIAN) -> float:
    """The factor that brings a scene whose scale-1 median is ``median_luminance`` to ``reference`` (1 if black)."""
    return reference / median_luminance if median_luminance > 0.0 and np.isfinite(median_luminance) else 1.0


def choose_sky(*, n_windows: int, has_own_sky: bool, openings: float, pool_size: int, policy: str = "replace",
               min_openings: float = 0.01) -> tuple[str, str]:
    """``("pool" | "own" | "none", why)``: which sky lights the scene."""
    if policy not in SKY_POLICIES:
        raise ValueError(f"lights.source_sky must be one of {SKY_POLICIES}, got {policy!r}")
    if has_own_sky and policy == "keep":
        return "own", "the source's sky is kept (lights.source_sky = keep)"
    if pool_size and n_windows:
        return "pool", f"{n_windows} window(s)"
    if pool_size and openings >= min_openings:
        return "pool", f"{openings:.1%} of pilot rays leave through openings (>= {min_openings:.1%})"
    if has_own_sky:
        return "own", (f"no window or opening for a panorama ({openings:.1%} of pilot rays leave)" if pool_size
                       else "the panorama pool is empty")
    return "none", "no window, opening or sky" if pool_size else "no sky and an empty panorama pool"


def describe(pilot: Pilot, factor: float, sky: str, why: str, spp: int, width: int) -> dict[str, Any]:
    """What was found and done, JSON-able, for the lights manifest."""
    return {"factor": factor, "sky": sky, "sky_reason": why, "pilot_views": len(pilot.poses),
            "pilot_median_luminance": pilot.median_luminance, "pilot_per_view": pilot.per_view_median,
            "openings_fraction": pilot.openings_fraction, "pilot_spp": spp, "pilot_width": width,
            "reference_median": REFERENCE_MEDIAN}

