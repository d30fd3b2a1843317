"""Parquet manifests: one part per unit, latest commit wins, compaction (also interrupted), plans."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from svlight.storage.manifest_io import (compact, done_keys, part_rel, read_plan, read_stage, table_to_bytes,
                                       unit_statuses, write_part, write_plan)
from svlight.storage.manifest_query import plan_keys
from svlight.pipeline.execute import UnitTask, rows_to_table
from svlight.storage.keys import unit_key
from svlight.pipeline.stage import UnitSpec
from svlight.storage.store import TMP_MARK, Store
from svlight.pipeline.testing import REGISTRY, STAGES
from svlight.schemas.manifest import manifest_schema

NUMBERS = STAGES[0]
T0 = dt.datetime(2026, 1, 1, tzinfo=dt.timezone.utc)


def _key(i: int) -> str:
    return unit_key("numbers", 1, {}, [], 0, f"n{i:06d}")


def _table(i: int, rows: list[dict] | None = None, *, at: dt.datetime = T0) -> pa.Table:
    """Manifest rows of numbers unit ``i`` committed at ``at``."""
    task = UnitTask(REGISTRY, "numbers", _key(i), UnitSpec(f"n{i:06d}"), {}, "unused")
    table = rows_to_table(NUMBERS, task, rows or [{"value": i, "noise": 0.5}], array_path=None, checksums={},
                          duration_s=0.0)
    stamp = pa.array([at] * table.num_rows, table.schema.field("committed_at").type)
    return table.set_column(table.schema.get_field_index("committed_at"), "committed_at", stamp)


def _failed(i: int, at: dt.datetime) -> pa.Table:
    return _table(i, [{"status": "failed", "error_class": "ValueError", "error_message": "boom"}], at=at)


def _by_key(table: pa.Table) -> pa.Table:
    return table.sort_by([("unit_key", "ascending"), ("item_id", "ascending")])


@pytest.fixture
def store(tmp_path: Path) -> Store:
    return Store(str(tmp_path / "root"))


def test_write_part_read_stage(store: Store) -> None:
    assert read_stage(store, "numbers") is None
    for i in range(3):
        write_part(store, "numbers", _key(i), _table(i))
    table = read_stage(store, "numbers")
    assert table.schema == manifest_schema(NUMBERS.schema)
    assert sorted(table["value"].to_pylist()) == [0, 1, 2]
    assert set(table["unit_key"].to_pylist()) == {_key(i) for i in range(3)}
    assert store.ls("manifests/numbers") == sorted(f"part-{_key(i)}.parquet" for i in range(3))
    cols = read_stage(store, "numbers", ["value"])
    assert cols.column_names == ["value"] and sorted(cols["value"].to_pylist()) == [0, 1, 2]


def test_latest_commit_per_unit_wins(store: Store) -> None:
    # An old failed commit sits in a compacted file; the retry's part file is newer.
    old = pa.concat_tables([_failed(0, T0), _table(1, at=T0)])
    store.put_atomic("manifests/numbers/compacted-a.parquet", table_to_bytes(old))
    write_part(store, "numbers", _key(0), _table(0, at=T0 + dt.timedelta(seconds=5)))
    table = read_stage(store, "numbers")
    assert table.num_rows == 2
    assert dict(zip(table["unit_id"].to_pylist(), table["status"].to_pylist())) == {"n000000": "ok",
                                                                                  "n000001": "ok"}
    assert unit_statuses(store, "numbers") == {_key(0): "ok", _key(1): "ok"}


def test_latest_commit_wins_by_time_not_file_kind(store: Store) -> None:
    write_part(store, "numbers", _key(0), _failed(0, T0))
    store.put_atomic("manifests/numbers/compacted-b.parquet", table_to_bytes(_table(0, at=T0 + dt.timedelta(1))))
    assert read_stage(store, "numbers")["status"].to_pylist() == ["ok"]


def test_a_new_commit_replaces_all_old_rows_of_the_unit(store: Store) -> None:
    three = _table(0, [{"item_id": str(j), "value": j} for j in range(3)], at=T0)
    store.put_atomic("manifests/numbers/compacted-c.parquet", table_to_bytes(three))
    write_part(store, "numbers", _key(0), _failed(0, T0 + dt.timedelta(seconds=1)))
    table = read_stage(store, "numbers")
    assert table.num_rows == 1 and table["status"].to_pylist() == ["failed"]


def test_unit_status_ranks_rows(store: Store) -> None:
    write_part(store, "numbers", _key(0), _table(0, [{"item_id": "a", "status": "rejected", "reason": "dark"},
                                                     {"item_id": "b", "status": "ok"}]))
    write_part(store, "numbers", _key(1), _table(1, [{"item_id": "a", "status": "rejected", "reason": "dark"}]))
    write_part(store, "numbers", _key(2), _table(2, [{"item_id": "a", "status": "ok"},
                                                     {"item_id": "b", "status": "failed", "error_class": "E"}]))
    assert unit_statuses(store, "numbers") == {_key(0): "ok", _key(1): "rejected", _key(2): "failed"}


def test_done_keys_come_from_file_names(store: Store) -> None:
    for i in range(4):
        write_part(store, "numbers", _key(i), _table(i))
    # A part that is not even Parquet: done_keys must not open parts, so it still counts.
    store.put_atomic(part_rel("numbers", "f" * 32), b"not parquet")
    store.put_atomic(f"manifests/numbers/{TMP_MARK}123-part-{'e' * 32}.parquet", b"half written")
    assert done_keys(store, "numbers") == {_key(i) for i in range(4)} | {"f" * 32}


def test_compact_merges_and_reads_identically(store: Store) -> None:
    for i in range(20):
        write_part(store, "numbers", _key(i), _table(i, at=T0 + dt.timedelta(seconds=i)))
    before, keys_before = read_stage(store, "numbers"), done_keys(store, "numbers")
    statuses_before = unit_statuses(store, "numbers")
    assert compact(store, "numbers") == 20
    names = store.ls("manifests/numbers")
    assert len(names) == 1 and names[0].startswith("compacted-")
    assert _by_key(read_stage(store, "numbers")).equals(_by_key(before))
    assert done_keys(store, "numbers") == keys_before
    assert unit_statuses(store, "numbers") == statuses_before
    assert compact(store, "numbers") == 0  # nothing left to merge
    write_part(store, "numbers", _key(20), _table(20))
    assert compact(store, "numbers") == 1
    assert len(store.ls("manifests/numbers")) == 1 and read_stage(store, "numbers").num_rows == 21


def test_interrupted_compaction_still_reads_correctly(store: Store) -> None:
    for i in range(6):
        write_part(store, "numbers", _key(i), _table(i))
    before = read_stage(store, "numbers")
    # The crash came after the compacted file was written, before any part was removed.
    store.put_atomic("manifests/numbers/compacted-0123456789abcdef.parquet", table_to_bytes(_by_key(before)))
    assert _by_key(read_stage(store, "numbers")).equals(_by_key(before))
    assert len(unit_statuses(store, "numbers")) == 6
    assert done_keys(store, "numbers") == {_key(i) for i in range(6)}
    # A second, older compacted file left over as well (crash before removing it).
    store.put_atomic("manifests/numbers/compacted-fedcba9876543210.parquet", table_to_bytes(before.slice(0, 3)))
    assert _by_key(read_stage(store, "numbers")).equals(_by_key(before))
    compact(store, "numbers")  # finishing the job leaves one file and the same rows
    assert len(store.ls("manifests/numbers")) == 1
    assert _by_key(read_stage(store, "numbers")).equals(_by_key(before))


def test_temp_files_are_not_read(store: Store) -> None:
    write_part(store, "numbers", _key(0), _table(0))
    store.put_atomic(f"manifests/numbers/{TMP_MARK}abc-part-{_key(1)}.parquet", table_to_bytes(_table(1)))
    assert read_stage(store, "numbers")["unit_id"].to_pylist() == ["n000000"]


def test_plans_round_trip(store: Store) -> None:
    assert read_plan(store, "numbers") is None and plan_keys(store, "numbers") is None
    keys = [_key(i) for i in range(5)]
    write_plan(store, "numbers", keys, [f"n{i:06d}" for i in range(5)])
    plan = read_plan(store, "numbers")
    assert plan["unit_key"].to_pylist() == keys and plan["unit_id"].to_pylist()[-1] == "n000004"
    assert plan_keys(store, "numbers") == set(keys)
    write_plan(store, "numbers", [], [])
    assert plan_keys(store, "numbers") == set()


def test_two_thousand_parts(store: Store) -> None:
    n = 2000
    keys = [_key(i) for i in range(n)]
    rows = _table(0, [{"item_id": "n000000", "value": i, "noise": 0.5} for i in range(n)])
    for name, values in (("unit_key", keys), ("unit_id", [f"n{i:06d}" for i in range(n)])):
        f = rows.schema.field(name)
        rows = rows.set_column(rows.schema.get_field_index(name), f, pa.array(values, f.type))
    # Plain uncompressed writes (no fsync): this checks reading many parts, not the commit path.
    Path(store.path("manifests/numbers")).mkdir(parents=True)
    for i in range(n):
        pq.write_table(rows.slice(i, 1), store.path(part_rel("numbers", keys[i])), compression="none")
    table = read_stage(store, "numbers")
    assert table.num_rows == n
    assert dict(zip(table["unit_key"].to_pylist(), table["value"].to_pylist())) == dict(zip(keys, range(n)))
    assert done_keys(store, "numbers") == set(keys)
    assert set(unit_statuses(store, "numbers").values()) == {"ok"}
