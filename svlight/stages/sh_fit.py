"""sh_fit — one unit per batch of kept probes: light SH (36x3), depth SH (36) and fit residuals."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Iterable

import numpy as np

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.render import SH_FIT_FIELDS


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    """Batches never straddle houses, so adding a house adds batches and leaves the others' keys."""
    size = ctx.config.sh.batch_size
    rendered = {r["probe_id"]: r for r in ctx.row_dicts("render_probes")}
    houses = {r["image_id"]: r["house_id"] for r in ctx.row_dicts("render_camera")}
    by_house: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for f in ctx.row_dicts("filter"):
        r = rendered.get(f["probe_id"])
        if r is not None:
            by_house[houses.get(r["image_id"], "")].append(r)
    for house in sorted(by_house):
        probes = sorted(by_house[house], key=lambda r: r["probe_id"])
        for b in range(0, len(probes), size):
            batch = probes[b : b + size]
            yield UnitSpec(
                unit_id=f"{house}-b{b // size:04d}",
                inputs={"render_probes": sorted({p["unit_key"] for p in batch})},
                params={"probes": [[p["probe_id"], p["image_id"], p["unit_key"], p["index"]] for p in batch]},
            )


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.sh.basis import degrees
    from svlight.sh.projection import fit_residual, project_cubemap

    lmax = ctx.config.sh.lmax
    probes = ctx.params["probes"]
    cache: dict[str, dict[str, np.ndarray]] = {}
    light, depth = [], []
    for _, _, key, index in probes:
        if key not in cache:
            cache[key] = ctx.read_arrays("render_probes", key, ["light", "depth"])
        light.append(cache[key]["light"][index])
        depth.append(cache[key]["depth"][index])
    light_a = np.stack(light).astype(np.float32)
    depth_a = np.stack(depth).astype(np.float32)
    # Channel axes stated, not inferred: a depth batch [B, 6, N, N] looks like a cubemap of RGB-less texels.
    light_sh = project_cubemap(light_a, lmax, channels=True).astype(np.float32)  # [B, K, 3]
    depth_sh = project_cubemap(depth_a, lmax, channels=False).astype(np.float32)  # [B, K]
    light_res = np.atleast_1d(fit_residual(light_a, light_sh, channels=True))
    depth_res = np.atleast_1d(fit_residual(depth_a, depth_sh, channels=False))
    deg = np.asarray(degrees(lmax))
    ctx.write_arrays({"light_sh": light_sh, "depth_sh": depth_sh})
    rows = []
    for i, (pid, image_id, _, _) in enumerate(probes):
        energy = [float((light_sh[i][deg == l] ** 2).sum()) for l in range(lmax + 1)]
        rows.append({"item_id": pid, "probe_id": pid, "image_id": image_id, "index": i,
                     "light_residual": float(light_res[i]), "depth_residual": float(depth_res[i]),
                     "energy_per_degree": energy})
    return rows


STAGE = Stage(
    name="sh_fit",
    version=2,
    inputs=("filter", "render_probes", "render_camera"),
    config=("sh",),
    unit="batch of probes",
    schema=SH_FIT_FIELDS,
    plan=plan,
    run=run,
    doc="5th-order SH of light (36x3) and depth (36) per kept probe, with fit residuals",
)
