"""Probe placement (paper §3.2): quadrants, border, 10 cm along the camera-facing normal, redraws."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, quad, use_render_variant

from svlight.placement.probe_points import quadrant_bounds, sample_probes
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import pixel_directions, pose_frame
from svlight.scenes.record import SceneRecord

W, H = 640, 480
LO, HI = np.array([0.0, 0.0, 0.0]), np.array([5.0, 2.7, 4.0])


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def test_quadrant_bounds_exclude_a_five_percent_border():
    expected = [(32, 320, 24, 240), (320, 608, 24, 240), (32, 320, 240, 456), (320, 608, 240, 456)]
    assert quadrant_bounds(W, H, 0.05) == expected


def test_probes_sit_ten_cm_along_the_camera_facing_normal():
    room = box_room(LO, HI)
    scene, labels = build_scene(room), [s.label for s in room.shapes]
    rng = np.random.default_rng(0)
    bounds = quadrant_bounds(W, H)
    seen_labels = set()
    for k in range(40):
        origin, target = [1.0 + 0.07 * k, 1.5, 3.0], [2.5, 0.3 + 0.08 * k, 0.0]
        pose = {"origin": origin, "target": target, "up": [0, 1, 0], "fov_deg": 60.0}
        frame = pose_frame(pose)
        for p in sample_probes(scene, pose, W, H, rng, labels=labels):
            assert p.status == "ok" and p.tries == 1  # a closed room: every draw hits
            u, v = p.pixel
            u0, u1, v0, v1 = bounds[p.quadrant]
            assert u0 <= u < u1 and v0 <= v < v1
            assert p.pixel_norm == ((u + 0.5) / W, (v + 0.5) / H)
            d = pixel_directions(frame, 60.0, W, H, u + 0.5, v + 0.5)
            np.testing.assert_allclose(p.ray_direction, d, atol=1e-12)
            hit, n, pos = np.array(p.hit_point), np.array(p.normal), np.array(p.position)
            np.testing.assert_allclose(hit, np.array(p.ray_origin) + p.hit_distance * d, atol=1e-5)
            np.testing.assert_allclose(pos - hit, 0.10 * n, atol=1e-9)
            assert np.isclose(np.linalg.norm(n), 1.0) and n @ (np.array(pose["origin"]) - hit) > 0
            assert np.isclose(np.abs(n).max(), 1.0, atol=1e-6)  # box room: an axis-aligned wall normal
            assert np.all(pos > LO) and np.all(pos < HI)  # still inside the room
            seen_labels.add(p.label)
    assert seen_labels == {"wall", "floor", "ceiling"}


def test_pixels_are_uniform_over_each_quadrant():
    scene = build_scene(box_room(LO, HI))
    pose = {"origin": [2.0, 1.5, 3.0], "target": [2.5, 1.0, 0.0], "up": [0, 1, 0], "fov_deg": 60.0}
    rng = np.random.default_rng(3)
    draws = np.array([[p.pixel for p in sample_probes(scene, pose, W, H, rng)] for _ in range(250)])  # [250, 4, 2]
    for q, (u0, u1, v0, v1) in enumerate(quadrant_bounds(W, H)):
        for axis, (lo, hi) in enumerate(((u0, u1), (v0, v1))):
            x = draws[:, q, axis]
            sigma = (hi - lo) / np.sqrt(12 * len(x))
            assert abs(x.mean() - (lo + hi - 1) / 2) < 4 * sigma
            assert x.min() < lo + 0.05 * (hi - lo) and x.max() >= hi - 0.05 * (hi - lo)


def test_an_offset_through_a_surface_is_rejected_with_a_reason():
    """A crawl space: floor and a panel 8 cm above it; the camera lies in between."""
    floor = quad((0, 0, 0), (0, 0, 50), (50, 0, 0), name="floor", label="floor")
    panel = quad((0, 0.08, 0), (50, 0, 0), (0, 0, 50), name="panel", label="furniture")
    scene = build_scene(SceneRecord("crawl", "procedural", [floor, panel]))
    pose = {"origin": [0, 0.04, 0], "target": [0, 0.04, -1], "up": [0, 1, 0], "fov_deg": 60.0}
    probes = sample_probes(scene, pose, W, H, np.random.default_rng(1), max_tries=10)
    assert [p.status for p in probes] == ["rejected"] * 4
    for p in probes:
        assert p.reason.startswith("offset crosses a surface (") and p.position is None and p.tries == 10


def test_misses_are_redrawn_then_rejected():
    """An endless floor seen with the horizon at 3/4 of the image height: top quadrants see only sky."""
    floor = quad((0, 0, 0), (0, 0, 1000), (1000, 0, 0), name="floor", label="floor")
    scene = build_scene(SceneRecord("plain", "procedural", [floor]))
    pitch = np.arctan(0.5 * np.tan(np.radians(30)) * H / W)  # horizon at v = 0.75 H
    pose = {"origin": [0, 1.5, 0], "target": [0, 1.5 + np.tan(pitch), -1], "up": [0, 1, 0], "fov_deg": 60.0}
    rng = np.random.default_rng(2)
    redrawn = 0
    for _ in range(10):
        probes = sample_probes(scene, pose, W, H, rng, max_tries=10)
        for p in probes[:2]:
            assert p.status == "rejected" and p.reason == "no hit after 10 draws"
        for p in probes[2:]:
            assert p.status == "ok" and p.pixel[1] > 0.75 * H and p.label is None
            redrawn += p.tries > 1
    assert redrawn >= 3


def _checked_house(*extra):
    """A 5 x 2.7 x 4 m room (no rooms recorded) over a 1 m crawl space, plus ``extra`` shapes."""
    from render_scenes import box_shapes

    room = box_room(LO, HI, extra=extra)
    crawl = box_shapes((0.0, -1.0, 0.0), (5.0, -0.02, 4.0), inward=True, name="crawl")
    return SceneRecord("checked", "mesh", room.shapes + crawl)


def test_probes_on_an_emitter_are_redrawn_then_rejected_with_the_reason():
    from svlight.placement.probe_points import PlacementChecks

    panel = quad((2.5, 1.35, 0.01), (2.5, 0, 0), (0, 1.35, 0), label="light", emission=(5, 5, 5))  # the -Z wall glows
    record = _checked_house(panel)
    scene = build_scene(record)
    pose = {"origin": [2.5, 1.35, 3.5], "target": [2.5, 1.35, 0.0], "up": [0, 1, 0], "fov_deg": 40.0}
    plain = sample_probes(scene, pose, 64, 48, np.random.default_rng(0), max_tries=3)
    assert all(p.status == "ok" for p in plain)  # without checks the probes float 10 cm off the panel
    checked = sample_probes(scene, pose, 64, 48, np.random.default_rng(0), max_tries=3,
                            checks=PlacementChecks(frozenset({len(record.shapes) - 7})))
    assert [p.reason for p in checked] == ["probe on an emitter (3 of 3 draws)"] * 4


def test_probes_below_the_floor_or_outside_are_rejected_with_the_reason():
    from svlight.placement.probe_points import PlacementChecks

    record = _checked_house()
    scene = build_scene(record)
    checks = PlacementChecks()
    crawl_view = {"origin": [0.5, -0.5, 2.0], "target": [5.0, -0.6, 2.0], "up": [0, 1, 0], "fov_deg": 60.0}
    probes = sample_probes(scene, crawl_view, 64, 48, np.random.default_rng(1), max_tries=2, checks=checks)
    assert [p.reason for p in probes] == ["probe below the floor (2 of 2 draws)"] * 4
    # A camera outside looking at a 1 m sign 14 m away: the probe 10 cm off it sees mostly sky.
    outside = {"origin": [2.5, 1.0, -6.0], "target": [2.5, 1.0, -20.0], "up": [0, 1, 0], "fov_deg": 3.0}
    far_wall = SceneRecord("w", "mesh", [*record.shapes, quad((2.5, 1.0, -20.0), (0.5, 0, 0), (0, 0.5, 0))])
    probes = sample_probes(build_scene(far_wall), outside, 64, 48, np.random.default_rng(2), max_tries=2,
                           checks=checks)
    assert [p.reason for p in probes] == ["probe outside the house (2 of 2 draws)"] * 4


def test_a_probe_inside_a_lamp_is_found():
    from render_scenes import box_shapes

    from svlight.placement.probe_points import PlacementChecks, placement_causes

    lamp = box_shapes((2.0, 1.0, 2.0), (2.4, 1.4, 2.4), inward=True, name="lamp", label="light", emission=(3, 3, 3))
    record = _checked_house(*lamp)
    n = len(record.shapes)
    checks = PlacementChecks(frozenset(range(n - 6 - 6, n - 6)))  # the lamp's six faces (before the crawl space)
    causes = placement_causes(build_scene(record), np.array([[2.2, 1.2, 2.2], [1.0, 1.2, 1.0]]),
                              np.array([-1, -1]), checks)
    assert causes == ["probe inside an emitter", None]


def test_a_probe_past_the_floor_edge_under_a_leaning_wall_is_rejected():
    from render_scenes import ROOM_LABELS, box_shapes, quad

    from svlight.placement.probe_points import PlacementChecks, placement_causes

    # A 4 x 2.6 x 3 box whose +X wall leans out: 4.0 at the floor, 4.1 at the ceiling (cbox's red wall).
    shapes = [s for k, s in enumerate(box_shapes((0, 0, 0), (4, 2.6, 3), inward=True, name="room",
                                                 labels=ROOM_LABELS)) if k != 1]
    shapes.append(quad((4.05, 1.3, 1.5), (0.05, 1.3, 0.0), (0.0, 0.0, 1.5), name="leaning", label="wall"))
    shapes[2] = quad((2.0, 0.0, 1.5), (0.0, 0.0, 1.5), (2.0, 0.0, 0.0), name="floor", label="floor")
    shapes[3] = quad((2.05, 2.6, 1.5), (2.05, 0.0, 0.0), (0.0, 0.0, 1.5), name="ceiling", label="ceiling")
    record = SceneRecord("leaning", "mesh", shapes)
    causes = placement_causes(build_scene(record), np.array([[4.06, 2.3, 1.5], [3.9, 2.3, 1.5]]),
                              np.array([-1, -1]), PlacementChecks())
    assert causes == ["probe over no floor", None]
