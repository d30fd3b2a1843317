"""Procedural houses in two styles: ``homes`` (furnished, textured rooms; ``homes.py``) and ``boxes``
(plain box rooms; ``boxes.py``), both on the room grid of ``grid.py``.

``generate_house`` is deterministic for a seed: the same (seed, params) always gives the same record.
"""

from __future__ import annotations

from svlight.scenes.procedural.boxes import generate_boxes
from svlight.scenes.procedural.homes import generate_homes
from svlight.scenes.procedural.params import GENERATOR_VERSION, ProceduralParams, params_to_json
from svlight.scenes.record import SceneRecord

__all__ = ["GENERATOR_VERSION", "ProceduralParams", "generate_house", "params_to_json"]


def generate_house(house_id: str, seed: int, params: ProceduralParams = ProceduralParams()) -> SceneRecord:
    """One procedural house of ``params.style`` ("homes" or "boxes")."""
    if params.style == "homes":
        return generate_homes(house_id, seed, params)
    if params.style != "boxes":
        raise ValueError(f"procedural style {params.style!r} is not one of homes, boxes")
    return generate_boxes(house_id, seed, params)
