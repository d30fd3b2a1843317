"""split — one unit for the whole dataset: train/val by house, the consolidated dataset and its card."""

from __future__ import annotations

import io
import json
import logging
from collections import Counter, defaultdict
from typing import Any, Iterable

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from svlight.dataset.card import card_markdown, input_sources, make_card
from svlight.dataset.layout import DIMS, IMAGES_PER_SHARD, IMAGES_SCHEMA, PROBES_SCHEMA, SPLITS
from svlight.dataset.metadata import array_attrs, group_attrs
from svlight.dataset.split_rule import assign_splits, split_warnings
from svlight.dataset.targets import patch_targets
from svlight.dataset.writer import SplitWriter
from svlight.pipeline.config import keyed_slice
from svlight.pipeline.inputs import UnitInputs
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.split import HOUSE_INDEX_SCHEMA, SPLIT_FIELDS
from svlight.storage.keys import rng_for_key, unit_key

# The card records every keyed setting (not machine-specific paths or cluster options).
CARD_SECTIONS = ("build", "scenes", "panoramas", "lights", "cameras", "camera_render", "probe_sampling",
                 "probes", "filter", "sh", "split")
# What the dataset's content (its order) depends on beside the inputs; the other card sections reach it
# through the upstream keys, or only change the card.
DATA_SECTIONS = ("split", "build", "probes")

log = logging.getLogger(__name__)


def _sides(config: Any, house_ids: Iterable[str]) -> dict[str, str]:
    cfg = config.split
    return assign_splits(house_ids, cfg.salt, cfg.val_fraction, cfg.min_val_houses)


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    houses = sorted(ctx.row_dicts("ingest"), key=lambda r: r["house_id"])
    if not houses:
        return
    for message in split_warnings(_sides(ctx.config, [h["house_id"] for h in houses])):
        log.warning("WARNING split: %s", message)  # planning runs in the driver: the user sees it
    cubes = {r["probe_id"]: r for r in ctx.row_dicts("render_probes")}
    cams = {r["image_id"]: r for r in ctx.row_dicts("cameras")}
    renders = {r["image_id"]: r for r in ctx.row_dicts("render_camera")}
    sampled = {r["probe_id"]: r for r in ctx.row_dicts("probe_sampling")}
    filtered = {r["probe_id"]: r for r in ctx.row_dicts("filter")}
    probes, images_used = [], set()
    for r in sorted(ctx.row_dicts("sh_fit"), key=lambda r: r["probe_id"]):
        s, c = sampled.get(r["probe_id"]), cubes.get(r["probe_id"])
        if s is None or c is None or r["image_id"] not in renders or r["image_id"] not in cams:
            continue
        f = filtered.get(r["probe_id"], {})
        probes.append({"probe_id": r["probe_id"], "image_id": r["image_id"], "sh_key": r["unit_key"],
                       "index": r["index"], "cube_key": c["unit_key"], "cube_index": c["index"],
                       "quadrant": s["quadrant"], "u": s["u"], "v": s["v"],
                       "u_norm": s["u_norm"], "v_norm": s["v_norm"], "position": s["position"],
                       "normal": s["normal"], "mean_intensity": f.get("mean_intensity"),
                       "light_residual": r["light_residual"], "depth_residual": r["depth_residual"]})
        images_used.add(r["image_id"])
    images = []
    for image_id in sorted(images_used):
        rc, cam = renders[image_id], cams[image_id]
        images.append({"image_id": image_id, "house_id": rc["house_id"], "scene_id": rc["scene_id"],
                       "render_key": rc["unit_key"], "width": rc["width"], "height": rc["height"],
                       "origin": cam["origin"], "target": cam["target"], "up": cam["up"], "fov_deg": cam["fov_deg"]})
    inputs = {"ingest": [h["unit_key"] for h in houses], "render_camera": [i["render_key"] for i in images],
              "sh_fit": sorted({p["sh_key"] for p in probes}), "render_probes": sorted({p["cube_key"] for p in probes})}
    # The shuffle is drawn from a key of the inputs and DATA_SECTIONS only (the unit key of split v3, before
    # the card's sections were declared): a setting only the card records re-writes the card, not the order.
    shuffle_key = unit_key(STAGE.name, STAGE.version, keyed_slice(ctx.config, DATA_SECTIONS),
                           UnitInputs(inputs).flat(), ctx.config.build.seed, "dataset")
    yield UnitSpec(unit_id="dataset", inputs=inputs,
                   params={"shuffle_key": shuffle_key, "houses": [[h["house_id"], h["unit_key"]] for h in houses],
                           "images": images, "probes": probes,
                           "sources": input_sources(houses, ctx.row_dicts("lights"), ctx.row_dicts("panoramas"))})


def _parquet_bytes(table: pa.Table) -> bytes:
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def camera_to_world(img: dict[str, Any]) -> list[float]:
    """4x4 row-major camera-to-world; columns x right, y up, z backward (docs/conventions.md)."""
    o, t, up = (np.asarray(img[k], np.float64) for k in ("origin", "target", "up"))
    z = o - t
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, o
    return [float(v) for v in m.reshape(-1)]


def intrinsics(width: int, height: int, fov_deg: float) -> dict[str, float]:
    """Pinhole intrinsics in pixels of a horizontal field of view (square pixels, centred principal point)."""
    f = (width / 2.0) / np.tan(np.radians(fov_deg) / 2.0)
    return {"fx_px": float(f), "fy_px": float(f), "cx_px": width / 2.0, "cy_px": height / 2.0}


def _probe_cubes(ctx: UnitContext, p: dict, cache: dict[str, dict[str, np.ndarray]],
                 n: int) -> tuple[np.ndarray, np.ndarray]:
    """One probe's (light [6, n, n, 3], depth [6, n, n]) cubemaps from its render_probes unit."""
    if p["cube_key"] not in cache:
        cache[p["cube_key"]] = ctx.read_arrays("render_probes", p["cube_key"], ["light", "depth"])
    light, depth = cache[p["cube_key"]]["light"][p["cube_index"]], cache[p["cube_key"]]["depth"][p["cube_index"]]
    if light.shape[:3] != (6, n, n):
        raise ValueError(f"probe {p['probe_id']}: cubemap {light.shape} is not 6 faces of {n}x{n}")
    return light, depth


def _write_split(ctx: UnitContext, split: str, images: list[dict], probes_by_image: dict[str, list[dict]],
                 image_rows: list[dict], probe_rows: list[dict]) -> dict[str, str]:
    n_probes = sum(len(probes_by_image[i["image_id"]]) for i in images)
    h, w = (images[0]["height"], images[0]["width"]) if images else (1, 1)
    n, far, with_cubes = ctx.config.probes.face_size, ctx.config.probes.far_m, ctx.config.split.cubemaps
    writer = SplitWriter(ctx.store, ctx.output_dir(), split, len(images), (h, w), n_probes,
                         face_size=n if with_cubes else None,
                         group_attrs=group_attrs(split, n, far, (h, w)),
                         array_attrs={k: array_attrs(k, far, n) for k in DIMS})
    sh_cache: dict[str, dict[str, np.ndarray]] = {}
    targets: dict[str, list[np.ndarray]] = defaultdict(list)
    p_index = 0
    for b in range(0, len(images), IMAGES_PER_SHARD):
        block, block_ids, probe_ids = [], [], []
        cubes: dict[str, list[np.ndarray]] = defaultdict(list)  # streamed per block: cubemaps are large
        for i_local, img in enumerate(images[b : b + IMAGES_PER_SHARD]):
            i = b + i_local
            arr = ctx.read_arrays("render_camera", img["render_key"], ["rgb", "albedo"])
            rgb, albedo = arr["rgb"][0].astype(np.float32), arr["albedo"][0].astype(np.float32)
            if rgb.shape[:2] != (h, w):
                raise ValueError(f"image {img['image_id']} is {rgb.shape[1]}x{rgb.shape[0]}, the dataset {w}x{h}")
            block.append(rgb)
            block_ids.append(img["image_id"])
            image_rows.append({"image_id": img["image_id"], "house_id": img["house_id"], "scene_id": img["scene_id"],
                               "split": split, "index": i, "width": w, "height": h, "fov_deg": img["fov_deg"],
                               **intrinsics(w, h, img["fov_deg"]), "camera_to_world": camera_to_world(img)})
            cube_cache: dict[str, dict[str, np.ndarray]] = {}  # one render_probes unit per image
            for p in probes_by_image[img["image_id"]]:
                if with_cubes:
                    light_cube, depth_cube = _probe_cubes(ctx, p, cube_cache, n)
                    cubes["light_cube"].append(light_cube)
                    cubes["depth_cube"].append(depth_cube)
                if p["sh_key"] not in sh_cache:
                    sh_cache[p["sh_key"]] = ctx.read_arrays("sh_fit", p["sh_key"], ["light_sh", "depth_sh"])
                sh = sh_cache[p["sh_key"]]
                alb, shade = patch_targets(rgb, albedo, p["u"], p["v"])
                targets["light_sh"].append(sh["light_sh"][p["index"]])
                targets["depth_sh"].append(sh["depth_sh"][p["index"]])
                targets["albedo"].append(alb)
                targets["shading"].append(shade)
                probe_ids.append(p["probe_id"])
                probe_rows.append({
                    "probe_id": p["probe_id"], "image_id": img["image_id"], "house_id": img["house_id"],
                    "split": split, "index": p_index, "image_index": i, "quadrant": p["quadrant"], "u": p["u"],
                    "v": p["v"], "u_norm": p["u_norm"], "v_norm": p["v_norm"], "position": p["position"],
                    "normal": p["normal"], "mean_intensity": p["mean_intensity"],
                    "light_residual": p["light_residual"], "depth_residual": p["depth_residual"]})
                p_index += 1
        writer.append("images", np.stack(block))
        writer.append("image_id", np.array(block_ids))
        writer.append("probe_id", np.array(probe_ids, dtype=str))
        for name, items in cubes.items():
            writer.append(name, np.stack(items))
    for name in ("light_sh", "depth_sh", "albedo", "shading"):
        if targets[name]:
            writer.append(name, np.stack(targets[name]))
    return writer.checksums()


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    side = _sides(ctx.config, [h for h, _ in ctx.params["houses"]])
    probes_by_image: dict[str, list[dict]] = defaultdict(list)
    for p in ctx.params["probes"]:
        probes_by_image[p["image_id"]].append(p)
    image_rows: list[dict] = []
    probe_rows: list[dict] = []
    rng = rng_for_key(ctx.params["shuffle_key"])
    for split in SPLITS:
        images = [i for i in ctx.params["images"] if side[i["house_id"]] == split]
        order = rng.permutation(len(images))  # shards mix houses: shuffled reads stay well mixed
        ctx.checksums.update(_write_split(ctx, split, [images[k] for k in order], probes_by_image,
                                          image_rows, probe_rows))
    houses = pa.table({"house_id": [h for h, _ in ctx.params["houses"]],
                       "split": [side[h] for h, _ in ctx.params["houses"]],
                       "ingest_key": [k for _, k in ctx.params["houses"]]}, schema=HOUSE_INDEX_SCHEMA)
    ctx.put_output("houses.parquet", _parquet_bytes(houses))
    ctx.put_output("images.parquet", _parquet_bytes(pa.Table.from_pylist(image_rows, schema=IMAGES_SCHEMA)))
    ctx.put_output("probes.parquet", _parquet_bytes(pa.Table.from_pylist(probe_rows, schema=PROBES_SCHEMA)))
    n_img = Counter(r["split"] for r in image_rows)
    n_prb = Counter(r["split"] for r in probe_rows)
    n_house = Counter(side.values())
    counts = {"houses": len(side)}
    for s in SPLITS:
        counts.update({f"{s}_houses": n_house.get(s, 0), f"{s}_images": n_img.get(s, 0),
                       f"{s}_probes": n_prb.get(s, 0)})
    card = make_card(ctx.config.build.name, counts, keyed_slice(ctx.config, CARD_SECTIONS),
                     {"split": STAGE.version}, face_size=ctx.config.probes.face_size, far_m=ctx.config.probes.far_m,
                     sources=ctx.params.get("sources", {}), warnings=split_warnings(side),
                     cubemaps=ctx.config.split.cubemaps)
    ctx.put_output("card.json", json.dumps(card, indent=1, sort_keys=True).encode())
    ctx.put_output("CARD.md", card_markdown(card).encode())
    img_per_house = Counter(r["house_id"] for r in image_rows)
    prb_per_house = Counter(r["house_id"] for r in probe_rows)
    return [{"item_id": h, "house_id": h, "split": side[h], "n_images": img_per_house.get(h, 0),
             "n_probes": prb_per_house.get(h, 0), "dataset_dir": ctx.output_dir()}
            for h, _ in ctx.params["houses"]]


STAGE = Stage(
    name="split",
    version=4,  # 4: probe_id / image_id / face coordinate arrays (dims renamed); shading cells masked (NaN)
    inputs=("ingest", "panoramas", "lights", "cameras", "render_camera", "probe_sampling", "render_probes", "filter",
            "sh_fit"),
    # The card records every keyed setting, so the unit is keyed on them all: a setting that changes no
    # upstream key (a filter threshold that keeps the same probes) must still re-write the card.
    config=CARD_SECTIONS,
    unit="dataset",
    schema=SPLIT_FIELDS,
    plan=plan,
    run=run,
    doc="train/val by house; consolidated dataset (Zarr + Parquet index, probe cubemaps) + dataset card",
)
