"""Per-degree windows that damp SH ringing (Gibbs lobes) before display.

Windows scale band l by w_l, with w_0 = 1 so the mean is kept. ``width`` defaults to
lmax + 1, so every band up to lmax keeps a non-zero weight:

- ``"hanning"``: w_l = (1 + cos(π l / width)) / 2 for l < width, 0 from l = width on;
- ``"lanczos"``: the sigma factors w_l = sinc(l / width) = sin(π l / width) / (π l / width).

These change the function (they blur it); use them for viewing, never on training data.
"""

from __future__ import annotations

import numpy as np

from svlight.sh.basis import degrees
from svlight.sh.layout import coeff_layout, scale_per_coeff

WINDOW_KINDS = ("hanning", "lanczos")


def window_weights(kind: str, lmax: int, width: float | None = None) -> np.ndarray:
    """Weights w_l for degrees 0..lmax: float64 ``[lmax + 1]``."""
    width = float(lmax + 1 if width is None else width)
    if width <= 0:
        raise ValueError(f"window width must be > 0, got {width}")
    l = np.arange(lmax + 1, dtype=np.float64)
    if kind == "hanning":
        return np.where(l < width, 0.5 * (1.0 + np.cos(np.pi * l / width)), 0.0)
    if kind == "lanczos":
        return np.sinc(l / width)
    raise ValueError(f"unknown window {kind!r}; expected one of {WINDOW_KINDS}")


def apply_window(
    coeffs: np.ndarray, kind: str = "hanning", width: float | None = None, channels: bool | None = None
) -> np.ndarray:
    """Coefficients with band l scaled by ``window_weights(kind, lmax, width)[l]``."""
    _, _, lmax = coeff_layout(coeffs, channels)
    return scale_per_coeff(coeffs, window_weights(kind, lmax, width)[degrees(lmax)], channels)
