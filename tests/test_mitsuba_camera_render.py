"""The camera render: AOV channel layout, depth and normal conventions, emission scaling."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, lit_room, quad, use_render_variant

from svlight.mitsuba.camera_render import render_camera, split_camera_film
from svlight.mitsuba.errors import RenderError
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.sensors import pixel_directions, pose_frame

W, H = 32, 24
LO, HI = np.array([0.0, 0.0, 0.0]), np.array([5.0, 2.7, 4.0])
POSE = {"origin": [2.5, 1.4, 3.2], "target": [2.2, 1.2, 0.0], "up": [0, 1, 0], "fov_deg": 60.0}


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _pixel_rays():
    v, u = np.meshgrid(np.arange(H) + 0.5, np.arange(W) + 0.5, indexing="ij")
    return pixel_directions(pose_frame(POSE), POSE["fov_deg"], W, H, u, v)


def test_depth_albedo_and_normals_follow_the_conventions():
    # a panel wound the "wrong" way (normal away from the camera) still reports a camera-facing normal
    panel = quad((2.0, 1.0, 1.5), (0, 0.3, 0), (0.3, 0, 0), name="panel", reflectance=(0.9, 0.1, 0.2))
    room = lit_room(20.0)
    room.shapes.append(panel)
    out = render_camera(room, POSE, width=W, height=H, spp=32, seed=4)
    shapes = {k: v.shape for k, v in out.items()}
    assert shapes == {"rgb": (H, W, 3), "albedo": (H, W, 3), "depth": (H, W), "normal": (H, W, 3)}
    assert all(v.dtype == np.float32 for v in out.values())
    dirs = _pixel_rays()
    # the panel is at z = 1.5, in front of the camera (z = 3.2): find its pixels through the albedo
    on_panel = np.all(np.abs(out["albedo"] - [0.9, 0.1, 0.2]) < 1e-4, axis=-1)
    assert on_panel.sum() >= 4
    expected_t = (1.5 - POSE["origin"][2]) / dirs[on_panel][:, 2]
    np.testing.assert_allclose(out["depth"][on_panel], expected_t, rtol=5e-3)  # pixel average vs centre ray
    np.testing.assert_allclose(out["normal"][on_panel], np.tile([0, 0, 1.0], (on_panel.sum(), 1)), atol=1e-5)
    # everywhere: unit normals that face the camera, positive depth, finite radiance
    assert np.all(np.sum(out["normal"] * dirs, axis=-1) < 0)
    np.testing.assert_allclose(np.linalg.norm(out["normal"], axis=-1), 1.0, atol=1e-5)
    assert out["depth"].min() > 0.5 and np.isfinite(out["rgb"]).all() and out["rgb"].mean() > 0


def test_depth_is_zero_where_the_camera_sees_nothing():
    room = box_room(LO, HI, emission=(1, 1, 1))
    up = {**POSE, "target": [2.5, 5.0, 3.0]}  # looking up at the missing ceiling
    out = render_camera(room, up, width=W, height=H, spp=4, seed=1, lighting=Lighting(removed_shapes={3}))
    assert np.mean(out["depth"] == 0.0) > 0.5
    np.testing.assert_array_equal(out["normal"][out["depth"] == 0.0], 0.0)


def test_emission_scale_is_linear_and_deterministic():
    room = lit_room(10.0)
    scale = np.ones(len(room.shapes))
    once = render_camera(room, POSE, width=W, height=H, spp=8, seed=9, lighting=Lighting(emitter_scales=scale))
    twice = render_camera(room, POSE, width=W, height=H, spp=8, seed=9,
                          lighting=Lighting(emitter_scales=2.0 * scale))
    np.testing.assert_allclose(twice["rgb"], 2.0 * once["rgb"], rtol=1e-5, atol=1e-7)
    np.testing.assert_array_equal(twice["depth"], once["depth"])


def test_nan_in_any_output_is_a_render_error():
    film = np.ones((2, 3, 10), np.float32)
    film[1, 2, 6] = np.inf
    pose = {"origin": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0], "fov_deg": 60.0}
    with pytest.raises(RenderError, match="NaN/Inf in camera depth"):
        split_camera_film(film, pose)
