"""SH fitting of cubemaps and latlong maps: exact factorisation, band-limited recovery, residual."""

import numpy as np
import pytest

from svlight.geometry.cubemap import latlong_directions, latlong_solid_angles, texel_directions, texel_solid_angles
from svlight.sh import projection
from svlight.sh.basis import sh_basis
from svlight.sh.projection import cube_projection_weights, fit_residual, project_cubemap, project_latlong
from svlight.sh.reconstruct import evaluate, reconstruct_cubemap, reconstruct_latlong


def _coeffs(*lead, seed=0, lmax=5, c=3):
    return np.random.default_rng(seed).normal(size=lead + ((lmax + 1) ** 2, c))


def test_solid_angles_sum_to_four_pi():
    for n in (1, 8, 64):
        assert abs(texel_solid_angles(n).sum() - 4 * np.pi) < 1e-12
    assert abs(latlong_solid_angles(16, 32).sum() - 4 * np.pi) < 1e-12


@pytest.mark.parametrize("n", [1, 3, 8, 16])
@pytest.mark.parametrize("lmax", [0, 1, 2, 5])
def test_fast_cubemap_fit_equals_dense_quadrature(n, lmax):
    cube = np.random.default_rng(n).random((2, 6, n, n, 3))
    dense = np.einsum("fijk,bfijc->bkc", cube_projection_weights(n, lmax), cube)
    assert np.abs(project_cubemap(cube, lmax) - dense).max() < 1e-12


def test_float32_fit_of_a_batch_matches_float64():
    cube = np.random.default_rng(1).random((4, 6, 64, 64, 3), dtype=np.float32)
    fit32 = project_cubemap(cube)
    assert fit32.dtype == np.float32 and fit32.shape == (4, 36, 3)
    fit64 = project_cubemap(cube.astype(np.float64))
    assert np.abs(fit32 - fit64).max() < 1e-5 * np.abs(fit64).max()


def test_band_limited_function_is_recovered_from_cubemaps():
    c = _coeffs()
    errors = []
    for n in (8, 16, 32, 64):
        err = np.abs(project_cubemap(reconstruct_cubemap(c, n)) - c).max()
        assert err < 2.0 / n**2  # midpoint-rule error: 0.024, 0.0061, 0.0015, 0.00038 measured
        errors.append(err)
    assert all(a > 3.5 * b for a, b in zip(errors, errors[1:]))


def test_band_limited_function_is_recovered_from_latlong_maps():
    c = _coeffs(seed=1)
    errors = []
    for h in (16, 32, 64, 128):
        img = reconstruct_latlong(c, h, 2 * h)
        err = np.abs(project_latlong(img) - c).max()
        assert err < 10.0 / h**2  # 0.032, 0.0077, 0.0019, 0.00047 measured
        errors.append(err)
    assert all(a > 3.5 * b for a, b in zip(errors, errors[1:]))


def test_latlong_fit_and_synthesis_equal_the_dense_definitions():
    img = np.random.default_rng(2).random((12, 20, 2))
    dirs = latlong_directions(12, 20)
    dense = np.einsum("hwk,hwc->kc", sh_basis(dirs, 4) * latlong_solid_angles(12, 20)[..., None], img)
    assert np.abs(project_latlong(img, 4) - dense).max() < 1e-12
    c = _coeffs(seed=3, lmax=4, c=2)
    assert np.abs(reconstruct_latlong(c, 12, 20) - evaluate(c, dirs)).max() < 1e-12


def test_layouts_batches_and_single_channel():
    c = _coeffs(2, 3, seed=4, lmax=2)
    cubes = reconstruct_cubemap(c, 8)
    assert cubes.shape == (2, 3, 6, 8, 8, 3)
    fit = project_cubemap(cubes, 2)
    assert fit.shape == (2, 3, 9, 3)
    assert np.allclose(fit[1, 2], project_cubemap(cubes[1, 2], 2), atol=1e-14)
    depth = cubes[..., 0]  # [2, 3, 6, 8, 8] without a channel axis
    fit_depth = project_cubemap(depth, 2)
    assert fit_depth.shape == (2, 3, 9)
    assert np.allclose(fit_depth, fit[..., 0], atol=1e-14)
    assert np.allclose(reconstruct_cubemap(fit_depth, 8, channels=False), reconstruct_cubemap(fit, 8)[..., 0])
    assert project_cubemap(cubes[0, 0].astype(np.float16), 2).dtype == np.float32
    with pytest.raises(ValueError):
        project_cubemap(np.zeros((5, 8, 8, 3)))


@pytest.mark.parametrize("chunk_bytes", [1, 64 << 20])  # one probe per chunk, one chunk
def test_fit_residual_matches_a_dense_reference(chunk_bytes, monkeypatch):
    monkeypatch.setattr(projection, "_RESIDUAL_CHUNK_BYTES", chunk_bytes)
    rng = np.random.default_rng(5)
    cube = rng.random((3, 6, 8, 8, 3))
    coeffs = project_cubemap(cube)
    recon = np.einsum("fijk,bkc->bfijc", sh_basis(texel_directions(8), 5), coeffs)
    w = texel_solid_angles(8)[None, ..., None]
    ref = np.sqrt((w * (cube - recon) ** 2).sum(axis=(1, 2, 3, 4)) / (w * cube**2).sum(axis=(1, 2, 3, 4)))
    got = fit_residual(cube, coeffs)
    assert got.shape == (3,)
    assert np.abs(got - ref).max() < 1e-12
    assert 0.05 < got.min()  # white noise is far from band-limited


def test_fit_residual_of_band_limited_and_black_cubemaps():
    c = _coeffs(2, seed=6).astype(np.float32)
    cube = reconstruct_cubemap(c, 16)
    kept = cube.copy()
    assert fit_residual(cube, c).max() < 1e-6
    assert np.array_equal(cube, kept)  # the input is not squared in place
    assert fit_residual(cube, 1.1 * c) == pytest.approx(0.1, rel=1e-5)
    black = np.zeros((6, 4, 4, 3))
    assert fit_residual(black, np.zeros((36, 3))) == 0.0
    assert fit_residual(black, np.ones((36, 3))) == np.inf
