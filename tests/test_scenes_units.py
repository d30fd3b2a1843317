"""The unit guess: a scene far beyond any house at unit 1 is taken to be in cm/mm, recorded and warned."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from render_scenes import box_room

from svlight.scenes.record import SceneRecord, Viewpoint
from svlight.scenes.units import apply_unit_guess, guess_unit


def test_guess_brings_the_extent_to_a_house():
    assert guess_unit(559.2) == pytest.approx(0.01)  # Mitsuba's cbox
    assert guess_unit(5500.0) == pytest.approx(0.001)  # a room in millimetres
    assert guess_unit(450.0) == pytest.approx(0.01)  # a 4.5 m room in cm rather than a 45 m hall in dm
    assert guess_unit(20000.0) == pytest.approx(0.001)  # 20 m in mm rather than 2 m in cm
    assert guess_unit(60.0) is None and guess_unit(float("nan")) is None


def _mm_room(unit: float | None = None) -> SceneRecord:
    room = box_room((0, 0, 0), (4000.0, 2600.0, 3000.0))
    meta = {} if unit is None else {"unit": unit}
    return SceneRecord("mm", "mesh", room.shapes, viewpoints=[Viewpoint((2000.0, 1500.0, 2500.0), (2000.0, 1400.0, 0))],
                       meta=meta)


def test_a_millimetre_scene_is_scaled_recorded_and_warned(caplog):
    with caplog.at_level(logging.WARNING, logger="svlight.scenes.units"):
        out = apply_unit_guess(_mm_room(1.0), "room.obj")
    lo, hi = out.bbox()
    np.testing.assert_allclose(np.asarray(hi) - np.asarray(lo), [4.0, 2.6, 3.0], rtol=1e-6)
    assert out.viewpoints[0].origin == pytest.approx((2.0, 1.5, 2.5))
    assert out.meta["unit"] == pytest.approx(0.001) and out.meta["unit_guessed"] is True
    assert "room.obj" in caplog.text and "unit = 0.001" in caplog.text


def test_an_explicit_unit_is_never_guessed_over():
    record = _mm_room(0.01)
    assert apply_unit_guess(record, "room.obj") is record
