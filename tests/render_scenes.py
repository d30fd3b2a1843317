"""Hand-built ``SceneRecord``s for the rendering tests (no procedural generator)."""

from __future__ import annotations

import numpy as np

from svlight.scenes.record import Room, SceneRecord, Shape


GREY = (0.5, 0.5, 0.5)
DARK = (0.0, 0.0, 0.0)


def quad(center, u, v, *, name="quad", label="other", reflectance=GREY, emission=DARK, room=-1) -> Shape:
    """Rectangle center ± u ± v; its normal (the side an emitter lights) is u × v."""
    c, u, v = (np.asarray(a, np.float64) for a in (center, u, v))
    verts = np.array([c - u - v, c + u - v, c + u + v, c - u + v], np.float32)
    faces = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    return Shape(name, label, verts, faces, tuple(reflectance), tuple(emission), room)


def box_shapes(lo, hi, *, inward: bool, name="box", label="other", reflectance=GREY, emission=DARK, room=-1,
               labels=None):
    """The 6 faces of an axis-aligned box as quads, normals pointing in or out.

    Order: -X, +X, -Y (floor), +Y (ceiling), -Z, +Z sides. ``labels`` overrides per face.
    """
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    ex, ey, ez = np.diag(h)
    # (centre offset, u, v) with u × v pointing outwards
    sides = [(-ex, ez, ey), (ex, ey, ez), (-ey, ex, ez), (ey, ez, ex), (-ez, ey, ex), (ez, ex, ey)]
    shapes = []
    for k, (off, u, v) in enumerate(sides):
        if inward:
            u, v = v, u
        lab = labels[k] if labels else label
        shapes.append(quad(c + off, u, v, name=f"{name}_{k}", label=lab, reflectance=reflectance, emission=emission,
                           room=room))
    return shapes


ROOM_LABELS = ["wall", "wall", "floor", "ceiling", "wall", "wall"]


def box_room(lo=(0.0, 0.0, 0.0), hi=(4.0, 2.6, 3.0), *, reflectance=GREY, emission=DARK, extra=(),
             house_id="test_box") -> SceneRecord:
    """A closed box room (inward normals, labelled walls/floor/ceiling) plus ``extra`` shapes."""
    shapes = box_shapes(lo, hi, inward=True, name="room", reflectance=reflectance, emission=emission, room=0,
                        labels=ROOM_LABELS)
    shapes += list(extra)
    return SceneRecord(house_id, "procedural", shapes, rooms=[Room(0, "room", tuple(lo), tuple(hi))])


def lit_room(light_radiance: float = 15.0, *, size=(5.0, 2.7, 4.0)) -> SceneRecord:
    """A furnished demo room: grey walls, a 0.6 m square ceiling light, a table and a cabinet."""
    w, h, d = size
    light = quad((w / 2, h - 0.01, d / 2), (0.3, 0, 0), (0, 0, 0.3), name="ceiling_light", label="light",
                 emission=(light_radiance,) * 3)  # (x × z) = -y: lights the room below
    table = box_shapes((1.5, 0.0, 1.2), (2.7, 0.75, 2.0), inward=False, name="table", label="furniture",
                       reflectance=(0.45, 0.3, 0.2))
    cabinet = box_shapes((0.1, 0.0, 3.3), (1.3, 1.8, 3.9), inward=False, name="cabinet", label="furniture",
                         reflectance=(0.7, 0.7, 0.65))
    room = box_room((0, 0, 0), size, reflectance=(0.6, 0.6, 0.6), extra=[light, *table, *cabinet], house_id="lit_room")
    room.shapes[2].reflectance = (0.35, 0.3, 0.25)  # darker floor
    return room


def use_render_variant() -> str:
    """Activate the variant the rendering tests run on (llvm here, scalar if LLVM is broken)."""
    from svlight.mitsuba.variant import activate, choose_variant

    return activate(choose_variant("auto"))


def tilted_frame(yaw_deg: float = 35.0, pitch_deg: float = -20.0) -> np.ndarray:
    """A non-trivial camera frame (columns x right, y up, z backward) from yaw and pitch."""
    from svlight.placement.viewpoints import view_direction
    from svlight.mitsuba.sensors import camera_frame

    return camera_frame(np.zeros(3), view_direction(yaw_deg, pitch_deg), (0.0, 1.0, 0.0))


def open_front_box(size: float = 2.0, light_radiance: float = 15.0, *, blocks: bool = True) -> SceneRecord:
    """A Cornell-style box ``size`` m on each side, open at +Z, with a ceiling light and two blocks (a foreign source)."""
    room = box_shapes((0, 0, 0), (size, size, size), inward=True, name="box", labels=ROOM_LABELS)
    del room[5]  # the +Z side: the open front
    s = size / 2.0
    light = quad((s, size - 0.005, s), (0.12 * size, 0, 0), (0, 0, 0.12 * size), name="light", label="light",
                 emission=(light_radiance,) * 3)
    extra = []
    if blocks:
        extra += box_shapes((0.15 * size, 0, 0.2 * size), (0.45 * size, 0.3 * size, 0.5 * size), inward=False,
                            name="short_block", label="furniture")
        extra += box_shapes((0.55 * size, 0, 0.15 * size), (0.85 * size, 0.6 * size, 0.4 * size), inward=False,
                            name="tall_block", label="furniture")
    return SceneRecord("open_front_box", "mesh", [*room, light, *extra])
