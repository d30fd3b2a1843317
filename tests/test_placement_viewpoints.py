"""Viewpoint sampling and the recorded reasons for rejected views."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, use_render_variant

from svlight.placement.viewpoints import rejection_reason, sample_viewpoints, view_figures
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.scene_builder import build_scene


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def test_views_of_a_normal_room_respect_the_ranges():
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0))
    scene = build_scene(room)
    labels = [s.label for s in room.shapes]
    views = sample_viewpoints(scene, ((0, 0, 0), (6.0, 2.7, 5.0)), np.random.default_rng(0), 30, labels=labels)
    valid = [(pose, fig) for pose, fig in views if pose is not None]
    assert len(valid) >= 15
    for pose, fig in valid:
        o, t = np.array(pose["origin"]), np.array(pose["target"])
        pitch = np.degrees(np.arcsin((t - o)[1] / np.linalg.norm(t - o)))
        assert 1.2 <= o[1] <= 1.8 and -15.0 <= pitch <= 10.0 and 50.0 <= pose["fov_deg"] <= 70.0
        assert 0.5 <= o[0] <= 5.5 and 0.5 <= o[2] <= 4.5
        assert fig["valid"] and fig["reason"] is None and fig["wall_distance_m"] >= 0.5
        assert fig["max_surface_fraction"] <= 0.7 and fig["hit_fraction"] == 1.0
    for pose, fig in views:
        if pose is None:
            assert not fig["valid"] and fig["reason"] and fig["candidate"]["fov_deg"] > 0


def test_a_room_too_small_gives_reasons():
    room = box_room((0, 0, 0), (0.6, 2.5, 0.6))
    views = sample_viewpoints(build_scene(room), ((0, 0, 0), (0.6, 2.5, 0.6)), np.random.default_rng(1), 8)
    assert all(pose is None for pose, _ in views)
    for _, fig in views:
        assert fig["reason"].startswith("too close to a wall (") and fig["reason"].endswith(" m < 0.5 m)")
        assert fig["wall_distance_m"] < 0.5


def test_one_surface_filling_the_view_is_rejected_and_named():
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0))
    pose = {"origin": [3.0, 1.35, 1.2], "target": [3.0, 1.35, 0.0], "up": [0, 1, 0], "fov_deg": 50.0}
    fig = view_figures(build_scene(room), pose, 640, 480, 16, [s.label for s in room.shapes])
    assert fig["dominant_shape"] == 4 and fig["dominant_label"] == "wall"  # the -Z wall
    assert fig["wall_distance_m"] == pytest.approx(1.2, abs=1e-5)
    assert fig["max_surface_fraction"] > 0.9
    reason = rejection_reason(fig, 0.5, 0.7)
    assert reason == f"one surface fills {fig['max_surface_fraction']:.0%} of the view (> 70%)"


def test_a_view_mostly_out_of_a_window_is_rejected():
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0))
    pose = {"origin": [3.0, 1.35, 3.5], "target": [3.0, 1.35, 0.0], "up": [0, 1, 0], "fov_deg": 70.0}
    fig = view_figures(build_scene(room, Lighting(removed_shapes={4})), pose, 640, 480, 16)  # the -Z wall is gone
    assert 0.0 < fig["hit_fraction"] < 0.5
    assert rejection_reason(fig, 0.5, 0.7).startswith("the view is mostly outside (")


def test_a_view_filled_by_a_lamp_or_the_sky_is_rejected_before_rendering():
    from render_scenes import quad
    from svlight.placement.viewpoints import scene_emitters

    # a 1.2 m x 0.8 m light panel on the -Z wall, facing the room, in front of a camera 2.5 m away
    panel = quad((3.0, 1.35, 0.02), (0.6, 0, 0), (0, 0.4, 0), name="panel", emission=(8.0, 8.0, 8.0))
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0), extra=[panel])
    scene, emitters = build_scene(room), scene_emitters(room)
    assert emitters.tolist() == [False] * 6 + [True]
    pose = {"origin": [3.0, 1.35, 2.5], "target": [3.0, 1.35, 0.0], "up": [0, 1, 0], "fov_deg": 60.0}
    fig = view_figures(scene, pose, 640, 480, 16, emitters=emitters)
    assert 0.1 < fig["emitter_fraction"] < 0.3 and fig["sky_fraction"] == 0.0
    assert fig["light_fraction"] == fig["emitter_fraction"]
    assert rejection_reason(fig, 0.5, 1.0, 0.5, 0, 0.1) == \
        f"lights fill {fig['light_fraction']:.0%} of the view (emitters {fig['emitter_fraction']:.0%}, sky 0%; > 10%)"
    assert rejection_reason(fig, 0.5, 1.0, 0.5, 0, 0.3) is None  # the cap is the configured one
    away = {**pose, "target": [3.0, 1.35, 5.0]}  # the same place looking at the other wall
    assert view_figures(scene, away, 640, 480, 16, emitters=emitters)["light_fraction"] == 0.0
    # the sky: the -Z wall (shape 4) and the panel removed, the rays through the opening leave the house
    fig = view_figures(build_scene(room, Lighting(removed_shapes={4, 6})), {**pose, "origin": [3.0, 1.35, 4.0]}, 640, 480, 16)
    assert fig["sky_fraction"] == pytest.approx(1.0 - fig["hit_fraction"]) and fig["sky_fraction"] > 0.25
    assert fig["light_fraction"] == fig["sky_fraction"] and fig["emitter_fraction"] == 0.0
    assert rejection_reason(fig, 0.5, 1.0, 0.1, 0, 0.25).startswith(f"lights fill {fig['light_fraction']:.0%} of")
    assert rejection_reason(fig, 0.5, 1.0, 0.1, 0, 0.9) is None


def _foreign_house_with_outlier():
    from svlight.scenes.record import SceneRecord
    from render_scenes import quad

    room = box_room((0, 0, 0), (6.0, 2.7, 5.0))
    stray = quad((3, -3, 2.5), (8, 0, 0), (0, 0, 8), name="stray")  # outlier geometry 3 m below the floor
    return SceneRecord("foreign", "mesh", room.shapes + [stray])  # no rooms: the old sampler used the bbox


def test_outlier_geometry_below_the_floor_puts_no_camera_under_it():
    from svlight.placement.viewpoints import house_rooms

    record = _foreign_house_with_outlier()
    scene = build_scene(record)
    rooms = house_rooms(scene, record)
    assert len(rooms) == 1 and rooms[0][1].floor_y == pytest.approx(0.0, abs=1e-5)
    views = sample_viewpoints(scene, rooms[0][1], np.random.default_rng(3), 20)
    valid = [(p, f) for p, f in views if p is not None]
    assert len(valid) >= 5
    assert not [f["reason"] for p, f in views if p is None and f["floor_y"] is None]  # every candidate stood on it
    for pose, fig in valid:
        assert 1.2 <= pose["origin"][1] <= 1.8 and fig["floor_y"] == pytest.approx(0.0, abs=1e-5)
        assert fig["inside_fraction"] >= 0.7 and 0.0 <= pose["origin"][0] <= 6.0


def test_candidates_outside_or_without_floor_are_rejected_with_their_reason():
    from svlight.placement.viewpoints import placement_reason

    record = _foreign_house_with_outlier()
    scene = build_scene(record)
    # A room box far larger than the house: candidates outside it have no floor with a ceiling above.
    views = sample_viewpoints(scene, ((-20, -3, -20), (26, 2.7, 25)), np.random.default_rng(4), 30)
    reasons = [f["reason"] for p, f in views if p is None]
    assert "no walkable floor under the camera" in reasons
    for pose, fig in views:
        o = pose["origin"] if pose else fig["candidate"]["origin"]
        if pose is not None:
            assert 0 <= o[0] <= 6 and 0 <= o[2] <= 5 and 1.2 <= o[1] <= 1.8
    assert placement_reason((0.0, 2.7), 0.4, 0.7) == "outside the house (40% of rays hit geometry < 70%)"
    assert placement_reason(None, 1.0, 0.7) == "no walkable floor under the camera"


def _room_with_boxes(n: int):
    from render_scenes import box_shapes

    boxes = []
    for i in range(n):  # n boxes in a row along x, in front of the -Z wall
        boxes += box_shapes((0.6 + 1.1 * i, 0.0, 0.4), (1.4 + 1.1 * i, 0.8, 1.0), inward=False, name=f"box{i}",
                            label="furniture", room=0)
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0), extra=boxes)
    room.meta["pieces"] = [{"name": f"box{i}", "kind": "cabinet", "room": 0} for i in range(n)]
    return room


def test_objects_seen_are_counted_per_piece_and_too_few_are_rejected():
    from svlight.placement.viewpoints import objects_in_room, scene_objects

    room = _room_with_boxes(4)
    objects, clear = scene_objects(room)
    assert objects_in_room(room, objects, 0) == 4 and not clear.any()
    assert sorted(set(objects[objects >= 0].tolist())) == [0, 1, 2, 3]  # six faces, one object
    scene = build_scene(room)
    pose = {"origin": [3.0, 1.5, 4.5], "target": [3.0, 0.9, 0.0], "up": [0, 1, 0], "fov_deg": 70.0}
    fig = view_figures(scene, pose, 640, 480, 16, objects=objects, see_through=clear)
    assert fig["visible_objects"] == 4 and fig["surfaces"] >= 6
    away = {"origin": [3.0, 1.5, 1.5], "target": [3.0, 1.5, 5.0], "up": [0, 1, 0], "fov_deg": 50.0}
    fig_away = view_figures(scene, away, 640, 480, 16, objects=objects, see_through=clear)
    assert fig_away["visible_objects"] == 0
    assert rejection_reason(fig_away, 0.5, 1.0, 0.5, 3) == "sees 0 object(s) (< 3)"
    assert rejection_reason(fig, 0.5, 1.0, 0.5, 3) is None


def test_glass_is_looked_through():
    from render_scenes import quad

    from svlight.placement.viewpoints import scene_objects
    from svlight.scenes.record import Material

    room = box_room((0, 0, 0), (6.0, 2.7, 5.0))
    pane = quad((3.0, 1.35, 2.0), (2.9, 0, 0), (0, 1.3, 0), name="pane", label="other")
    pane.material = Material(kind="thin_dielectric", base_color=(1.0, 1.0, 1.0))
    room.shapes.append(pane)
    objects, clear = scene_objects(room)
    assert clear.tolist() == [False] * 6 + [True]
    pose = {"origin": [3.0, 1.35, 4.0], "target": [3.0, 1.35, 0.0], "up": [0, 1, 0], "fov_deg": 40.0}
    scene = build_scene(room)
    seen = view_figures(scene, pose, 640, 480, 16, objects=objects, see_through=clear)
    blind = view_figures(scene, pose, 640, 480, 16)
    # Glass stands in windows: a ray through it leaves the house (counted like a window opening).
    assert blind["dominant_shape"] == 6 and blind["wall_distance_m"] == pytest.approx(2.0, abs=1e-4)
    assert seen["dominant_shape"] != 6 and seen["wall_distance_m"] == float("inf")
    assert seen["hit_fraction"] < blind["hit_fraction"] == 1.0
