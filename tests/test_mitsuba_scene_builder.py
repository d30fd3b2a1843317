"""Record materials, textures, UVs and two-sided emitters as Mitsuba scenes."""

from __future__ import annotations

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from render_scenes import use_render_variant  # noqa: E402

from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.mitsuba.lighting_spec import Environment, Lighting  # noqa: E402
from svlight.mitsuba.scene_builder import (build_scene, material_bsdf_dict, shape_id,  # noqa: E402
                                          shape_index_from_id)
from svlight.mitsuba.variant import is_jit_variant  # noqa: E402
from svlight.scenes.record import MATERIAL_KINDS, Material, SceneRecord, Shape, Texture  # noqa: E402

SQUARE = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)  # facing +z
FACES = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)  # v up, as OBJ
SKY = Lighting(environment=Environment(kind="constant", radiance=(1.0, 1.0, 1.0)))


@pytest.fixture(scope="module", autouse=True)
def variant():
    use_render_variant()
    if not is_jit_variant():
        pytest.skip("renders need a JIT variant")


def _front(z: float = 2.0) -> dict:
    return {"origin": [0.0, 0.0, z], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov_deg": 40.0}


def test_ids_of_back_copies_map_to_their_shape() -> None:
    assert shape_index_from_id(shape_id(12)) == 12
    assert shape_index_from_id(shape_id(12) + "_back") == 12
    assert shape_index_from_id("foreign") == -1


def test_two_sided_emitter_lights_both_sides_one_sided_only_its_front() -> None:
    for two_sided, expect_back in ((False, False), (True, True)):
        panel = Shape("panel", "light", SQUARE, FACES, emission=(2.0, 2.0, 2.0), emitter_two_sided=two_sided)
        rec = SceneRecord("p", "mesh", [panel])
        front = render_camera(rec, _front(2.0), width=8, height=8, spp=4, aov_spp=1)["rgb"]
        back = render_camera(rec, _front(-2.0), width=8, height=8, spp=4, aov_spp=1)["rgb"]
        assert front[3:5, 3:5].mean() == pytest.approx(2.0, rel=1e-4)
        assert (back[3:5, 3:5].mean() == pytest.approx(2.0, rel=1e-4)) if expect_back else back.max() == 0.0
    scene = build_scene(rec)
    assert sorted(s.id() for s in scene.shapes()) == [shape_id(0), shape_id(0) + "_back"]


def test_texture_orientation_and_srgb_decoding_through_uvs() -> None:
    px = np.zeros((4, 1, 3), np.uint8)
    px[:2] = 255  # the top rows of the image white: v near 1 in OBJ convention
    px[2:] = 128
    tex = Texture.from_pixels(px)
    rec = SceneRecord("t", "mesh", [Shape("board", "wall", SQUARE, FACES, uvs=UV,
                                          material=Material(base_color=(1, 1, 1), base_color_texture=tex.key))])
    rec.add_texture(tex)
    pose = {**_front(1.0), "fov_deg": 60.0}
    albedo = render_camera(rec, pose, width=16, height=16, spp=1, aov_spp=16)["albedo"]
    top, bottom = albedo[1, 8, 0], albedo[14, 8, 0]  # rows between texels of one value
    assert top > 0.9 and bottom == pytest.approx(0.2158, abs=0.02)  # 128 sRGB is 0.2158 linear
    bsdf = build_scene(rec).shapes()[0].bsdf()
    assert np.asarray(mi.traverse(bsdf)["brdf_0.reflectance.data"]).dtype == np.uint8  # kept as Mitsuba stores it


def test_tinted_texture_albedo_is_tint_times_linear_mean() -> None:
    rng = np.random.default_rng(3)
    tex = Texture.from_pixels(rng.integers(0, 256, (8, 8, 3), dtype=np.uint8))
    tint = (0.5, 0.8, 1.0)
    uv = UV * 4  # whole repeats: the view's mean is the texel mean
    rec = SceneRecord("t", "mesh", [Shape("board", "wall", SQUARE, FACES, uvs=uv,
                                          material=Material(base_color=tint, base_color_texture=tex.key))])
    rec.add_texture(tex)
    pose = {**_front(1.0), "fov_deg": 90.0}  # exactly the square
    albedo = render_camera(rec, pose, width=32, height=32, spp=1, aov_spp=64, lighting=SKY)["albedo"]
    np.testing.assert_allclose(albedo.reshape(-1, 3).mean(axis=0), np.array(tint) * tex.linear_mean(), rtol=0.02)


@pytest.mark.parametrize("kind", MATERIAL_KINDS)
def test_every_material_kind_builds_and_renders(kind: str) -> None:
    for roughness, opacity in ((0.0, 1.0), (0.4, 0.5)):
        m = Material(kind, base_color=(0.9, 0.8, 0.7), roughness=roughness, opacity=opacity,
                     conductor="Au" if kind == "conductor" else "none")
        d = material_bsdf_dict(m)
        assert (d["type"] == "mask") == (opacity < 1)
        rec = SceneRecord("m", "mesh", [Shape("board", "wall", SQUARE, FACES, material=m)])
        rgb = render_camera(rec, _front(), width=8, height=8, spp=4, aov_spp=1, lighting=SKY)["rgb"]
        assert np.all(np.isfinite(rgb)) and rgb.max() > 0
    # A white diffuse in a white sky reflects exactly the sky: the diffuse mapping is energy-true.
    white = SceneRecord("w", "mesh", [Shape("board", "wall", SQUARE, FACES, material=Material(base_color=(1, 1, 1)))])
    rgb = render_camera(white, _front(), width=8, height=8, spp=64, aov_spp=1, lighting=SKY, max_depth=2)["rgb"]
    assert rgb[2:6, 2:6].mean() == pytest.approx(1.0, rel=0.02)


def test_shapes_with_equal_materials_share_one_bsdf_and_render_as_with_their_own(monkeypatch) -> None:
    """One BSDF per distinct description (a build's main cost) changes no pixel: BSDFs are pure functions."""
    from svlight.mitsuba import scene_builder

    grey, red = Material(base_color=(0.5, 0.5, 0.5)), Material(base_color=(0.8, 0.2, 0.2))
    shapes = [Shape(f"board{i}", "wall", SQUARE + np.float32([2.1 * i - 2.1, 0, 0]), FACES, material=m)
              for i, m in enumerate((grey, red, grey))]
    shapes.append(Shape("lamp", "light", SQUARE + np.float32([0, 0, 1.5]), FACES[:, ::-1], emission=(3.0,) * 3,
                        reflectance=(0.9, 0.9, 0.9)))
    rec = SceneRecord("s", "mesh", shapes)
    bsdf = {s.id(): s.bsdf() for s in build_scene(rec).shapes()}
    assert bsdf[shape_id(0)] is bsdf[shape_id(2)]
    assert bsdf[shape_id(1)] is not bsdf[shape_id(0)]
    assert bsdf[shape_id(3)] is not bsdf[shape_id(0)]  # the lamp's own reflectance: another BSDF
    pose = {"origin": [0.0, -1.5, 3.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov_deg": 70.0}
    shared = render_camera(rec, pose, width=16, height=12, spp=8, aov_spp=1, lighting=SKY, seed=3)["rgb"]
    monkeypatch.setattr(scene_builder.BsdfCache, "get", lambda self, description: mi.load_dict(description))
    own = {s.id(): s.bsdf() for s in build_scene(rec).shapes()}
    assert own[shape_id(0)] is not own[shape_id(2)]  # the patch gives every shape its own BSDF
    private = render_camera(rec, pose, width=16, height=12, spp=8, aov_spp=1, lighting=SKY, seed=3)["rgb"]
    assert shared.max() > 0
    np.testing.assert_array_equal(shared, private)


def test_bsdf_cache_keys_plain_values_by_value_and_objects_by_identity() -> None:
    from svlight.mitsuba.scene_builder import BsdfCache

    def diffuse(reflectance):
        return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": reflectance}}

    cache = BsdfCache()
    grey = cache.get(diffuse({"type": "rgb", "value": [0.5, 0.5, 0.5]}))
    assert cache.get(diffuse({"type": "rgb", "value": [0.5, 0.5, 0.5]})) is grey  # a new, equal dict
    assert cache.get(diffuse({"type": "rgb", "value": [0.5, 0.5, 0.51]})) is not grey
    assert cache.get({"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}) is not grey
    tex_a, tex_b = (mi.load_dict({"type": "checkerboard"}) for _ in range(2))  # equal content, two objects
    with_a = cache.get(diffuse(tex_a))
    assert cache.get(diffuse(tex_a)) is with_a and cache.get(diffuse(tex_b)) is not with_a
