"""Lighting at one pixel of one photograph, with a picture: the image (point marked) beside a relit sphere.

Inputs. EXR/HDR images are linear: they go through the training pipeline without its random draws
(exposure 1, camera response x^(1/γ) with γ = 2.1, the middle of the training range), so the
predicted SH are in the image's own radiance units. PNG/JPG images are already LDR and are fed as
they are. Any resolution: the image is resized to 341×256 and (u, v) (pixels from the top-left of
the given image) are scaled with it.

The PNG shows the network's LDR view of the image with the point marked, and a diffuse sphere
(albedo 0.8, seen as the camera sees the probe) relit by the predicted SH through the same camera
response.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from svlight.train.augment import NEUTRAL_GAMMA, Augmentation, camera_response
from svlight.train.image_io import read_image
from svlight.train.inference import load_model, predict_batches
from svlight.train.batches import collate
from svlight.train.loop import resolve_device
from svlight.train.samples import build_sample

SPHERE_PIXELS = 128


def predict_light(model: torch.nn.Module, image: np.ndarray, u: int, v: int, is_hdr: bool = True,
                  device: torch.device | str = "cpu") -> np.ndarray:
    """Light SH ``[36, 3]`` predicted at pixel (u, v) of a loaded ``[H, W, 3]`` image."""
    sample = build_sample(image, int(u), int(v), Augmentation(), None, ldr_input=not is_hdr)
    return predict_batches(model, [collate([sample])], device)["light_sh"][0]


def render_prediction_png(image: np.ndarray, is_hdr: bool, u: int, v: int, light_sh: np.ndarray,
                          out_png: str | Path) -> None:
    """Write the two-panel picture: the marked image and the relit sphere."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from svlight.sh.relight import relight_sh, sphere_normals, to_image

    shown = camera_response(image, NEUTRAL_GAMMA) if is_hdr else np.clip(image, 0, 1)
    nmap = sphere_normals(SPHERE_PIXELS)
    sphere = to_image(camera_response(relight_sh(light_sh, nmap.visible), NEUTRAL_GAMMA), nmap)
    h, w = image.shape[:2]
    fig, (ax_img, ax_sph) = plt.subplots(1, 2, figsize=(8.0, 3.6), gridspec_kw={"width_ratios": [w / h, 1.0]})
    ax_img.imshow(shown)
    ax_img.scatter([u], [v], s=120, facecolors="none", edgecolors="red", linewidths=2)
    ax_img.scatter([u], [v], s=30, marker="+", c="red")
    ax_img.set_title(f"input, probe at ({u}, {v})")
    ax_sph.imshow(np.clip(sphere, 0, 1))
    ax_sph.set_title("diffuse sphere, predicted SH")
    for ax in (ax_img, ax_sph):
        ax.set_axis_off()
    fig.tight_layout()
    Path(out_png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=100, bbox_inches="tight")
    plt.close(fig)


def predict(checkpoint: str, image_path: str, u: int, v: int, out_png: str, device: str = "auto") -> np.ndarray:
    """Predict the light SH ``[36, 3]`` at pixel (u, v) of ``image_path``; write ``out_png``."""
    dev = resolve_device(device)
    image, is_hdr = read_image(image_path)
    h, w = image.shape[:2]
    if not (0 <= u < w and 0 <= v < h):
        raise ValueError(f"pixel ({u}, {v}) is outside the {w}×{h} image {image_path}")
    model = load_model(checkpoint, dev)
    light_sh = predict_light(model, image, u, v, is_hdr, dev)
    render_prediction_png(image, is_hdr, u, v, light_sh, out_png)
    return light_sh
