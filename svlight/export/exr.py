"""EXR files through the OpenEXR package: RGB images or Z depth maps, with string attributes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import OpenEXR


def write_exr(path: str | Path, image: np.ndarray, envmap: str | None = None,
              attrs: dict[str, str] | None = None) -> None:
    """Write an RGB image [H, W, 3] as channels R, G, B, or a depth map [H, W] as channel Z.

    float16 stays HALF, anything else is written as FLOAT. ``envmap`` is "cube" or "latlong"
    to set OpenEXR's ``envmap`` header attribute; ``attrs`` are extra string attributes
    (svlight's conventions travel with the file).
    """
    image = np.asarray(image)
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[-1] == 3)):
        raise ValueError(f"{path}: expected an RGB image [H, W, 3] or a depth map [H, W], got {image.shape}")
    if image.dtype != np.float16:
        image = image.astype(np.float32)
    channels: dict[str, Any] = {"RGB" if image.ndim == 3 else "Z": np.ascontiguousarray(image)}
    header: dict[str, Any] = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if envmap is not None:
        header["envmap"] = {"cube": OpenEXR.ENVMAP_CUBE, "latlong": OpenEXR.ENVMAP_LATLONG}[envmap]
    header.update({k: str(v) for k, v in (attrs or {}).items()})
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def read_exr(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(channels, header) of an EXR file: channel name -> array ("RGB" [H, W, 3] when R, G, B are present)."""
    with OpenEXR.File(str(path)) as f:
        return {k: np.array(v.pixels) for k, v in f.channels().items()}, dict(f.header())
