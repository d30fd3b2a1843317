"""The scene record: materials, normals, UVs and textures round-trip through arrays + attrs and a Zarr store."""

from __future__ import annotations

import json

import numpy as np
import pytest

from svlight.storage.store import Store
from svlight.scenes.record import Material, SceneRecord, Shape, Texture, srgb_to_linear


def _quad(y: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[0, y, 0], [1, y, 0], [1, y, 1], [0, y, 1]], np.float32)
    f = np.array([[0, 2, 1], [0, 3, 2]], np.int32)
    return v, f


def _plain_record() -> SceneRecord:
    v, f = _quad()
    return SceneRecord("h", "procedural", [Shape("floor", "floor", v, f, (0.3, 0.4, 0.5)),
                                           Shape("lamp", "light", v + 1, f, emission=(5.0, 5.0, 5.0))])


def _rich_record() -> SceneRecord:
    rng = np.random.default_rng(0)
    tex = Texture.from_pixels(rng.integers(0, 256, (4, 6, 3), dtype=np.uint8))
    hdr = Texture.from_pixels(rng.random((2, 3, 1)).astype(np.float32))
    v, f = _quad()
    n = np.tile(np.array([[0, 1, 0]], np.float32), (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    rec = SceneRecord("h", "mitsuba_xml", [
        Shape("a", "floor", v, f, normals=n, uvs=uv,
              material=Material(base_color=(1, 1, 1), base_color_texture=tex.key, name="wood")),
        Shape("b", "wall", v + 2, f),  # no normals / uvs / material between two shapes that have them
        Shape("c", "furniture", v + 3, f, uvs=uv * 2,
              material=Material("conductor", conductor="Au", roughness=0.2)),
        Shape("d", "window", v + 4, f, normals=-n,
              material=Material("thin_dielectric", ior=1.52, base_color_texture=tex.key)),
        Shape("e", "light", v + 5, f, emission=(3, 2, 1), emitter_two_sided=True,
              material=Material("principled", metallic=0.7, specular=0.3, base_color_texture=hdr.key)),
    ])
    rec.add_texture(tex)
    rec.add_texture(tex)  # stored once however often it is added
    rec.add_texture(hdr)
    return rec


def _same(a: SceneRecord, b: SceneRecord) -> None:
    assert len(a.shapes) == len(b.shapes)
    for s, t in zip(a.shapes, b.shapes):
        assert (s.name, s.label, s.room, s.material, s.emitter_two_sided) == \
               (t.name, t.label, t.room, t.material, t.emitter_two_sided)
        np.testing.assert_array_equal(s.vertices, t.vertices)
        np.testing.assert_array_equal(s.faces, t.faces)
        assert np.allclose(s.reflectance, t.reflectance) and np.allclose(s.emission, t.emission)
        for name in ("normals", "uvs"):
            x, y = getattr(s, name), getattr(t, name)
            assert (x is None) == (y is None), (s.name, name)
            if x is not None:
                np.testing.assert_array_equal(x, y)
    assert sorted(a.textures) == sorted(b.textures)
    for k in a.textures:
        assert a.textures[k].srgb == b.textures[k].srgb
        assert a.textures[k].pixels.dtype == b.textures[k].pixels.dtype
        np.testing.assert_array_equal(a.textures[k].pixels, b.textures[k].pixels)


def test_rich_record_round_trips_in_memory_and_through_zarr(tmp_path):
    rec = _rich_record()
    arrays, attrs = rec.to_arrays()
    assert sum(k.startswith("texture_") for k in arrays) == 2
    _same(rec, SceneRecord.from_arrays(arrays, json.loads(json.dumps(attrs))))
    store = Store(str(tmp_path))
    store.write_arrays("ingest/x.zarr", arrays, attrs, item_arrays=())
    back = SceneRecord.from_arrays(store.read_arrays("ingest/x.zarr"), store.read_attrs("ingest/x.zarr"))
    _same(rec, back)


def test_record_without_new_fields_serializes_as_before():
    arrays, attrs = _plain_record().to_arrays()
    assert sorted(arrays) == ["emission", "faces", "reflectance", "shape_face_count", "shape_vertex_count",
                              "vertices"]
    assert sorted(attrs) == ["environment", "house_id", "meta", "rooms", "shapes", "source", "viewpoints"]
    assert attrs["shapes"][0] == {"name": "floor", "label": "floor", "room": -1}
    back = SceneRecord.from_arrays(arrays, attrs)
    assert all(s.material is None and s.normals is None and s.uvs is None for s in back.shapes)
    assert back.textures == {}


def test_texture_key_is_content_hash_and_linear_mean_decodes_srgb():
    px = np.full((2, 2, 3), 128, np.uint8)
    a, b = Texture.from_pixels(px), Texture.from_pixels(px.copy())
    assert a.key == b.key and len(a.key) >= 16
    assert Texture.from_pixels(px, srgb=False).key != a.key  # same bytes, other meaning
    assert Texture.from_pixels(px[:, :1]).key != a.key
    # 128/255 sRGB is 0.2158 linear, not the 0.502 a raw average gives
    assert a.linear_mean() == pytest.approx((0.21586,) * 3, abs=1e-4)
    assert Texture.from_pixels(px, srgb=False).linear_mean() == pytest.approx((128 / 255,) * 3)
    grey = Texture.from_pixels(np.array([[0, 255]], np.uint8))
    assert grey.pixels.shape == (1, 2, 1) and grey.linear_mean() == pytest.approx((0.5,) * 3)
    rgba = Texture.from_pixels(np.dstack([px, np.zeros((2, 2), np.uint8)]))
    assert rgba.linear_mean() == pytest.approx(a.linear_mean())  # alpha does not enter the colour
    assert srgb_to_linear(np.array([0.0, 1.0])).tolist() == pytest.approx([0.0, 1.0])


def test_bad_inputs_are_refused_with_a_reason():
    with pytest.raises(ValueError, match="kind 'velvet'"):
        Material("velvet")
    with pytest.raises(ValueError, match="C in 1, 3, 4"):
        Texture.from_pixels(np.zeros((2, 2, 2), np.uint8))
    v, f = _quad()
    rec = SceneRecord("h", "mesh", [Shape("a", "wall", v, f, uvs=np.zeros((3, 2), np.float32))])
    with pytest.raises(ValueError, match="shape 'a': 3 uvs for 4 vertices"):
        rec.to_arrays()
    rec = SceneRecord("h", "mesh", [Shape("a", "wall", v, f, material=Material(base_color_texture="abc"))])
    with pytest.raises(ValueError, match="not in the record: abc"):
        rec.to_arrays()


def test_source_bsdf_round_trips_and_its_textures_must_be_in_the_record(tmp_path):
    rec = _plain_record()
    tex = Texture.from_pixels(np.full((2, 2, 3), 90, np.uint8))
    rec.shapes[0].source_bsdf = {"type": "twosided", "bsdf_0": {"type": "roughplastic", "alpha": 0.15,
                                 "diffuse_reflectance": {"type": "bitmap", "texture": tex.key, "raw": False}}}
    with pytest.raises(ValueError, match=tex.key):
        rec.to_arrays()  # a description's texture is checked like a material's
    rec.add_texture(tex)
    arrays, attrs = rec.to_arrays()
    store = Store(str(tmp_path))
    store.write_arrays("ingest/x.zarr", arrays, attrs, item_arrays=())
    back = SceneRecord.from_arrays(store.read_arrays("ingest/x.zarr"), store.read_attrs("ingest/x.zarr"))
    assert back.shapes[0].source_bsdf == rec.shapes[0].source_bsdf and tex.key in back.textures
    assert all(s.source_bsdf is None for s in back.shapes[1:])
