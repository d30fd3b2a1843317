"""probe_sampling's image-level sanity rule: black and blown-out camera images."""

from __future__ import annotations

import numpy as np

from svlight.stages.probe_sampling import bright_fraction, image_reason


def test_black_and_blown_out_images_are_named():
    good = np.full((12, 16, 3), 0.18, np.float32)
    assert image_reason(good, 0.9, 0.5) is None
    black = np.zeros_like(good)
    black[0, :4] = 0.2  # a lamp in a corner does not make it usable
    assert image_reason(black, 0.9, 0.5) == "black image (98% of pixels black at exposure 1 > 90%)"
    blown = np.full_like(good, 4.0)
    assert image_reason(blown, 0.9, 0.5) == "blown-out image (100% of pixels >= 1 at exposure 1 > 50%)"
    assert image_reason(blown, 0.9, 1.0) is None


def test_light_dominated_images_are_rejected_at_the_configured_share():
    rng = np.random.default_rng(0)
    room = rng.uniform(0.1, 0.3, (40, 50, 3)).astype(np.float32)
    lamp = room.copy()
    lamp[:8, :25] = 40.0  # a lamp shade over 10% of the frame, 200x the room
    assert image_reason(room, 0.9, 0.5, 0.05, 10.0) is None
    assert image_reason(lamp, 0.9, 0.5, 0.05, 10.0) == "light-dominated image (10.0% of pixels over 10x the median > 5.0%)"
    assert image_reason(lamp, 0.9, 0.5, 0.15, 10.0) is None  # the cap is the configured one
    assert image_reason(lamp, 0.9, 0.5, 0.05, 500.0) is None  # and so is the factor
    assert bright_fraction(np.zeros((4, 4, 3), np.float32), 10.0) == 0.0  # a black image is the black rule's
