"""Named unit inputs: stored as a map column, read by name, keyed exactly as the positional lists were."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pipeline_helpers import build, numbers_config
from svlight.pipeline.errors import BuildError
from svlight.pipeline.inputs import InputsError, UnitInputs, row_inputs
from svlight.pipeline.stage import PlanContext, UnitContext, UnitSpec
from svlight.pipeline.testing import STAGES
from svlight.schemas.manifest import manifest_schema
from svlight.storage.keys import unit_key
from svlight.storage.manifest_io import compact, read_stage
from svlight.storage.manifest_query import current_table
from svlight.storage.store import Store

pytestmark = pytest.mark.filterwarnings("ignore:fs .* was not created with `asynchronous=True`")


def test_one_key_by_name_many_keys_as_a_list() -> None:
    inputs = UnitInputs({"ingest": "a" * 32, "panoramas": ["p1", "p2"]})
    assert inputs.key("ingest") == "a" * 32
    assert inputs.keys_of("panoramas") == ("p1", "p2")
    assert inputs.flat() == ["a" * 32, "p1", "p2"]
    with pytest.raises(InputsError, match="input 'panoramas' names 2 units, not one"):
        inputs.key("panoramas")
    with pytest.raises(InputsError, match="has no input 'lights' \\(its inputs: ingest, panoramas\\)"):
        inputs.key("lights")


def test_a_positional_tuple_is_refused() -> None:
    with pytest.raises(TypeError, match="must name their upstream keys"):
        UnitSpec("u", inputs=("k1", "k2"))
    with pytest.raises(TypeError, match="not a non-empty string"):
        UnitSpec("u", inputs={"ingest": ""})


def test_naming_inputs_changes_no_key() -> None:
    """The key hashes the flat key list (sorted), as the positional tuples of earlier versions did."""
    spec = UnitSpec("img-1", inputs={"cameras": "c" * 32, "lights": "l" * 32, "ingest": "i" * 32})
    positional = ("c" * 32, "l" * 32, "i" * 32)  # how render_camera listed them before
    assert unit_key("render_camera", 2, {"x": 1}, spec.inputs.flat(), 0, "img-1") == \
        unit_key("render_camera", 2, {"x": 1}, positional, 0, "img-1")
    # A golden value computed with a4e7cc0's unit_key (positional inputs), so the hash itself cannot drift.
    named = UnitInputs({"numbers": ["k2", "k1"]}).flat()
    assert unit_key("squares", 1, {"build": {}}, named, 0, "n000001") == "9b8c73b2706cacd450324836c719d1c0"


def test_rows_carry_a_map_column_that_survives_compaction(tmp_path: Path) -> None:
    build(numbers_config(3), tmp_path)
    store = Store(str(tmp_path))
    assert pa.types.is_map(manifest_schema(pa.schema([])).field("inputs").type)
    compact(store, "squares")
    squares = current_table(store, "squares").to_pylist()
    numbers = {r["unit_id"]: r["unit_key"] for r in current_table(store, "numbers").to_pylist()}
    assert {r["unit_id"]: row_inputs(r).key("numbers") for r in squares} == numbers
    total = current_table(store, "total").to_pylist()[0]
    assert sorted(row_inputs(total).keys_of("squares")) == sorted(r["unit_key"] for r in squares)
    assert row_inputs(current_table(store, "numbers").to_pylist()[0]) == {}  # no inputs: an empty map


def _plan_total_by_name(ctx: PlanContext) -> Iterable[UnitSpec]:
    """total, but it finds the numbers through the squares' named inputs (a plan reading row_inputs)."""
    rows = ctx.row_dicts("squares")
    if rows:
        yield UnitSpec(unit_id="total", inputs={"squares": [r["unit_key"] for r in rows],
                                                "numbers": [row_inputs(r).key("numbers") for r in rows]},
                       params={"squares": [r["square"] for r in rows]})


def _plan_total_naming_itself(ctx: PlanContext) -> Iterable[UnitSpec]:
    rows = ctx.row_dicts("squares")
    yield UnitSpec(unit_id="total", inputs={"sqaures": [r["unit_key"] for r in rows]})


BY_NAME = (*STAGES[:2], dataclasses.replace(STAGES[2], plan=_plan_total_by_name))
MISNAMED = (*STAGES[:2], dataclasses.replace(STAGES[2], plan=_plan_total_naming_itself))


def test_an_input_name_must_be_a_stage_above(tmp_path: Path) -> None:
    with pytest.raises(BuildError, match=r"stage 'total' unit 'total' names input\(s\) \['sqaures'\]"):
        build(numbers_config(2), tmp_path, registry="test_pipeline_inputs:MISNAMED")


def test_a_root_written_before_named_inputs_is_refused_with_the_fix(tmp_path: Path) -> None:
    assert build(numbers_config(2), tmp_path, registry="test_pipeline_inputs:BY_NAME").exit_code == 0
    store = Store(str(tmp_path))
    # Rewrite the squares' part files as an older svlight wrote them: a positional input_keys list.
    for part in (tmp_path / "manifests" / "squares").glob("part-*.parquet"):
        t = pq.read_table(part)
        keys = [[k for _, ks in m for k in ks] for m in t["inputs"].to_pylist()]
        t = t.drop_columns(["inputs"]).append_column("input_keys", pa.array(keys, pa.list_(pa.string())))
        pq.write_table(t, part)
    (tmp_path / "manifests" / "total").rename(tmp_path / "total-moved")  # total must be planned again
    assert "input_keys" in read_stage(store, "squares").column_names  # the old rows still read
    with pytest.raises(InputsError, match="written by an svlight before named inputs.*new root"):
        build(numbers_config(2), tmp_path, registry="test_pipeline_inputs:BY_NAME")


def test_a_unit_reads_its_inputs_by_name(tmp_path: Path) -> None:
    spec = UnitSpec("u", inputs={"numbers": "n" * 32})
    ctx = UnitContext(STAGES[1], "k" * 32, spec, numbers_config(1), Store(str(tmp_path)))
    assert ctx.input("numbers") == "n" * 32 and dict(ctx.inputs) == {"numbers": ("n" * 32,)}
