"""Settings of the BDPT integrator, parsed once from the Mitsuba properties."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr

# max_depth = -1 means unbounded paths ended by Russian roulette. Light subpaths are stored
# per vertex, so only paths of up to ``bidir_depth`` edges use every bidirectional strategy;
# longer ones are traced by the camera subpath alone (next-event estimation and emitter hits,
# MIS between the two), which is unbiased at every depth and needs no store.
UNBOUNDED = 2**31 - 1
DEFAULT_BIDIR_DEPTH = 16


@dataclass(frozen=True)
class BDPTConfig:
    max_depth: int  # longest path in edges (resolved: UNBOUNDED for -1)
    rr_depth: int
    hide_emitters: bool
    strategy: tuple[int, int] | None = None  # (s, t) to render alone, for debugging
    strategy_mis: bool = True  # with `strategy`: keep its MIS weight (else unweighted)
    bidir_depth: int = DEFAULT_BIDIR_DEPTH  # longest path (edges) that uses all strategies

    @classmethod
    def from_properties(cls, props: Any) -> "BDPTConfig":
        max_depth = int(props.get("max_depth", -1))
        rr_depth = int(props.get("rr_depth", 5))
        hide = bool(props.get("hide_emitters", False))
        s = int(props.get("strategy_s", -1))
        t = int(props.get("strategy_t", -1))
        strategy_mis = bool(props.get("strategy_mis", True))
        bidir = int(props.get("bidir_depth", DEFAULT_BIDIR_DEPTH))
        if bidir < 1:
            raise ValueError("bdpt: 'bidir_depth' must be >= 1")
        if max_depth < -1:
            raise ValueError("bdpt: 'max_depth' must be -1 (unlimited) or >= 0")
        if rr_depth < 1:
            raise ValueError("bdpt: 'rr_depth' must be >= 1")
        strategy = None
        if s >= 0 or t >= 0:
            if s < 0 or t < 1:
                raise ValueError("bdpt: the debug strategy needs strategy_s >= 0 and strategy_t >= 1")
            strategy = (s, t)
        return cls(
            max_depth=UNBOUNDED if max_depth == -1 else max_depth,
            rr_depth=rr_depth,
            hide_emitters=hide,
            strategy=strategy,
            strategy_mis=strategy_mis,
            bidir_depth=min(bidir, UNBOUNDED if max_depth == -1 else max(max_depth, 1)),
        )

    @property
    def light_vertices(self) -> int:
        """Stored light-subpath vertices y_1..y_n (y_0 on the light is never connected)."""
        return max(self.bidir_depth - 1, 0)

    def strategy_weight(self, s: Any, t: Any, w: Any) -> Any:
        """The factor a contribution of strategy (s, t) with MIS weight ``w`` enters with."""
        if self.strategy is None:
            return w
        keep = (s == self.strategy[0]) & (t == self.strategy[1])
        return dr.select(keep, w if self.strategy_mis else 1.0, 0.0)
