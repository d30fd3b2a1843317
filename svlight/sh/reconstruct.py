"""Evaluating SH coefficients at directions, on cubemaps and on latlong maps.

Layouts and the ``channels`` rule are described in ``svlight.sh.layout``.
"""

from __future__ import annotations

import numpy as np

from svlight.sh import cube_factors, latlong_factors
from svlight.sh.basis import sh_basis
from svlight.sh.layout import coeff_layout, compute_dtype


def evaluate(coeffs: np.ndarray, dirs: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Σ_k c_k Y_k(ω) for coefficients ``[..., K, C]`` at directions ``[*D, 3]`` → ``[..., *D, C]``.

    Without a channel axis, ``[..., K]`` gives ``[..., *D]``. Directions are normalised.
    """
    batched, layout, lmax = coeff_layout(coeffs, channels)
    d = np.asarray(dirs)
    basis = sh_basis(d.reshape(-1, 3), lmax)  # [D, K]
    out = np.einsum("dk,bkc->bdc", basis, batched)
    out = out.astype(compute_dtype(batched.dtype), copy=False)
    return layout.restore(out.reshape((layout.batch,) + d.shape[:-1] + (layout.n_channels,)))


def reconstruct_cubemap(coeffs: np.ndarray, n: int, channels: bool | None = None) -> np.ndarray:
    """Cubemaps ``[..., 6, n, n, C]`` of coefficients ``[..., K, C]`` (``[..., K]`` → ``[..., 6, n, n]``)."""
    batched, layout, _ = coeff_layout(coeffs, channels)
    c = np.ascontiguousarray(batched, dtype=compute_dtype(batched.dtype))
    return layout.restore(cube_factors.synthesize_batch(c, n))


def reconstruct_latlong(coeffs: np.ndarray, height: int, width: int, channels: bool | None = None) -> np.ndarray:
    """Latlong maps ``[..., H, W, C]`` (``svlight.geometry.cubemap.latlong_directions`` grid) of coefficients."""
    batched, layout, _ = coeff_layout(coeffs, channels)
    c = np.ascontiguousarray(batched, dtype=compute_dtype(batched.dtype))
    return layout.restore(latlong_factors.synthesize_batch(c, height, width))
