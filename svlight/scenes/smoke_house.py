"""The CI smoke scene: a fixed two-room procedural house, written as GLB + sidecar.

Run ``python -m svlight.scenes.smoke_house tests/data`` to (re)write
``tests/data/two_room_house.glb`` and ``tests/data/two_room_house.toml``; the smoke build
ingests them through the mesh path.
"""

from __future__ import annotations

import sys
from pathlib import Path

from svlight.scenes.meshfile import write_mesh_house
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.scenes.record import SceneRecord

HOUSE_ID = "two_room_house"
FIRST_SEED = 20190601
PARAMS = ProceduralParams(n_rooms=2, furniture_per_room=(1, 2), lamp_probability=0.0, lights_per_room=(1, 1),
                          style="boxes")


def _is_smoke_house(record: SceneRecord) -> bool:
    """Two rooms, a window, one ceiling light and a table in every room."""
    if len(record.rooms) != 2 or not any(s.is_window for s in record.shapes):
        return False
    for room in record.rooms:
        names = [s.name for s in record.shapes if s.room == room.index]
        if sum(n.startswith(f"room{room.index}_light_") for n in names) != 1:
            return False
        if not any(n.startswith(f"room{room.index}_table_") for n in names):
            return False
    return True


def make_two_room_house() -> SceneRecord:
    """The first seed from FIRST_SEED whose house meets the smoke requirements (deterministic)."""
    for seed in range(FIRST_SEED, FIRST_SEED + 10_000):
        record = generate_house(HOUSE_ID, seed, PARAMS)
        if _is_smoke_house(record):
            return record
    raise RuntimeError("no seed gives a smoke house: the generator or PARAMS changed")


def write_smoke_house(directory: str) -> str:
    """Write two_room_house.glb + two_room_house.toml into ``directory``; returns the sidecar path."""
    return write_mesh_house(make_two_room_house(), str(Path(directory) / f"{HOUSE_ID}.glb"))


if __name__ == "__main__":
    print(write_smoke_house(sys.argv[1] if len(sys.argv) > 1 else "tests/data"))
