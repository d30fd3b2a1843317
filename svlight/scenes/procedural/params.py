"""Parameters of the procedural house generators (both styles), and their canonical JSON."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

GENERATOR_VERSION = 3  # bump when the same (params, seed) would give a different house


@dataclass(frozen=True)
class ProceduralParams:
    min_rooms: int = 1
    max_rooms: int = 4
    room_size: tuple[float, float] = (3.0, 6.0)  # column width / row depth range, m
    room_height: tuple[float, float] = (2.5, 3.0)
    furniture_per_room: tuple[int, int] = (6, 14)
    window_probability: float = 0.6  # per exterior wall
    lamp_probability: float = 0.3
    light_base_radiance: float = 0.05
    lights_per_room: tuple[int, int] = (1, 2)
    n_rooms: int | None = None  # force a room count
    style: str = "homes"  # "homes" (svlight.scenes.procedural.homes) or "boxes" (plain box rooms, below)
    l_shape_probability: float = 0.4  # homes: per room with a free exterior corner
    glass_panes: bool = True  # homes: a thin glass pane in every window


def params_to_json(params: ProceduralParams) -> dict[str, Any]:
    """Params as canonical JSON-able data (tuples as lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(params).items()}
