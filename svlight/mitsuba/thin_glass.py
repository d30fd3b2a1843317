"""Thin window glass as a shadow-ray transmittance (what the ``volpath`` integrator applies).

A thin pane (Mitsuba ``thindielectric``) is two parallel interfaces close enough to be one
surface: light leaves it in the direction it came (no refraction), either reflected or
transmitted. Summing the rays bouncing between the two interfaces, a pane of relative
index η reflects R' = R + T²R / (1 − R²) = 2R / (1 + R) and transmits T' = 1 − R' of
unpolarised light, R being the Fresnel reflectance of one interface at the incidence angle.

Because transmission keeps the direction, a shadow ray that crosses panes is a valid light
path whose weight is the product of the panes' T' (at the ray's own angle) and their
``specular_transmittance``: next-event estimation through glass is exact. Mitsuba 3's
``thindielectric`` exposes its transmission as a null component with exactly this
``eval_null_transmission``, and ``volpath`` passes shadow rays through null components
(``svlight.mitsuba.integrators``). ``thin_glass_transmittance`` is an independent
implementation of T', for the tests and benchmarks that check the renderer against a scene
where the pane is replaced by that transmittance.
"""

from __future__ import annotations

import mitsuba as mi
import numpy as np


def fresnel_reflectance(cos_theta: np.ndarray | float, eta: float) -> np.ndarray:
    """Unpolarised Fresnel reflectance of one interface at incidence cosine ``cos_theta`` (relative index ``eta``)."""
    if eta <= 0.0:
        raise ValueError(f"relative index of refraction must be > 0, got {eta}")
    cos_i = np.clip(np.abs(np.asarray(cos_theta, np.float64)), 0.0, 1.0)
    sin_t2 = (1.0 - cos_i**2) / eta**2
    cos_t = np.sqrt(np.maximum(1.0 - sin_t2, 0.0))
    r_s = (cos_i - eta * cos_t) / np.maximum(cos_i + eta * cos_t, 1e-300)
    r_p = (eta * cos_i - cos_t) / np.maximum(eta * cos_i + cos_t, 1e-300)
    return np.where(sin_t2 >= 1.0, 1.0, 0.5 * (r_s**2 + r_p**2))


def thin_glass_transmittance(cos_theta: np.ndarray | float, ior: float = 1.5, ext_ior: float = 1.0) -> np.ndarray:
    """Transmittance T' = 1 − 2R / (1 + R) of a thin pane at incidence cosine ``cos_theta`` (inter-reflections summed)."""
    r = fresnel_reflectance(cos_theta, float(ior) / float(ext_ior))
    return 1.0 - 2.0 * r / (1.0 + r)


def passes_shadow_rays(bsdf: mi.BSDF) -> bool:
    """Whether ``volpath``'s shadow rays pass this BSDF (it has a null component: thin glass, masks)."""
    return mi.has_flag(bsdf.flags(), mi.BSDFFlags.Null)


def shadow_passing_shapes(scene: mi.Scene) -> list[str]:
    """Ids of the scene's shapes that shadow rays pass (window panes, masked surfaces), in scene order."""
    return [shape.id() for shape in scene.shapes() if shape.bsdf() is not None and passes_shadow_rays(shape.bsdf())]
