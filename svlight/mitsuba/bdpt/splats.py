"""Accumulators for the light-tracing (t = 1) splats of BDPT.

Splats land on random pixels from many threads at once, so float32 atomics make the sum
depend on thread timing. With a box filter (what probes use) splats go to a float64
buffer instead: its order-dependent rounding (~1e-16 relative) is far below float32
resolution, so the image is bit-identical for a fixed seed in all but ~1e-9 of its
values. Other filters fall back to an ``ImageBlock`` (filtered, not bit-reproducible).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi


class BoxSplats:
    """Float64 RGB per pixel of the crop window (JIT variants, box filter)."""

    def __init__(self, film: mi.Film) -> None:
        size = film.crop_size()
        self.width, self.height = int(size[0]), int(size[1])
        self._rgb = dr.zeros(mi.Float64, self.width * self.height * 3)

    def put(self, uv: Any, wavelengths: Any, value: Any, active: Any) -> None:
        """Add ``value`` at sensor position ``uv`` (pixels, relative to the crop window)."""
        x = dr.clip(mi.Int32(dr.floor(uv.x)), 0, self.width - 1)
        y = dr.clip(mi.Int32(dr.floor(uv.y)), 0, self.height - 1)
        inside = active & (uv.x >= 0) & (uv.y >= 0) & (uv.x <= self.width) & (uv.y <= self.height)
        base = mi.UInt32(y * self.width + x) * 3
        for c in range(3):
            dr.scatter_add(self._rgb, mi.Float64(value[c]), base + c, inside)

    def arrays(self) -> list[Any]:
        return [self._rgb]

    def as_block_layout(self, channels: int) -> Any:
        """Float32 data shaped like an image block's flat tensor (RGB, zeros elsewhere)."""
        n = self.width * self.height * channels
        idx = dr.arange(mi.UInt32, n)
        pixel, ch = idx // channels, idx % channels
        rgb = dr.gather(mi.Float64, self._rgb, pixel * 3 + dr.minimum(ch, 2), ch < 3)
        return mi.Float(rgb)


class BlockSplats:
    """Splats through an ``ImageBlock`` with the film's filter and weight 0 (as ``ptracer``)."""

    def __init__(self, film: mi.Film) -> None:
        self.block = film.create_block(normalize=True)
        self.block.set_offset(film.crop_offset())
        self.block.set_coalesce(False)  # splats land anywhere

    def put(self, uv: Any, wavelengths: Any, value: Any, active: Any) -> None:
        pos = uv + mi.Vector2f(self.block.offset())
        self.block.put(pos, wavelengths, value, 0.0, 0.0, active)

    def arrays(self) -> list[Any]:
        return [self.block.tensor()]

    def as_block_layout(self, channels: int) -> Any:
        return self.block.tensor().array


def make_splats(film: mi.Film) -> BoxSplats | BlockSplats:
    if dr.is_jit_v(mi.Float) and film.rfilter().is_box_filter():
        return BoxSplats(film)
    return BlockSplats(film)
