"""Galleries of what a build rejected, each picture captioned with its recorded reason.

- Rejected camera views have no render: each is shown as an exact ray cast of its candidate pose
  (one colour per shape, shaded by the angle to the ray; windows/sky in light blue), the picture
  the cameras stage judged (one surface filling the view, too few hits, a wall too close).
- Rejected probes (dark / behind a surface) are shown by their rendered light cubemap.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from svlight.imaging.tonemap import tonemap

DPI = 80
COLUMNS = 4
MISS_COLOUR = (0.62, 0.78, 0.95)  # rays that leave the house (windows, doors)


@dataclass(frozen=True)
class GalleryItem:
    title: str  # the view or probe id
    reason: str
    picture: np.ndarray  # [H, W, 3] floats in [0, 1] (display-ready)


@dataclass(frozen=True)
class ViewHits:
    """What a camera pose sees, per pixel ``[height, width]``: the shape hit (-1: none) and |cos| to the ray."""

    shape_index: np.ndarray
    cosine: np.ndarray

    @property
    def hit_fraction(self) -> float:
        return float(np.mean(self.shape_index >= 0))

    @property
    def max_surface_fraction(self) -> float:
        """The share of the view filled by the single most frequent shape (the cameras stage's figure)."""
        hit = self.shape_index[self.shape_index >= 0]
        return float(np.bincount(hit).max() / self.shape_index.size) if hit.size else 0.0


def view_hits(scene: Any, pose: dict[str, Any], width: int, height: int) -> ViewHits:
    """Cast one exact ray through every pixel centre of a ``width`` x ``height`` view of ``pose``."""
    from svlight.mitsuba.raycast import cast_rays
    from svlight.mitsuba.sensors import pixel_directions, pose_frame

    v, u = np.meshgrid(np.arange(height) + 0.5, np.arange(width) + 0.5, indexing="ij")
    dirs = pixel_directions(pose_frame(pose), float(pose["fov_deg"]), width, height, u.ravel(), v.ravel())
    d = dirs.reshape(-1, 3) / np.linalg.norm(dirs.reshape(-1, 3), axis=1, keepdims=True)
    hits = cast_rays(scene, np.asarray(pose["origin"], np.float64)[None], d)
    cos = np.abs(np.sum(hits.normal * d, axis=1))
    return ViewHits(hits.shape_index.reshape(height, width), cos.reshape(height, width))


def view_picture(hits: ViewHits) -> np.ndarray:
    """``[H, W, 3]`` in [0, 1]: one colour per shape, shaded by 0.3 + 0.7 |cos|; misses light blue."""
    palette = np.asarray(colormaps["tab20"].colors, np.float64)
    colour = palette[np.maximum(hits.shape_index, 0) % len(palette)] * (0.3 + 0.7 * hits.cosine)[..., None]
    return np.where((hits.shape_index >= 0)[..., None], colour, np.asarray(MISS_COLOUR))


def probe_picture(light: np.ndarray, exposure: float) -> np.ndarray:
    """A light cubemap ``[6, n, n, 3]`` as a display-ready horizontal cross (empty cells white)."""
    from svlight.report.cubemap_layout import cubemap_to_cross

    cross = cubemap_to_cross(tonemap(light, exposure).astype(np.float64) / 255.0, fill=np.nan)
    return np.where(np.isnan(cross), 1.0, cross)


def gallery_sheet(items: list[GalleryItem], out_png: str, title: str, total: int | None = None) -> str:
    """Pictures in a grid of ``COLUMNS``, each titled with its id and its reason (wrapped)."""
    n = max(len(items), 1)
    cols = min(COLUMNS, n)
    rows = -(-n // cols)
    fig = Figure(figsize=(3.8 * cols, 3.5 * rows + 0.6), dpi=DPI, layout="constrained")
    shown = f" ({len(items)} of {total})" if total is not None and total > len(items) else ""
    fig.suptitle(title + shown, fontsize=12)
    for i, item in enumerate(items):
        ax = fig.add_subplot(rows, cols, i + 1)
        ax.imshow(np.clip(item.picture, 0, 1), interpolation="nearest")
        ax.set_title(item.title + "\n" + "\n".join(textwrap.wrap(item.reason, 42)[:3]), fontsize=8)
        ax.set_axis_off()
    if not items:
        ax = fig.add_subplot(1, 1, 1)
        ax.set_axis_off()
        ax.text(0.5, 0.5, "nothing was rejected", ha="center", va="center", transform=ax.transAxes)
    fig.savefig(out_png)
    return out_png
