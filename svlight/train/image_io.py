"""Reading photographs for training, inference and evaluation: EXR/HDR (linear) or PNG/JPG (LDR)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

HDR_SUFFIXES = (".exr", ".hdr")
LDR_SUFFIXES = (".png", ".jpg", ".jpeg")
IMAGE_SUFFIXES = HDR_SUFFIXES + LDR_SUFFIXES


def _to_rgb(a: np.ndarray) -> np.ndarray:
    if a.ndim == 2:
        a = a[..., None]
    if a.shape[-1] == 1:
        a = np.repeat(a, 3, axis=-1)
    return np.ascontiguousarray(a[..., :3], dtype=np.float32)  # drop alpha


def read_image(path: str | Path) -> tuple[np.ndarray, bool]:
    """``(rgb [H, W, 3] float32, is_hdr)``: linear radiance for EXR/HDR, [0, 1] display values for PNG/JPG."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in HDR_SUFFIXES:
        import mitsuba as mi  # lazy: only HDR files need it; Bitmap works without a variant

        return _to_rgb(np.array(mi.Bitmap(str(path)))), True
    if suffix in LDR_SUFFIXES:
        import matplotlib.image as mpimg

        a = mpimg.imread(str(path))
        if a.dtype == np.uint8:
            a = a.astype(np.float32) / 255.0
        return _to_rgb(a), False
    raise ValueError(f"{path}: unsupported image type (use one of {', '.join(IMAGE_SUFFIXES)})")


def write_exr(path: str | Path, rgb: np.ndarray) -> None:
    """Write a float image as an EXR file (used for cubemap/latlong probes and test folders)."""
    import mitsuba as mi

    mi.Bitmap(np.ascontiguousarray(rgb, dtype=np.float32)).write(str(path))


def list_images(folder: str | Path) -> list[Path]:
    """Every readable image under ``folder`` (recursively), sorted for a stable order."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: not a folder of images")
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
