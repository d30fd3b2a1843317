"""Per-scene light normalisation to the procedural exposure reference, and the choice of sky."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, lit_room, use_render_variant

from svlight.mitsuba.camera_render import render_camera
from svlight.placement.viewpoints import house_rooms, sample_viewpoints
from svlight.lighting.normalisation import (
    REFERENCE_E, REFERENCE_MEDIAN, choose_sky, normalisation_factor, openings_fraction, pilot_lighting, render_pilot,
    survey)
from svlight.lighting.value import Environment, Lighting, pool_sky, window_sky_scale
from svlight.mitsuba.scene_builder import build_scene
from svlight.imaging.tonemap import MIDDLE_GREY, exposure_stats


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _foreign(radiance: float):
    record = lit_room(radiance)
    record.rooms, record.source = [], "mesh"  # a foreign source: no rooms, its own units
    return record


def _median_at(record, factor: float, e: float = 300.0) -> float:
    """Median luminance over a few independent views, every emitter at ``factor * e``."""
    scene = build_scene(record)
    (_, region), = house_rooms(scene, record)
    poses = [p for p, _ in sample_viewpoints(scene, region, np.random.default_rng(11), 8, width=64, height=48) if p]
    emitter = np.array([s.is_emitter for s in record.shapes])
    lighting = Lighting(emitter_scales=np.where(emitter, factor * e, 1.0))
    meds = [exposure_stats(render_camera(record, p, width=64, height=48, spp=32, seed=5 + i, aov_spp=1,
                                         lighting=lighting)["rgb"])["median_luminance"]
            for i, p in enumerate(poses[:3])]
    return float(np.median(meds))


def test_absurd_units_land_near_the_target_after_normalisation():
    factors, medians = {}, {}
    for radiance in (0.12, 120.0):  # the procedural calibration's units, then x1000 (e.g. watts, not W/m^2/sr)
        record = _foreign(radiance)
        pilot = render_pilot(record, survey(record, np.random.default_rng(1), 4), width=48, spp=16, seed=3)
        assert len(pilot.poses) == 4 and len(pilot.per_view_median) == 4
        factors[radiance] = normalisation_factor(pilot.median_luminance)
        medians[radiance] = median = _median_at(record, factors[radiance])
        assert MIDDLE_GREY / 2 <= median <= MIDDLE_GREY * 2, (radiance, median)
    # Linear in the emitters: x1000 radiance gives a factor 1000x smaller (same seeds, same views).
    assert factors[0.12] / factors[120.0] == pytest.approx(1000.0, rel=1e-3)
    # Without normalisation (radiance is linear in the emitters) the x1000 scene is ~1000x too bright.
    assert medians[120.0] / factors[120.0] > 100 * MIDDLE_GREY


def test_factor_of_a_black_pilot_is_one():
    assert normalisation_factor(0.0) == 1.0 and normalisation_factor(float("nan")) == 1.0
    assert normalisation_factor(REFERENCE_MEDIAN * 4) == pytest.approx(0.25)


def test_openings_are_rays_that_leave_the_scene():
    closed = build_scene(box_room((0, 0, 0), (4, 2.6, 3)))
    assert openings_fraction(closed, [[2, 1.3, 1.5]]) == 0.0
    open_top = build_scene(box_room((0, 0, 0), (4, 2.6, 3)), Lighting(removed_shapes={3}))  # the ceiling is gone
    assert 0.1 < openings_fraction(open_top, [[2, 1.3, 1.5]]) < 0.5
    assert openings_fraction(closed, np.zeros((0, 3))) == 0.0


def test_choice_of_sky():
    kw = dict(n_windows=0, has_own_sky=True, openings=0.05, pool_size=3)
    assert choose_sky(**kw)[0] == "pool"  # the own sky is replaced through detected openings
    assert choose_sky(**{**kw, "openings": 0.0})[0] == "own"  # nothing for a panorama to shine through
    assert choose_sky(**kw, policy="keep") == ("own", "the source's sky is kept (lights.source_sky = keep)")
    assert choose_sky(**{**kw, "pool_size": 0})[0] == "own"
    assert choose_sky(**{**kw, "has_own_sky": False, "openings": 0.0, "n_windows": 2})[0] == "pool"
    assert choose_sky(**{**kw, "has_own_sky": False, "openings": 0.0})[0] == "none"
    with pytest.raises(ValueError, match="lights.source_sky"):
        choose_sky(**kw, policy="sometimes")


def test_environment_scaling_keeps_the_spec():
    const = Environment.from_spec({"type": "constant", "radiance": [1, 2, 3]}).scaled(0.5)
    assert const.radiance == (1.0, 2.0, 3.0) and const.scale == 0.5  # the radiance times the scale is rendered
    env = Environment.from_spec({"type": "envmap", "filename": "sky.exr", "scale": 2.0}).scaled(3.0)
    assert env == Environment(kind="envmap", path="sky.exr", scale=6.0)


def test_an_open_front_box_lit_by_the_pool_panorama_is_normalised_with_it():
    from render_scenes import open_front_box

    from svlight.placement.floor import scaled_floor_rules

    record = open_front_box(2.0, light_radiance=0.5)  # its lamp in its own units, weak against the sky
    sky = np.full((16, 32, 3), 8.0, np.float32)  # a bright overcast panorama, in the pool's units
    window_scale = 30.0
    rules = scaled_floor_rules(record.bbox())
    pilot = survey(record, np.random.default_rng(2), 6, rules=rules)
    assert len(pilot.poses) == 6 and pilot.openings_fraction > 0.01
    pilot_sky = pool_sky("", sky, 0.0, window_sky_scale(window_scale, emitters_at=REFERENCE_E))
    assert pilot_sky.scale == window_scale / REFERENCE_E
    render_pilot(record, pilot, pilot_lighting((), pilot_sky), width=48, spp=16, seed=4)
    factor = normalisation_factor(pilot.median_luminance)
    emitter = np.array([s.is_emitter for s in record.shapes])

    def median(sky_scale: float) -> float:
        lighting = Lighting(emitter_scales=np.where(emitter, factor * 300.0, 1.0),
                            environment=pool_sky("", sky, 0.0, sky_scale))
        meds = [exposure_stats(render_camera(record, p, width=48, height=36, spp=32, seed=9 + i, aov_spp=1,
                                             lighting=lighting)["rgb"])["median_luminance"]
                for i, p in enumerate(pilot.poses[:3])]
        return float(np.median(meds))

    # Emitters and the panorama both take the factor: the median lands on the target.
    assert MIDDLE_GREY / 2 <= median(window_sky_scale(window_scale, factor)) <= MIDDLE_GREY * 2
    # The panorama left at window_scale (emitters scaled alone) is far off it.
    assert median(window_scale) > 4 * MIDDLE_GREY
