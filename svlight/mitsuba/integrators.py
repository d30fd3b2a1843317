"""Integrator dictionaries for ``mi.load_dict``.

- ``auto`` (the default): ``volpath`` for a scene with surfaces that shadow rays can pass
  (thin glass, masks: ``resolve_integrator``), else ``path``, which renders the same
  expectation at 1/1.47 of ``volpath``'s CPU per sample (a homes house, 16² probe faces,
  process CPU; ``volpath`` traces full intersections in its shadow-ray loop).
- ``volpath``: Mitsuba's volumetric path tracer. On surfaces it is the path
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
- ``bdpt``: ``svlight.mitsuba.bdpt``. A pane it crosses makes no vertex and its connections pass
  panes with their transmittance, as ``volpath``'s shadow rays do (``bdpt.null_surfaces``).
"""

from __future__ import annotations

from typing import Any

from svlight.mitsuba.lighting_spec import Lighting

INTEGRATORS = ("auto", "volpath", "path", "bdpt")
DEFAULT_INTEGRATOR = "auto"

# Integrators this project implements itself, with the version of what they render: a change
# that changes their images bumps it, and the units rendered with them are keyed anew.
# bdpt 2: panes crossed make no vertex, connections pass them with their transmittance.
OWN_INTEGRATOR_VERSIONS = {"bdpt": 2}


def integrator_code_versions(name: str) -> dict[str, int]:
    """{name: version} for an integrator of this project's own (``bdpt``), else {} (Mitsuba's are pinned)."""
    return {name: OWN_INTEGRATOR_VERSIONS[name]} if name in OWN_INTEGRATOR_VERSIONS else {}

# The AOVs every camera render carries, in their film order: albedo (3),
# depth = ray distance, 0 on a miss (1), shading normal in world space (3).
CAMERA_AOVS = "albedo:albedo,depth:depth,normal:sh_normal"


def resolve_integrator(name: str, record: Any | None = None, lighting: Lighting | None = None) -> str:
    """The integrator that renders ``record`` lit by ``lighting`` for the configured ``name``: "auto" becomes
    "volpath" when the shapes it builds (all but ``lighting.removed_shapes``) include some that shadow rays pass
    (thin glass, opacity < 1: ``is_glazing``), else "path"; other names are kept."""
    if name not in INTEGRATORS:
        raise ValueError(f"unknown integrator {name!r}; expected one of {INTEGRATORS}")
    if name != "auto":
        return name
    if record is None:
        raise ValueError("integrator 'auto' needs the scene record to choose between volpath and path")
    dropped = lighting.removed_shapes if lighting is not None else frozenset()
    for i, shape in enumerate(record.shapes):
        if i not in dropped and len(shape.faces) and is_glazing(shape):
            return "volpath"
    return "path"


def is_glazing(shape: Any) -> bool:
    """Whether shadow rays pass the record shape's material (thin glass, opacity < 1, or a source BSDF with a
    null component). Such a shape is rendered even when it is labelled a window: the pane in the opening."""
    m = shape.material
    return (m is not None and (m.kind == "thin_dielectric" or m.opacity < 1.0)) or _passes_shadow_rays(shape.source_bsdf)


# Plugins with a null component that Mitsuba's volpath lets shadow rays through (with their transmittance).
_NULL_INTERFACE_PLUGINS = frozenset({"thindielectric", "mask", "null"})


def _passes_shadow_rays(description: dict[str, Any] | None) -> bool:
    """Whether a source's own BSDF (a plugin description, nested ones included) has a null component."""
    if not isinstance(description, dict):
        return False
    if description.get("type") in _NULL_INTERFACE_PLUGINS:
        return True
    return any(_passes_shadow_rays(v) for v in description.values() if isinstance(v, dict))


def integrator_dict(name: str = "volpath", max_depth: int = -1) -> dict[str, Any]:
    """Mitsuba integrator dict; "bdpt" is registered from ``svlight.mitsuba.bdpt`` on first use.

    ``max_depth=-1`` means unbounded paths ended by Russian roulette (a fixed 8 loses 2–3% of the energy in a closed bright room).
    "auto" is resolved per scene first (``resolve_integrator``).
    """
    if name not in INTEGRATORS or name == "auto":
        raise ValueError(f"unknown integrator {name!r}; expected one of {INTEGRATORS[1:]} (resolve 'auto' first)")
    if name == "bdpt":
        from svlight.mitsuba.bdpt import register_bdpt  # imports Mitsuba plugins: only when asked for

        register_bdpt()
    return {"type": name, "max_depth": int(max_depth)}
