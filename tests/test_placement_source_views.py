"""A source's own camera is kept when it stands inside the house over its floor and looks into it."""

from __future__ import annotations

import pytest
from render_scenes import open_front_box, use_render_variant

from svlight.placement.floor import scaled_floor_rules
from svlight.mitsuba.scene_builder import build_scene
from svlight.placement.source_views import source_view_check


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _pose(origin, target):
    return {"origin": list(origin), "target": list(target), "up": [0.0, 1.0, 0.0], "fov_deg": 40.0}


def test_cameras_outside_the_open_front_or_under_the_floor_are_rejected():
    record = open_front_box(2.0)
    scene, rules = build_scene(record), scaled_floor_rules(record.bbox())
    # Mitsuba's Cornell box camera: in front of the open side, looking in (most of its rays hit the box).
    reason, figures = source_view_check(scene, _pose((1.0, 1.0, 6.0), (1.0, 1.0, 0.0)), rules)
    assert figures["hit_fraction"] > 0.5 and reason is not None and "source camera" in reason
    assert "no walkable floor" in reason or "outside the house" in reason
    below, _ = source_view_check(scene, _pose((1.0, -0.5, 1.0), (1.0, -0.5, 0.0)), rules)
    assert below is not None
    inside, figures = source_view_check(scene, _pose((1.0, 1.1, 1.2), (1.0, 1.0, 0.0)), rules)
    assert inside is None, inside
    assert figures["floor_y"] == pytest.approx(0.0, abs=1e-5) and figures["inside_fraction"] >= 0.7


def test_a_camera_looking_out_of_the_opening_is_rejected():
    record = open_front_box(2.0)
    scene, rules = build_scene(record), scaled_floor_rules(record.bbox())
    reason, _ = source_view_check(scene, _pose((1.0, 1.1, 1.1), (1.0, 1.1, 5.0)), rules)
    assert reason is not None and "mostly outside" in reason
