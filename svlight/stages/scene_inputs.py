"""Reading a scene variant's inputs (house record, lighting, panorama) from upstream units."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from svlight.lighting.value import Lighting, lighting_from_unit
from svlight.pipeline.stage import UnitContext
from svlight.scenes.record import SceneRecord


@dataclass
class SceneInputs:
    record: SceneRecord
    lighting: Lighting


def load_record(ctx: UnitContext, ingest_key: str) -> SceneRecord:
    arrays = ctx.read_arrays("ingest", ingest_key)
    return SceneRecord.from_arrays(arrays, ctx.read_attrs("ingest", ingest_key))


def load_lighting(ctx: UnitContext, lights_key: str, record: SceneRecord) -> Lighting:
    """The ``Lighting`` lights unit ``lights_key`` stored for ``record`` (with the panorama it names)."""
    scales = ctx.read_arrays("lights", lights_key, ["emission_scale"])["emission_scale"]
    attrs = ctx.read_attrs("lights", lights_key)
    latlong = None
    if attrs.get("panorama_key"):
        latlong = ctx.read_arrays("panoramas", attrs["panorama_key"], ["latlong"])["latlong"]
    return lighting_from_unit(record, scales, attrs, latlong)


def load_scene_inputs(ctx: UnitContext, keys: dict[str, str], geometry_only: bool = False) -> SceneInputs:
    """The record plus, unless ``geometry_only``, the variant's ``Lighting``.

    ``keys`` names the upstream units: the ``ingest`` and ``lights`` keys (the lights unit
    names its panorama).
    """
    record = load_record(ctx, keys["ingest"])
    if geometry_only:
        return SceneInputs(record, Lighting())
    return SceneInputs(record, load_lighting(ctx, keys["lights"], record))


def pose_of(row: dict[str, Any]) -> dict[str, Any]:
    """A camera pose dict from a cameras manifest row."""
    return {"origin": list(row["origin"]), "target": list(row["target"]), "up": list(row["up"]),
            "fov_deg": float(row["fov_deg"])}


def loads(text: str | None) -> Any:
    return json.loads(text) if text else None
