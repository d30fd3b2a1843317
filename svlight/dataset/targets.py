"""Per-probe targets of the albedo/shading decoder: the local patch at 7x7 (paper §4.2)."""

from __future__ import annotations

import numpy as np

from svlight.imaging.tonemap import luminance

# The network's local patch is 150x150 pixels of its 341x256 input image.
PATCH_FRACTION = (150.0 / 341.0, 150.0 / 256.0)  # of the image width, height
# Shading = luminance(image) / luminance(albedo) is only a measurement where the pixel sees a surface
# that reflects: a window or the sky has albedo 0 and a radiance of its own, and the old floor of
# 1e-3 turned it into shading of ~3e3 that a log loss chases. Such pixels are left out of their cell.
ALBEDO_MIN = 0.01  # darker than any painted or natural surface (black paint ~0.03-0.05)
MIN_VALID_SHARE = 0.5  # a cell with fewer measurable pixels is masked
SHADING_CAP = 100.0  # a cell above it is masked: an emitter's own radiance, not light falling on it
MASKED = float("nan")  # the stored value of a masked cell (losses skip NaN targets)


def patch_bounds(u: int, v: int, width: int, height: int, size: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Pixel edges (x, y) of the ``size``x``size`` cells of the patch centred on pixel (u, v)."""
    pw, ph = PATCH_FRACTION[0] * width, PATCH_FRACTION[1] * height
    xs = (u + 0.5) - pw / 2 + np.arange(size + 1) * pw / size
    ys = (v + 0.5) - ph / 2 + np.arange(size + 1) * ph / size
    return xs, ys


def patch_targets(rgb: np.ndarray, albedo: np.ndarray, u: int, v: int, size: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Mean albedo [size, size, 3] and mean shading [size, size] over the patch cells.

    Shading per pixel = luminance(rgb) / luminance(albedo), over the pixels whose albedo luminance
    is at least ``ALBEDO_MIN``; a cell with fewer than ``MIN_VALID_SHARE`` such pixels, or whose
    mean exceeds ``SHADING_CAP``, is ``MASKED`` (NaN). Cells reaching past the image border take the
    nearest border pixels (edge padding).
    """
    h, w = rgb.shape[:2]
    xs, ys = patch_bounds(u, v, w, h, size)
    alb_lum = luminance(albedo)
    valid = alb_lum >= ALBEDO_MIN
    shading = np.where(valid, luminance(rgb) / np.maximum(alb_lum, ALBEDO_MIN), 0.0)
    alb = np.zeros((size, size, 3), np.float32)
    sh = np.zeros((size, size), np.float32)
    for i in range(size):
        r = np.clip(np.arange(int(np.floor(ys[i])), max(int(np.ceil(ys[i + 1])), int(np.floor(ys[i])) + 1)), 0, h - 1)
        for j in range(size):
            c = np.clip(np.arange(int(np.floor(xs[j])), max(int(np.ceil(xs[j + 1])), int(np.floor(xs[j])) + 1)), 0, w - 1)
            alb[i, j] = albedo[np.ix_(r, c)].reshape(-1, 3).mean(axis=0)
            ok = valid[np.ix_(r, c)]
            mean = shading[np.ix_(r, c)][ok].mean() if ok.mean() >= MIN_VALID_SHARE else MASKED
            sh[i, j] = mean if mean <= SHADING_CAP else MASKED  # NaN <= cap is False: stays masked
    return alb, sh
