"""Light rescaling and erroneous-emitter detection."""

from __future__ import annotations

import numpy as np
from render_scenes import box_room, box_shapes, quad

from svlight.lighting.emitter_scales import erroneous_emitters, rescale_emitters


def _room_with(*extra, floor_emission=(0.0, 0.0, 0.0)):
    room = box_room((0, 0, 0), (4.0, 2.6, 3.0), extra=extra)
    room.shapes[2].emission = floor_emission
    return room


def test_every_emitter_gets_its_own_uniform_scale():
    lamps = [quad((1, 2.59, 1), (0.2, 0, 0), (0, 0, 0.2), label="light", emission=(1, 1, 1)) for _ in range(200)]
    room = _room_with(*lamps)
    scale = rescale_emitters(room, np.random.default_rng(0), 100.0, 500.0)
    assert scale.shape == (len(room.shapes),)
    np.testing.assert_array_equal(scale[:6], 1.0)  # walls, floor, ceiling are not emitters
    lamp_scale = scale[6:]
    assert lamp_scale.min() >= 100.0 and lamp_scale.max() <= 500.0
    assert abs(lamp_scale.mean() - 300.0) < 20.0 and len(np.unique(lamp_scale)) == 200
    np.testing.assert_array_equal(scale, rescale_emitters(room, np.random.default_rng(0)))


def test_floor_wall_and_ceiling_emitters_are_found_with_reasons():
    big_ceiling_sheet = quad((2.0, 2.59, 1.5), (1.9, 0, 0), (0, 0, 1.4), label="light", emission=(1, 1, 1))
    wall_sheet = quad((3.98, 1.3, 1.5), (0, 1.2, 0), (0, 0, 1.4), label="other", emission=(1, 1, 1))
    lamp = quad((2.0, 2.59, 1.5), (0.3, 0, 0), (0, 0, 0.3), label="light", emission=(1, 1, 1))
    midair = quad((2.0, 1.3, 1.5), (1.9, 0, 0), (0, 0, 1.4), label="light", emission=(1, 1, 1))
    cube_lamp = box_shapes((1, 1, 1), (1.2, 1.2, 1.2), inward=False, label="light", emission=(1, 1, 1))
    room = _room_with(big_ceiling_sheet, wall_sheet, lamp, midair, *cube_lamp, floor_emission=(2.0, 2.0, 2.0))
    found = dict(erroneous_emitters(room))
    assert sorted(found) == [2, 6, 7]
    assert found[2] == "emissive floor (label)"
    assert found[6].startswith("emitter covers 89% of the room's ceiling")
    assert "+X wall" in found[7]
