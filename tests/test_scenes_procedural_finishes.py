"""The homes palette: shared textures tinted to the wanted albedo, glossy and matte kinds."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.scenes.procedural.finishes import TextureBank, floor_finish, house_palette, textured
from svlight.scenes.record import MATERIAL_KINDS


def test_a_texture_kind_is_made_once_and_tinted_to_the_albedo() -> None:
    bank = TextureBank(np.random.default_rng(0))
    a = textured(bank, "diffuse", "plaster", (0.6, 0.5, 0.4), 1.0)
    b = textured(bank, "diffuse", "plaster", (0.2, 0.3, 0.7), 1.0)
    assert a.texture is b.texture and a.material.base_color_texture == a.texture.key
    np.testing.assert_allclose(a.reflectance(), (0.6, 0.5, 0.4), rtol=1e-4)
    np.testing.assert_allclose(b.reflectance(), (0.2, 0.3, 0.7), rtol=1e-4)
    # No texel's albedo above 0.95, however bright the wanted colour.
    c = textured(bank, "diffuse", "tiles", (0.95, 0.95, 0.95), 1.0)
    peak = (c.texture.linear()[:, :, :3] * np.array(c.material.base_color)).max()
    assert peak <= 0.95 + 1e-4


def test_palette_has_glossy_and_matte_kinds_and_valid_materials() -> None:
    pal = house_palette(np.random.default_rng(1), TextureBank(np.random.default_rng(2)))
    kinds = {f.material.kind for f in pal.values()}
    assert {"diffuse", "plastic", "principled", "conductor", "thin_dielectric"} <= kinds <= set(MATERIAL_KINDS)
    assert pal["metal"].material.conductor != "none" and pal["ceramic"].material.roughness == 0.0
    assert all(0.0 <= f.material.roughness <= 1.0 for f in pal.values())
    assert pal["glass"].reflectance() == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("room", ["living", "bedroom", "dining", "study"])
def test_floors_are_planks_tiles_or_carpet(room: str) -> None:
    bank = TextureBank(np.random.default_rng(0))
    names = {floor_finish(np.random.default_rng(s), bank, room).material.name for s in range(40)}
    assert names <= {"wood_planks", "tiles", "carpet"} and "wood_planks" in names
    varnish = floor_finish(np.random.default_rng(5), bank, "living")
    if varnish.material.name == "wood_planks":
        assert varnish.material.kind == "plastic" and varnish.material.roughness <= 0.35
