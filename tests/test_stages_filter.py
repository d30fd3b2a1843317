"""The filter stage's enclosure rule on depth cubemaps."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.stages.filter import ENCLOSED_SHARE, near_share


def test_near_share_is_solid_angle_weighted():
    depth = np.full((6, 8, 8), 0.03)
    assert near_share(depth, 0.05) == pytest.approx(1.0)
    depth[0] = 3.0  # one face of six sees a wall 3 m away: exactly a sixth of the sphere
    assert near_share(depth, 0.05) == pytest.approx(5 / 6)
    corner = np.full((6, 8, 8), 3.0)
    corner[:, 0, 0] = 0.01  # corner texels hold less solid angle than a sixth of a face's 64 texels each
    assert near_share(corner, 0.05) < 1 / 64  # 6 of 384 texels, each smaller than average
    assert ENCLOSED_SHARE > 5 / 6  # a probe open to one side is not enclosed
