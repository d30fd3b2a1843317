"""Exact ray casting: the depth-only cast agrees bit for bit with the full one."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, use_render_variant

from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.raycast import cast_distances, cast_rays
from svlight.mitsuba.scene_builder import build_scene

LO, HI = np.array([0.0, 0.0, 0.0]), np.array([4.0, 2.6, 3.0])


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def test_cast_distances_are_cast_rays_t_and_hit_bit_for_bit():
    """Without the ceiling (shape 3) upward rays miss: both kinds of ray, unnormalised directions."""
    scene = build_scene(box_room(LO, HI), Lighting(removed_shapes={3}))
    rng = np.random.default_rng(4)
    origins = rng.uniform(LO + 0.2, HI - 0.2, (500, 3))
    dirs = rng.normal(size=(500, 3)) * rng.uniform(0.1, 5.0, (500, 1))
    t, hit = cast_distances(scene, origins, dirs)
    full = cast_rays(scene, origins, dirs)
    assert t.dtype == np.float64 and hit.dtype == bool and t.shape == hit.shape == (500,)
    assert 50 < hit.sum() < 500  # some rays escape through the missing ceiling
    np.testing.assert_array_equal(hit, full.hit)
    np.testing.assert_array_equal(t, full.t)
    assert np.all(np.isinf(t[~hit]))
    # one origin for every direction broadcasts as in cast_rays
    t1, hit1 = cast_distances(scene, origins[:1], dirs)
    np.testing.assert_array_equal(t1, cast_rays(scene, origins[:1], dirs).t)


def test_cast_distances_checks_counts_and_takes_no_rays():
    scene = build_scene(box_room(LO, HI))
    with pytest.raises(ValueError, match="2 origins for 3 directions"):
        cast_distances(scene, np.zeros((2, 3)) + 1.0, np.eye(3))
    t, hit = cast_distances(scene, np.ones((1, 3)), np.zeros((0, 3)))
    assert t.shape == hit.shape == (0,)
