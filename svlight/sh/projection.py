"""Fitting SH coefficients to cubemaps and latlong maps, and the fit residual (docs/conventions.md).

Coefficients are ``Σ_texels L(ω)·Y_k(ω)·Δω`` with exact per-texel solid angles: a
quadrature of ``∫ L Y_k dω`` on the texel grid, not a least-squares fit. Layouts and the
``channels`` rule are described in ``svlight.sh.layout``. float16/float32 inputs are
fitted in float32 (no float64 copy of the big array), anything else in float64.
"""

from __future__ import annotations

import numpy as np

from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.sh import cube_factors, latlong_factors
from svlight.sh.basis import sh_basis
from svlight.sh.layout import compute_dtype, coeff_layout, cube_layout, latlong_layout

_RESIDUAL_CHUNK_BYTES = 64 << 20  # bounds the temporaries of fit_residual on big batches


def cube_projection_weights(n: int, lmax: int = 5) -> np.ndarray:
    """Dense weights ``Y_k(ω)·Δω`` per texel, float64 ``[6, n, n, K]`` (reference and tests)."""
    return sh_basis(texel_directions(n), lmax) * texel_solid_angles(n)[..., None]


def project_cubemap(cube: np.ndarray, lmax: int = 5, channels: bool | None = None) -> np.ndarray:
    """SH coefficients of cubemaps ``[..., 6, N, N, C]`` → ``[..., K, C]`` (or ``[..., 6, N, N]`` → ``[..., K]``).

    Batches go through a few BLAS matmuls on views of the input (see
    ``svlight.sh.cube_factors``); the per-(N, lmax) factors are built once and cached.
    """
    batched, layout, _ = cube_layout(cube, channels)
    x = np.ascontiguousarray(batched, dtype=compute_dtype(batched.dtype))
    return layout.restore(cube_factors.project_batch(x, lmax))


def project_latlong(img: np.ndarray, lmax: int = 5, channels: bool | None = None) -> np.ndarray:
    """SH coefficients of latlong maps ``[..., H, W, C]`` → ``[..., K, C]`` (or ``[H, W]`` → ``[K]``).

    The map follows ``svlight.geometry.cubemap.latlong_directions`` (Mitsuba's envmap
    parameterisation, +Y up); directions are used as they are, in the probe frame's axes.
    """
    batched, layout = latlong_layout(img, channels)
    x = np.ascontiguousarray(batched, dtype=compute_dtype(batched.dtype))
    return layout.restore(latlong_factors.project_batch(x, lmax))


def fit_residual(cube: np.ndarray, coeffs: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Relative L2 error of an SH fit, one float64 per cubemap: ``[...]``.

    ``sqrt(Σ Δω Σ_c (L − L̂)²) / sqrt(Σ Δω Σ_c L²)``, with L̂ the reconstruction of
    ``coeffs`` at the texel centres, sums over all texels and channels together, and Δω
    the exact texel solid angles (so it approximates the L2 norm on the sphere). A black
    cubemap gives 0 when L̂ is black too and inf otherwise.
    """
    batched, layout, n = cube_layout(cube, channels)
    c_batched, c_layout, _ = coeff_layout(coeffs, layout.channels)
    if c_layout.batch != layout.batch or c_layout.n_channels != layout.n_channels:
        raise ValueError(f"coefficients {np.shape(coeffs)} do not match cubemaps {np.shape(cube)}")
    dtype = compute_dtype(batched.dtype)
    x = np.ascontiguousarray(batched, dtype=dtype)
    c = np.ascontiguousarray(c_batched, dtype=dtype)
    weights = np.repeat(texel_solid_angles(n).reshape(-1), layout.n_channels).astype(dtype)
    err = np.empty(layout.batch)
    ref = np.empty(layout.batch)
    # Chunks of probes bound the reconstruction's memory; smaller chunks measured no faster.
    step = max(1, _RESIDUAL_CHUNK_BYTES // (weights.size * dtype.itemsize))
    for start in range(0, layout.batch, step):
        part = slice(start, start + step)
        recon = cube_factors.synthesize_batch(c[part], n)
        err[part] = _weighted_sq_norm(np.subtract(x[part], recon, out=recon), weights)
        ref[part] = _weighted_sq_norm(x[part], weights, scratch=recon)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(ref > 0, np.sqrt(err / ref), np.where(err > 0, np.inf, 0.0))
    return rel.reshape(layout.lead)


def _weighted_sq_norm(x: np.ndarray, weights: np.ndarray, scratch: np.ndarray | None = None) -> np.ndarray:
    # Σ_texels Δω Σ_c x² per cubemap as one BLAS matrix-vector product; the terms are all
    # positive, so float32 accumulation keeps ~1e-6 relative accuracy. x is squared in
    # place unless a scratch array of its shape is given.
    sq = np.square(x, out=x if scratch is None else scratch)
    return sq.reshape(len(x), -1) @ weights
