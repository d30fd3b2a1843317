"""Surfaces that light crosses without turning: thin window glass in BDPT.

A thin pane (``thindielectric``) either reflects a ray or lets it through in the direction it
came; Mitsuba gives that transmission as a *null* component whose value is
``BSDF.eval_null_transmission`` (the pane's Fresnel transmittance T' at the ray's own angle,
times its ``specular_transmittance``; ``svlight.mitsuba.thin_glass``). BDPT treats such a
crossing as no vertex at all, as Mitsuba's ``volpath`` does:

- a subpath that samples the null component goes on in the same direction with its
  throughput times the sample weight, its depth and its MIS quantities unchanged, and the
  next real vertex measures its distance from the last real one (the segment is one line);
- every connection (next-event estimation, light vertex to camera vertex, light vertex to
  the sensor, a portal start's ray back out to the sky) walks through such surfaces and is
  weighted by the product of their transmittances, and is blocked by anything else.

Both strategies then see a pane as the same factor T' on the segment it crosses, sampled in one
case and evaluated in the other, and the MIS weights, computed over the real vertices only,
stay a partition of unity. Only BSDFs whose every component is null or delta pass
(thin glass, ``null``, a mask over thin glass): a mask over a smooth BSDF (a half-opaque
curtain) keeps its null sample as a delta vertex (Mitsuba's ``BSDFFlags.Delta`` includes
``Null``) and blocks connections, as every pane did before: unbiased too, only noisier.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from svlight.mitsuba.bdpt.bsdf import lnot, scalar_inactive, si_flags


def passes_straight(bsdf: Any, active: Any) -> Any:
    """Per lane: the surface's BSDF has a null component and nothing smooth (thin glass, not a curtain)."""
    if scalar_inactive(active) or bsdf is None:
        return False
    flags = bsdf.flags()
    return active & mi.has_flag(flags, mi.BSDFFlags.Null) & lnot(mi.has_flag(flags, mi.BSDFFlags.Smooth))


def next_ray(si: mi.SurfaceInteraction3f, ray: mi.Ray3f, wo_world: Any, crossed: Any) -> mi.Ray3f:
    """The next segment of a subpath; across a crossed pane it stays on the same line (the distances add up)."""
    if isinstance(crossed, bool) and not crossed:
        return si.spawn_ray(wo_world)
    return si.spawn_ray(dr.select(crossed, ray.d, wo_world))


def scene_has_straight_passes(scene: mi.Scene) -> bool:
    """Whether any shape of ``scene`` has a BSDF that ``passes_straight``: only then do connections walk."""
    return any(bool(passes_straight(shape.bsdf(), True)) for shape in scene.shapes())


def transmittance(scene: mi.Scene, ray: mi.Ray3f, target: Any | None, active: Any) -> Any:
    """Transmittance along ``ray`` up to ``target`` (a point; ``None``: to infinity), 0 where blocked.

    ``ray`` is the first segment as ``spawn_ray_to(target)`` (or ``spawn_ray``) makes it; after
    each surface that passes straight the walk respawns from the crossing towards the target.
    """
    if scalar_inactive(active):
        return mi.Spectrum(0.0)

    def body(ray, tr, active):
        pi = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
        hit = active & pi.is_valid()
        # The shape's BSDF decides; the full surface interaction is computed for panes only.
        bsdf = pi.shape.bsdf() if not scalar_inactive(hit) else None
        through = passes_straight(bsdf, hit)
        if not scalar_inactive(through):
            si = pi.compute_surface_interaction(ray, si_flags(), through)
            tr = dr.select(through, tr * bsdf.eval_null_transmission(si, through), tr)
            ray = si.spawn_ray(ray.d) if target is None else si.spawn_ray_to(target)
        tr = dr.select(hit & lnot(through), 0.0, tr)
        active = through & (dr.max(tr) > 0)
        return ray, tr, active

    state = (mi.Ray3f(ray), mi.Spectrum(1.0), mi.Bool(active))
    state = dr.while_loop(state, lambda *s: s[-1], body, label="bdpt shadow transmittance")
    return state[1]
