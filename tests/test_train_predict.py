"""predict(): SH at a pixel of an EXR or PNG photograph, and the picture it writes."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
import torch

from svlight.train.augment import Augmentation
from svlight.train.checkpoint import last_checkpoint
from svlight.train.image_io import write_exr
from svlight.train.inference import load_model
from svlight.train.batches import collate
from svlight.train.predict import predict
from svlight.train.samples import build_sample

from train_fixtures import torch_one_thread, write_untrained_run  # noqa: F401  (autouse fixture)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    return write_untrained_run(tmp_path_factory.mktemp("run"))


def _photo(seed: int = 0) -> np.ndarray:
    """A smooth 80×60 colour image."""
    yy, xx = np.mgrid[0:60, 0:80] / 60.0
    phases = np.random.default_rng(seed).uniform(0, 6, 3)
    return np.stack([0.3 + 0.2 * np.sin(6 * xx + p) * np.cos(4 * yy) for p in phases], -1).astype(np.float32)


def test_predict_on_exr_matches_the_network_on_the_sample(run_dir: Path, tmp_path: Path) -> None:
    img = _photo()
    write_exr(tmp_path / "photo.exr", img)
    sh = predict(str(last_checkpoint(run_dir)), str(tmp_path / "photo.exr"), 50, 12, str(tmp_path / "out.png"),
                 device="cpu")
    assert sh.shape == (36, 3) and np.isfinite(sh).all()
    model = load_model(run_dir)
    batch = collate([build_sample(img, 50, 12, Augmentation(), None)])
    with torch.inference_mode():
        ref = model(batch["image"], batch["patch"], batch["coord_mask"])["light_sh"][0].numpy()
    np.testing.assert_allclose(sh, ref, rtol=1e-5, atol=1e-6)
    png = mpimg.imread(tmp_path / "out.png")
    assert png.shape[1] > png.shape[0] > 100  # two panels side by side
    # a different pixel gives a different estimate (the mask and the patch move)
    other = predict(str(run_dir), str(tmp_path / "photo.exr"), 5, 55, str(tmp_path / "out2.png"), device="cpu")
    assert not np.allclose(other, sh)


def test_predict_on_png_and_bad_pixel(run_dir: Path, tmp_path: Path) -> None:
    mpimg.imsave(tmp_path / "photo.png", np.clip(_photo(1), 0, 1))
    sh = predict(str(run_dir), str(tmp_path / "photo.png"), 10, 10, str(tmp_path / "png_out.png"), device="cpu")
    assert sh.shape == (36, 3) and np.isfinite(sh).all()
    assert (tmp_path / "png_out.png").stat().st_size > 0
    with pytest.raises(ValueError, match="outside"):
        predict(str(run_dir), str(tmp_path / "photo.png"), 80, 10, str(tmp_path / "bad.png"), device="cpu")
    with pytest.raises(FileNotFoundError):
        predict(str(tmp_path / "nowhere"), str(tmp_path / "photo.png"), 1, 1, str(tmp_path / "bad.png"))
