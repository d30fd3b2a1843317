"""LDR previews and exposure statistics: simple exposure + gamma, no Reinhard (paper §3.1)."""

from __future__ import annotations

import numpy as np

REC709_LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
MIDDLE_GREY = 0.18


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Linear Rec.709 luminance of ``[..., 3]``."""
    return np.asarray(rgb, np.float64) @ REC709_LUMINANCE


def median_exposure(rgb: np.ndarray, target: float = MIDDLE_GREY) -> float:
    """Exposure that maps the median luminance to ``target`` (1 for an all-black image)."""
    med = float(np.median(luminance(rgb)))
    return target / med if med > 0.0 else 1.0


def tonemap(rgb: np.ndarray, exposure: float = 1.0, gamma: float = 2.2) -> np.ndarray:
    """``uint8`` image of ``clip((exposure * rgb) ** (1 / gamma), 0, 1)``."""
    x = np.clip(np.asarray(rgb, np.float64) * exposure, 0.0, 1.0) ** (1.0 / gamma)
    return np.round(x * 255.0).astype(np.uint8)


def exposure_stats(rgb: np.ndarray, gamma: float = 2.2) -> dict[str, float]:
    """How well exposed a linear HDR image is at exposure 1 with a plain gamma curve."""
    lum = luminance(rgb)
    return {
        "median_luminance": float(np.median(lum)),
        "mean_luminance": float(lum.mean()),
        "p99_luminance": float(np.percentile(lum, 99)),
        "clipped_fraction": float(np.mean(np.max(np.asarray(rgb), axis=-1) >= 1.0)),
        "black_fraction": float(np.mean(lum < (0.5 / 255.0) ** gamma)),  # rounds to 8-bit code 0 after gamma
        "median_gamma": float(np.clip(np.median(lum), 0.0, 1.0) ** (1.0 / gamma)),
    }
