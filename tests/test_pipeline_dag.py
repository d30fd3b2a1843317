"""The stage DAG: order from declared inputs, up/downstream sets, --only/--until selections, errors."""

from __future__ import annotations

import pyarrow as pa
import pytest

from svlight.pipeline.dag import DagError, StageGraph
from svlight.pipeline.stage import Stage
from svlight.pipeline.testing import STAGES


def _stage(name: str, *inputs: str) -> Stage:
    return Stage(name, 1, tuple(inputs), (), "unit", pa.schema([]), lambda ctx: [], lambda ctx: [])


# a → b, a → c, (b, c) → d; e stands alone. Declared with d first to exercise the ordering.
DIAMOND = [_stage("d", "b", "c"), _stage("a"), _stage("c", "a"), _stage("b", "a"), _stage("e")]


def test_order_is_topological_and_follows_declaration() -> None:
    g = StageGraph(DIAMOND)
    assert g.order == ["a", "c", "b", "d", "e"]
    pos = {n: i for i, n in enumerate(g.order)}
    assert all(pos[dep] < pos[s.name] for s in DIAMOND for dep in s.inputs)


def test_testing_dag_order() -> None:
    assert StageGraph(STAGES).order == ["numbers", "squares", "total"]


def test_upstream_and_downstream() -> None:
    g = StageGraph(DIAMOND)
    assert g.upstream("d") == {"a", "b", "c"}
    assert g.upstream("b") == {"a"} and g.upstream("a") == set() and g.upstream("e") == set()
    assert g.downstream("a") == {"b", "c", "d"}
    assert g.downstream("c") == {"d"} and g.downstream("d") == set() and g.downstream("e") == set()


def test_select() -> None:
    g = StageGraph(DIAMOND)
    assert g.select() == ["a", "c", "b", "d", "e"]
    assert g.select(only="b") == ["b"]
    assert g.select(until="b") == ["a", "b"]
    assert g.select(until="d") == ["a", "c", "b", "d"]
    assert g.select(until="e") == ["e"]
    with pytest.raises(DagError, match="unknown stage 'zz'"):
        g.select(only="zz")
    with pytest.raises(DagError, match="unknown stage 'zz'"):
        g.select(until="zz")


def test_unknown_input() -> None:
    with pytest.raises(DagError, match="stage 'b' reads unknown stage 'x'"):
        StageGraph([_stage("a"), _stage("b", "x")])


def test_cycle() -> None:
    with pytest.raises(DagError, match="cycle"):
        StageGraph([_stage("a", "c"), _stage("b", "a"), _stage("c", "b"), _stage("d")])
    with pytest.raises(DagError, match="cycle"):
        StageGraph([_stage("a", "a")])


def test_duplicate_names() -> None:
    with pytest.raises(DagError, match="share a name"):
        StageGraph([_stage("a"), _stage("a")])
