"""Questions answered from manifests and plans alone: per-stage status, current rows, the dataset."""

from __future__ import annotations

import json
import re
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc

from svlight.storage.manifest_io import read_plan, read_stage, stage_names_on_disk, unit_statuses
from svlight.storage.store import CONFIG_SNAPSHOT, TMP_MARK, Store




@dataclass
class StageStatus:
    stage: str
    planned: int | None  # None: not planned yet (its upstream has not run)
    units: Counter = field(default_factory=Counter)  # ok / rejected / failed / pending over the plan
    items: Counter = field(default_factory=Counter)  # row statuses over the plan
    stale: int = 0  # committed units outside the current plan (older configs)

    def as_dict(self) -> dict[str, Any]:
        return {"stage": self.stage, "planned": self.planned, "units": dict(self.units),
                "items": dict(self.items), "stale": self.stale}


def rows_of_units(table: pa.Table, keys: set[str] | list[str]) -> pa.Array:
    """Mask of the rows whose unit key is in ``keys``."""
    return pc.is_in(table["unit_key"], value_set=pa.array(sorted(keys), pa.string()))


def snapshot(store: Store) -> dict[str, Any] | None:
    if not store.exists(CONFIG_SNAPSHOT):
        return None
    return json.loads(store.read_bytes(CONFIG_SNAPSHOT))


def planned_stages(store: Store) -> set[str]:
    """Stages with a plan file: half-written temp files and empty files (a full disk) are not stages."""
    out = set()
    for n in store.ls("plans"):
        if not n.endswith(".parquet") or TMP_MARK in n:
            continue
        try:
            if store.fs.size(store.path(f"plans/{n}")) == 0:
                continue
        except OSError:
            continue
        out.add(n[: -len(".parquet")])
    return out


def stage_order(store: Store) -> list[str]:
    """Stages in the DAG order the last build recorded in its snapshot, then any others found on disk.

    The order comes from the root, not from importing the stage registry: storage sits below the
    engine and never imports it. A root whose snapshot has no order lists its stages sorted.
    """
    snap = snapshot(store) or {}
    on_disk = sorted(set(stage_names_on_disk(store)) | planned_stages(store))
    order = [s for s in snap.get("stage_order", []) if isinstance(s, str)]
    return order + [s for s in on_disk if s not in order]


def build_status(store: Store) -> list[StageStatus]:
    return [stage_status(store, s) for s in stage_order(store)]


def plan_keys(store: Store, stage: str) -> set[str] | None:
    plan = read_plan(store, stage)
    return None if plan is None else set(plan["unit_key"].to_pylist())


def stage_status(store: Store, stage: str) -> StageStatus:
    keys = plan_keys(store, stage)
    statuses = unit_statuses(store, stage)
    st = StageStatus(stage, planned=None if keys is None else len(keys))
    scope = keys if keys is not None else set(statuses)
    for k in scope:
        st.units[statuses.get(k, "pending")] += 1
    st.stale = len(set(statuses) - scope)
    table = read_stage(store, stage, ["unit_key", "status"])
    if table is not None and scope:
        cur = table.filter(rows_of_units(table, scope))
        st.items.update(cur["status"].to_pylist())
    return st


def current_table(store: Store, stage: str, ok_only: bool = True) -> pa.Table | None:
    """Rows of the current plan's units of a stage."""
    table = read_stage(store, stage)
    keys = plan_keys(store, stage)
    if table is None:
        return None
    if keys is not None:
        table = table.filter(rows_of_units(table, keys))
    if ok_only:
        table = table.filter(pc.equal(table["status"], "ok"))
    return table


def failures(store: Store, stage: str) -> list[dict[str, Any]]:
    table = current_table(store, stage, ok_only=False)
    if table is None:
        return []
    failed = table.filter(pc.equal(table["status"], "failed"))
    return failed.select(["unit_id", "error_class", "error_message", "traceback_digest"]).to_pylist()


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def reason_category(reason: str | None) -> str:
    """A rejection reason with its numbers replaced by '#', so equal causes group together."""
    return _NUMBER.sub("#", reason or "(no reason given)").strip()


def _number_range(values: list[str]) -> str:
    """One slot of a reason group: the value when all agree, else 'lowest–highest' as they were written."""
    distinct = sorted(set(values), key=float)
    if len(distinct) == 1:
        return distinct[0]
    return f"{distinct[0]}\u2013{distinct[-1]}"


def summarise_reasons(counts: Counter) -> Counter:
    """Reasons grouped by ``reason_category``, each number shown as the range observed in the group.

    ``one surface fills 51% of the view (> 50%)`` and ``... 97% ... (> 50%)`` become
    ``one surface fills 51–97% of the view (> 50%)``: the threshold (equal in every reason of a
    group) stays as written, figures that differ show their range, so a reader sees both what the
    rule asks and how far the rejected items were from it.
    """
    slots: dict[str, list[list[str]]] = {}
    first: dict[str, str] = {}
    totals: Counter = Counter()
    for reason, n in counts.items():
        text = (reason or "(no reason given)").strip()
        cat = reason_category(text)
        totals[cat] += n
        first.setdefault(cat, text)
        numbers = _NUMBER.findall(text)
        group = slots.setdefault(cat, [[] for _ in numbers])
        for slot, value in zip(group, numbers):
            slot.append(value)
    out: Counter = Counter()
    for cat, n in totals.items():
        ranges = iter([_number_range(v) for v in slots[cat]])
        out[_NUMBER.sub(lambda _m: next(ranges), first[cat])] += n  # the group's first reason as the template
    return out


def rejections(store: Store, stage: str, grouped: bool = False) -> Counter:
    """Rejection reasons of the current plan's rows, as written or grouped (``summarise_reasons``)."""
    table = current_table(store, stage, ok_only=False)
    if table is None:
        return Counter()
    rej = table.filter(pc.equal(table["status"], "rejected"))
    reasons = Counter(rej["reason"].to_pylist())
    return summarise_reasons(reasons) if grouped else reasons


def dataset_dir(store: Store) -> str | None:
    """Root-relative folder of the current consolidated dataset (the split stage's output)."""
    table = current_table(store, "split")
    if table is None or table.num_rows == 0:
        return None
    return table["dataset_dir"][0].as_py()


@dataclass
class DatasetStatus:
    """Which consolidated dataset is current, and which older ones are still on disk."""

    current: str | None  # root-relative folder of the current plan's split output; None when not built
    others: list[str] = field(default_factory=list)  # split outputs of other (older) configs

    def as_dict(self) -> dict[str, Any]:
        return {"current": self.current, "others": list(self.others)}


def dataset_status(store: Store, stage: str = "split") -> DatasetStatus:
    """The current dataset folder and the other ``outputs/<stage>/<key>`` folders beside it."""
    current = dataset_dir(store) if read_stage(store, stage, ["unit_key"]) is not None else None
    on_disk = [f"outputs/{stage}/{name}" for name in store.ls(f"outputs/{stage}")]
    return DatasetStatus(current, [d for d in on_disk if d != current])

