"""Dominant light direction from degree-1 SH, and angle measurement."""

import numpy as np
import pytest

from svlight.geometry.cubemap import texel_directions
from svlight.sh.basis import sh_basis
from svlight.sh.direction import LUMINANCE_WEIGHTS, angle_between_deg, dominant_direction
from svlight.sh.projection import project_cubemap


def _dirs(n, seed):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_delta_lobes_give_back_their_direction():
    omega = _dirs(20, 0)
    coeffs = sh_basis(omega, 5)[..., None] * [3.0, 1.0, 0.5]  # [20, 36, 3], coloured light
    got = dominant_direction(coeffs)
    assert got.shape == (20, 3)
    assert angle_between_deg(got, omega).max() < 1e-6


def test_small_cap_on_a_cubemap_gives_back_its_direction():
    omega0 = np.array([-0.4, 0.3, -0.866])
    omega0 /= np.linalg.norm(omega0)
    cap = (texel_directions(32) @ omega0 > np.cos(np.radians(8)))[..., None] * [5.0, 4.0, 3.0]
    assert angle_between_deg(dominant_direction(project_cubemap(cap)), omega0) < 0.5
    # Plus ambient light, which has no degree-1 part.
    assert angle_between_deg(dominant_direction(project_cubemap(cap + 0.3)), omega0) < 0.5


def test_channels_are_combined_by_luminance():
    coeffs = np.zeros((9, 3))
    coeffs[:, 0] = sh_basis(np.array([1.0, 0, 0]), 2)  # red light along +x
    coeffs[:, 1] = sh_basis(np.array([0, 1.0, 0]), 2)  # green light along +y
    expected = np.array([LUMINANCE_WEIGHTS[0], LUMINANCE_WEIGHTS[1], 0.0])
    assert angle_between_deg(dominant_direction(coeffs), expected) < 1e-9
    single = sh_basis(np.array([0, 0, -1.0]), 2)  # one channel [K]
    assert np.allclose(dominant_direction(single), [0, 0, -1.0])


def test_zero_lobe_gives_zero_vector_and_nan_angle():
    coeffs = np.zeros((2, 36, 3))
    coeffs[:, 0] = 1.0  # ambient only
    assert np.all(dominant_direction(coeffs) == 0.0)
    assert np.isnan(angle_between_deg(dominant_direction(coeffs)[0], [1.0, 0, 0]))


def test_angle_between_deg():
    assert angle_between_deg([1.0, 0, 0], [0, 2.0, 0]) == pytest.approx(90.0)
    assert angle_between_deg([1.0, 0, 0], [-3.0, 0, 0]) == pytest.approx(180.0)
    tiny = 1e-7
    assert angle_between_deg([1.0, 0, 0], [np.cos(tiny), np.sin(tiny), 0]) == pytest.approx(np.degrees(tiny), rel=1e-6)
    assert angle_between_deg(_dirs(5, 1), _dirs(5, 1)).max() < 1e-6
