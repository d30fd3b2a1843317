"""Cube-face orientation, the camera model, and the film layout of the probe sensor."""

from __future__ import annotations

import mitsuba as mi
import numpy as np
import pytest
from render_scenes import box_room, box_shapes, tilted_frame, use_render_variant

from svlight.geometry.cubemap import face_axes, texel_directions
from svlight.mitsuba.probe_render import render_probe
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import camera_frame, film_to_cubemap, perspective_sensor, pixel_directions

N = 16
PROBE = np.array([2.0, 1.3, 1.5])


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _emitter_cube(center, half, radiance):
    c = np.asarray(center)
    return box_shapes(c - half, c + half, inward=False, name="lamp", label="light", emission=(radiance,) * 3)


def test_camera_frame_is_right_handed_and_looks_along_minus_z():
    f = camera_frame([1, 2, 3], [4, 2, -1], [0, 1, 0])
    np.testing.assert_allclose(f.T @ f, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(f), 1.0)
    np.testing.assert_allclose(-f[:, 2], np.array([3, 0, -4]) / 5.0, atol=1e-12)
    assert f[1, 1] > 0.99  # level camera: y is world up


def test_pixel_directions_match_mitsuba_camera_rays():
    origin, target = np.array([0.3, 1.2, -0.4]), np.array([2.0, 0.5, -3.0])
    w, h, fov = 40, 30, 65.0
    sensor = mi.load_dict(perspective_sensor(origin, target, [0, 1, 0], fov, w, h, spp=1))
    u = np.array([0.5, 39.5, 12.5, 20.0])
    v = np.array([0.5, 29.5, 7.5, 15.0])
    ours = pixel_directions(camera_frame(origin, target, [0, 1, 0]), fov, w, h, u, v)
    pos = mi.Point2f(mi.Float(u / w), mi.Float(v / h))
    ray, _ = sensor.sample_ray(0.0, 0.5, pos, mi.Point2f(0.5, 0.5))
    theirs = np.asarray(ray.d, np.float64).reshape(3, -1).T
    np.testing.assert_allclose(ours, theirs, atol=2e-6)


def test_film_to_cubemap_splits_faces_in_order():
    film = np.concatenate([np.full((4, 4, 1), k, np.float32) for k in range(6)], axis=1)
    cube = film_to_cubemap(film)
    assert cube.shape == (6, 4, 4, 1)
    assert [float(cube[k].mean()) for k in range(6)] == [0, 1, 2, 3, 4, 5]


def test_emitters_land_in_the_right_face_and_quadrant():
    """A lamp slightly right of and above each face axis shows up in that face, top-right."""
    frame = tilted_frame(35.0, -20.0)
    lamps, dirs = [], []
    for k in range(6):
        fwd, right, down = face_axes(k)
        d = frame @ (fwd + 0.35 * right - 0.35 * down)
        d /= np.linalg.norm(d)
        dirs.append(d)
        lamps += _emitter_cube(PROBE + 0.9 * d, 0.06, 10.0)
    room = box_room((0, 0, 0), (4, 2.6, 3), reflectance=(0.0, 0.0, 0.0), extra=lamps)
    light, depth = render_probe(build_scene(room), PROBE, frame, n=N, spp=16, seed=3)
    texel_world = texel_directions(N) @ frame.T
    lum = light.mean(axis=-1)
    for k in range(6):
        face = lum[k]
        assert face.max() > 1.0, f"face {k} sees no lamp"
        rows, cols = np.nonzero(face > 0.5 * face.max())
        assert rows.max() < N // 2 and cols.min() >= N // 2, f"face {k}: lamp not in the top-right quadrant"
        i, j = np.unravel_index(np.argmax(face), face.shape)
        assert np.degrees(np.arccos(texel_world[k, i, j] @ dirs[k])) < 8.0
    assert abs(lum.sum() - sum(lum[k][lum[k] > 0.5 * lum[k].max()].sum() for k in range(6))) < 0.2 * lum.sum()


def test_minus_z_face_is_the_camera_view():
    """The -Z face equals a 90° square render of the scene camera with the same frame."""
    origin, target = PROBE, PROBE + np.array([1.0, -0.4, -1.3])
    frame = camera_frame(origin, target, [0, 1, 0])
    lamps = []
    for offset in ([0.5, 0.3, -1.0], [-0.4, -0.2, -1.0], [0.1, 0.45, -1.0]):
        lamps += _emitter_cube(PROBE + frame @ np.array(offset), 0.08, 5.0)
    room = box_room((0, 0, 0), (4, 2.6, 3), reflectance=(0.0, 0.0, 0.0), extra=lamps)
    scene = build_scene(room, sensors=[perspective_sensor(origin, target, [0, 1, 0], 90.0, N, N, spp=256)])
    camera = np.asarray(mi.render(scene, sensor=0, seed=1, spp=256))[..., :3]
    light, _ = render_probe(scene, origin, frame, n=N, spp=256, seed=2)
    face = light[5]
    assert camera.max() > 1.0
    # same pixels lit (up to noise at lamp edges), same energy, same weighted centre
    assert np.mean((camera.mean(-1) > 2.5) != (face.mean(-1) > 2.5)) < 0.02
    assert abs(camera.sum() - face.sum()) < 0.05 * camera.sum()
    rows, cols = np.mgrid[0:N, 0:N]
    for img_a, img_b in ((camera, face),):
        wa, wb = img_a.mean(-1), img_b.mean(-1)
        ca = np.array([(rows * wa).sum(), (cols * wa).sum()]) / wa.sum()
        cb = np.array([(rows * wb).sum(), (cols * wb).sum()]) / wb.sum()
        np.testing.assert_allclose(ca, cb, atol=0.3)
    # the frame's right half (x > 0) holds the lamp at +0.5 x
    assert camera[:, N // 2 :].sum() > camera[:, : N // 2].sum()
