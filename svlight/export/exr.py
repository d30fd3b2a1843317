"""EXR files through the OpenEXR package: RGB (+ Z depth) images with string attributes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import OpenEXR


def write_exr(path: str | Path, rgb: np.ndarray, depth: np.ndarray | None = None, envmap: str | None = None,
              attrs: dict[str, str] | None = None) -> None:
    """Write ``rgb`` [H, W, 3] (float16 stays HALF, else FLOAT) and an optional ``depth`` [H, W] as channel Z.

    ``envmap`` is "cube" or "latlong" to set OpenEXR's ``envmap`` header attribute; ``attrs``
    are extra string attributes (svlight's conventions travel with the file).
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[-1] != 3:
        raise ValueError(f"{path}: expected an RGB image [H, W, 3], got {rgb.shape}")
    if rgb.dtype != np.float16:
        rgb = rgb.astype(np.float32)
    channels: dict[str, Any] = {"RGB": np.ascontiguousarray(rgb)}
    if depth is not None:
        depth = np.asarray(depth, dtype=np.float32)
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"{path}: depth {depth.shape} does not match the image {rgb.shape[:2]}")
        channels["Z"] = np.ascontiguousarray(depth)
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
