"""EXR layouts of probes: OpenEXR cube strip and latlong, skylibs cross; files round-trip through OpenEXR."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

from svlight.export.cross import cross_to_cube, cube_to_cross
from svlight.export.cube import cube_to_strip, strip_to_cube
from svlight.export.exr import read_exr, write_exr
from svlight.export.latlong import cube_to_latlong, latlong_directions, sample_cube
from svlight.geometry.cubemap import texel_directions
from svlight.sh.basis import degrees
from svlight.sh.reconstruct import evaluate, reconstruct_cubemap


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1, 1)))


def openexr_cube_direction(n: int, row: int, col: int) -> np.ndarray:
    """Direction of strip pixel (row, col) by OpenEXR's CubeMap::direction / pixelPosition (ImfEnvmap.cpp)."""
    face, r = divmod(row, n)
    # Invert pixelPosition: the position in face (px, py) each face stores at (col, r).
    px, py = {0: (n - 1 - r, col), 1: (n - 1 - r, n - 1 - col), 2: (col, n - 1 - r), 3: (col, r),
              4: (n - 1 - col, n - 1 - r), 5: (col, n - 1 - r)}[face]
    x, y = px / (n - 1) * 2 - 1, py / (n - 1) * 2 - 1
    return np.array([(1, x, y), (-1, x, y), (x, 1, y), (x, -1, y), (x, y, 1), (x, y, -1)][face], float)


def skylibs_cross_direction(n: int, row: int, col: int) -> np.ndarray | None:
    """Direction of cross pixel (row, col) by skylibs' cube2world (pixel centres), None off the cross."""
    u, v = (col + 0.5) / n, (row + 0.5) / n  # in face units: u in [0, 3), v in [0, 4)
    if 1 <= u < 2 and v < 1:
        return np.array([(u - 1.5) * 2, 1.0, (v - 0.5) * -2])
    if u < 1 and 1 <= v < 2:
        return np.array([-1.0, (v - 1.5) * -2, (u - 0.5) * -2])
    if 1 <= u < 2 and 1 <= v < 2:
        return np.array([(u - 1.5) * 2, (v - 1.5) * -2, -1.0])
    if u >= 2 and 1 <= v < 2:
        return np.array([1.0, (v - 1.5) * -2, (u - 2.5) * 2])
    if 1 <= u < 2 and 2 <= v < 3:
        return np.array([(u - 1.5) * 2, -1.0, (v - 2.5) * 2])
    if 1 <= u < 2 and v >= 3:
        return np.array([(u - 1.5) * 2, (v - 3.5) * 2, 1.0])
    return None


def test_cube_strip_matches_openexr_cube_map_directions() -> None:
    n = 16
    strip = cube_to_strip(texel_directions(n))  # each texel's colour = its own direction
    worst = max(_angles_deg(strip[r, c], openexr_cube_direction(n, r, c)) for r in range(6 * n) for c in range(n))
    # OpenEXR puts pixel indices on the face edges, svlight texel centres half a texel inside:
    # at most atan-level few degrees at N = 16; any flipped axis would be tens of degrees off.
    assert worst < 3.0
    assert np.array_equal(strip_to_cube(strip), texel_directions(n))


def test_skylibs_cross_places_and_orients_every_face() -> None:
    n = 8
    cube = texel_directions(n)
    cross = cube_to_cross(cube)
    assert cross.shape == (4 * n, 3 * n, 3)
    on = 0
    for r in range(4 * n):
        for c in range(3 * n):
            d = skylibs_cross_direction(n, r, c)
            if d is None:
                assert np.all(cross[r, c] == 0)
            else:
                on += 1
                assert _angles_deg(cross[r, c], d) < 1e-6, (r, c)
    assert on == 6 * n * n
    assert np.array_equal(cross_to_cube(cross), cube)


def test_skylibs_cross_markers_land_in_skylibs_corners() -> None:
    # A marker in each face's top-left texel: five stay top-left of their cell, +Z's goes bottom-right.
    n = 4
    cube = np.zeros((6, n, n))
    cube[:, 0, 0] = np.arange(1, 7)
    cross = cube_to_cross(cube)
    assert cross[0, n] == 3 and cross[n, 0] == 2 and cross[n, n] == 6 and cross[n, 2 * n] == 1
    assert cross[2 * n, n] == 4 and cross[4 * n - 1, 2 * n - 1] == 5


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


@pytest.mark.parametrize("dtype", [np.float16, np.float32])
def test_exr_round_trip_is_exact(tmp_path, dtype) -> None:
    rng = np.random.default_rng(0)
    rgb = (rng.random((12, 5, 3)) * 100).astype(dtype)
    z = rng.random((12, 5)).astype(np.float32) * 20
    write_exr(tmp_path / "p.exr", rgb, envmap="cube", attrs={"svlight_frame": "x right"})
    write_exr(tmp_path / "z.exr", z, envmap="latlong")
    channels, header = read_exr(tmp_path / "p.exr")
    assert set(channels) == {"RGB"} and channels["RGB"].dtype == dtype and np.array_equal(channels["RGB"], rgb)
    assert header["envmap"] == OpenEXR.ENVMAP_CUBE and header["svlight_frame"] == "x right"
    channels, header = read_exr(tmp_path / "z.exr")
    assert set(channels) == {"Z"} and np.array_equal(channels["Z"], z)
    assert header["envmap"] == OpenEXR.ENVMAP_LATLONG


def test_exr_rejects_a_non_rgb_image(tmp_path) -> None:
    with pytest.raises(ValueError, match="RGB"):
        write_exr(tmp_path / "bad.exr", np.zeros((4, 4, 2)))
