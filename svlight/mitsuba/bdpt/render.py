"""Whole-image BDPT rendering: chunks of samples, the two passes, the two image blocks.

Camera-path estimates go to an image block with weight 1 per sample, as in Mitsuba's own
integrators (with a box filter, summed per pixel first with ``dr.block_sum``, so the
order of additions never depends on thread timing). Light-tracing splats (t = 1) go to a
separate accumulator (``splats``). One light subpath is traced per camera sample, so
N_light = pixels × spp and a pixel's light-tracing estimate is (Σ splats) / spp. The two
are merged by scaling the splats with (camera weight of the pixel) / spp before the film
divides by that weight, which is exact for any reconstruction filter.

JIT variants trace chunks of whole pixels (all their spp) so the light-vertex store stays
within a memory budget; each chunk seeds the sampler with a hash of (seed, chunk index).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from svlight.mitsuba.bdpt.camera import trace_camera_subpaths
from svlight.mitsuba.bdpt.config import BDPTConfig
from svlight.mitsuba.bdpt.light import LightSampling, trace_light_subpaths
from svlight.mitsuba.bdpt.splats import make_splats
from svlight.mitsuba.bdpt.vertices import BYTES_PER_VERTEX, make_vertex_store

STORE_BUDGET_BYTES = 512 * 2**20  # light-vertex store per chunk
STATE_BYTES_PER_SAMPLE = 512  # rays, sampler state, accumulators (rough)


def plan_chunks(pixels: int, spp: int, slots: int, budget_bytes: int | None = None) -> list[tuple[int, int]]:
    """(first sample, sample count) per chunk; whole pixels per chunk when spp fits."""
    budget_bytes = STORE_BUDGET_BYTES if budget_bytes is None else budget_bytes
    per_sample = max(slots, 1) * BYTES_PER_VERTEX + STATE_BYTES_PER_SAMPLE
    cap = max(budget_bytes // per_sample, 1)
    chunk = (cap // spp) * spp if cap >= spp else cap
    total = pixels * spp
    return [(start, min(chunk, total - start)) for start in range(0, total, chunk)]


def chunk_seed(seed: int, chunk: int) -> int:
    """A 32-bit seed per chunk (splitmix64 finaliser of seed and chunk index)."""
    if chunk == 0:
        return seed & 0xFFFFFFFF
    z = (seed * 0x9E3779B97F4A7C15 + chunk * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return (z ^ (z >> 31)) & 0xFFFFFFFF


def _shutter_time(sensor: mi.Sensor, sampler: mi.Sampler) -> Any:
    time = mi.Float(sensor.shutter_open())
    if sensor.shutter_open_time() > 0:
        time = time + sampler.next_1d() * sensor.shutter_open_time()
    return time


def _put_camera(cam_block, film, pos, pos_f, wavelengths, L, spp, count):
    """Camera estimates into the block; per-pixel sums first where the filter is a box."""
    box = film.rfilter().is_box_filter()
    if box and count % spp == 0:
        first_of_pixel = dr.arange(mi.UInt32, count // spp) * spp
        pixel_pos = mi.Vector2f(dr.gather(mi.Vector2i, pos, first_of_pixel))
        total = mi.Spectrum([dr.block_sum(L[c], spp) for c in range(3)])
        cam_block.put(pixel_pos, dr.zeros(mi.Color0f), total, float(spp), float(spp))
    else:
        cam_block.put(mi.Vector2f(pos) if box else pos_f, wavelengths, L, 1.0, 1.0)


def _one_chunk(scene, sensor, sampler, cfg, lights, first, count, spp, cam_block, splats):
    """Trace ``count`` samples starting at global sample index ``first``; JIT variants."""
    film = sensor.film()
    crop_size = film.crop_size()
    crop_offset = mi.Vector2i(film.crop_offset())
    lane = dr.arange(mi.UInt32, count)
    # Opaque: a literal offset would give every chunk its own kernels (one compile per chunk).
    pixel = (lane + dr.opaque(mi.UInt32, first)) // dr.opaque(mi.UInt32, spp)
    pos = mi.Vector2i(mi.Int32(pixel % crop_size[0]), mi.Int32(pixel // crop_size[0])) + crop_offset
    pos_f = mi.Vector2f(pos) + sampler.next_2d()
    pos_adj = (pos_f - mi.Vector2f(crop_offset)) / mi.ScalarVector2f(crop_size)
    aperture = sampler.next_2d() if sensor.needs_aperture_sample() else mi.Point2f(0.5)
    time = _shutter_time(sensor, sampler)
    ray, ray_weight = sensor.sample_ray_differential(time, 0.0, pos_adj, aperture)
    active = mi.Bool(True)

    store = make_vertex_store(count, cfg.light_vertices)
    n_light = mi.UInt32(0)
    if cfg.light_vertices > 0:
        n_light = trace_light_subpaths(scene, sensor, sampler, store, splats, cfg, lights, lane, time, active)
        sampler.schedule_state()
        dr.eval(n_light, store.arrays(), splats.arrays())

    L = trace_camera_subpaths(scene, sensor, sampler, ray, ray_weight, store, n_light, cfg, lights, lane, active)
    # One kernel for all channels: reductions of single channels would re-run the loop.
    sampler.schedule_state()
    dr.eval(L)
    _put_camera(cam_block, film, pos, pos_f, ray.wavelengths, L, spp, count)
    sampler.schedule_state()
    dr.eval(cam_block.tensor(), splats.arrays())


def _scalar_samples(scene, sensor, sampler, cfg, lights, spp, cam_block, splats):
    """The scalar variant: one sample at a time, in pixel order."""
    film = sensor.film()
    crop_size = film.crop_size()
    crop_offset = film.crop_offset()
    store = make_vertex_store(1, cfg.light_vertices)
    box = film.rfilter().is_box_filter()
    for y in range(crop_size[1]):
        for x in range(crop_size[0]):
            for _ in range(spp):
                pos = mi.Vector2f(x + crop_offset[0], y + crop_offset[1])
                pos_f = pos + sampler.next_2d()
                pos_adj = mi.Vector2f((pos_f[0] - crop_offset[0]) / crop_size[0], (pos_f[1] - crop_offset[1]) / crop_size[1])
                aperture = sampler.next_2d() if sensor.needs_aperture_sample() else mi.Point2f(0.5)
                time = _shutter_time(sensor, sampler)
                ray, ray_weight = sensor.sample_ray_differential(time, 0.0, pos_adj, aperture)
                store.clear()
                n_light = 0
                if cfg.light_vertices > 0:
                    n_light = trace_light_subpaths(scene, sensor, sampler, store, splats, cfg, lights, 0, time, True)
                L = trace_camera_subpaths(scene, sensor, sampler, ray, ray_weight, store, n_light, cfg, lights, 0, True)
                cam_block.put(pos if box else pos_f, ray.wavelengths, L, 1.0, 1.0)
                sampler.advance()


def _merge_blocks(film: mi.Film, cam_block: mi.ImageBlock, splats: Any, spp: int) -> mi.ImageBlock:
    """Camera block plus splats scaled by camera weight / spp (see the module docstring)."""
    cam = cam_block.tensor()
    shape = tuple(cam.shape)
    channels = shape[2]
    cam_a = cam.array
    light_a = splats.as_block_layout(channels)
    if dr.is_jit_v(mi.Float):
        idx = dr.arange(mi.UInt32, dr.width(cam_a))
        w = dr.gather(type(cam_a), cam_a, (idx // channels) * channels + (channels - 1))
        merged = cam_a + light_a * w / spp
    else:
        merged = type(cam_a)(cam_a)
        for i in range(len(cam_a)):
            merged[i] = cam_a[i] + light_a[i] * cam_a[(i // channels) * channels + channels - 1] / spp
    return mi.ImageBlock(
        type(cam)(merged, shape),
        cam_block.offset(),
        film.rfilter(),
        border=cam_block.has_border(),
        normalize=cam_block.normalize(),
    )


def render_bdpt(
    scene: mi.Scene,
    sensor: mi.Sensor,
    seed: int,
    spp: int,
    cfg: BDPTConfig,
    develop: bool = True,
) -> mi.TensorXf:
    """Render ``sensor`` with BDPT; returns the developed film (empty tensor if not ``develop``)."""
    film = sensor.film()
    sampler = sensor.sampler().clone()
    if spp:
        sampler.set_sample_count(spp)
    spp = sampler.sample_count()
    film.prepare([])
    cam_block = film.create_block()
    splats = make_splats(film)
    if cfg.max_depth > 0 and scene.emitters():
        lights = LightSampling.of_scene(scene)
        crop = film.crop_size()
        if dr.is_jit_v(mi.Float):
            for c, (first, count) in enumerate(plan_chunks(int(crop[0]) * int(crop[1]), spp, cfg.light_vertices)):
                sampler.set_samples_per_wavefront(spp if count % spp == 0 else 1)
                sampler.seed(chunk_seed(seed, c), count)
                _one_chunk(scene, sensor, sampler, cfg, lights, first, count, spp, cam_block, splats)
        else:
            sampler.seed(seed & 0xFFFFFFFF)
            _scalar_samples(scene, sensor, sampler, cfg, lights, spp, cam_block, splats)
    film.put_block(_merge_blocks(film, cam_block, splats, spp))
    if not develop:
        return mi.TensorXf()
    return film.develop()
