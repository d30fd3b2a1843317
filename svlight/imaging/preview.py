"""PNG bytes of HDR images for previews (simple exposure + gamma, as the paper: no Reinhard)."""

from __future__ import annotations

import io

import numpy as np

from svlight.imaging.tonemap import median_exposure, tonemap


def png_bytes(rgb: np.ndarray, exposure: float | None = None, gamma: float = 2.2) -> bytes:
    """Encode an HDR ``[H, W, 3]`` image; the exposure defaults to median luminance → 0.18."""
    import matplotlib.image  # only previews need it

    rgb = np.asarray(rgb, np.float32)
    ldr = tonemap(rgb, median_exposure(rgb) if exposure is None else exposure, gamma)
    buf = io.BytesIO()
    matplotlib.image.imsave(buf, ldr, format="png")  # tonemap gives uint8
    return buf.getvalue()
