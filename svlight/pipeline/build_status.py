"""A build's status per stage, in DAG order (the order needs the stage registry, so it lives in the engine)."""

from __future__ import annotations

from svlight.pipeline.dag import StageGraph
from svlight.pipeline.registry import load_stages
from svlight.storage.manifest_io import stage_names_on_disk
from svlight.storage.manifest_query import StageStatus, planned_stages, snapshot, stage_status
from svlight.storage.store import Store


def stage_order(store: Store) -> list[str]:
    """Stages in DAG order when the build's registry is importable, else as found on disk."""
    snap = snapshot(store)
    on_disk = sorted(set(stage_names_on_disk(store)) | planned_stages(store))
    if snap:
        try:
            order = StageGraph(load_stages(snap["registry"])).order
            return order + [s for s in on_disk if s not in order]
        except Exception:  # an unimportable registry still leaves the manifests readable
            pass
    return on_disk


def build_status(store: Store) -> list[StageStatus]:
    return [stage_status(store, s) for s in stage_order(store)]
