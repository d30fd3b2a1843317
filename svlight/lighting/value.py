"""The lights stage's decisions as one ``Lighting`` value, and back from its stored output.

The lights unit stores its decisions as data (docs/pipeline.md): an ``emission_scale`` array
(one per shape; removed emitters at 0) and attrs ``removed_emitters``, ``panorama_key``,
``rotation_deg``, ``window_scale`` (the pool panorama's weight, normalisation included) and
``environment_scale`` (a source's own sky: normalisation times its e). ``lighting_from_unit``
turns them into the ``Lighting`` that every render takes: it is the only reader of that layout.

``lights.window_scale`` is applied in one place, ``window_sky_scale``: the lights stage uses it for
the panorama the pilot sees and for the one it stores; renders read the stored scale as it is.

The types themselves live in ``svlight.mitsuba.lighting_spec`` (below this package, so that the
Mitsuba adaptors take them without importing lighting policy); they are re-exported here.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.scenes.record import SceneRecord

__all__ = ["Environment", "Lighting", "lighting_from_unit", "own_sky", "pool_sky", "window_sky_scale"]


def window_sky_scale(window_scale: float, factor: float = 1.0, emitters_at: float = 1.0) -> float:
    """The radiance scale of a pool panorama behind the windows: ``window_scale · factor / emitters_at``.

    ``window_scale`` (``lights.window_scale``) is the panorama's weight against emitters at e = 1;
    ``factor`` the scene's normalisation (1 for procedural houses); ``emitters_at``: the scale
    the emitters are rendered at when that is not their final e (the pilot: 1 instead of the
    reference e, so the panorama takes ``1 / REFERENCE_E`` to keep its weight against them).
    """
    return float(window_scale) * float(factor) / float(emitters_at)


def pool_sky(panorama_key: str, latlong: np.ndarray, rotation_deg: float, scale: float) -> Environment:
    """A pool panorama (``[H, W, 3]`` linear radiance, from unit ``panorama_key``) as the sky, turned
    ``rotation_deg`` about +Y."""
    return Environment(kind="latlong", data=np.asarray(latlong, np.float32), rotation_deg=rotation_deg,
                       scale=scale, source=panorama_key)


def own_sky(record: SceneRecord, scale: float = 1.0) -> Environment | None:
    """The sky the source itself carries (``record.environment``) times ``scale``; None without one."""
    if record.environment is None:
        return None
    sky = Environment.from_spec(record.environment)
    return sky if scale == 1.0 else sky.scaled(scale)


def lighting_from_unit(record: SceneRecord, emission_scale: np.ndarray, attrs: dict[str, Any],
                       latlong: np.ndarray | None = None) -> Lighting:
    """The ``Lighting`` a lights unit stored for ``record``.

    ``emission_scale``, ``attrs``: the unit's array and attrs; ``latlong``: the panorama its
    ``panorama_key`` names (required when it names one). A source's own
    sky is used when no panorama was drawn, scaled by ``environment_scale`` when the unit has
    one (units from before normalisation existed have none, and keep the sky as ingested).
    """
    scales = np.asarray(emission_scale).reshape(-1)
    if len(scales) != len(record.shapes):
        raise ValueError(f"lights unit has {len(scales)} emission scales for {len(record.shapes)} shapes")
    environment = None
    if attrs.get("panorama_key"):
        if latlong is None:
            raise ValueError(f"lights unit names panorama {attrs['panorama_key']} but no panorama was given")
        environment = pool_sky(attrs["panorama_key"], latlong, float(attrs["rotation_deg"]),
                               float(attrs.get("window_scale", 1.0)))
    elif record.environment is not None:
        environment = own_sky(record, float(attrs["environment_scale"]) if "environment_scale" in attrs else 1.0)
    return Lighting(emitter_scales=scales, removed_emitters=_indices(attrs.get("removed_emitters", ())),
                    environment=environment)


def _indices(values: Iterable[Any]) -> frozenset[int]:
    return frozenset(int(i) for i in values)
