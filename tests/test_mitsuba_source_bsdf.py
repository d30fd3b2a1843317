"""A source BSDF description back into Mitsuba: bitmaps from the record by key, spectra, shared textures."""

from __future__ import annotations

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from svlight.mitsuba.source_bsdf import source_bsdf_dict  # noqa: E402
from svlight.scenes.record import Texture  # noqa: E402


@pytest.fixture(autouse=True)
def variant():
    if mi.variant() is None:
        mi.set_variant("scalar_rgb")


def _texture() -> Texture:
    px = np.arange(4 * 2 * 3, dtype=np.uint8).reshape(4, 2, 3) * 10
    return Texture.from_pixels(px, srgb=True)


def test_bitmaps_come_from_the_record_and_are_shared_within_one_build() -> None:
    tex = _texture()
    desc = {"type": "twosided", "bsdf_0": {"type": "roughplastic", "alpha": 0.2, "diffuse_reflectance": {
        "type": "bitmap", "texture": tex.key, "filter_type": "nearest", "to_uv": [[2, 0, 0.5], [0, 3, 0], [0, 0, 1]]}}}
    cache: dict = {}
    a = source_bsdf_dict(desc, {tex.key: tex}, cache)
    b = source_bsdf_dict(desc, {tex.key: tex}, cache)
    assert a["bsdf_0"]["diffuse_reflectance"] is b["bsdf_0"]["diffuse_reflectance"]  # one texture per build
    params = mi.traverse(mi.load_dict(a))
    np.testing.assert_array_equal(np.asarray(params["brdf_0.diffuse_reflectance.data"]), tex.pixels)
    np.testing.assert_allclose(np.asarray(params["brdf_0.diffuse_reflectance.to_uv"].matrix),
                               [[2, 0, 0.5], [0, 3, 0], [0, 0, 1]])
    assert desc["bsdf_0"]["diffuse_reflectance"]["texture"] == tex.key  # the description is not changed


def test_spectra_and_rgb_values_are_rebuilt_as_mitsuba_reads_the_file() -> None:
    desc = {"type": "diffuse", "reflectance": {"type": "spectrum", "value": [[400, 0.1], [500, 0.4], [700, 0.6]]}}
    from_desc = mi.traverse(mi.load_dict(source_bsdf_dict(desc, {})))["reflectance.value"]
    from_xml = mi.traverse(mi.load_string(
        '<bsdf version="3.0.0" type="diffuse"><spectrum name="reflectance" value="400:0.1, 500:0.4, 700:0.6"/>'
        '</bsdf>'))["reflectance.value"]
    np.testing.assert_allclose(np.asarray(from_desc), np.asarray(from_xml))


def test_a_texture_key_missing_from_the_record_is_an_error_naming_it() -> None:
    with pytest.raises(ValueError, match="'abc' is not in the record"):
        source_bsdf_dict({"type": "diffuse", "reflectance": {"type": "bitmap", "texture": "abc"}}, {})
