"""Shading targets of the local patch: windows and emitters are masked, never stored as huge values."""

from __future__ import annotations

import numpy as np

from svlight.dataset.targets import ALBEDO_MIN, SHADING_CAP, patch_targets


def _scene(h: int = 48, w: int = 64) -> tuple[np.ndarray, np.ndarray]:
    albedo = np.full((h, w, 3), 0.5, np.float32)
    rgb = np.full((h, w, 3), 0.2, np.float32)  # shading 0.4 everywhere
    return rgb, albedo


def test_uniform_surface_gives_its_shading() -> None:
    rgb, albedo = _scene()
    alb, sh = patch_targets(rgb, albedo, 32, 24)
    assert np.allclose(sh, 0.4, rtol=1e-5) and np.allclose(alb, 0.5)


def test_a_window_in_the_patch_is_masked_not_blown_up() -> None:
    rgb, albedo = _scene()
    rgb[:20], albedo[:20] = 3.0, 0.0  # the sky through a window: radiance over albedo 0
    alb, sh = patch_targets(rgb, albedo, 32, 24)
    assert np.isnan(sh[0]).all()  # the top row of cells sees only the window
    finite = sh[np.isfinite(sh)]
    assert finite.size and finite.max() <= SHADING_CAP
    assert np.allclose(sh[-1], 0.4, rtol=1e-5)  # the wall below is measured as before
    # a cell that is part window averages its wall pixels only (the old 1e-3 floor gave ~3e3 here)
    mixed = sh[np.isfinite(sh) & (sh != np.float32(0.4))]
    assert np.all(np.abs(mixed - 0.4) < 1e-5)


def test_an_emitter_is_masked_by_the_cap() -> None:
    rgb, albedo = _scene()
    rgb[:, :24] = 80.0  # a lamp shade: its own radiance over albedo 0.5 -> "shading" 160
    _, sh = patch_targets(rgb, albedo, 32, 24)
    assert np.isnan(sh[:, 0]).all() and np.isfinite(sh[:, -1]).all()
    assert 80.0 / 0.5 > SHADING_CAP and ALBEDO_MIN < 0.05
