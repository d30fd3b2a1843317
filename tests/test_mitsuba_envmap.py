"""Latlong environments in Mitsuba: pixel <-> world direction, rotation sign, re-gridding."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from render_scenes import use_render_variant

from svlight.geometry.cubemap import latlong_directions, texel_directions
from svlight.mitsuba.envmap import mitsuba_rows
from svlight.mitsuba.probe_render import render_probe
from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.mitsuba.scene_builder import build_scene
from svlight.scenes.record import SceneRecord

H, W = 16, 32
SPOT = (4, 9)  # row, column


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _spot_latlong():
    img = np.full((H, W, 3), 0.01, np.float32)
    img[SPOT] = [30.0, 20.0, 10.0]
    return img


def _rot_y(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _empty(environment):
    sky = Environment.from_spec(environment)
    return build_scene(SceneRecord("sky_only", "procedural", []), Lighting(environment=sky))


def _eval(emitter, dirs):
    si = dr.zeros(mi.SurfaceInteraction3f, len(dirs))
    si.wi = mi.Vector3f(*(mi.Float(-c) for c in np.asarray(dirs).T))
    return np.asarray(emitter.eval(si)).reshape(3, -1).T


@pytest.mark.parametrize("rotation", [0.0, 90.0, -37.5])
def test_every_pixel_is_seen_along_its_rotated_latlong_direction(rotation):
    img = _spot_latlong()
    img[..., 1] += np.linspace(0, 1, H)[:, None]  # a gradient so every row differs
    env = _empty({"type": "latlong", "data": img, "rotation_deg": rotation}).environment()
    dirs = latlong_directions(H, W).reshape(-1, 3) @ _rot_y(rotation).T
    np.testing.assert_allclose(_eval(env, dirs).reshape(H, W, 3), img, rtol=1e-4, atol=1e-4)  # float32 directions


def test_rotation_sign_in_a_rendered_probe():
    """Rotating by +90° moves what the panorama shows along +X to world -Z."""
    img = np.full((H, W, 3), 0.01, np.float32)
    img[H // 2 - 1 : H // 2 + 1, W // 4] = 50.0  # column W/4 looks along +X, on the horizon
    for rotation, expected in ((0.0, [1.0, 0, 0]), (90.0, [0, 0, -1.0])):
        scene = _empty({"type": "latlong", "data": img, "rotation_deg": rotation})
        light, depth = render_probe(scene, np.zeros(3), np.eye(3), n=8, spp=16, seed=1, far=7.0)
        brightest = texel_directions(8).reshape(-1, 3)[np.argmax(light.mean(-1))]
        assert brightest @ np.array(expected) > 0.9
        np.testing.assert_array_equal(depth, 7.0)


def test_mitsuba_rows_keep_pixels_on_odd_rows():
    img = np.random.default_rng(0).random((5, 4, 3)).astype(np.float32)
    rows = mitsuba_rows(img)
    assert rows.shape == (11, 4, 3)
    np.testing.assert_array_equal(rows[1::2], img)
    np.testing.assert_allclose(rows[2], 0.5 * (img[0] + img[1]))
    np.testing.assert_array_equal(rows[0], img[0])


def test_bad_environment_is_refused():
    with pytest.raises(ValueError, match="non-finite"):
        _empty({"type": "latlong", "data": np.full((4, 8, 3), np.nan, np.float32)})
    with pytest.raises(ValueError, match="unsupported environment 'cubemap'"):
        _empty({"type": "cubemap"})


def test_ingested_envmap_file_and_constant_specs(tmp_path):
    img = _spot_latlong()
    path = tmp_path / "sky.exr"
    mi.Bitmap(img).write(str(path))
    to_world = np.eye(4)
    to_world[:3, :3] = _rot_y(90.0)
    env = _empty({"type": "envmap", "filename": str(path), "scale": 2.0, "to_world": to_world.tolist()}).environment()
    d = _rot_y(90.0) @ latlong_directions(H, W)[SPOT]
    np.testing.assert_allclose(_eval(env, d[None])[0], 2.0 * img[SPOT], rtol=1e-4)
    const = _empty({"type": "constant", "radiance": [0.1, 0.2, 0.3]}).environment()
    np.testing.assert_allclose(_eval(const, [[0.0, 1.0, 0.0]])[0], [0.1, 0.2, 0.3], rtol=1e-6)
