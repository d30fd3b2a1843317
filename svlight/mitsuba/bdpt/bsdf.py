"""BSDF, geometry and mask helpers shared by the light and camera passes of BDPT."""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from svlight.mitsuba.bdpt.mis import safe_div


def abs_dot(a: Any, b: Any) -> Any:
    return dr.abs(dr.dot(a, b))


def si_flags() -> Any:
    """Surface-interaction fields the connections need (no normal derivatives)."""
    return mi.RayFlags.UV | mi.RayFlags.dPdUV | mi.RayFlags.ShadingFrame


def zeros_record(cls: Any) -> Any:
    """A zero-filled Mitsuba record (``dr.zeros`` cannot build some of them in scalar mode)."""
    return dr.zeros(cls) if dr.is_jit_v(mi.Float) else cls()


def scalar_inactive(mask: Any) -> bool:
    """True for the scalar variant's False mask: skip work whose objects may be None."""
    return isinstance(mask, bool) and not mask


def lnot(mask: Any) -> Any:
    """Logical not for Dr.Jit masks and the scalar variant's Python bools (where ~ is -2)."""
    return not mask if isinstance(mask, bool) else ~mask


def reverse_pdf(bsdf: Any, ctx: mi.BSDFContext, si: mi.SurfaceInteraction3f, wo: Any, active: Any) -> Any:
    """Solid-angle density of sampling ``si.wi`` when arriving from ``wo`` (both local)."""
    si_rev = mi.SurfaceInteraction3f(si)  # a copy: scalar arrays are mutable objects
    si_rev.wi = wo
    return bsdf.pdf(ctx, si_rev, si.wi, active)


def adjoint_correction(si: mi.SurfaceInteraction3f, wi_world: Any, wo_local: Any, wo_world: Any) -> tuple[Any, Any]:
    """Veach's shading-normal factor for importance transport, and the no-light-leak mask.

    Light subpaths evaluate BSDFs in importance mode; with shading normals the adjoint
    BSDF picks up |cos_s(wi) cos_g(wo)| / |cos_s(wo) cos_g(wi)| (Veach 1997, §5.3). It is
    1 wherever shading and geometric normals agree.
    """
    cos_si = mi.Frame3f.cos_theta(si.wi)
    cos_so = mi.Frame3f.cos_theta(wo_local)
    cos_gi = dr.dot(si.n, wi_world)
    cos_go = dr.dot(si.n, wo_world)
    ok = (cos_gi * cos_si > 0) & (cos_go * cos_so > 0)
    corr = dr.select(ok, dr.abs(safe_div(cos_si * cos_go, cos_so * cos_gi)), 0.0)
    return corr, ok


def first_channel(spectrum: Any) -> Any:
    """The first channel of a spectrum whose channels are all equal (sensor weights)."""
    return spectrum[0]
