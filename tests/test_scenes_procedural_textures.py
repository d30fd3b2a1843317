"""Generated textures: tileable, deterministic, around their base colour."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.scenes.record import Texture
from svlight.scenes.procedural.textures import GENERATORS, periodic_noise


def test_periodic_noise_is_seamless_zero_mean_unit_std() -> None:
    n = periodic_noise(np.random.default_rng(0), 64)
    assert abs(n.mean()) < 1e-9 and n.std() == pytest.approx(1.0)
    # The step across the wrap-around edge is no larger than steps inside the image.
    inside = np.abs(np.diff(n, axis=1)).max()
    assert np.abs(n[:, 0] - n[:, -1]).max() <= inside + 1e-9


@pytest.mark.parametrize("kind", sorted(GENERATORS))
def test_every_kind_is_deterministic_uint8_rgb_near_its_colour(kind: str) -> None:
    colour = (0.4, 0.3, 0.2)
    a = GENERATORS[kind](np.random.default_rng(3), colour)
    b = GENERATORS[kind](np.random.default_rng(3), colour)
    c = GENERATORS[kind](np.random.default_rng(4), colour)
    assert a.dtype == np.uint8 and a.shape == (128, 128, 3)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.std() > 1.0  # a pattern, not a flat colour
    mean = np.array(Texture.from_pixels(a).linear_mean())
    if kind != "painting":  # paintings mix several colour fields on purpose
        np.testing.assert_allclose(mean, colour, rtol=0.35)
