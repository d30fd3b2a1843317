"""Probe light and depth cubemaps: furnace test, analytic depth, one-load rendering of 4 probes,
adaptive (SH-converged) sampling."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, lit_room, tilted_frame, use_render_variant

from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.mitsuba.errors import RenderError
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.probe_render import (probe_depth, probe_depths, render_cubemap, render_cubemap_adaptive,
                                         render_probe, render_probes, render_probes_adaptive)
from svlight.mitsuba.raycast import cast_rays
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import cubemap_sensor
from svlight.sh.convergence import StopRule, round_seed
from svlight.sh.projection import project_cubemap

LO, HI = np.array([0.0, 0.0, 0.0]), np.array([4.0, 2.6, 3.0])


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


@pytest.mark.parametrize("albedo", [0.5, 0.8])
def test_furnace_closed_room_gives_le_over_one_minus_rho(albedo):
    """Uniform emission Le and albedo ρ on every wall: radiance Le / (1 - ρ) everywhere."""
    le = 0.7
    room = box_room(LO, HI, reflectance=(albedo,) * 3, emission=(le,) * 3)
    light, _ = render_probe(build_scene(room), [1.1, 0.9, 2.2], tilted_frame(), n=8, spp=64, seed=5, max_depth=-1)
    expected = le / (1.0 - albedo)
    weights = texel_solid_angles(8)[..., None]
    mean = float((light * weights).sum() / (weights.sum() * 3))
    assert abs(mean - expected) < 0.015 * expected
    assert np.all(np.abs(light - expected) < 0.5 * expected)


def _box_distances(position, directions):
    t_hi = (HI - position) / np.where(directions > 0, directions, np.inf)
    t_lo = (LO - position) / np.where(directions < 0, directions, -np.inf)
    return np.minimum(np.where(directions > 0, t_hi, np.inf), np.where(directions < 0, t_lo, np.inf)).min(axis=-1)


def test_depth_probe_matches_box_distances_per_texel():
    p = np.array([1.0, 1.2, 0.8])
    frame = tilted_frame(-50.0, 15.0)
    depth = probe_depth(build_scene(box_room(LO, HI)), p, frame, n=12)
    expected = _box_distances(p, texel_directions(12) @ frame.T)
    assert depth.shape == (6, 12, 12) and depth.dtype == np.float32
    np.testing.assert_allclose(depth, expected, rtol=1e-5, atol=1e-5)


def test_depth_misses_get_the_far_value():
    """Without the ceiling (shape 3) every upward texel sees nothing."""
    p = np.array([2.0, 1.0, 1.5])
    depth = probe_depth(build_scene(box_room(LO, HI), Lighting(removed_shapes={3})), p, np.eye(3), n=8, far=33.0)
    up = (texel_directions(8) @ np.eye(3))[..., 1]
    expected = _box_distances(p, texel_directions(8))
    ceiling = (HI[1] - p[1]) / np.where(up > 0, up, 1.0)
    escapes = (up > 0) & np.isclose(expected, ceiling)
    assert escapes.sum() > 64
    np.testing.assert_allclose(depth[escapes], 33.0)
    np.testing.assert_allclose(depth[~escapes], expected[~escapes], rtol=1e-5)


def test_batched_depths_are_the_per_probe_full_casts_bit_for_bit():
    """All probes' texels in one depth-only cast give each probe's full ``cast_rays`` depth, misses at ``far``."""
    scene = build_scene(box_room(LO, HI), Lighting(removed_shapes={3}))
    probes = [(np.array([1.0, 1.2, 0.8]), tilted_frame(-50.0, 15.0)), (np.array([3.1, 2.0, 2.2]), np.eye(3)),
              (np.array([0.4, 0.3, 2.9]), tilted_frame(170.0, -35.0))]
    depths = probe_depths(scene, probes, n=10, far=25.0)
    assert depths.shape == (3, 6, 10, 10) and depths.dtype == np.float32
    for (p, frame), depth in zip(probes, depths):
        hits = cast_rays(scene, p[None], texel_directions(10).reshape(-1, 3) @ frame.T)
        np.testing.assert_array_equal(depth, np.where(hits.hit, hits.t, 25.0).reshape(6, 10, 10).astype(np.float32))
    assert np.any(depths == 25.0) and np.any(depths < 25.0)
    assert probe_depths(scene, [], n=4).shape == (0, 6, 4, 4)


def test_render_probes_loads_once_and_matches_single_probe_renders():
    room = lit_room(20.0)
    probes = [(np.array([1.0, 1.0, 1.0]), tilted_frame()), (np.array([3.5, 1.6, 2.5]), tilted_frame(120.0, 5.0))]
    batch = render_probes(room, probes, n=8, spp=16, seed=[11, 12])
    scene = build_scene(room)
    for (pos, frame), (light, depth), seed in zip(probes, batch, [11, 12]):
        single_light, single_depth = render_probe(scene, pos, frame, n=8, spp=16, seed=seed)
        assert light.shape == (6, 8, 8, 3) and light.dtype == np.float32
        np.testing.assert_array_equal(depth, single_depth)
        np.testing.assert_array_equal(light, single_light)  # same seed, same samples
        assert light.mean() > 0.01


def test_nan_in_a_render_is_a_render_error(monkeypatch):
    import mitsuba as mi

    real = mi.render
    monkeypatch.setattr(mi, "render", lambda *a, **k: np.asarray(real(*a, **k)) * np.nan)
    with pytest.raises(RenderError, match="NaN/Inf in probe light"):
        render_probe(build_scene(box_room(LO, HI, emission=(1, 1, 1))), [1, 1, 1], np.eye(3), n=4, spp=1)


def _lit_scene(n=8):
    return build_scene(lit_room(20.0), sensors=[cubemap_sensor([2.0, 1.2, 2.0], tilted_frame(), n, 8, 0)])


def test_adaptive_probe_stops_at_tolerance_and_records_spp_and_error():
    scene = _lit_scene()
    rule = StopRule(round_spp=8, min_rounds=3, max_spp=512, tol_l2=0.02, tol_l5=0.04)
    got = render_cubemap_adaptive(scene, 0, seed=5, rule=rule)
    assert got.converged and got.error_l2 <= 0.02 and got.error_l5 <= 0.04
    assert got.spp == 8 * got.rounds and 3 <= got.rounds < 64
    # the rounds' mean is the estimate: the same rounds rendered one by one give the same cubemap
    rounds = [render_cubemap(scene, 0, 8, round_seed(5, r)) for r in range(got.rounds)]
    np.testing.assert_array_equal(got.light, (np.sum(np.asarray(rounds, np.float64), axis=0) / got.rounds)
                                  .astype(np.float32))
    # and the reported error is an honest one: an 8x longer render agrees within ~3 standard errors
    ref = project_cubemap(render_cubemap(scene, 0, 8 * got.spp, 99), 5)
    err = np.linalg.norm(project_cubemap(got.light, 5) - ref) / np.linalg.norm(ref)
    assert err < 3.0 * got.error_l5


def test_adaptive_probe_stops_at_max_spp_when_the_tolerance_is_out_of_reach():
    got = render_cubemap_adaptive(_lit_scene(), 0, seed=5, rule=StopRule(round_spp=4, min_rounds=2, max_spp=16,
                                                                         tol_l2=1e-6, tol_l5=1e-6))
    assert not got.converged and got.spp == 16 and got.rounds == 4 and got.error_l5 > 1e-6


def test_adaptive_furnace_gives_le_over_one_minus_rho():
    room = box_room(LO, HI, reflectance=(0.5,) * 3, emission=(0.7,) * 3)
    rule = StopRule(round_spp=8, min_rounds=2, max_spp=256, tol_l2=0.01, tol_l5=0.02)
    (got, depth), = render_probes_adaptive(room, [(np.array([1.1, 0.9, 2.2]), tilted_frame())], rule, n=8, seed=2)
    weights = texel_solid_angles(8)[..., None]
    assert float((got.light * weights).sum() / (weights.sum() * 3)) == pytest.approx(1.4, rel=0.015)
    assert depth.shape == (6, 8, 8) and got.light.shape == (6, 8, 8, 3)
