"""Galleries of rejected items and G-buffer sheets: pictures, shares and the PNGs they make."""

from __future__ import annotations

import matplotlib.image
import numpy as np

from svlight.dataset.targets import patch_targets
from svlight.report.galleries import MISS_COLOUR, GalleryItem, ViewHits, gallery_sheet, probe_picture, view_picture
from svlight.report.gbuffers import gbuffer_sheet, normal_rgb, probe_targets


def test_view_shares_and_picture() -> None:
    index = np.array([[0, 0, 1, -1], [0, 2, 1, -1]])
    hits = ViewHits(index, np.ones(index.shape))
    assert hits.hit_fraction == 6 / 8 and hits.max_surface_fraction == 3 / 8
    pic = view_picture(hits)
    assert pic.shape == (2, 4, 3)
    np.testing.assert_allclose(pic[0, 3], MISS_COLOUR)
    assert np.allclose(pic[0, 0], pic[1, 0]) and not np.allclose(pic[0, 0], pic[0, 2])  # one colour per shape
    dim = view_picture(ViewHits(index, np.zeros(index.shape)))
    np.testing.assert_allclose(dim[0, 0], 0.3 * pic[0, 0])  # grazing rays are darker


def test_probe_picture_keeps_a_dark_probe_dark() -> None:
    bright = probe_picture(np.full((6, 4, 4, 3), 0.5, np.float32), exposure=1.0)
    dark = probe_picture(np.full((6, 4, 4, 3), 0.001, np.float32), exposure=1.0)
    assert bright.shape == dark.shape == (12, 16, 3)
    face = (slice(4, 8), slice(4, 8))  # -Z, the view face, in the cross
    assert dark[face].max() < 0.1 < bright[face].min()
    assert (bright[0:4, 0:4] == 1.0).all()  # empty cross cells are white


def test_gallery_sheet_writes_a_png(tmp_path) -> None:
    reason = "one surface fills 90% of the view (> 70%)"
    items = [GalleryItem(f"v{i}", reason, np.random.default_rng(i).random((12, 16, 3))) for i in range(5)]
    out = gallery_sheet(items, str(tmp_path / "g.png"), "rejected views", total=9)
    img = matplotlib.image.imread(out)
    assert img.shape[1] > img.shape[0] and img[..., :3].std() > 0.05
    assert matplotlib.image.imread(gallery_sheet([], str(tmp_path / "e.png"), "none")).ndim == 3


def test_normals_and_targets(tmp_path) -> None:
    n = np.zeros((2, 2, 3), np.float32)
    n[0, 0] = (0, 0, 1)
    n[0, 1] = (-1, 0, 0)
    c = normal_rgb(n)
    np.testing.assert_allclose(c[0, 0], (0.5, 0.5, 1.0))
    np.testing.assert_allclose(c[0, 1], (0.0, 0.5, 0.5))
    np.testing.assert_allclose(c[1, 1], 0.0)  # no hit: black
    rng = np.random.default_rng(0)
    rgb, albedo = rng.random((24, 32, 3)).astype(np.float32), rng.random((24, 32, 3)).astype(np.float32) + 0.1
    [t] = probe_targets(rgb, albedo, [("p", 1, 20, 6)])
    alb, sh = patch_targets(rgb, albedo, 20, 6)
    np.testing.assert_array_equal(t.albedo, alb)
    np.testing.assert_array_equal(t.shading, sh)
    depth = rng.random((24, 32)).astype(np.float32) * 3
    depth[:4] = 0  # no hit
    out = gbuffer_sheet("img", rgb, albedo, normal_rgb(n).repeat(12, 0).repeat(16, 1) * 2 - 1, depth, [t],
                        str(tmp_path / "gb.png"))
    assert matplotlib.image.imread(out)[..., :3].std() > 0.05
