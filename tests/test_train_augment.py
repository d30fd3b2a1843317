"""Augmentation and sample building: flip equivariance, exposure, camera response, patch geometry."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.sh.basis import sh_basis
from svlight.train.augment import Augmentation, camera_response, draw_augmentation, flip_sh, flip_u
from svlight.train.samples import build_sample, crop_patch, patch_origin, resize_image

from train_fixtures import random_light_sh


def _probe(seed: int = 0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    image = rng.uniform(0.0, 1.5, size=(48, 64, 3)).astype(np.float32)
    targets = {"light_sh": random_light_sh(rng, 1)[0], "depth_sh": rng.normal(size=36).astype(np.float32),
               "albedo": rng.uniform(0.1, 0.9, (7, 7, 3)).astype(np.float32),
               "shading": rng.uniform(0.2, 2.0, (7, 7)).astype(np.float32)}
    return image, targets


def _project(values: np.ndarray, n: int = 24) -> np.ndarray:
    """SH [36, C] of per-texel values [6, n, n, C] by direct quadrature (independent of svlight.sh fits)."""
    w = sh_basis(texel_directions(n)) * texel_solid_angles(n)[..., None]
    return np.einsum("fijk,fijc->kc", w, values)


def test_sh_mirror_is_the_sh_of_the_mirrored_lighting() -> None:
    dirs = texel_directions(24)
    lobe = np.array([0.6, 0.3, -0.74]) / np.linalg.norm([0.6, 0.3, -0.74])

    def light(d: np.ndarray) -> np.ndarray:
        return np.stack([np.exp(4 * (d @ lobe - 1)), 0.5 + 0.5 * d[..., 0], np.exp(2 * (d @ -lobe - 1))], -1)

    mirrored = dirs * np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(flip_sh(_project(light(dirs))), _project(light(mirrored)), atol=1e-9)
    depth = _project(light(dirs))[:, 0]
    np.testing.assert_allclose(flip_sh(flip_sh(depth)), depth)  # an involution, channel-less too


def test_flip_sample_equals_sample_of_flipped_input() -> None:
    image, targets = _probe()
    u, v = 9, 30
    plain = build_sample(image, u, v, Augmentation(flip=False, exposure=1.3, gamma=2.0), targets)
    flipped = build_sample(image, u, v, Augmentation(flip=True, exposure=1.3, gamma=2.0), targets)
    for key in ("image", "patch", "coord_mask", "albedo", "shading", "patch_7x7"):
        np.testing.assert_allclose(flipped[key], plain[key][..., ::-1], atol=1e-6, err_msg=key)
    assert flipped["u_norm"] == pytest.approx(1.0 - plain["u_norm"])
    assert flipped["v_norm"] == plain["v_norm"]
    np.testing.assert_allclose(flipped["light_sh"], flip_sh(plain["light_sh"]), rtol=1e-6)
    np.testing.assert_allclose(flipped["depth_sh"], flip_sh(plain["depth_sh"]), rtol=1e-6)
    # A prediction on the flipped input, un-flipped with the mirror, is compared with the plain target.
    np.testing.assert_allclose(flip_sh(flipped["light_sh"]), plain["light_sh"], rtol=1e-6)
    # Built from the explicitly flipped render at u -> W-1-u it is the same sample.
    again = build_sample(np.ascontiguousarray(image[:, ::-1]), flip_u(u, 64), v,
                         Augmentation(exposure=1.3, gamma=2.0), None)
    np.testing.assert_allclose(again["image"], flipped["image"])
    np.testing.assert_allclose(again["patch"], flipped["patch"])


def test_exposure_scales_image_and_light_together() -> None:
    image, targets = _probe(1)
    image *= 0.3  # keep most pixels below the clip point at both exposures
    gamma, f = 2.2, 2.5
    a = build_sample(image, 20, 20, Augmentation(exposure=1.0, gamma=gamma), targets)
    b = build_sample(image, 20, 20, Augmentation(exposure=f, gamma=gamma), targets)
    for key in ("light_sh", "shading", "patch_7x7"):
        np.testing.assert_allclose(b[key], f * a[key], rtol=1e-5, err_msg=key)
    for key in ("depth_sh", "albedo"):
        np.testing.assert_array_equal(b[key], a[key])
    lin_a, lin_b = a["image"] ** gamma, b["image"] ** gamma
    unclipped = lin_b < 0.999
    assert unclipped.mean() > 0.5
    np.testing.assert_allclose(lin_b[unclipped], f * lin_a[unclipped], rtol=1e-4, atol=1e-6)
    np.testing.assert_array_equal(b["image"][~unclipped] >= 0.999, True)


def test_camera_response_and_draws() -> None:
    x = np.array([-1.0, 0.0, 0.25, 1.0, 7.0], np.float32)
    np.testing.assert_allclose(camera_response(x, 2.0), [0.0, 0.0, 0.5, 1.0, 1.0])
    draws = [draw_augmentation(np.random.default_rng([3, i])) for i in range(400)]
    assert draws[:5] == [draw_augmentation(np.random.default_rng([3, i])) for i in range(5)]
    assert all(0.16 <= d.exposure <= 3.0 and 1.8 <= d.gamma <= 2.4 for d in draws)
    assert 0.4 < np.mean([d.flip for d in draws]) < 0.6
    assert not any(draw_augmentation(np.random.default_rng(i), hflip=False).flip for i in range(50))


def test_patch_geometry_and_padding() -> None:
    # A 640x480 render maps onto 341x256; a probe in the middle is centred, one at a corner is padded.
    assert patch_origin(319, 239, (640, 480)) == (170 - 75, 128 - 75)
    img = np.arange(5 * 6, dtype=np.float32).reshape(5, 6, 1)
    np.testing.assert_array_equal(crop_patch(img, -1, -1, 3)[..., 0], [[0, 0, 0], [0, 0, 1], [0, 6, 7]])
    np.testing.assert_array_equal(crop_patch(img, -1, -1, 3, pad="edge")[..., 0], [[0, 0, 1], [0, 0, 1], [6, 6, 7]])
    image, targets = _probe(2)
    s = build_sample(image, 1, 1, Augmentation(), targets)
    assert s["image"].shape == (3, 256, 341) and s["patch"].shape == (3, 150, 150)
    assert (s["patch"][:, :67, :] == 0).all() and (s["patch"][:, :, :67] == 0).all()
    assert (s["patch"][:, 67:, 67:] > 0).all()  # x = 1.5·341/64 = 8: columns [8 − 75, 8 + 75)
    # mask: the patch covers the top-left corner cells only
    rows, cols = np.nonzero(s["coord_mask"][0])
    assert rows.min() == 0 and cols.min() == 0 and rows.max() < 8 and cols.max() < 10


@pytest.mark.parametrize("hw", [(24, 32), (480, 640)])
def test_resize_matches_torch_antialiased_bilinear(hw: tuple[int, int]) -> None:
    img = np.random.default_rng(0).uniform(size=(*hw, 3)).astype(np.float32)
    ref = F.interpolate(torch.from_numpy(img).permute(2, 0, 1)[None], size=(256, 341), mode="bilinear",
                        antialias=True, align_corners=False)[0].permute(1, 2, 0).numpy()
    np.testing.assert_allclose(resize_image(img, 341, 256), ref, atol=1e-4)
