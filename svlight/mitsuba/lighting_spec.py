"""How a scene is lit, as one frozen value: the ``Lighting`` that every render takes.

``Lighting`` gathers what used to travel as loose keyword arguments (emission scales, removed
shapes, an environment dict, a portals flag): per-shape emitter scales, emitters switched off,
shapes left out of the scene, a typed ``Environment`` and whether (and how) the environment is
sampled through the windows. ``svlight.mitsuba.scene_builder.build_scene`` reads it; the lights
stage's output becomes one (``svlight.lighting.value``).

The plain data lives here, below ``svlight.lighting``, so that the Mitsuba adaptors can take it
without importing the lighting policy (imports point down only). Both classes are frozen
dataclasses with defaults: a new light setting is one more field, and ``dataclasses.replace``
derives a variant (``Lighting.with_portals``).

``Lighting()`` is the record as it is: every emitter at scale 1, nothing removed, no sky.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

# Environment kinds the scene builder renders (``svlight.mitsuba.envmap``); a source may carry
# another (e.g. sunsky), which is kept as data and refused when a scene is built with it.
ENVIRONMENT_KINDS = ("latlong", "envmap", "constant")


@dataclass(frozen=True)
class Environment:
    """The sky: a latlong panorama (``data``), an HDR file (``path``) or a constant ``radiance``.

    ``scale`` multiplies its radiance (all kinds). Orientation: ``to_world`` (16 floats, a
    row-major 4x4, as ingested from a source) or else ``rotation_deg`` about +Y (right-hand rule,
    ``svlight.mitsuba.envmap``). ``source`` names where ``data`` came from (the pool panorama's
    unit key; "" for a source's own sky); ``data`` itself is not compared (two skies from one
    panorama are equal when their sources, orientation and scale are).
    """

    kind: str
    data: np.ndarray | None = field(default=None, compare=False, repr=False)
    path: str = ""
    radiance: tuple[float, float, float] | None = None
    rotation_deg: float = 0.0
    to_world: tuple[float, ...] | None = None
    scale: float = 1.0
    source: str = ""
    rows: str = ""  # "mitsuba": an envmap file authored for Mitsuba's envmap (pole-pinned rows), used as it is

    def __post_init__(self) -> None:
        if self.radiance is not None:
            object.__setattr__(self, "radiance", tuple(float(c) for c in self.radiance))
        if self.to_world is not None:
            m = tuple(float(c) for c in np.asarray(self.to_world, np.float64).reshape(-1))
            if len(m) != 16:
                raise ValueError(f"environment to_world must be a 4x4 matrix, got {len(m)} numbers")
            object.__setattr__(self, "to_world", m)
        object.__setattr__(self, "rotation_deg", float(self.rotation_deg))
        object.__setattr__(self, "scale", float(self.scale))

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> Environment:
        """A record's environment dict (``SceneRecord.environment``, as ingested) as a typed value.

        Keys: ``type``, ``data`` (latlong), ``filename`` (envmap), ``radiance`` (constant),
        ``rotation_deg``, ``to_world``, ``scale``, ``rows``. A constant sky's ``scale`` in the dict is not
        read: ingest folds its value into ``radiance``.
        """
        kind = str(spec.get("type"))
        return cls(
            kind=kind,
            data=None if spec.get("data") is None else np.asarray(spec["data"], np.float32),
            path=str(spec.get("filename") or ""),
            radiance=None if spec.get("radiance") is None else tuple(spec["radiance"]),
            rotation_deg=float(spec.get("rotation_deg", 0.0)),
            to_world=spec.get("to_world"),
            scale=1.0 if kind == "constant" else float(spec.get("scale", 1.0)),
            rows=str(spec.get("rows") or ""),
        )

    def scaled(self, factor: float) -> Environment:
        """The same sky with its radiance multiplied by ``factor``."""
        return replace(self, scale=self.scale * float(factor))


@dataclass(frozen=True)
class Lighting:
    """Everything about the light of one render, except the record's own emission values.

    ``emitter_scales``: one multiplier per record shape (None: 1 for all), applied to its emission.
    ``removed_emitters``: shapes whose emission is switched off; their geometry stays (an erroneous
    emitter that is really a floor or wall, paper §3.2). ``removed_shapes``: shapes left out of the
    scene entirely, geometry too (and windows among them no longer let the sky in).
    ``environment``: the sky, or None. ``portals``: sample the environment through the record's
    windows (``svlight.mitsuba.portal_emitter``: same expectation, less noise in window-lit rooms);
    ``portal_env_fraction`` fixes the share of plain environment sampling (None: from its peaks).
    """

    emitter_scales: tuple[float, ...] | None = None
    removed_emitters: frozenset[int] = frozenset()
    removed_shapes: frozenset[int] = frozenset()
    environment: Environment | None = None
    portals: bool = False
    portal_env_fraction: float | None = None

    def __post_init__(self) -> None:
        if self.emitter_scales is not None:
            scales = np.asarray(self.emitter_scales, np.float64).reshape(-1)
            if not np.all(np.isfinite(scales)) or (scales < 0.0).any():
                raise ValueError("emitter_scales must be finite and >= 0")
            # Exact: float32 scales (as stored) become the same float64 values the renderer multiplies by.
            object.__setattr__(self, "emitter_scales", tuple(float(s) for s in scales))
        object.__setattr__(self, "removed_emitters", frozenset(int(i) for i in self.removed_emitters))
        object.__setattr__(self, "removed_shapes", frozenset(int(i) for i in self.removed_shapes))
        object.__setattr__(self, "portals", bool(self.portals))

    def shape_scales(self, n_shapes: int) -> np.ndarray:
        """float64 ``[n_shapes]``: each shape's emission multiplier, 0 for removed emitters."""
        if self.emitter_scales is None:
            scale = np.ones(n_shapes)
        else:
            scale = np.asarray(self.emitter_scales, np.float64)
            if len(scale) != n_shapes:
                raise ValueError(f"emitter_scales has {len(scale)} entries for {n_shapes} shapes")
        off = [i for i in self.removed_emitters if 0 <= i < n_shapes]
        if len(off) != len(self.removed_emitters):
            raise ValueError(f"removed_emitters {sorted(self.removed_emitters)} outside the {n_shapes} shapes")
        scale[off] = 0.0
        return scale

    def with_portals(self, portals: bool = True, env_fraction: float | None = None) -> Lighting:
        """This lighting with window portal sampling switched on or off (a render setting, not a light)."""
        return replace(self, portals=portals, portal_env_fraction=env_fraction)
