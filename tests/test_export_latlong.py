"""OpenEXR latlong maps from cubemaps: the OpenEXR pixel mapping, resampling against the SH reconstruction."""

from __future__ import annotations

import numpy as np

from svlight.export.latlong import cube_to_latlong, latlong_directions, sample_cube
from svlight.geometry.cubemap import texel_directions
from svlight.sh.basis import degrees
from svlight.sh.reconstruct import evaluate, reconstruct_cubemap


def test_latlong_directions_follow_openexr() -> None:
    h = 9
    d = latlong_directions(h)
    w = d.shape[1]
    assert d.shape == (h, 2 * h, 3)
    assert np.allclose(d[0, 5], (0, 1, 0), atol=1e-12) and np.allclose(d[-1, 5], (0, -1, 0), atol=1e-12)
    mid = (h - 1) // 2
    assert np.allclose(d[mid, 0], (0, 0, -1), atol=1e-12) and np.allclose(d[mid, w - 1], (0, 0, -1), atol=1e-12)
    x_quarter = (w - 1) / 4
    lon = -2 * np.pi * (x_quarter / (w - 1) - 0.5)
    assert np.isclose(lon, np.pi / 2)  # the quarter column is +X


def test_latlong_resampling_matches_the_sh_reconstruction() -> None:
    rng = np.random.default_rng(3)
    l = degrees(5)
    coeffs = rng.normal(size=(36, 3)) * (0.5 / (1.0 + l) ** 2)[:, None]
    coeffs[0] = (2.0, 1.5, 1.0)
    cube = reconstruct_cubemap(coeffs, 32, channels=True)
    lat = cube_to_latlong(cube, 48)
    ref = evaluate(coeffs, latlong_directions(48), channels=True)
    assert lat.shape == ref.shape == (48, 96, 3)
    err = np.abs(lat - ref)
    assert err.max() / np.abs(ref).max() < 0.015
    assert np.sqrt((err ** 2).mean()) / np.sqrt((ref ** 2).mean()) < 0.0015


def test_nearest_sampling_never_invents_depths() -> None:
    depth = np.where(texel_directions(8)[..., 2] > 0.3, 20.0, 2.0)  # a far value behind, a wall elsewhere
    lat = cube_to_latlong(depth, 16, linear=False)
    assert set(np.unique(lat)) <= {2.0, 20.0}
    assert np.allclose(sample_cube(depth, texel_directions(8), linear=False), depth)
