"""Mesh-file houses rendered: the albedo AOV over a textured floor is Kd (or the base colour) x the
texture's linear mean, and the OBJ / glTF emitters light the room, not the ceiling above them."""

from __future__ import annotations


import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from mesh_fixtures import FLOOR_TEXTURE, H, srgb_mean, write_glb_room, write_obj_room  # noqa: E402
from render_scenes import use_render_variant  # noqa: E402

from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.mitsuba.lighting_spec import Environment, Lighting  # noqa: E402
from svlight.mitsuba.variant import is_jit_variant  # noqa: E402
from svlight.scenes.meshfile import load_mesh_house  # noqa: E402


@pytest.fixture(scope="module", params=["obj", "glb"])
def house(request, tmp_path_factory):
    use_render_variant()
    if not is_jit_variant():
        pytest.skip("renders need a JIT variant")
    tmp = tmp_path_factory.mktemp(request.param)
    path = write_obj_room(tmp) if request.param == "obj" else write_glb_room(tmp / "room.glb")
    return load_mesh_house(path)


def test_albedo_aov_over_the_textured_floor_is_the_factor_times_the_texture_mean(house) -> None:
    floor = next(i for i, s in enumerate(house.shapes) if s.label == "floor")
    base = np.asarray(house.shapes[floor].material.base_color)
    others = [i for i in range(len(house.shapes)) if i != floor]
    # 1 m above the 4 x 3 m floor's centre, looking down with a 90° field: the image is all floor.
    pose = {"origin": [2.0, 1.0, 1.5], "target": [2.0, 0.0, 1.5], "up": [0.0, 0.0, -1.0], "fov_deg": 90.0}
    sky_only = Lighting(removed_shapes=others, environment=Environment(kind="constant", radiance=(1.0, 1.0, 1.0)))
    out = render_camera(house, pose, width=16, height=16, spp=1, aov_spp=64, lighting=sky_only)
    albedo = out["albedo"].reshape(-1, 3).mean(axis=0)
    # The view covers x in [1, 3], z in [0.5, 2.5]: u from 1/4 to 3/4 and v from 1/6 to 5/6 of an image
    # whose top half is red and bottom half blue, so both halves are seen equally.
    np.testing.assert_allclose(albedo, base * srgb_mean(FLOOR_TEXTURE), rtol=0.02)


def test_emitters_light_the_room_below_them(house) -> None:
    lamp = next(i for i, s in enumerate(house.shapes) if s.is_emitter)
    others = [i for i in range(len(house.shapes)) if i != lamp]
    below = {"origin": [2.0, 1.0, 1.5], "target": [2.0, H, 1.5], "up": [0.0, 0.0, 1.0], "fov_deg": 30.0}
    above = {"origin": [2.0, H + 1.0, 1.5], "target": [2.0, 0.0, 1.5], "up": [0.0, 0.0, 1.0], "fov_deg": 30.0}
    lamp_only = Lighting(removed_shapes=others)
    seen_below = render_camera(house, below, width=8, height=8, spp=4, aov_spp=1, lighting=lamp_only)["rgb"]
    seen_above = render_camera(house, above, width=8, height=8, spp=4, aov_spp=1, lighting=lamp_only)["rgb"]
    radiance = np.asarray(house.shapes[lamp].emission)
    np.testing.assert_allclose(seen_below.reshape(-1, 3).mean(0), radiance, rtol=0.05)
    assert seen_above.max() < 1e-4 * radiance.max()  # one-sided: nothing leaves the back
