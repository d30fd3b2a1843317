"""An XML room as a user lays it out, ingested and rendered by svlight, against Mitsuba's own load of it.

Must hold: the XML's own camera rendered from the record matches ``mi.load_file``'s render
(mean radiance within 2 %, per-pixel error within the noise of two Mitsuba renders);
the camera albedo AOV over the textured floor is the texture's linear mean (within 2 %);
every emitter lights the side Mitsuba lights, into the room.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from render_scenes import use_render_variant  # noqa: E402
from xml_scenes import (CAMERA, FOV_DEG, HEIGHT, MIRRORED_EMITTERS, ROOM_HALF, ROOM_HEIGHT, WIDTH,  # noqa: E402
                        texture_pixels, write_room)

from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.mitsuba.lighting_spec import Environment, Lighting  # noqa: E402
from svlight.mitsuba.variant import is_jit_variant  # noqa: E402
from svlight.scenes.mitsuba_xml import load_xml_house  # noqa: E402
from svlight.scenes.record import Texture  # noqa: E402
from svlight.scenes.validate import validate_record  # noqa: E402
from svlight.scenes.procedural.walls import face_normals  # noqa: E402

SPP = 128


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    use_render_variant()
    if not is_jit_variant():
        pytest.skip("renders need a JIT variant")
    folder = tmp_path_factory.mktemp("xml") / "attic"
    user = write_room(folder)
    reference = write_room(folder, reference=True, name="reference.xml")
    return user, reference, load_xml_house(str(user))


def _mitsuba_render(path: Path, seed: int) -> np.ndarray:
    scene = mi.load_file(str(path), optimize=False)
    return np.asarray(mi.render(scene, spp=SPP, seed=seed), np.float64)[..., :3]


def test_ingest_ignores_render_settings_and_keeps_what_the_file_says(room) -> None:
    user, _, rec = room
    validate_record(rec, str(user))
    assert rec.house_id == "attic"  # <dir>/scene.xml is named after its folder
    assert "integrator svlight_missing_integrator" in rec.meta["ignored_settings"]
    (vp,) = rec.viewpoints
    np.testing.assert_allclose(vp.origin, CAMERA["origin"], atol=1e-5)
    assert vp.fov_deg == pytest.approx(FOV_DEG)
    s = {x.name: x for x in rec.shapes}
    assert s["cabinet"].label == "furniture"  # from the mesh file's stem
    unnamed_wall = rec.shapes[2]
    assert unnamed_wall.label == "wall"  # from its BSDF id 'wall_paint'
    np.testing.assert_allclose(s["ceiling"].reflectance, [0.6, 0.58, 0.55], atol=1e-6)  # $wall default
    floor = s["floor"]
    assert floor.material.base_color_texture in rec.textures and floor.uvs is not None and floor.normals is not None
    tex = rec.textures[floor.material.base_color_texture]
    assert tex.pixels.dtype == np.uint8 and tex.srgb
    np.testing.assert_array_equal(tex.pixels, texture_pixels())
    assert len(rec.textures) == 1  # the door uses the same image: stored once
    # The raw-uint8 averaging bug: the reflectance is the decoded linear mean, not clipped to 1.
    np.testing.assert_allclose(floor.reflectance, Texture.from_pixels(texture_pixels()).linear_mean(), atol=1e-6)
    assert s["ball"].material.kind == "plastic" and s["ball"].material.distribution == "ggx"
    assert s["metal_block"].material.kind == "conductor" and s["metal_block"].material.conductor == "Cu"
    table = s["side_table"].material
    assert table.kind == "principled" and table.metallic == pytest.approx(0.3) and table.roughness == pytest.approx(0.4)
    assert table.specular == pytest.approx(((1.4 - 1) / (1.4 + 1)) ** 2 / 0.08, rel=1e-5)  # Mitsuba's eta <-> specular
    glass = s["glass_ball"].material
    assert glass.kind == "dielectric" and glass.ior == pytest.approx(1.5046 / 1.000277, rel=1e-4)  # bk7 in air
    assert glass.base_color == (1.0, 1.0, 1.0) and s["glass_pane"].material.kind == "thin_dielectric"


def test_every_emitter_faces_where_mitsuba_emits_into_the_room(room) -> None:
    _, reference, rec = room
    mi.set_variant("scalar_rgb")
    try:
        scene = mi.load_file(str(reference), optimize=False)
        centre = np.array([0.0, ROOM_HEIGHT / 2, 0.0])
        emitters = [s for s in rec.shapes if s.is_emitter]
        assert {s.name for s in emitters} == set(MIRRORED_EMITTERS)
        for s in emitters:
            n = face_normals(s.vertices, s.faces)
            np.testing.assert_allclose(n, np.broadcast_to(MIRRORED_EMITTERS[s.name], n.shape), atol=1e-5)
            c = s.vertices.astype(np.float64).mean(axis=0)
            assert np.dot(n[0], centre - c) > 0, s.name  # lights the room
            for side, lit in ((1.0, True), (-1.0, False)):  # Mitsuba's own scene: radiance only on the front
                o = c + side * 0.05 * n[0]
                si = scene.ray_intersect(mi.Ray3f(mi.ScalarPoint3f(o), mi.ScalarVector3f(-side * n[0])))
                assert si.is_valid()
                radiance = np.asarray(si.emitter(scene).eval(si)) if si.emitter(scene) is not None else np.zeros(3)
                assert (float(np.max(radiance)) > 0) == lit, (s.name, side)
    finally:
        use_render_variant()


def test_own_camera_render_matches_mitsuba_load_file(room) -> None:
    _, reference, rec = room
    ref_a, ref_b = _mitsuba_render(reference, 1), _mitsuba_render(reference, 2)
    vp = rec.viewpoints[0]
    pose = {"origin": list(vp.origin), "target": list(vp.target), "up": list(vp.up), "fov_deg": vp.fov_deg}
    ours = render_camera(rec, pose, width=WIDTH, height=HEIGHT, spp=SPP, seed=3, aov_spp=4)["rgb"].astype(np.float64)
    assert ours.shape == ref_a.shape
    mean = ref_a.mean()
    assert ours.mean() == pytest.approx(mean, rel=0.02)
    assert ref_b.mean() == pytest.approx(mean, rel=0.02)  # the reference itself is converged this far
    noise = np.sqrt(np.mean((ref_b - ref_a) ** 2)) / mean
    error = np.sqrt(np.mean((ours - ref_a) ** 2)) / mean
    assert error < 1.15 * noise, (error, noise)


def test_albedo_aov_over_the_textured_floor_is_the_texture_linear_mean(room) -> None:
    _, _, rec = room
    floor = next(i for i, s in enumerate(rec.shapes) if s.name == "floor")
    others = [i for i in range(len(rec.shapes)) if i != floor]
    # Straight down from ROOM_HALF above the floor with a 90° view: the image is exactly the floor.
    pose = {"origin": [0.0, ROOM_HALF, 0.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 0.0, -1.0], "fov_deg": 90.0}
    sky_only = Lighting(removed_shapes=others, environment=Environment(kind="constant", radiance=(1.0, 1.0, 1.0)))
    out = render_camera(rec, pose, width=32, height=32, spp=1, aov_spp=64, lighting=sky_only)
    expected = np.array(Texture.from_pixels(texture_pixels()).linear_mean())
    np.testing.assert_allclose(out["albedo"].reshape(-1, 3).mean(axis=0), expected, rtol=0.02)
    raw_mean = texture_pixels().reshape(-1, 3).mean(axis=0) / 255.0  # what an undecoded texture would give
    assert np.all(np.abs(raw_mean - expected) / expected > 0.2)
