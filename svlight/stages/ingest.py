"""ingest — one unit per house: any scene source → the normalized scene record (Zarr group)."""

from __future__ import annotations

from collections import Counter
from typing import Any, Iterable

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.scenes.record import SceneError
from svlight.scenes.sources import HouseRef, list_houses, load_house
from svlight.schemas.ingest import INGEST_FIELDS


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    refs = list_houses(ctx.config.scenes)
    seen = Counter(r.house_id for r in refs)
    taken: set[str] = set()
    for ref in refs:
        unit_id = ref.house_id
        if seen[ref.house_id] > 1:
            # Two sources claim one house id: each becomes its own unit that fails clearly.
            unit_id = f"{ref.house_id}@{ref.location}"
        if unit_id in taken:
            continue
        taken.add(unit_id)
        yield UnitSpec(unit_id=unit_id, inputs={"source": ref.digest},
                       params={"ref": ref.__dict__, "duplicate": seen[ref.house_id] > 1})


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    ref = HouseRef(**ctx.params["ref"])
    if ctx.params.get("duplicate"):
        raise SceneError(f"{ref.location}: house id '{ref.house_id}' is used by more than one source file")
    record = load_house(ref, ctx.config.scenes)
    arrays, attrs = record.to_arrays()
    ctx.write_arrays(arrays, attrs, item_arrays=())
    lo, hi = record.bbox()
    return [{
        "house_id": record.house_id,
        "source": record.source,
        "location": ref.location,
        "source_digest": ref.digest,
        "n_shapes": len(record.shapes),
        "n_vertices": record.n_vertices,
        "n_faces": record.n_faces,
        "n_emitters": sum(s.is_emitter for s in record.shapes),
        "n_windows": sum(s.is_window for s in record.shapes),
        "n_rooms": len(record.rooms),
        "n_viewpoints": len(record.viewpoints),
        "bbox_min": [float(x) for x in lo],
        "bbox_max": [float(x) for x in hi],
    }]


STAGE = Stage(
    name="ingest",
    version=1,
    inputs=(),
    config=("scenes",),
    unit="house",
    schema=INGEST_FIELDS,
    plan=plan,
    run=run,
    doc="normalized scene: mesh arrays, materials, emitters, windows, rooms, semantic labels",
)
