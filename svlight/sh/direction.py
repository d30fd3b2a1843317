"""Dominant light direction from the degree-1 SH coefficients, and angles between directions.

With the Condon–Shortley phase (``svlight.sh.basis``) the degree-1 functions are
``Y_1,−1 = −c·y`` (k = 1), ``Y_10 = c·z`` (k = 2), ``Y_11 = −c·x`` (k = 3), so the
direction of the first moment ∫ L(ω) ω dω is normalize(−c₃, −c₁, c₂). Colour is reduced
to luminance first, with the Rec. 709 weights for three channels (linear RGB), the
channel itself for one channel, and the mean of the channels otherwise.
"""

from __future__ import annotations

import numpy as np

from svlight.sh.layout import coeff_layout

LUMINANCE_WEIGHTS = (0.2126, 0.7152, 0.0722)


def luminance_coeffs(coeffs: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Coefficients reduced to one channel ``[..., K]`` (Rec. 709 luminance for RGB)."""
    batched, layout, _ = coeff_layout(coeffs, channels)
    c = layout.n_channels
    weights = np.asarray(LUMINANCE_WEIGHTS) if c == 3 else np.full(c, 1.0 / c)
    lum = batched.astype(np.float64) @ weights  # [B, K]
    return lum.reshape(layout.lead + lum.shape[1:])


def dominant_direction(coeffs: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Unit direction of the degree-1 lobe: ``[..., 3]`` float64; zeros where that lobe is zero."""
    lum = luminance_coeffs(coeffs, channels)
    if lum.shape[-1] < 4:
        raise ValueError("dominant_direction needs degree-1 coefficients (K >= 4)")
    v = np.stack([-lum[..., 3], -lum[..., 1], lum[..., 2]], axis=-1)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)


def angle_between_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in degrees between direction arrays ``[..., 3]`` (need not be unit); NaN if one is zero."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    dot = np.sum(a * b, axis=-1)
    # atan2 stays accurate near 0° and 180°, where acos of a dot product does not.
    angle = np.degrees(np.arctan2(cross, dot))
    zero = (np.linalg.norm(a, axis=-1) == 0) | (np.linalg.norm(b, axis=-1) == 0)
    return np.where(zero, np.nan, angle)
