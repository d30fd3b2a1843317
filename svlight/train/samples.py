"""One network sample from an HDR image and a probe: inputs (global image, local patch, mask) + targets.

Geometry. The render (W×H, e.g. 640×480) is resized to the network's 341×256 (bilinear with
antialiasing, so it is a proper low-pass when shrinking). A probe at render pixel (u, v) sits at
continuous position x = (u + 0.5)·341/W, y = (v + 0.5)·256/H in the resized image (pixel i covers
[i, i+1)). The 150×150 patch spans columns [bx − 75, bx + 75) and rows [by − 75, by + 75) with
bx = round(x), by = round(y): centring on a pixel *corner* makes an even-sized patch exactly
mirror-symmetric, so flipping the render and u -> W−1−u flips the patch too. Where the patch runs
past the image border it is **zero-padded** (black): the network then sees where the picture ends,
instead of invented content a replicate or reflect pad would show.

The coordinate mask is :func:`svlight.train.model.coordinate_mask` with the paper's footprint: every
16×21 cell the patch overlaps is 1 (``patch_extent = (150/341, 150/256)``, centred on the patch).

Targets (synthetic samples; real ones get NaN placeholders, see ``losses``): light SH ``[36,3]``,
depth SH ``[36]``, albedo ``[3,7,7]``, shading ``[1,7,7]`` and ``patch_7x7`` ``[3,7,7]`` for
L_rs-recons: the *linear* exposed patch average-pooled to 7×7, so log(patch_7x7) ≈ log(albedo) +
log(shading) holds in the units of the shading target. It is edge-padded, not zero-padded, because
the store's albedo/shading targets take the nearest border pixels past the image edge
(``svlight.dataset.targets``) and the three must describe the same cells.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from scipy import sparse

from svlight.train.augment import Augmentation, camera_response, expose, flip_image, flip_targets, flip_u
from svlight.train.model import IMAGE_HW, MASK_HW, PATCH_HW, coordinate_mask

IMAGE_WH = (IMAGE_HW[1], IMAGE_HW[0])
PATCH_SIZE = PATCH_HW[0]
TARGET_SHAPES = {"light_sh": (36, 3), "depth_sh": (36,), "albedo": (3, 7, 7), "shading": (1, 7, 7),
                 "patch_7x7": (3, 7, 7)}


def resample_matrix(n_in: int, n_out: int) -> np.ndarray:
    """``[n_out, n_in]`` weights of a triangle (bilinear) filter, widened by the factor when shrinking.

    Output sample i sits at input position (i + 0.5)·n_in/n_out − 0.5; taps past the border are
    dropped and the rest renormalised (the PIL / ``antialias=True`` convention).
    """
    scale = n_in / n_out
    support = max(scale, 1.0)
    centre = (np.arange(n_out) + 0.5) * scale - 0.5
    taps = np.arange(n_in)
    w = np.clip(1.0 - np.abs(taps[None, :] - centre[:, None]) / support, 0.0, None)
    return (w / w.sum(axis=1, keepdims=True)).astype(np.float32)


def resize_image(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """Bilinear, antialiased resize of an ``[H, W, C]`` image to ``[height, width, C]`` float32."""
    image = np.asarray(image, dtype=np.float32)
    h, w = image.shape[:2]
    if (h, w) == (height, width):
        return image.copy()
    # Separable sparse matmuls (a few taps per output): single-threaded and faster than torch's
    # interpolate, which slows down several times when its threads contend with the model's.
    rows = sparse.csr_matrix(resample_matrix(h, height))
    cols = sparse.csr_matrix(resample_matrix(w, width))
    c = image.shape[2]
    tmp = (rows @ image.reshape(h, w * c)).reshape(height, w, c)  # [height, w, c]
    out = cols @ np.ascontiguousarray(tmp.transpose(1, 0, 2)).reshape(w, height * c)  # [width, height*c]
    return np.ascontiguousarray(out.reshape(width, height, c).transpose(1, 0, 2), dtype=np.float32)


def average_pool(image: np.ndarray, size: int) -> np.ndarray:
    """``[H, W, C]`` -> ``[size, size, C]`` means over the bins of adaptive average pooling."""
    h, w = image.shape[:2]
    r = [(i * h // size, -(-(i + 1) * h // size)) for i in range(size)]
    c = [(j * w // size, -(-(j + 1) * w // size)) for j in range(size)]
    return np.array([[image[r0:r1, c0:c1].mean(axis=(0, 1)) for c0, c1 in c] for r0, r1 in r], np.float32)


def patch_origin(u: int, v: int, render_wh: tuple[int, int], image_wh: tuple[int, int] = IMAGE_WH,
                 patch: int = PATCH_SIZE) -> tuple[int, int]:
    """(left, top) of the patch around render pixel (u, v), in the resized image's pixels."""
    x = (u + 0.5) * image_wh[0] / render_wh[0]
    y = (v + 0.5) * image_wh[1] / render_wh[1]
    return math.floor(x + 0.5) - patch // 2, math.floor(y + 0.5) - patch // 2


def crop_patch(image: np.ndarray, left: int, top: int, size: int, pad: str = "zero") -> np.ndarray:
    """``image[top:top+size, left:left+size]``, padded with zeros (``"zero"``) or the border pixels (``"edge"``)."""
    h, w = image.shape[:2]
    if pad == "edge":
        rows = np.clip(np.arange(top, top + size), 0, h - 1)
        cols = np.clip(np.arange(left, left + size), 0, w - 1)
        return image[np.ix_(rows, cols)]
    if pad != "zero":
        raise ValueError(f"pad must be 'zero' or 'edge', got {pad!r}")
    out = np.zeros((size, size) + image.shape[2:], dtype=image.dtype)
    r0, r1 = max(top, 0), min(top + size, h)
    c0, c1 = max(left, 0), min(left + size, w)
    if r0 < r1 and c0 < c1:
        out[r0 - top:r1 - top, c0 - left:c1 - left] = image[r0:r1, c0:c1]
    return out


def placeholder_targets() -> dict[str, np.ndarray]:
    """NaN targets for real (unlabelled) samples; the losses never read them."""
    return {k: np.full(s, np.nan, np.float32) for k, s in TARGET_SHAPES.items()}


def _store_to_network(targets: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Store layout (albedo ``[7,7,3]``, shading ``[7,7]``) -> channels-first network layout."""
    return {
        "light_sh": np.asarray(targets["light_sh"], np.float32),
        "depth_sh": np.asarray(targets["depth_sh"], np.float32),
        "albedo": np.ascontiguousarray(np.moveaxis(np.asarray(targets["albedo"], np.float32), -1, 0)),
        "shading": np.asarray(targets["shading"], np.float32)[None],
    }


def build_sample(
    hdr: np.ndarray, u: int, v: int, aug: Augmentation, targets: dict[str, np.ndarray] | None = None,
    *, image_wh: tuple[int, int] = IMAGE_WH, patch: int = PATCH_SIZE,
    mask_hw: tuple[int, int] = MASK_HW, ldr_input: bool = False,
) -> dict[str, np.ndarray]:
    """Network inputs and targets for the probe at render pixel (u, v) of a linear ``[H, W, 3]`` image.

    ``targets`` holds the store's per-probe arrays (``light_sh``, ``depth_sh``, ``albedo``
    ``[7,7,3]``, ``shading`` ``[7,7]``), or ``None`` for a real image (NaN targets, ``is_real``).
    ``ldr_input``: the image is already display-referred in [0, 1] (a PNG/JPG photograph); only
    the flip is applied to it, not exposure or camera response.
    """
    h, w = hdr.shape[:2]
    if not (0 <= u < w and 0 <= v < h):
        raise ValueError(f"probe pixel ({u}, {v}) is outside the {w}×{h} image")
    if aug.flip:
        hdr, u = flip_image(hdr), flip_u(u, w)
        targets = flip_targets(targets) if targets is not None else None
    image = resize_image(hdr, *image_wh)
    if not ldr_input:
        image, targets = expose(image, targets, aug.exposure)
    left, top = patch_origin(u, v, (w, h), image_wh, patch)
    linear_patch = crop_patch(image, left, top, patch, pad="edge")
    patch_7x7 = average_pool(linear_patch, 7).transpose(2, 0, 1)
    ldr = image if ldr_input else camera_response(image, aug.gamma)
    centre_u = (left + patch / 2) / image_wh[0]
    centre_v = (top + patch / 2) / image_wh[1]
    mask = coordinate_mask(torch.tensor([centre_u]), torch.tensor([centre_v]), mask_hw,
                           patch_extent=(patch / image_wh[0], patch / image_wh[1]))[0].numpy()
    sample = {
        "image": np.ascontiguousarray(np.clip(ldr, 0, 1).transpose(2, 0, 1), np.float32),
        "patch": np.ascontiguousarray(np.clip(crop_patch(ldr, left, top, patch), 0, 1).transpose(2, 0, 1),
                                      np.float32),
        "coord_mask": mask.astype(np.float32),
        "u_norm": np.float32((u + 0.5) / w),
        "v_norm": np.float32((v + 0.5) / h),
        "is_real": np.bool_(targets is None),
    }
    if targets is None:
        sample.update(placeholder_targets())
    else:
        sample.update(_store_to_network(targets))
        sample["patch_7x7"] = np.ascontiguousarray(patch_7x7, np.float32)
    return sample
