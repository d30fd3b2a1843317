"""Sunsky panoramas, HDR file reading and previews."""

from __future__ import annotations

from pathlib import Path

import mitsuba as mi
import numpy as np
import pytest
from render_scenes import use_render_variant

from svlight.geometry.cubemap import latlong_directions, latlong_solid_angles
from svlight.mitsuba.errors import HDRFileError
from svlight.mitsuba.panorama import panorama_preview_png, read_hdr, resample_latlong, sunsky_panorama

H, W = 32, 64
HDRI = Path(__file__).resolve().parents[1] / "data" / "hdri"  # the CC0 demo panoramas shipped in the repo


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def test_sunsky_has_a_sky_a_sun_and_a_lit_ground():
    pano, params = sunsky_panorama(np.random.default_rng(1), H, W, sun_elevation_deg=(35.0, 35.0), turbidity=(3.0, 3.0),
                                   ground_albedo=(0.3, 0.3))
    assert pano.shape == (H, W, 3) and pano.dtype == np.float32 and np.isfinite(pano).all()
    dirs, omega = latlong_directions(H, W), latlong_solid_angles(H, W)
    up = dirs[..., 1] > 0
    assert pano[up].min() > 0 and pano[0].mean(0)[2] > pano[0].mean(0)[0]  # blue zenith
    # the sun: brightest pixel along the recorded direction, carrying the recorded irradiance
    sun = np.array(params["sun_direction"])
    assert dirs.reshape(-1, 3)[np.argmax(pano.sum(-1))] @ sun > np.cos(np.radians(8.0))
    assert np.degrees(np.arcsin(sun[1])) == pytest.approx(35.0)
    # ground = albedo x horizontal irradiance of the panorama's own upper half / π
    e_up = (pano * (np.where(up, dirs[..., 1], 0.0) * omega)[..., None]).sum(axis=(0, 1))
    np.testing.assert_allclose(pano[~up], np.broadcast_to(0.3 * e_up / np.pi, pano[~up].shape), rtol=0.02)
    e_sun, e_sky = np.array(params["sun_irradiance_rgb"]), np.array(params["sky_irradiance_rgb"])
    np.testing.assert_allclose(e_up, e_sky + e_sun * sun[1], rtol=0.02)
    assert 1.0 < (e_sun * sun[1]).sum() / e_sky.sum() < 10.0  # a clear day: direct beats diffuse, not by 10^5


def test_sunsky_draws_within_the_ranges():
    rng = np.random.default_rng(7)
    for _ in range(3):
        _, p = sunsky_panorama(rng, 8, 16, sun_elevation_deg=(10, 20), turbidity=(2, 4), ground_albedo=(0.1, 0.2))
        assert 10 <= p["sun_elevation_deg"] <= 20 and 2 <= p["turbidity"] <= 4 and 0.1 <= p["ground_albedo"] <= 0.2
    with pytest.raises(ValueError, match="turbidity"):
        sunsky_panorama(rng, 8, 16, turbidity=(12.0, 12.0))


@pytest.mark.parametrize("suffix", [".exr", ".hdr"])
def test_read_hdr_round_trips_and_resamples(tmp_path, suffix):
    img = np.random.default_rng(3).random((16, 32, 3)).astype(np.float32) * 50.0
    path = tmp_path / f"pano{suffix}"
    mi.Bitmap(img).write(str(path))
    back = read_hdr(path)
    # RGBE shares one exponent per pixel: errors are relative to the pixel's largest channel
    tol = (0.01 if suffix == ".hdr" else 1e-6) * img.max(axis=-1, keepdims=True)
    assert np.all(np.abs(back - img) <= tol)
    small = read_hdr(path, 8, 16)
    assert small.shape == (8, 16, 3)
    np.testing.assert_allclose(small[0, 0], back[:2, :2].mean(axis=(0, 1)), rtol=1e-5)


def test_resample_preserves_the_mean_for_any_ratio():
    img = np.random.default_rng(4).random((10, 30, 3))
    np.testing.assert_allclose(resample_latlong(img, 7, 11).mean(axis=(0, 1)), img.mean(axis=(0, 1)), rtol=1e-5)


@pytest.mark.skipif(not HDRI.is_dir(), reason="data/hdri not present")
def test_read_hdr_reads_the_shipped_poly_haven_files():
    for path in sorted(HDRI.glob("*.hdr"))[:2]:
        data = read_hdr(path, 64, 128)
        assert data.shape == (64, 128, 3) and data.max() > 1.0  # HDR: values above 1


def test_read_hdr_refuses_png_and_garbage_naming_the_file(tmp_path):
    png = tmp_path / "photo.png"
    import matplotlib.image

    matplotlib.image.imsave(png, np.zeros((4, 8, 3), np.uint8))
    with pytest.raises(HDRFileError, match="photo.png.*not an HDR image"):
        read_hdr(png)
    junk = tmp_path / "junk.exr"
    junk.write_bytes(b"definitely not an image" * 20)
    with pytest.raises(HDRFileError, match="junk.exr"):
        read_hdr(junk)
    with pytest.raises(ValueError, match="missing.hdr"):  # HDRFileError is a ValueError
        read_hdr(tmp_path / "missing.hdr")


def test_preview_png_puts_the_median_at_middle_grey(tmp_path):
    import matplotlib.image

    pano = np.random.default_rng(5).random((16, 32, 3)).astype(np.float32) * 100.0
    out = matplotlib.image.imread(panorama_preview_png(pano, tmp_path / "p.png"))
    lum = out[..., :3] @ [0.2126, 0.7152, 0.0722]
    assert out.shape[:2] == (16, 32)
    assert abs(np.median(lum) - 0.18 ** (1 / 2.2)) < 0.08
