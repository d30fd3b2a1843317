"""Training-time augmentation of Garon et al. 2019 (§4.3): horizontal flip, exposure, camera response.

Images are linear HDR in the store; the LDR the network sees is made here, in this order:

1. horizontal flip (probability 1/2): the image's columns reversed, the probe pixel u -> W−1−u
   and every SH target mirrored (x -> −x in the probe frame, ``svlight.sh.transforms.mirror_x``),
   the 7×7 albedo/shading targets' columns reversed;
2. exposure f ~ U[0.16, 3]: image, light SH and shading (all linear radiance) scaled by f; depth
   SH and albedo do not depend on exposure;
3. camera response x^(1/γ), γ ~ U[1.8, 2.4], on the image clipped to [0, 1].

All draws come from a ``numpy.random.Generator`` passed in, so a seeded generator gives the same
augmentation in any process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.sh.transforms import mirror_x

EXPOSURE_RANGE = (0.16, 3.0)
GAMMA_RANGE = (1.8, 2.4)
# Inference has no random draw: exposure 1 (the data's own units) and the middle of the γ range.
NEUTRAL_GAMMA = 0.5 * (GAMMA_RANGE[0] + GAMMA_RANGE[1])


@dataclass(frozen=True)
class Augmentation:
    """One draw of the three augmentations."""

    flip: bool = False
    exposure: float = 1.0
    gamma: float = NEUTRAL_GAMMA


def draw_augmentation(
    rng: np.random.Generator,
    exposure_range: tuple[float, float] = EXPOSURE_RANGE,
    gamma_range: tuple[float, float] = GAMMA_RANGE,
    hflip: bool = True,
) -> Augmentation:
    """Flip with probability 1/2 (when ``hflip``), f ~ U[exposure_range], γ ~ U[gamma_range]."""
    # Always draw all three so the generator advances the same way whatever ``hflip`` is.
    flip = bool(rng.random() < 0.5)
    exposure = float(rng.uniform(*exposure_range))
    gamma = float(rng.uniform(*gamma_range))
    return Augmentation(flip=flip and hflip, exposure=exposure, gamma=gamma)


def flip_image(image: np.ndarray) -> np.ndarray:
    """Reverse the columns of an ``[H, W, ...]`` image."""
    return np.ascontiguousarray(image[:, ::-1])


def flip_u(u: int, width: int) -> int:
    """Pixel column of ``u`` in the flipped image."""
    return width - 1 - int(u)


def flip_sh(coeffs: np.ndarray) -> np.ndarray:
    """SH of the mirrored function (x -> −x in the probe frame); ``[36]`` or ``[36, C]``."""
    return np.asarray(mirror_x(np.asarray(coeffs)), dtype=np.asarray(coeffs).dtype)


def flip_targets(targets: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Flip a probe's targets: SH mirrored, 7×7 maps (``[7, 7, ...]``) column-reversed."""
    out = dict(targets)
    for name in ("light_sh", "depth_sh"):
        if name in out:
            out[name] = flip_sh(out[name])
    for name in ("albedo", "shading"):
        if name in out:
            out[name] = flip_image(out[name])
    return out


def expose(image: np.ndarray, targets: dict[str, np.ndarray] | None, f: float):
    """Scale the linear image and the radiance-like targets (light SH, shading) by ``f``."""
    image = image * np.float32(f)
    if targets is None:
        return image, None
    out = dict(targets)
    for name in ("light_sh", "shading"):
        if name in out:
            out[name] = out[name] * np.float32(f)
    return image, out


def camera_response(image: np.ndarray, gamma: float) -> np.ndarray:
    """LDR image ``clip(x, 0, 1) ** (1/γ)``, float32."""
    return np.power(np.clip(np.asarray(image, np.float32), 0.0, 1.0), np.float32(1.0 / gamma))
