"""Reading a scene variant's inputs (house record, lighting, panorama) from upstream units."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from svlight.pipeline.stage import UnitContext
from svlight.lighting.emitter_scales import scaled_environment
from svlight.scenes.record import SceneRecord


@dataclass
class SceneInputs:
    record: SceneRecord
    emission_scale: np.ndarray | None
    removed: list[int]
    environment: dict[str, Any] | None


def load_record(ctx: UnitContext, ingest_key: str) -> SceneRecord:
    arrays = ctx.read_arrays("ingest", ingest_key)
    return SceneRecord.from_arrays(arrays, ctx.read_attrs("ingest", ingest_key))


def load_scene_inputs(ctx: UnitContext, keys: dict[str, str], geometry_only: bool = False) -> SceneInputs:
    """The record plus, unless ``geometry_only``, the variant's emitter scales and panorama.

    ``keys`` names the upstream units: the ``ingest`` and ``lights`` keys (the lights unit
    names its panorama).
    """
    record = load_record(ctx, keys["ingest"])
    if geometry_only:
        return SceneInputs(record, None, [], None)
    lights = ctx.read_arrays("lights", keys["lights"])
    attrs = ctx.read_attrs("lights", keys["lights"])
    environment = None
    if attrs.get("panorama_key"):
        pano = ctx.read_arrays("panoramas", attrs["panorama_key"], ["latlong"])["latlong"]
        environment = {"type": "latlong", "data": pano, "rotation_deg": float(attrs["rotation_deg"]),
                       "scale": float(attrs.get("window_scale", 1.0))}
    elif record.environment is not None:
        environment = record.environment
        if "environment_scale" in attrs:  # the lights stage's normalisation and e for the source's own sky
            environment = scaled_environment(environment, float(attrs["environment_scale"]))
    # Removed emitters carry a zero scale; their shapes stay in the scene.
    return SceneInputs(record, lights["emission_scale"], [], environment)


def pose_of(row: dict[str, Any]) -> dict[str, Any]:
    """A camera pose dict from a cameras manifest row."""
    return {"origin": list(row["origin"]), "target": list(row["target"]), "up": list(row["up"]),
            "fov_deg": float(row["fov_deg"])}


def loads(text: str | None) -> Any:
    return json.loads(text) if text else None
