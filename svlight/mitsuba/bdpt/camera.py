"""The camera pass of BDPT: camera subpaths and every strategy with t ≥ 2.

At camera vertex z_j (t = j + 1 vertices counting the sensor) the pass adds
s = 0 (z_j lies on an emitter, or the ray escaped to an emitter at infinity),
s = 1 (next-event estimation) and s ≥ 2 (a connection to one stored light vertex
y_{s-1}, chosen uniformly among the n that form a path of at most ``bidir_depth`` edges, its
contribution times n: an unbiased estimate of the sum over all n connections at the cost of
one, as in the light-vertex-cache BDPT of Davidović et al. 2014), all with power-heuristic
weights over the strategies of the same length k = s + t - 1. Paths longer than
``bidir_depth`` edges have only s = 0 and s = 1, weighted against each other as in ``path``.
"""

from __future__ import annotations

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
from svlight.mitsuba.bdpt.light import LightSampling
from svlight.mitsuba.bdpt.mis import after_hit, after_scatter, mis, safe_div, safe_rcp, side_sum, weight
from svlight.mitsuba.bdpt.null_surfaces import next_ray, passes_straight


def _unidirectional_weight(p_this: Any, p_other: Any) -> Any:
    """Power-heuristic weight of one of the two camera-only strategies (s = 0, s = 1)."""
    return weight(mis(safe_div(p_other, p_this)))


def _emitted(scene, cfg, lights, si, dist, ray, prev_it, prev_pdf, prev_delta, beta, dvcm, dvc, depth, active):
    """Strategy s = 0, t = depth + 1: radiance the camera path found by itself (``dist``: from ``prev_it``)."""
    hit = active & si.is_valid()
    emitter = si.emitter(scene, active)
    if emitter is None:  # scalar variant
        return mi.Spectrum(0.0)
    has_em = active & (emitter != None)  # noqa: E711 (Dr.Jit pointer comparison)
    le = emitter.eval(si, has_em)
    first = depth == 1
    ds = mi.DirectionSample3f(scene, si, prev_it)
    p_nee = scene.pdf_emitter_direction(prev_it, ds, has_em & lnot(first))
    cos_in = abs_dot(si.n, ray.d)
    # Area emitter: next-event and emission densities of the hit point (area measure).
    on_shape = has_em & hit
    p_pos = si.shape.pdf_position(mi.PositionSample3f(si), on_shape) if not scalar_inactive(on_shape) else 0.0
    p_sel = emitter.sampling_weight() * lights.selection_norm
    p_nee_area = safe_div(p_nee * cos_in, dr.square(dist))
    s_area = mis(p_nee_area) * dvcm + mis(p_sel * p_pos * cos_in / dr.pi) * dvc
    # Emitter at infinity: directions in solid angle, emission adds the disk density.
    env = has_em & lnot(hit)
    s_env = mis(p_nee) * dvcm + mis(lights.infinite_emission_density(p_nee, prev_it.p, ray.d, env)) * dvc
    w = weight(dr.select(hit, s_area, s_env))
    # Beyond bidir_depth only s = 0 and s = 1 exist (no NEE after a delta lobe).
    w_uni = dr.select(prev_delta, 1.0, _unidirectional_weight(prev_pdf, p_nee))
    w = dr.select(depth <= cfg.bidir_depth, w, w_uni)
    w = dr.select(first, 0.0 if cfg.hide_emitters else 1.0, w)
    return dr.select(has_em, beta * le * cfg.strategy_weight(0, depth + 1, w), 0.0)


def _next_event(scene, sampler, cfg, lights, si, bsdf, beta, dvcm, dvc, depth, active):
    """Strategy s = 1, t = depth + 1: sample a point on an emitter and connect."""
    ctx_rad = mi.BSDFContext()
    ctx_imp = mi.BSDFContext(mi.TransportMode.Importance)
    if scalar_inactive(active):
        return mi.Spectrum(0.0)
    glass = lights.straight_passes
    ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(active), not glass, active)
    act = active & (ds.pdf > 0)
    if scalar_inactive(act):
        return mi.Spectrum(0.0)
    if glass:  # the shadow ray passes panes with their transmittance
        act, tr = lights.visibility(scene, si.spawn_ray_to(ds.p), ds.p, act)
        em_weight = em_weight * tr
    wo = si.to_local(ds.d)
    f, pdf_fwd = bsdf.eval_pdf(ctx_rad, si, wo, act)
    pdf_rev = reverse_pdf(bsdf, ctx_imp, si, wo, act)
    emitter = ds.emitter
    is_inf = mi.has_flag(emitter.flags(), mi.EmitterFlags.Infinite)
    cos_light = dr.select(is_inf, 1.0, abs_dot(ds.n, ds.d))
    ps = zeros_record(mi.PositionSample3f)
    ps.p, ps.n, ps.uv, ps.time = ds.p, ds.n, ds.uv, ds.time
    area = act & lnot(is_inf)
    p_pos = emitter.get_shape().pdf_position(ps, area) if not scalar_inactive(area) else 0.0
    p_sel = emitter.sampling_weight() * lights.selection_norm
    # Density of a light subpath emitting from this point towards z (solid angle · area).
    p_inf = lights.infinite_emission_density(ds.pdf, si.p, ds.d, act & is_inf)
    p_emission = dr.select(is_inf, p_inf, p_sel * p_pos * cos_light / dr.pi)
    s_light = dr.select(ds.delta, 0.0, mis(safe_div(pdf_fwd, ds.pdf)))
    ratio_cam = safe_div(p_emission * abs_dot(si.n, ds.d), ds.pdf * cos_light)
    w = weight(s_light, side_sum(ratio_cam, dvcm, dvc, pdf_rev))
    w_uni = dr.select(ds.delta, 1.0, _unidirectional_weight(ds.pdf, pdf_fwd))
    w = dr.select(depth + 1 <= cfg.bidir_depth, w, w_uni)
    value = beta * f * em_weight * cfg.strategy_weight(1, depth + 1, w)
    return dr.select(act, value, 0.0)


def _connect_one_light_vertex(scene, sampler, store, lane, n_conn, cfg, lights, si, bsdf, beta, dvcm, dvc, depth,
                              active):
    """Strategies s ≥ 2, t = depth + 1: connect z_depth to one of y_1..y_n_conn, chosen uniformly."""
    ctx_rad = mi.BSDFContext()
    ctx_imp = mi.BSDFContext(mi.TransportMode.Importance)
    u = sampler.next_1d(active)
    act = active & (n_conn > 0)
    if scalar_inactive(act):
        return mi.Spectrum(0.0)
    i = dr.minimum(mi.UInt32(u * mi.Float(n_conn)), n_conn - 1) + 1  # light vertex y_i, s = i + 1
    v = store.read(i - 1, lane, act)
    si_y = v.interaction(si.time, si.wavelengths)
    d = v.p - si.p
    dist2 = dr.squared_norm(d)
    inv_dist2 = safe_rcp(dist2)
    d = d * dr.sqrt(inv_dist2)
    wo_z = si.to_local(d)
    f_z, pdf_z = bsdf.eval_pdf(ctx_rad, si, wo_z, act)
    rev_z = reverse_pdf(bsdf, ctx_imp, si, wo_z, act)
    wo_y = si_y.to_local(-d)
    f_y, pdf_y = v.bsdf.eval_pdf(ctx_imp, si_y, wo_y, act)
    corr, ok = adjoint_correction(si_y, v.wi, wo_y, -d)
    rev_y = reverse_pdf(v.bsdf, ctx_rad, si_y, wo_y, act)
    contrib = beta * f_z * f_y * corr * v.beta * inv_dist2 * mi.Float(n_conn)
    act = act & ok & (dr.max(contrib) > 0)
    act, tr = lights.visibility(scene, si.spawn_ray_to(v.p), v.p, act)
    if tr is not None:
        contrib = contrib * tr
    s_light = side_sum(pdf_z * abs_dot(v.n, d) * inv_dist2, v.dvcm, v.dvc, rev_y)
    s_cam = side_sum(pdf_y * abs_dot(si.n, d) * inv_dist2, dvcm, dvc, rev_z)
    w = weight(s_light, s_cam)
    return dr.select(act, contrib * cfg.strategy_weight(i + 1, depth + 1, w), 0.0)


def trace_camera_subpaths(
    scene: mi.Scene,
    sensor: mi.Sensor,
    sampler: mi.Sampler,
    ray: mi.Ray3f,
    beta: Any,
    store: Any,
    n_light: Any,
    cfg: BDPTConfig,
    lights: LightSampling,
    lane: Any,
    active: Any,
) -> Any:
    """Radiance of every t ≥ 2 strategy for one camera sample per lane."""
    ctx_rad = mi.BSDFContext()
    ctx_imp = mi.BSDFContext(mi.TransportMode.Importance)
    ray = mi.Ray3f(ray)
    pi = scene.ray_intersect_preliminary(ray, coherent=True, active=active)

    # Solid-angle density of the sensor sampling this direction: the sensor's importance,
    # read back from a connection to the first hit (we = importance / d²).
    hit1 = active & pi.is_valid()
    si1 = pi.compute_surface_interaction(ray, si_flags(), hit1)
    _, we = sensor.sample_direction(si1, mi.Point2f(0.5, 0.5), hit1)
    p_cam = first_channel(we) * dr.square(si1.t)
    dvcm = dr.select(hit1, safe_rcp(mis(p_cam)), 0.0)
    dvc = mi.Float(0.0)
    n_light = mi.UInt32(n_light)

    glass = lights.straight_passes

    def body(depth, ray, pi, beta, dvcm, dvc, prev_it, prev_pdf, prev_delta, t_prev, result, sampler, active):
        si = pi.compute_surface_interaction(ray, si_flags(), active)
        hit = active & si.is_valid()
        dist = t_prev + si.t if glass else si.t  # from the last real vertex: panes crossed keep the line
        dvcm_in, dvc_in = dvcm, dvc
        dvcm_h, dvc_h = after_hit(dvcm, dvc, dr.square(dist), abs_dot(si.n, ray.d))
        dvcm = dr.select(hit, dvcm_h, dvcm)
        dvc = dr.select(hit, dvc_h, dvc)
        result = result + _emitted(
            scene, cfg, lights, si, dist, ray, prev_it, prev_pdf, prev_delta, beta, dvcm, dvc, depth, active
        )

        # A pane is crossed at any depth: it adds no edge.
        straight = passes_straight(si.bsdf(ray), hit) if glass and not scalar_inactive(hit) else False
        active = hit & ((depth < cfg.max_depth) | straight)
        if scalar_inactive(active):
            return depth + 1, ray, pi, beta, dvcm, dvc, prev_it, prev_pdf, prev_delta, t_prev, result, sampler, active
        bsdf = si.bsdf(ray)
        smooth = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        result = result + _next_event(scene, sampler, cfg, lights, si, bsdf, beta, dvcm, dvc, depth, smooth)
        # Light vertices y_i that make a path of k = i + depth + 1 <= bidir_depth edges.
        k_max = max(cfg.bidir_depth - 1, 0)
        n_conn = dr.minimum(n_light, mi.UInt32(k_max) - dr.minimum(depth, k_max))
        result = result + _connect_one_light_vertex(
            scene, sampler, store, lane, n_conn, cfg, lights, si, bsdf, beta, dvcm, dvc, depth, smooth
        )

        bs, bsdf_weight = bsdf.sample(ctx_rad, si, sampler.next_1d(active), sampler.next_2d(active), active)
        wo_world = si.to_world(bs.wo)
        pdf_rev = reverse_pdf(bsdf, ctx_imp, si, bs.wo, active)
        crossed = (active & straight & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)) if glass else False
        is_delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)  # Null included
        dvcm, dvc = after_scatter(dvcm, dvc, bs.pdf, pdf_rev, abs_dot(si.n, wo_world), is_delta)
        beta = beta * bsdf_weight
        active = active & (dr.max(beta) > 0)
        if glass:  # a crossing keeps the last real vertex's quantities
            dvcm = dr.select(crossed, dvcm_in, dvcm)
            dvc = dr.select(crossed, dvc_in, dvc)
            active = active & (crossed | (depth < cfg.max_depth))
            t_prev = dr.select(crossed, dist, 0.0)

        use_rr = active & lnot(crossed) & (depth >= cfg.rr_depth)
        q = dr.minimum(dr.max(beta), 0.95)
        u_rr = sampler.next_1d(use_rr)
        active = active & (lnot(use_rr) | (u_rr < q))
        beta = dr.select(use_rr, beta * safe_rcp(q), beta)

        if glass:
            prev_it = dr.select(crossed, prev_it, mi.Interaction3f(si))
            prev_pdf = dr.select(crossed, prev_pdf, bs.pdf)
            prev_delta = dr.select(crossed, prev_delta, is_delta)
            depth = dr.select(crossed, depth, depth + 1)
        else:
            prev_it = mi.Interaction3f(si)
            prev_pdf = bs.pdf
            prev_delta = is_delta
            depth = depth + 1
        ray = next_ray(si, ray, wo_world, crossed)
        pi = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
        return depth, ray, pi, beta, dvcm, dvc, prev_it, prev_pdf, prev_delta, t_prev, result, sampler, active

    state = (
        mi.UInt32(1),
        ray,
        pi,
        mi.Spectrum(beta),
        dvcm,
        dvc,
        dr.zeros(mi.Interaction3f),
        mi.Float(0.0),
        mi.Bool(False),
        mi.Float(0.0),
        dr.zeros(mi.Spectrum),
        sampler,
        mi.Bool(active),
    )
    state = dr.while_loop(state, lambda *s: s[-1], body, label="bdpt camera subpaths")
    return state[10]
