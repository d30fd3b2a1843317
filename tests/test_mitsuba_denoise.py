"""OIDN denoising of camera images: it runs, keeps a flat region's mean radiance, skips cleanly."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from render_scenes import box_room, use_render_variant

from svlight.mitsuba.camera_render import render_camera
from svlight.mitsuba.denoise import denoise, device_for_variant

LE, RHO = 0.7, 0.5
POSE = {"origin": [2.0, 1.3, 2.5], "target": [2.0, 1.2, 0.0], "up": [0, 1, 0], "fov_deg": 60.0}


@pytest.fixture(scope="module")
def furnace_render():
    use_render_variant()
    room = box_room(reflectance=(RHO,) * 3, emission=(LE,) * 3)
    return render_camera(room, POSE, width=48, height=36, spp=4, seed=3, aov_spp=16)


def test_denoiser_keeps_the_mean_of_a_flat_lit_region_and_removes_noise(furnace_render):
    # every wall emits LE and reflects RHO: the radiance is LE / (1 - RHO) everywhere, the image is flat
    out = furnace_render
    result = denoise(out["rgb"], out["albedo"], out["normal"])
    assert result.skipped == "" and result.denoiser.startswith("oidn 2.5") and result.rgb.dtype == np.float32
    expected = LE / (1.0 - RHO)
    assert abs(float(result.rgb.mean()) / expected - 1.0) < 0.01
    assert abs(float(out["rgb"].mean()) / expected - 1.0) < 0.02  # the noisy input is unbiased too
    assert result.rgb.std() < 0.5 * out["rgb"].std()  # and the denoiser did remove noise


def test_a_failing_import_is_a_recorded_skip_not_a_crash(furnace_render, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyoidn", None)  # `import pyoidn` now raises ImportError
    out = furnace_render
    result = denoise(out["rgb"], out["albedo"], out["normal"])
    assert result.rgb is None and result.skipped.startswith("pyoidn unavailable: ModuleNotFoundError")


@pytest.mark.parametrize("device,probe", [("cpu", "is_cpu_available"), ("cuda", "is_cuda_available")])
def test_a_missing_device_is_a_recorded_skip(furnace_render, monkeypatch, device, probe):
    import pyoidn

    monkeypatch.setattr(pyoidn.Device, probe, staticmethod(lambda *a: False))
    out = furnace_render
    result = denoise(out["rgb"], out["albedo"], out["normal"], device=device)
    assert result.rgb is None and result.skipped == f"OIDN {device.upper()} device not supported" + (
        " on this CPU" if device == "cpu" else " here")


def test_mismatched_aovs_are_a_caller_error():
    with pytest.raises(ValueError, match="albedo has shape"):
        denoise(np.zeros((4, 4, 3), np.float32), np.zeros((4, 5, 3), np.float32), np.zeros((4, 4, 3), np.float32))


def test_device_follows_the_variant():
    assert device_for_variant("cuda_ad_rgb") == "cuda" and device_for_variant("llvm_ad_rgb") == "cpu"
