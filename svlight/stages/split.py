"""split — one unit for the whole dataset: train/val by house, the dataset index and its card."""

from __future__ import annotations

import io
import json
from collections import Counter
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from svlight.dataset.card import card_markdown, make_card
from svlight.dataset.split_rule import assign_split
from svlight.pipeline.config import keyed_slice
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.split import HOUSE_INDEX_SCHEMA, SPLIT_FIELDS


# The card records every keyed setting (not machine-specific paths or cluster options).
CARD_SECTIONS = ("build", "scenes", "panoramas", "lights", "cameras", "camera_render", "probe_sampling",
                 "probes", "filter", "sh", "split")


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    houses = ctx.row_dicts("ingest")
    if not houses:
        return
    houses.sort(key=lambda r: r["house_id"])
    yield UnitSpec(
        unit_id="dataset",
        inputs=tuple(r["unit_key"] for r in houses),
        params={"houses": [[r["house_id"], r["unit_key"]] for r in houses]},
    )


def _parquet_bytes(table: pa.Table) -> bytes:
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    cfg = ctx.config.split
    houses = [(h, k, assign_split(h, cfg.salt, cfg.val_fraction)) for h, k in ctx.params["houses"]]
    index = pa.table({"house_id": [h for h, _, _ in houses], "split": [s for _, _, s in houses],
                      "ingest_key": [k for _, k, _ in houses]}, schema=HOUSE_INDEX_SCHEMA)
    out_dir = ctx.output_dir()
    ctx.put_output("houses.parquet", _parquet_bytes(index))
    counts = Counter(s for _, _, s in houses)
    card = make_card(ctx.config.build.name,
                     {"houses": len(houses), "train_houses": counts.get("train", 0),
                      "val_houses": counts.get("val", 0)},
                     keyed_slice(ctx.config, CARD_SECTIONS), {"split": STAGE.version})
    ctx.put_output("card.json", json.dumps(card, indent=1, sort_keys=True).encode())
    ctx.put_output("CARD.md", card_markdown(card).encode())
    return [{"item_id": h, "house_id": h, "split": s, "n_images": 0, "n_probes": 0, "dataset_dir": out_dir}
            for h, _, s in houses]


STAGE = Stage(
    name="split",
    version=1,
    inputs=("ingest",),
    config=("split", "build"),
    unit="dataset",
    schema=SPLIT_FIELDS,
    plan=plan,
    run=run,
    doc="train/val by house; consolidated dataset + dataset card",
)
