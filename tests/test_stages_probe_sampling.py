"""probe_sampling's image-level sanity rule: black and blown-out camera images."""

from __future__ import annotations

import numpy as np

from svlight.stages.probe_sampling import image_reason


def test_black_and_blown_out_images_are_named():
    good = np.full((12, 16, 3), 0.18, np.float32)
    assert image_reason(good, 0.9, 0.5) is None
    black = np.zeros_like(good)
    black[0, :4] = 0.2  # a lamp in a corner does not make it usable
    assert image_reason(black, 0.9, 0.5) == "black image (98% of pixels black at exposure 1 > 90%)"
    blown = np.full_like(good, 4.0)
    assert image_reason(blown, 0.9, 0.5) == "blown-out image (100% of pixels >= 1 at exposure 1 > 50%)"
    assert image_reason(blown, 0.9, 1.0) is None
