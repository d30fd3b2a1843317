"""EXR files: RGB and Z maps round-trip exactly through OpenEXR, with the envmap and svlight attributes."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

from svlight.export.exr import read_exr, write_exr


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
