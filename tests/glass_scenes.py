"""Window rooms with a thin glass pane, for the thin-glass and convergence tests (hand-built records)."""

from __future__ import annotations

import numpy as np
from render_scenes import ROOM_LABELS, box_shapes, quad

from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.scenes.record import Material, Room, SceneRecord

ROOM_HI = (4.0, 2.6, 3.0)
WINDOW_X, WINDOW_Y = (1.5, 2.5), (1.0, 2.0)  # the hole in the +Z wall
PROBE = np.array([0.8, 1.2, 1.5])  # sees the sun patch on the floor, not the sun itself


def window_wall(z: float) -> list:
    """The +Z wall (facing -Z, into the room) as 4 strips around the window hole."""
    (x0, x1), (y0, y1) = WINDOW_X, WINDOW_Y
    w, h = ROOM_HI[0], ROOM_HI[1]
    rects = [((0, w), (y1, h)), ((0, w), (0, y0)), ((0, x0), (y0, y1)), ((x1, w), (y0, y1))]
    strips = []
    for k, ((a, b), (c, d)) in enumerate(rects):
        centre = ((a + b) / 2, (c + d) / 2, z)
        # (y half) × (x half) points along -Z: the strip faces into the room.
        strips.append(quad(centre, (0, (d - c) / 2, 0), ((b - a) / 2, 0, 0), name=f"window_wall_{k}", label="wall",
                           room=0))
    return strips


def pane(reflecting: bool = True) -> object:
    """A thin-glass pane filling the hole (record material thin_dielectric, IOR 1.5)."""
    (x0, x1), (y0, y1) = WINDOW_X, WINDOW_Y
    shape = quad(((x0 + x1) / 2, (y0 + y1) / 2, ROOM_HI[2]), (0, (y1 - y0) / 2, 0), ((x1 - x0) / 2, 0, 0),
                 name="window_pane", label="window_glass", room=0)
    shape.material = Material(kind="thin_dielectric", base_color=(1.0, 1.0, 1.0), roughness=0.0, ior=1.5)
    return shape


def window_room(with_pane: bool = True) -> SceneRecord:
    """A 4 × 2.6 × 3 m grey room whose +Z wall has a 1 × 1 m window, glazed by a thin pane when ``with_pane``."""
    walls = box_shapes((0, 0, 0), ROOM_HI, inward=True, name="room", labels=ROOM_LABELS, room=0)
    del walls[5]  # the +Z side, rebuilt with the hole
    shapes = walls + window_wall(ROOM_HI[2]) + ([pane()] if with_pane else [])
    return SceneRecord("window_room", "procedural", shapes, rooms=[Room(0, "room", (0.0, 0.0, 0.0), ROOM_HI)])


def sun_sky(height: int = 64, sky: float = 0.5, sun: float = 2.0e4, elevation_deg: float = 30.0) -> dict:
    """A latlong environment: uniform sky and a one-texel sun toward +Z at ``elevation_deg`` (into the window)."""
    data = np.full((height, 2 * height, 3), sky, np.float32)
    row = int(round((90.0 - elevation_deg) / 180.0 * height - 0.5))
    data[row, height] = sun  # column W/2 looks along +Z
    return {"type": "latlong", "data": data, "rotation_deg": 0.0, "scale": 1.0}


def sky_lighting(spec: dict) -> Lighting:
    """A ``Lighting`` that only adds the sky ``spec`` (an ingested environment dict) to the record."""
    return Lighting(environment=Environment.from_spec(spec))

