"""Where the four probes of an image go (paper §3.2).

The image is split into quadrants 0 = top-left, 1 = top-right, 2 = bottom-left,
3 = bottom-right; a ``border`` fraction of the full image is excluded at every edge. In each
quadrant an integer pixel (u right, v down, from the top-left) is drawn uniformly; the camera
ray through its centre gives the first hit, and the probe goes ``offset`` metres from it
along the shading normal turned toward the camera. A draw is rejected when the ray hits
nothing (window, sky) or when the offset crosses a surface (something lies within
``offset + clearance`` along the normal). With ``checks`` (``PlacementChecks``) a draw is also
rejected when its probe lies outside the house (fewer than ``min_inside`` of the rays in all
directions hit geometry), below the lowest walkable floor under it
(``svlight.placement.floor.walkable_floors``), on an emitter (the ray hit an emitting shape) or
inside one (most of its rays hit emitters). After ``max_tries`` draws the quadrant is rejected
with the most frequent cause and the counts of the others. Probe axes are the camera axes: only
the position is sampled here.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.placement.floor import sphere_directions, vertical_crossings, walkable_floors
from svlight.mitsuba.raycast import cast_rays
from svlight.mitsuba.sensors import pixel_directions, pose_frame

QUADRANT_NAMES = ("top-left", "top-right", "bottom-left", "bottom-right")
RAY_EPSILON_M = 1e-4  # start of the clearance ray above the hit, avoids re-hitting its own surface
BELOW_FLOOR_TOLERANCE_M = 0.01
INSIDE_EMITTER_SHARE = 0.9  # a probe whose rays nearly all hit emitters is inside a lamp


@dataclass(frozen=True)
class PlacementChecks:
    """What makes a probe position unusable beyond a miss or a crossed surface."""

    emitters: frozenset[int] = frozenset()  # record shape indices that emit (after the lights stage)
    min_inside: float = 0.5  # probes sit 10 cm from walls, often beside a window: laxer than cameras
    min_headroom: float = 2.0  # walkable floor, as for cameras
    floor_min_inside: float = 0.7


def placement_causes(scene: mi.Scene, positions: np.ndarray, hit_shapes: np.ndarray,
                     checks: PlacementChecks) -> list[str | None]:
    """Per probe position, why it is unusable (outside, below the floor, on or inside an emitter) or None."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return []
    d = sphere_directions()
    around = cast_rays(scene, np.repeat(p, len(d), axis=0), np.tile(d, (len(p), 1)))
    inside = around.hit.reshape(len(p), len(d)).mean(axis=1)
    emitter_share = np.isin(around.shape_index, list(checks.emitters)).reshape(len(p), len(d)).mean(axis=1)
    y_start = float(np.asarray(scene.bbox().min)[1]) - 1.0
    floors, _ = walkable_floors(scene, p[:, [0, 2]], y_start, min_headroom=checks.min_headroom,
                                min_inside=checks.floor_min_inside)
    lowest = np.where(np.isfinite(floors).any(axis=1), np.nanmin(np.where(np.isfinite(floors), floors, np.inf),
                                                                 axis=1), -np.inf)
    # Any horizontal surface (floor, table top) under the probe: past a floor's edge where a model's
    # slanted wall does not meet it, a probe has none (and no walkable floor to be below either).
    ys, flat = vertical_crossings(scene, p[:, [0, 2]], y_start)
    supported = (flat & (np.nan_to_num(ys, nan=np.inf) <= p[:, 1:2] + BELOW_FLOOR_TOLERANCE_M)).any(axis=1)
    causes: list[str | None] = []
    for i in range(len(p)):
        if int(hit_shapes[i]) in checks.emitters:
            causes.append("probe on an emitter")
        elif emitter_share[i] >= INSIDE_EMITTER_SHARE:
            causes.append("probe inside an emitter")
        elif inside[i] < checks.min_inside:
            causes.append("probe outside the house")
        elif p[i, 1] < lowest[i] - BELOW_FLOOR_TOLERANCE_M:
            causes.append("probe below the floor")
        elif not supported[i]:
            causes.append("probe over no floor")
        else:
            causes.append(None)
    return causes


@dataclass
class ProbeSample:
    """One quadrant's probe; the geometric fields are None when ``status`` is "rejected"."""

    quadrant: int
    status: str  # "ok" | "rejected"
    reason: str | None
    tries: int  # draws used (max_tries when rejected)
    pixel: tuple[int, int] | None = None  # (u, v), integer, from the top-left corner
    pixel_norm: tuple[float, float] | None = None  # pixel centre / (W, H)
    ray_origin: tuple[float, float, float] | None = None
    ray_direction: tuple[float, float, float] | None = None
    hit_point: tuple[float, float, float] | None = None
    normal: tuple[float, float, float] | None = None  # world shading normal, facing the camera
    position: tuple[float, float, float] | None = None  # hit_point + offset * normal
    hit_distance: float | None = None
    shape_index: int | None = None
    label: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def quadrant_bounds(width: int, height: int, border: float = 0.05) -> list[tuple[int, int, int, int]]:
    """Per quadrant, the half-open pixel ranges (u_lo, u_hi, v_lo, v_hi) it draws from."""
    bu, bv = int(round(border * width)), int(round(border * height))
    cu, cv = width // 2, height // 2
    if not (bu < cu < width - bu and bv < cv < height - bv):
        raise ValueError(f"border {border} leaves no pixels in a {width}x{height} quadrant")
    us, vs = [(bu, cu), (cu, width - bu)], [(bv, cv), (cv, height - bv)]
    return [(*us[q % 2], *vs[q // 2]) for q in range(4)]


def sample_probes(
    scene: mi.Scene,
    pose: dict[str, Any],
    width: int,
    height: int,
    rng: np.random.Generator,
    *,
    border: float = 0.05,
    offset: float = 0.10,
    max_tries: int = 10,
    clearance: float = 0.01,
    labels: Sequence[str] | None = None,
    checks: PlacementChecks | None = None,
) -> list[ProbeSample]:
    """The 4 probe samples of the image seen from ``pose`` (quadrant order 0..3).

    All ``max_tries`` candidates of a quadrant are drawn up front (vectorised ray casts) and
    the first valid one is kept. ``labels`` (the record's shape labels) fills ``label``;
    ``checks`` adds the placement checks (outside, below the floor, on or inside an emitter).
    """
    frame = pose_frame(pose)
    origin = np.asarray(pose["origin"], np.float64)
    bounds = quadrant_bounds(width, height, border)
    u = np.stack([rng.integers(b[0], b[1], size=max_tries) for b in bounds])  # [4, K]
    v = np.stack([rng.integers(b[2], b[3], size=max_tries) for b in bounds])
    dirs = pixel_directions(frame, pose["fov_deg"], width, height, u + 0.5, v + 0.5).reshape(-1, 3)
    hits = cast_rays(scene, origin[None], dirs)
    safe_hit = np.where(hits.hit[:, None], hits.position, origin)
    side = cast_rays(scene, safe_hit + RAY_EPSILON_M * hits.normal, np.where(hits.hit[:, None], hits.normal, dirs))
    crosses = hits.hit & (side.t < offset + clearance)
    placed = hits.hit & ~crosses
    cause = np.full(len(dirs), None, object)
    if checks is not None and placed.any():
        where = np.nonzero(placed)[0]
        probe_at = hits.position[where] + offset * hits.normal[where]
        cause[where] = placement_causes(scene, probe_at, hits.shape_index[where], checks)
        placed &= np.array([c is None for c in cause])
    ok = placed.reshape(4, max_tries)
    misses, crossing = (~hits.hit).reshape(4, max_tries), crosses.reshape(4, max_tries)
    cause = cause.reshape(4, max_tries)

    samples = []
    for q in range(4):
        if not ok[q].any():
            found = Counter(c for c in cause[q] if c is not None)
            if found:
                (primary, n), *others = found.most_common()
                rest = [f"{m} {c}" for c, m in others]
                rest += [f"{int(crossing[q].sum())} offset crosses a surface"] if crossing[q].any() else []
                rest += [f"{int(misses[q].sum())} without a hit"] if misses[q].any() else []
                reason = f"{primary} ({n} of {max_tries} draws" + "".join(f"; {r}" for r in rest) + ")"
            elif crossing[q].any():
                reason = (
                    f"offset crosses a surface ({int(crossing[q].sum())} of {max_tries} draws; "
                    f"{int(misses[q].sum())} without a hit)"
                )
            else:
                reason = f"no hit after {max_tries} draws"
            samples.append(ProbeSample(q, "rejected", reason, max_tries))
            continue
        k = int(np.argmax(ok[q]))
        i = q * max_tries + k
        n, p = hits.normal[i], hits.position[i]
        idx = int(hits.shape_index[i])
        samples.append(
            ProbeSample(
                quadrant=q,
                status="ok",
                reason=None,
                tries=k + 1,
                pixel=(int(u[q, k]), int(v[q, k])),
                pixel_norm=(float((u[q, k] + 0.5) / width), float((v[q, k] + 0.5) / height)),
                ray_origin=tuple(origin.tolist()),
                ray_direction=tuple(dirs[i].tolist()),
                hit_point=tuple(p.tolist()),
                normal=tuple(n.tolist()),
                position=tuple((p + offset * n).tolist()),
                hit_distance=float(hits.t[i]),
                shape_index=idx,
                label=labels[idx] if labels is not None and 0 <= idx < len(labels) else None,
            )
        )
    return samples
