"""Settings of the BDPT integrator, parsed once from the Mitsuba properties."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr

# max_depth = -1 means "unlimited with Russian roulette"; light subpaths are stored per
# vertex, so an internal cap bounds memory. With albedo 0.8 the energy beyond 32 bounces
# is 0.8^33 ≈ 0.06% of the total.
UNLIMITED_DEPTH_CAP = 32


@dataclass(frozen=True)
class BDPTConfig:
    max_depth: int  # longest path in edges (resolved: never -1)
    rr_depth: int
    hide_emitters: bool
    strategy: tuple[int, int] | None = None  # (s, t) to render alone, for debugging
    strategy_mis: bool = True  # with `strategy`: keep its MIS weight (else unweighted)

    @classmethod
    def from_properties(cls, props: Any) -> "BDPTConfig":
        max_depth = int(props.get("max_depth", -1))
        rr_depth = int(props.get("rr_depth", 5))
        hide = bool(props.get("hide_emitters", False))
        s = int(props.get("strategy_s", -1))
        t = int(props.get("strategy_t", -1))
        strategy_mis = bool(props.get("strategy_mis", True))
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
            max_depth=UNLIMITED_DEPTH_CAP if max_depth == -1 else max_depth,
            rr_depth=rr_depth,
            hide_emitters=hide,
            strategy=strategy,
            strategy_mis=strategy_mis,
        )

    @property
    def light_vertices(self) -> int:
        """Stored light-subpath vertices y_1..y_n (y_0 on the light is never connected)."""
        return max(self.max_depth - 1, 0)

    def strategy_weight(self, s: Any, t: Any, w: Any) -> Any:
        """The factor a contribution of strategy (s, t) with MIS weight ``w`` enters with."""
        if self.strategy is None:
            return w
        keep = (s == self.strategy[0]) & (t == self.strategy[1])
        return dr.select(keep, w if self.strategy_mis else 1.0, 0.0)
