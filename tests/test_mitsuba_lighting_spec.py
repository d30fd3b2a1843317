"""The Lighting value the scene builder takes: per-shape scales, removed emitters and shapes, a typed sky."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from render_scenes import lit_room, use_render_variant

from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.mitsuba.scene_builder import build_scene, mitsuba_scene_dict, shape_id


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _lamp(record) -> int:
    return next(i for i, s in enumerate(record.shapes) if s.is_emitter)


def test_the_default_is_the_record_as_it_is() -> None:
    assert Lighting().shape_scales(3).tolist() == [1.0, 1.0, 1.0]
    assert Lighting().environment is None and not Lighting().portals


def test_removed_emitters_emit_nothing_and_keep_their_geometry() -> None:
    room = lit_room(10.0)
    lamp = _lamp(room)
    scales = np.full(len(room.shapes), 250.0, np.float32)
    d = mitsuba_scene_dict(room, Lighting(emitter_scales=scales))
    assert d[shape_id(lamp)].emitter() is not None
    off = build_scene(room, Lighting(emitter_scales=scales, removed_emitters={lamp}))
    ids = {s.id(): s for s in off.shapes()}
    assert shape_id(lamp) in ids and ids[shape_id(lamp)].emitter() is None  # the geometry stays
    assert len(off.emitters()) == 0
    gone = build_scene(room, Lighting(removed_shapes={lamp}))
    assert shape_id(lamp) not in {s.id() for s in gone.shapes()}


def test_scales_are_checked_against_the_record() -> None:
    room = lit_room(10.0)
    with pytest.raises(ValueError, match=f"emitter_scales has 2 entries for {len(room.shapes)} shapes"):
        build_scene(room, Lighting(emitter_scales=[1.0, 2.0]))
    with pytest.raises(ValueError, match="removed_emitters"):
        build_scene(room, Lighting(removed_emitters={len(room.shapes)}))
    with pytest.raises(ValueError, match="finite and >= 0"):
        Lighting(emitter_scales=[1.0, -1.0])


def test_stored_float32_scales_reach_the_renderer_exactly() -> None:
    stored = np.array([0.1, 123.456, 1e-7], np.float32)  # none of them is a float64 exactly
    got = Lighting(emitter_scales=stored).shape_scales(3)
    assert got.dtype == np.float64 and np.array_equal(got, stored.astype(np.float64))


def test_the_value_is_frozen_and_extends_by_replace() -> None:
    lit = Lighting(removed_emitters=[2, 2, 5])
    assert lit.removed_emitters == frozenset({2, 5})
    with pytest.raises(dataclasses.FrozenInstanceError):
        lit.portals = True  # type: ignore[misc]
    on = lit.with_portals(True, env_fraction=0.3)
    assert on.portals and on.portal_env_fraction == 0.3 and not lit.portals
    assert hash(on) != hash(lit) and on == dataclasses.replace(lit, portals=True, portal_env_fraction=0.3)


def test_ingested_sky_specs_become_typed_environments() -> None:
    to_world = np.eye(4)
    env = Environment.from_spec({"type": "envmap", "filename": "/x/sky.exr", "scale": 2.0,
                                 "to_world": to_world.tolist(), "params": {"scale": 2.0}})
    assert (env.kind, env.path, env.scale, env.to_world) == ("envmap", "/x/sky.exr", 2.0, tuple(np.eye(4).ravel()))
    const = Environment.from_spec({"type": "constant", "radiance": [1, 2, 3], "scale": 9.0})
    assert const.radiance == (1.0, 2.0, 3.0) and const.scale == 1.0  # ingest folds a constant's scale into it
    assert const.scaled(0.5).scale == 0.5 and const.scaled(0.5).radiance == const.radiance
    sun = Environment.from_spec({"type": "sunsky", "params": {}})  # kept as data ...
    with pytest.raises(ValueError, match="unsupported environment 'sunsky'"):  # ... refused when built
        build_scene(lit_room(), Lighting(environment=sun))
    with pytest.raises(ValueError, match="4x4"):
        Environment(kind="envmap", path="a.exr", to_world=(1.0, 0.0))


def test_a_constant_sky_renders_its_radiance_times_its_scale() -> None:
    sky = Environment(kind="constant", radiance=(0.1, 0.2, 0.3), scale=4.0)
    emitter = build_scene(lit_room(), Lighting(environment=sky)).environment()
    import mitsuba as mi

    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(0.0, -1.0, 0.0)
    np.testing.assert_allclose(np.array(emitter.eval(si)).ravel()[:3], [0.4, 0.8, 1.2], rtol=1e-6)
