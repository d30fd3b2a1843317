"""``gc``: removes what no row vouches for (orphans, temp files) and, with ``stale``, old units."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from pipeline_helpers import FILE_REGISTRY, build, cli_here, numbers_config, submitted
from svlight.storage.manifest_io import compact, part_rel, read_stage
from svlight.storage.manifest_query import plan_keys, stage_status
from svlight.pipeline.gc import gc
from svlight.storage.store import TMP_MARK, Store
from svlight.pipeline.verify import verify

ORPHAN_ZARR = "arrays/squares/ab/ab" + "0" * 30 + ".zarr"
ORPHAN_OUTPUT = "outputs/notes/" + "c" * 32
TEMP = f"manifests/numbers/{TMP_MARK}0123-part-x.parquet"
STAGES = ("numbers", "squares", "total", "notes")


@pytest.fixture
def root(tmp_path: Path) -> Path:
    assert build(numbers_config(5), tmp_path / "root", registry=FILE_REGISTRY).exit_code == 0
    return tmp_path / "root"


def _litter(root: Path) -> None:
    (root / ORPHAN_ZARR).mkdir(parents=True)
    (root / ORPHAN_ZARR / "zarr.json").write_text("{}")
    (root / ORPHAN_OUTPUT).mkdir(parents=True)
    (root / ORPHAN_OUTPUT / "x.txt").write_text("x")
    (root / TEMP).write_bytes(b"half")


def test_gc_of_a_clean_build_removes_nothing(root: Path) -> None:
    assert gc(Store(str(root))).removed == []
    assert gc(Store(str(root)), stale=True).removed == []


def test_gc_removes_orphans_and_temp_files(root: Path) -> None:
    store = Store(str(root))
    digest = verify(store).digest
    _litter(root)
    assert len(verify(store).problems) == 3
    dry = gc(store, dry_run=True)
    assert sorted(dry.removed) == sorted([ORPHAN_ZARR, ORPHAN_OUTPUT, TEMP])
    assert len(verify(store).problems) == 3  # a dry run changes nothing
    assert sorted(gc(store).removed) == sorted([ORPHAN_ZARR, ORPHAN_OUTPUT, TEMP])
    after = verify(store)
    assert after.clean and after.digest == digest
    assert not (root / ORPHAN_ZARR).exists() and not (root / TEMP).exists()


def test_arrays_of_an_uncommitted_unit_are_garbage_and_rebuilt(root: Path) -> None:
    store = Store(str(root))
    digest = verify(store).digest
    # As if the worker died after writing the arrays, before the row: drop the row.
    row = next(r for r in read_stage(store, "squares").to_pylist() if r["unit_id"] == "n000003")
    store.rm(part_rel("squares", row["unit_key"]))
    assert gc(store).removed == [row["array_path"]]
    assert not store.exists(row["array_path"])
    report = build(numbers_config(5), root, registry=FILE_REGISTRY)
    assert submitted(report) == {"numbers": 0, "squares": 1, "total": 0, "notes": 0}
    assert verify(store).clean and verify(store).digest == digest


@pytest.mark.parametrize("compacted", [False, True], ids=["parts", "compacted"])
def test_gc_stale_drops_units_outside_the_plan(root: Path, compacted: bool) -> None:
    store = Store(str(root))
    if compacted:
        for stage in STAGES:
            compact(store, stage)
    report = build(numbers_config(5, scenes={"seed": 9}), root, registry=FILE_REGISTRY)
    assert submitted(report) == {"numbers": 5, "squares": 5, "total": 1, "notes": 1}
    assert [stage_status(store, s).stale for s in STAGES] == [5, 5, 1, 1]
    old_arrays = {r["array_path"] for r in read_stage(store, "squares").to_pylist()}
    digest = verify(store).digest

    assert gc(store).removed == []  # stale rows still vouch for their data
    removed = gc(store, stale=True).removed
    assert removed
    assert [stage_status(store, s).stale for s in STAGES] == [0, 0, 0, 0]
    for stage in STAGES:
        assert set(read_stage(store, stage)["unit_key"].to_pylist()) == plan_keys(store, stage)
        # No row is kept twice on disk (one row per unit in these stages).
        raw = sum(pq.read_metadata(f).num_rows for f in (root / "manifests" / stage).glob("*.parquet"))
        assert raw == len(plan_keys(store, stage)), stage
    live = {r["array_path"] for r in read_stage(store, "squares").to_pylist()}
    assert len(live) == 5 and all(not store.exists(p) for p in old_arrays - live)
    after = verify(store)
    assert after.clean and after.digest == digest
    assert build(numbers_config(5, scenes={"seed": 9}), root, registry=FILE_REGISTRY).submitted == 0


def test_gc_cli(root: Path) -> None:
    _litter(root)
    dry = cli_here("gc", str(root), "--dry-run")
    assert dry.returncode == 0 and f"would remove {TEMP}" in dry.stdout and "3 item(s) to remove" in dry.stdout
    real = cli_here("gc", str(root))
    assert real.returncode == 0 and f"removed {ORPHAN_ZARR}" in real.stdout
    assert verify(Store(str(root))).clean
