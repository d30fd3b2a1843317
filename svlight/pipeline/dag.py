"""The stage DAG, derived from the stages' declared inputs."""

from __future__ import annotations

from graphlib import CycleError, TopologicalSorter
from typing import Sequence

from svlight.pipeline.stage import Stage


class DagError(ValueError):
    pass


class StageGraph:
    """Topologically ordered stages, with selections for ``--only`` and ``--until``."""

    def __init__(self, stages: Sequence[Stage]):
        self.by_name = {s.name: s for s in stages}
        if len(self.by_name) != len(stages):
            raise DagError("two stages share a name")
        for s in stages:
            for dep in s.inputs:
                if dep not in self.by_name:
                    raise DagError(f"stage '{s.name}' reads unknown stage '{dep}'")
        ts = TopologicalSorter({s.name: set(s.inputs) for s in stages})
        try:
            static = list(ts.static_order())
        except CycleError as exc:
            raise DagError(f"stage inputs form a cycle: {exc.args[1]}") from None
        # Stable order: declaration order among stages whose inputs are satisfied.
        declared = [s.name for s in stages]
        order: list[str] = []
        while len(order) < len(declared):
            for name in declared:
                if name not in order and all(d in order for d in self.by_name[name].inputs):
                    order.append(name)
                    break
        assert set(order) == set(static)
        self.order = order

    def __getitem__(self, name: str) -> Stage:
        if name not in self.by_name:
            raise DagError(f"unknown stage '{name}' (stages: {', '.join(self.order)})")
        return self.by_name[name]

    def upstream(self, name: str) -> set[str]:
        out: set[str] = set()
        todo = list(self[name].inputs)
        while todo:
            n = todo.pop()
            if n not in out:
                out.add(n)
                todo.extend(self.by_name[n].inputs)
        return out

    def downstream(self, name: str) -> set[str]:
        return {n for n in self.order if name in self.upstream(n)}

    def select(self, only: str | None = None, until: str | None = None) -> list[str]:
        """Stages to run, in order: all, one (``only``), or up to and including ``until``."""
        if only is not None:
            self[only]
            return [only]
        if until is not None:
            keep = self.upstream(until) | {until}
            return [n for n in self.order if n in keep]
        return list(self.order)
