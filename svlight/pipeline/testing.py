"""A small DAG of cheap stages for exercising the engine (tests and benchmarks).

``numbers`` makes one unit per integer (count = ``scenes.n_houses``), ``squares`` writes
each square as an array, ``total`` sums them in one unit. A unit id listed in
``scenes.paths`` as ``"fail:<id>"`` fails; ``"die:<id>"`` kills its worker process every
time and ``"dieonce:<id>:<marker file>"`` only on the first attempt, so the retry of units
whose worker died can be tested (process executors only: in-process it would end the build).
``"sleep:<seconds>"`` makes every ``numbers`` unit take that long (to act on a build mid-way).
"""

from __future__ import annotations

import os
import time
from typing import Any, Iterable

import numpy as np
import pyarrow as pa

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec

REGISTRY = "svlight.pipeline.testing:STAGES"


def _plan_numbers(ctx: PlanContext) -> Iterable[UnitSpec]:
    for i in range(ctx.config.scenes.n_houses):
        yield UnitSpec(unit_id=f"n{i:06d}", params={"i": i})


def _run_numbers(ctx: UnitContext) -> list[dict[str, Any]]:
    paths = ctx.config.scenes.paths
    if f"fail:{ctx.unit_id}" in paths:
        raise ValueError(f"unit {ctx.unit_id} was told to fail")
    if f"die:{ctx.unit_id}" in paths:
        os._exit(17)  # a worker lost mid-unit: no exception, no row, the process is gone
    for p in paths:
        if p.startswith("sleep:"):
            time.sleep(float(p.split(":", 1)[1]))
        if p.startswith(f"dieonce:{ctx.unit_id}:"):
            marker = p.split(":", 2)[2]
            if not os.path.exists(marker):
                open(marker, "w").close()
                os._exit(17)
    return [{"value": int(ctx.params["i"]), "noise": float(ctx.rng.random())}]


def _plan_squares(ctx: PlanContext) -> Iterable[UnitSpec]:
    for row in ctx.row_dicts("numbers"):
        yield UnitSpec(unit_id=row["unit_id"], inputs={"numbers": row["unit_key"]}, params={"value": row["value"]})


def _run_squares(ctx: UnitContext) -> list[dict[str, Any]]:
    v = ctx.params["value"]
    ctx.write_arrays({"square": np.full((2, 3), v * v, np.int64)})
    return [{"square": v * v}]


def _plan_total(ctx: PlanContext) -> Iterable[UnitSpec]:
    rows = ctx.row_dicts("squares")
    if rows:
        yield UnitSpec(unit_id="total", inputs={"squares": [r["unit_key"] for r in rows]},
                       params={"squares": [r["square"] for r in rows]})


def _run_total(ctx: UnitContext) -> list[dict[str, Any]]:
    return [{"total": int(sum(ctx.params["squares"]))}]


STAGES = (
    Stage("numbers", 1, (), ("scenes",), "integer", pa.schema([("value", pa.int64()), ("noise", pa.float64())]),
          _plan_numbers, _run_numbers),
    Stage("squares", 1, ("numbers",), ("build",), "integer", pa.schema([("square", pa.int64())]),
          _plan_squares, _run_squares),
    Stage("total", 1, ("squares",), ("split",), "all", pa.schema([("total", pa.int64())]),
          _plan_total, _run_total),
)
