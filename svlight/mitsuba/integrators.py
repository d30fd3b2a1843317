"""Integrator dictionaries for ``mi.load_dict``.

- ``volpath`` (the default): Mitsuba's volumetric path tracer. On surfaces it is the path
  tracer with next-event estimation and MIS, and in addition its shadow rays pass surfaces
  whose BSDF has a null component, weighted by ``BSDF.eval_null_transmission``: for
  ``thindielectric`` that is the pane's Fresnel transmittance at the shadow ray's own
  incidence angle, with the pane's inter-reflections (T = 1 − R', R' = 2R / (1 + R)), times
  its ``specular_transmittance``; for ``mask`` it is 1 − opacity. A BSDF-sampled null
  event keeps the previous scattering vertex and its pdf for the MIS weight of an emitter
  found behind the pane, so the two strategies stay a partition of unity. A thin pane
  transmits straight (no refraction), so this is exact, not an approximation
  (``svlight.mitsuba.thin_glass``; tests/test_mitsuba_thin_glass.py). Camera and probe rays
  still see the pane's reflection. Thick dielectrics (``dielectric``) have no null component
  and block shadow rays as in ``path``.
- ``path``: Mitsuba's path tracer. Every surface blocks its shadow rays, so sun and sky
  behind a window pane reach the room only through BSDF-sampled paths: the sun is a caustic
  and the error stops falling with spp (docs/render_calibration.md). Without panes it
  gives the same expectation as ``volpath``.
- ``bdpt``: ``svlight.mitsuba.bdpt`` (its connections are blocked by panes, as in ``path``).
"""

from __future__ import annotations

from typing import Any

INTEGRATORS = ("volpath", "path", "bdpt")
DEFAULT_INTEGRATOR = "volpath"

# The AOVs every camera render carries, in their film order: albedo (3),
# depth = ray distance, 0 on a miss (1), shading normal in world space (3).
CAMERA_AOVS = "albedo:albedo,depth:depth,normal:sh_normal"


def integrator_dict(name: str = DEFAULT_INTEGRATOR, max_depth: int = -1) -> dict[str, Any]:
    """Mitsuba integrator dict; "bdpt" is registered from ``svlight.mitsuba.bdpt`` on first use.

    ``max_depth=-1`` means unbounded paths ended by Russian roulette (a fixed 8 loses 2–3% of the energy in a closed bright room).
    """
    if name not in INTEGRATORS:
        raise ValueError(f"unknown integrator {name!r}; expected one of {INTEGRATORS}")
    if name == "bdpt":
        from svlight.mitsuba.bdpt import register_bdpt  # imports Mitsuba plugins: only when asked for

        register_bdpt()
    return {"type": name, "max_depth": int(max_depth)}
