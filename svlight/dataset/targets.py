"""Per-probe targets of the albedo/shading decoder: the local patch at 7x7 (paper §4.2)."""

from __future__ import annotations

import numpy as np

from svlight.imaging.tonemap import luminance

# The network's local patch is 150x150 pixels of its 341x256 input image.
PATCH_FRACTION = (150.0 / 341.0, 150.0 / 256.0)  # of the image width, height
ALBEDO_FLOOR = 1e-3


def patch_bounds(u: int, v: int, width: int, height: int, size: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Pixel edges (x, y) of the ``size``x``size`` cells of the patch centred on pixel (u, v)."""
    pw, ph = PATCH_FRACTION[0] * width, PATCH_FRACTION[1] * height
    xs = (u + 0.5) - pw / 2 + np.arange(size + 1) * pw / size
    ys = (v + 0.5) - ph / 2 + np.arange(size + 1) * ph / size
    return xs, ys


def patch_targets(rgb: np.ndarray, albedo: np.ndarray, u: int, v: int, size: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Mean albedo [size, size, 3] and mean shading [size, size] over the patch cells.

    Shading per pixel = luminance(rgb) / luminance(albedo) (albedo floored at 1e-3); cells
    reaching past the image border take the nearest border pixels (edge padding).
    """
    h, w = rgb.shape[:2]
    xs, ys = patch_bounds(u, v, w, h, size)
    shading = luminance(rgb) / np.maximum(luminance(albedo), ALBEDO_FLOOR)
    alb = np.zeros((size, size, 3), np.float32)
    sh = np.zeros((size, size), np.float32)
    for i in range(size):
        r = np.clip(np.arange(int(np.floor(ys[i])), max(int(np.ceil(ys[i + 1])), int(np.floor(ys[i])) + 1)), 0, h - 1)
        for j in range(size):
            c = np.clip(np.arange(int(np.floor(xs[j])), max(int(np.ceil(xs[j + 1])), int(np.floor(xs[j])) + 1)), 0, w - 1)
            alb[i, j] = albedo[np.ix_(r, c)].reshape(-1, 3).mean(axis=0)
            sh[i, j] = shading[np.ix_(r, c)].mean()
    return alb, sh
