"""The light pass of BDPT: light subpaths, stored per vertex, and their t = 1 splats.

Light subpaths start on an area emitter (uniform position from the emitter's shape,
cosine-weighted direction) or, for emitters at infinity (envmap, constant, sunsky), with
a direction from the environment's own distribution and a point on the disk of the
scene's bounding sphere facing that direction (parallel rays). An environment seen through
window portals (``svlight.mitsuba.portal_emitter``) starts its subpaths on the windows
instead: a uniform point on the openings, kept if the ray back out to the sky is free;
the emission density of such a ray is that of its line through all the windows it crosses
(``svlight.mitsuba.portals``). Every surface vertex y_i
(i ≥ 1) is stored for the camera pass and connected to the sensor (strategy s = i + 1,
t = 1), splatting onto the film (see ``splats``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr
import mitsuba as mi

from svlight.mitsuba.bdpt.bsdf import (
    abs_dot,
    adjoint_correction,
    first_channel,
    lnot,
    reverse_pdf,
    scalar_inactive,
    si_flags,
    zeros_record,
)
from svlight.mitsuba.bdpt.config import BDPTConfig
from svlight.mitsuba.bdpt.mis import after_hit, after_scatter, mis, safe_div, safe_rcp, side_sum, weight
from svlight.mitsuba.bdpt.null_surfaces import (
    next_ray,
    passes_straight,
    scene_has_straight_passes,
    transmittance,
)
from svlight.mitsuba.portal_emitter import is_portal_environment


# Portal starts sit this fraction of the scene's bounding radius inside the window plane when
# the scene has glass (1e-5: 0.1 mm in a 10 m house, ~100x float32 resolution there).
PORTAL_INSET = 1e-5


@dataclass(frozen=True)
class LightSampling:
    """Scene-wide constants of emission sampling, shared by both passes."""

    center: tuple[float, float, float]  # bounding sphere of the scene
    radius: float
    selection_norm: float  # emitter selection pmf = sampling_weight * selection_norm
    portal: Any = None  # the scene's PortalEnvironment, if its environment has one
    straight_passes: bool = False  # thin glass in the scene: connections walk through it (``null_surfaces``)

    @property
    def disk_pdf(self) -> float:
        """Area density of the disk that rays from infinite emitters start on."""
        return 1.0 / (dr.pi * self.radius * self.radius)

    @classmethod
    def of_scene(cls, scene: mi.Scene) -> "LightSampling":
        sphere = scene.bbox().bounding_sphere()
        radius = max(float(sphere.radius), 1e-3) * 1.01  # the disk must clear all geometry
        total = sum(float(e.sampling_weight()) for e in scene.emitters())
        c = sphere.center
        portal = next((e for e in scene.emitters() if is_portal_environment(e)), None)
        return cls((float(c[0]), float(c[1]), float(c[2])), radius, 1.0 / total if total > 0 else 0.0, portal,
                   scene_has_straight_passes(scene))

    def visibility(self, scene: mi.Scene, ray: mi.Ray3f, target: Any, active: Any) -> tuple[Any, Any]:
        """(unblocked mask, transmittance or None) of a connection along ``ray`` to ``target`` (None: infinity).

        Without thin glass in the scene this is ``ray_test`` alone, as it always was.
        """
        if not self.straight_passes:
            return active & lnot(scene.ray_test(ray, active)), None
        tr = transmittance(scene, ray, target, active)
        return active & (dr.max(tr) > 0), tr

    def infinite_emission_density(self, p_nee: Any, o: Any, d: Any, active: Any) -> Any:
        """Selection × direction × line density of a light subpath from infinity along -d to ``o``.

        ``p_nee``: next-event density of d at ``o`` (selection included), which is the
        direction density of the bounding-sphere disk start.
        """
        if self.portal is None:
            return p_nee * self.disk_pdf
        ds = dr.zeros(mi.DirectionSample3f)
        ds.d = d
        p_dir = self.portal.env.pdf_direction(dr.zeros(mi.Interaction3f), ds, active)
        _, line = self.portal.portals.densities(o, d, active)
        return float(self.portal.sampling_weight()) * self.selection_norm * p_dir * line


def _gather_emitter(scene: mi.Scene, idx: Any, active: Any) -> Any:
    if dr.is_jit_v(mi.Float):
        return dr.gather(mi.EmitterPtr, scene.emitters_dr(), idx, active)
    return scene.emitters()[idx] if active else None


@dataclass
class _Origin:
    """A ray leaving an emitter with its throughput and pre-hit MIS quantities."""

    o: Any
    d: Any
    wavelengths: Any
    beta: Any
    dvcm: Any  # before the first-hit factor (see _sample_origin)
    dvc: Any
    ps: Any = None  # area emitters: the sampled point
    p_emit: Any = None  # area emitters: selection × area density of that point
    d_env: Any = None  # portals: direction towards the environment
    p_dir: Any = None  # portals: its density


def _area_origin(emitter, sel_weight, u_reused, u_pos, u_dir, time, active) -> _Origin:
    """Position by area on the emitter's shape, cosine-weighted direction."""
    ps, pos_weight = emitter.sample_position(time, u_pos, active)
    si_e = mi.SurfaceInteraction3f(ps, dr.zeros(mi.Color0f))
    wavelengths, le = emitter.sample_wavelengths(si_e, u_reused, active)
    local = mi.warp.square_to_cosine_hemisphere(u_dir)
    ray = si_e.spawn_ray(si_e.to_world(local))
    p_emit = ps.pdf / sel_weight
    beta = le * pos_weight * sel_weight * dr.pi  # Le cos / (p_emit · cos/π)
    # cos(y0) / (p_dir · p_emit) = π / p_emit for the cosine-weighted direction.
    return _Origin(ray.o, ray.d, wavelengths, beta, safe_rcp(mis(local.z / dr.pi)), mis(safe_div(dr.pi, p_emit)), ps, p_emit)


def _infinite_origin(emitter, sel_weight, u_pos, u_dir, time, lights: LightSampling, active) -> _Origin:
    """Direction as next-event estimation samples it, then a point on the facing disk."""
    it = dr.zeros(mi.Interaction3f)
    it.p = mi.Point3f(*lights.center)
    it.time = time
    ds, dir_weight = emitter.sample_direction(it, u_dir, active)
    frame = mi.Frame3f(ds.d)
    disk = mi.warp.square_to_uniform_disk_concentric(u_pos)
    origin = it.p + lights.radius * (ds.d + frame.s * disk.x + frame.t * disk.y)
    p_emit = ds.pdf / sel_weight
    beta = dir_weight * sel_weight / lights.disk_pdf
    return _Origin(
        origin, -ds.d, dr.zeros(mi.Color0f), beta, 1.0 / mis(lights.disk_pdf), safe_rcp(mis(lights.disk_pdf * p_emit))
    )


def _portal_origin(scene, lights: LightSampling, sel_weight, u_pos, u_dir, time, active) -> _Origin:
    """Direction from the environment's distribution, then a uniform point on the windows.

    ``beta`` and the MIS quantities still miss the line density and the next-event density
    at the first hit; ``_finish_portal_origin`` adds them. The ray back out to the sky
    passes window glass with its transmittance. Glass often lies in the window's own plane,
    where a ray starting on the plane may or may not hit it: with glass in the scene the
    start moves a hair into the room (``PORTAL_INSET`` of the scene's radius), so the ray
    out crosses such a pane exactly once and the subpath into the room never does.
    """
    portal = lights.portal
    it = dr.zeros(mi.Interaction3f)
    it.time = time
    ds, dir_weight = portal.env.sample_direction(it, u_dir, active)
    y, _ = portal.portals.sample(u_pos, active)
    if lights.straight_passes:
        y = y - ds.d * (PORTAL_INSET * lights.radius)
    free, tr = lights.visibility(scene, mi.Ray3f(y, ds.d, time), None, active)
    beta = dr.select(free, dir_weight * sel_weight * (1.0 if tr is None else tr), 0.0)
    return _Origin(y, -ds.d, dr.zeros(mi.Color0f), beta, 0.0, 0.0, d_env=ds.d, p_dir=ds.pdf)


def _finish_portal_origin(portal, lights: LightSampling, origin: _Origin, beta, si1, active):
    """(beta, dvcm before the first-hit factor, dvc) of a portal start whose first hit is ``si1``."""
    _, line = portal.portals.densities(si1.p, origin.d_env, active)
    p_nee = portal.mixture_pdf(si1.p, origin.d_env, active)
    p_sel = float(portal.sampling_weight()) * lights.selection_norm
    beta = beta * safe_rcp(line)
    # As for the disk start, with the disk density replaced by the line density and the
    # next-event density of this direction at y1 no longer equal to the emission's.
    dvcm = mis(safe_div(p_nee, origin.p_dir * line))
    dvc = safe_rcp(mis(line * p_sel * origin.p_dir))
    return beta, dvcm, dvc


def _area_nee_ratio(scene, emitter, origin: _Origin, si1, time, active) -> Any:
    """(P_nee(y0 | y1) / P_emit(y0))²: how next-event estimation from y1 would pick y0."""
    ps = origin.ps
    to_y0 = ps.p - si1.p
    dist = dr.norm(to_y0)
    inv_dist = safe_rcp(dist)
    ds0 = zeros_record(mi.DirectionSample3f)
    ds0.p = ps.p
    ds0.n = ps.n
    ds0.uv = ps.uv
    ds0.time = time
    ds0.d = to_y0 * inv_dist
    ds0.dist = dist
    ds0.emitter = emitter
    p_nee_area = scene.pdf_emitter_direction(si1, ds0, active) * abs_dot(ps.n, ds0.d) * dr.square(inv_dist)
    return mis(safe_div(p_nee_area, origin.p_emit))


def _sample_origin(scene: mi.Scene, sampler: mi.Sampler, time: Any, lights: LightSampling, active: Any):
    """First light-subpath segment: ray, first intersection, throughput, MIS quantities.

    The first-hit factors are folded in here so the loop can apply the generic
    ``after_hit`` update at every vertex: for area lights dvcm carries
    (P_nee(y0 | y1) / P_emit(y0))², the ratio of the two densities of picking y0; for
    lights at infinity the first segment has no 1/d², so dvcm is pre-divided by d².
    With thin glass in the scene the first hit may be a pane that the subpath crosses, so
    the factors are returned as ``finish`` for the loop to apply at the first real vertex
    (else ``finish`` is None and they are applied here, on the first hit).
    """
    idx, sel_weight, u_reused = scene.sample_emitter(sampler.next_1d(active), active)
    emitter = _gather_emitter(scene, idx, active)
    u_pos = sampler.next_2d(active)
    u_dir = sampler.next_2d(active)
    jit = dr.is_jit_v(mi.Float)
    if not jit and emitter is None:
        return mi.Ray3f(), None, mi.Spectrum(0.0), 0.0, 0.0, False, None
    is_inf = mi.has_flag(emitter.flags(), mi.EmitterFlags.Infinite)
    fin = active & lnot(is_inf)
    inf = active & is_inf
    area = _area_origin(emitter, sel_weight, u_reused, u_pos, u_dir, time, fin) if jit or fin else None
    if lights.portal is not None and jit:
        infinite = _portal_origin(scene, lights, sel_weight, u_pos, u_dir, time, inf)
    elif jit or inf:
        infinite = _infinite_origin(emitter, sel_weight, u_pos, u_dir, time, lights, inf)
    else:
        infinite = None
    if jit:
        def pick(a, b):
            return dr.select(is_inf, a, b)

        org = _Origin(
            pick(infinite.o, area.o),
            pick(infinite.d, area.d),
            area.wavelengths,
            pick(infinite.beta, area.beta),
            pick(infinite.dvcm, area.dvcm),
            pick(infinite.dvc, area.dvc),
        )
    else:
        org = infinite if inf else area
    ray = mi.Ray3f(org.o, org.d, time, org.wavelengths)
    active = active & (dr.max(org.beta) > 0)
    pi = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
    active = active & pi.is_valid()

    def finish(beta, dvcm, dvc, si1, dist, active):
        """The first-hit factors, at the subpath's first real vertex ``si1``, ``dist`` from the origin."""
        if jit or (active and fin):
            ratio = _area_nee_ratio(scene, emitter, area, si1, time, fin & active)
            if lights.portal is not None:
                p_beta, p_dvcm, p_dvc = _finish_portal_origin(lights.portal, lights, infinite, beta, si1, inf & active)
                beta = dr.select(is_inf, p_beta, beta)
                dvcm = dr.select(is_inf, p_dvcm, dvcm)
                dvc = dr.select(is_inf, p_dvc, dvc)
                active = active & (dr.max(beta) > 0)
            dvcm = dr.select(is_inf, safe_div(dvcm, mis(dr.square(dist))), dvcm * ratio)
        elif inf and active:
            dvcm = safe_div(dvcm, mis(dr.square(dist)))
        return beta, dvcm, dvc, active

    if lights.straight_passes:
        # The first hit may be a pane the subpath crosses: the loop finishes at the first real vertex.
        return ray, pi, org.beta, org.dvcm, org.dvc, active, finish
    si1 = pi.compute_surface_interaction(ray, si_flags(), active) if jit or (active and fin) else None
    beta, dvcm, dvc, active = finish(org.beta, org.dvcm, org.dvc, si1, pi.t, active)
    return ray, pi, beta, dvcm, dvc, active, None


def _splat_to_sensor(
    scene: mi.Scene,
    sensor: mi.Sensor,
    sampler: mi.Sampler,
    splats: Any,
    cfg: BDPTConfig,
    lights: LightSampling,
    si: mi.SurfaceInteraction3f,
    bsdf: Any,
    wi_world: Any,
    beta: Any,
    dvcm: Any,
    dvc: Any,
    depth: Any,
    active: Any,
) -> None:
    """Strategy (s = depth + 1, t = 1): connect light vertex y_depth to the sensor."""
    ctx_imp = mi.BSDFContext(mi.TransportMode.Importance)
    ctx_rad = mi.BSDFContext()
    ds, we = sensor.sample_direction(si, sampler.next_2d(active), active)
    act = active & (ds.pdf > 0)
    if scalar_inactive(act):
        return
    wo = si.to_local(ds.d)
    f = bsdf.eval(ctx_imp, si, wo, act)
    corr, ok = adjoint_correction(si, wi_world, wo, ds.d)
    pdf_rev = reverse_pdf(bsdf, ctx_rad, si, wo, act)
    act = act & ok & (dr.max(f) > 0)
    act, tr = lights.visibility(scene, si.spawn_ray_to(ds.p), ds.p, act)
    # we * dist² is the sensor's solid-angle density of sampling this direction.
    p_cam_area = first_channel(we) * abs_dot(si.n, ds.d)
    w = weight(side_sum(p_cam_area, dvcm, dvc, pdf_rev))
    value = beta * f * corr * we * cfg.strategy_weight(depth + 1, 1, w)
    if tr is not None:
        value = value * tr
    splats.put(ds.uv, si.wavelengths, value, act)


def trace_light_subpaths(
    scene: mi.Scene,
    sensor: mi.Sensor,
    sampler: mi.Sampler,
    store: Any,
    splats: Any,
    cfg: BDPTConfig,
    lights: LightSampling,
    lane: Any,
    time: Any,
    active: Any,
) -> Any:
    """Trace one light subpath per lane; return the number of stored vertices per lane.

    A pane the subpath crosses (``null_surfaces``) makes no vertex: its hit is stored and
    splatted like any (its delta BSDF gives nothing), then un-counted and overwritten by the
    next real vertex, which keeps the depth, MIS quantities and distance of the last real one.
    """
    ctx_imp = mi.BSDFContext(mi.TransportMode.Importance)
    ctx_rad = mi.BSDFContext()
    slots = cfg.light_vertices
    ray, pi, beta, dvcm, dvc, active, finish = _sample_origin(scene, sampler, time, lights, active)
    glass = lights.straight_passes
    beta0 = dr.max(beta)  # Russian roulette follows the throughput relative to the emission

    def body(depth, ray, pi, beta, dvcm, dvc, n_stored, t_prev, beta0, sampler, active):
        si = pi.compute_surface_interaction(ray, si_flags(), active)
        dist = t_prev + si.t if glass else si.t  # from the last real vertex: panes crossed keep the line
        beta_in, dvcm_in, dvc_in, n_in = beta, dvcm, dvc, n_stored
        if finish is not None:
            first = active & (depth == 1)
            f_beta, f_dvcm, f_dvc, f_active = finish(beta, dvcm, dvc, si, dist, first)
            beta = dr.select(first, f_beta, beta)
            dvcm = dr.select(first, f_dvcm, dvcm)
            dvc = dr.select(first, f_dvc, dvc)
            active = dr.select(first, f_active, active)
            beta0 = dr.select(first, dr.max(beta), beta0)
        dvcm, dvc = after_hit(dvcm, dvc, dr.square(dist), abs_dot(si.n, ray.d))
        bsdf = si.bsdf(ray)
        wi_world = -ray.d
        store.write(depth - 1, lane, si, wi_world, beta, dvcm, dvc, bsdf, active)
        n_stored = dr.select(active, depth, n_stored)
        _splat_to_sensor(scene, sensor, sampler, splats, cfg, lights, si, bsdf, wi_world, beta, dvcm, dvc, depth,
                         active)

        straight = passes_straight(bsdf, active) if glass else False
        active = active & ((depth < slots) | straight)
        bs, bsdf_weight = bsdf.sample(ctx_imp, si, sampler.next_1d(active), sampler.next_2d(active), active)
        wo_world = si.to_world(bs.wo)
        corr, ok = adjoint_correction(si, wi_world, bs.wo, wo_world)
        pdf_rev = reverse_pdf(bsdf, ctx_rad, si, bs.wo, active)
        crossed = (active & straight & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)) if glass else False
        is_delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)  # Null included
        dvcm, dvc = after_scatter(dvcm, dvc, bs.pdf, pdf_rev, abs_dot(si.n, wo_world), is_delta)
        beta = beta * bsdf_weight * corr
        active = active & ok & (dr.max(beta) > 0)
        if glass:
            beta = dr.select(crossed, beta_in * bsdf_weight, beta)
            dvcm = dr.select(crossed, dvcm_in, dvcm)
            dvc = dr.select(crossed, dvc_in, dvc)
            n_stored = dr.select(crossed, n_in, n_stored)
            active = dr.select(crossed, dr.max(beta) > 0, active & (depth < slots))
            t_prev = dr.select(crossed, dist, 0.0)

        use_rr = active & lnot(crossed) & (depth >= cfg.rr_depth)
        q = dr.minimum(safe_div(dr.max(beta), beta0), 0.95)
        u_rr = sampler.next_1d(use_rr)
        active = active & (lnot(use_rr) | (u_rr < q))
        beta = dr.select(use_rr, beta * safe_rcp(q), beta)

        ray = next_ray(si, ray, wo_world, crossed)
        pi = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
        active = active & pi.is_valid()
        depth = dr.select(crossed, depth, depth + 1) if glass else depth + 1
        return depth, ray, pi, beta, dvcm, dvc, n_stored, t_prev, beta0, sampler, active

    state = (mi.UInt32(1), ray, pi, beta, dvcm, dvc, mi.UInt32(0), mi.Float(0.0), beta0, sampler, active)
    state = dr.while_loop(state, lambda *s: s[-1], body, label="bdpt light subpaths")
    return state[6]

