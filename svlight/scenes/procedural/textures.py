"""Tileable surface textures generated in numpy: wood planks, tiles, plaster, fabric, carpet, paintings.

Every generator takes a ``numpy.random.Generator`` and a linear-RGB base colour and returns uint8
sRGB pixels ``[size, size, 3]`` (row 0 = top) whose pattern repeats seamlessly across the image
edges (noise is built from periodic sums of cosines and periodic blurs), so a texture can be tiled
by UVs in metres. The pattern modulates brightness around the base colour; the linear mean of the
result stays close to it (``Texture.linear_mean`` gives the exact figure).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

TEXTURE_SIZE = 128  # px; a tile is a few tens of cm, so 128 px is ~2-4 mm per pixel


def _encode(linear: np.ndarray) -> np.ndarray:
    x = np.clip(linear, 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(srgb * 255.0).astype(np.uint8)


def periodic_noise(rng: np.random.Generator, size: int, octaves: Sequence[int] = (2, 4, 8, 16)) -> np.ndarray:
    """Zero-mean, unit-std periodic value noise [size, size]: random cosines of integer frequencies."""
    y, x = np.meshgrid(np.arange(size) / size, np.arange(size) / size, indexing="ij")
    out = np.zeros((size, size))
    for f in octaves:
        for _ in range(3):
            kx, ky = rng.integers(-f, f + 1, size=2)
            phase = rng.uniform(0.0, 2 * np.pi)
            out += np.cos(2 * np.pi * (kx * x + ky * y) + phase) / f
    return (out - out.mean()) / max(float(out.std()), 1e-9)


def _shade(colour: Sequence[float], factor: np.ndarray) -> np.ndarray:
    return _encode(np.asarray(colour, np.float64)[None, None, :] * factor[:, :, None])


def wood_planks(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE,
                planks: int = 4) -> np.ndarray:
    """Planks along u with grain, per-plank brightness and dark seams (floors, furniture)."""
    y, x = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    row = y * planks // size
    per_plank = rng.uniform(0.8, 1.2, size=planks)[row]
    grain = periodic_noise(rng, size, (1, 2, 4))
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (planks * y / size * 6 + 0.8 * grain))
    fine = periodic_noise(rng, size, (16, 32))
    factor = per_plank * (0.85 + 0.2 * rings + 0.05 * fine)
    seam = (y % (size // planks)) < 1
    offset = rng.integers(0, size, size=planks)[row]  # staggered plank ends
    seam |= ((x + offset) % size) < 1
    return _shade(colour, np.where(seam, 0.45, factor))


def tiles(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE, n: int = 4) -> np.ndarray:
    """Square tiles with light grout lines and slight per-tile variation (kitchen, bath floors)."""
    y, x = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    cell = size // n
    tile = rng.uniform(0.9, 1.1, size=(n, n))[y // cell, x // cell]
    factor = tile * (1.0 + 0.04 * periodic_noise(rng, size, (8, 16)))
    grout = ((x % cell) < 2) | ((y % cell) < 2)
    return _shade(colour, np.where(grout, 1.25, factor))


def plaster(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE) -> np.ndarray:
    """Painted plaster: a soft, low-contrast mottling (walls, ceilings)."""
    factor = 1.0 + 0.05 * periodic_noise(rng, size, (2, 4, 8)) + 0.025 * periodic_noise(rng, size, (32, 64))
    return _shade(colour, factor)


def fabric(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE) -> np.ndarray:
    """Woven fabric: a fine over-under weave with thread noise and sometimes stripes (sofas, beds)."""
    y, x = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    weave = np.where(((x // 2) + (y // 2)) % 2 == 0, 1.06, 0.94)
    factor = weave * (1.0 + 0.06 * periodic_noise(rng, size, (32, 64)))
    if rng.random() < 0.3:
        factor = factor * np.where((y // (size // 8)) % 2 == 0, 1.15, 0.85)
    return _shade(colour, factor)


def carpet(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE) -> np.ndarray:
    """Carpet pile: strong fine noise, a faint large-scale pattern (carpets, rugs)."""
    factor = 1.0 + 0.15 * periodic_noise(rng, size, (32, 64)) + 0.08 * periodic_noise(rng, size, (2, 4))
    if rng.random() < 0.5:  # a patterned rug border
        y, x = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
        edge = np.minimum(np.minimum(x, size - 1 - x), np.minimum(y, size - 1 - y))
        factor = factor * np.where((edge > size // 12) & (edge < size // 7), 0.6, 1.0)
    return _shade(colour, np.maximum(factor, 0.2))


def painting(rng: np.random.Generator, colour: Sequence[float], size: int = TEXTURE_SIZE) -> np.ndarray:
    """An abstract picture: a few soft colour fields (picture frames)."""
    out = np.zeros((size, size, 3))
    weights = np.zeros((size, size))
    for _ in range(4):
        c = np.asarray(colour) * rng.uniform(0.3, 1.6, size=3)
        w = np.exp(2.0 * periodic_noise(rng, size, (1, 2)))
        out += w[:, :, None] * c
        weights += w
    return _encode(out / weights[:, :, None])


GENERATORS: dict[str, Callable[..., np.ndarray]] = {
    "wood_planks": wood_planks,
    "wood_grain": lambda rng, colour, size=TEXTURE_SIZE: wood_planks(rng, colour, size, planks=1),
    "tiles": tiles,
    "plaster": plaster,
    "fabric": fabric,
    "carpet": carpet,
    "painting": painting,
}
