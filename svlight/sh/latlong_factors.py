"""Exact separable form of the SH basis on a latlong grid (fast latlong fit and synthesis).

On a latlong row (fixed θ) every basis function of degree <= lmax is a trigonometric
polynomial of degree <= lmax in the column angle φ, whatever the axis convention of the
map. So ``Y_k(row, φ) = Σ_t R[row, t, k]·T_t(φ)`` with T = (1, cos φ, sin φ, …, cos lmax·φ,
sin lmax·φ), and a fit is one contraction over columns with T followed by one over
(row, t) with R weighted by the row's solid angle. R is fitted per row from 2·lmax + 1
columns; the grid follows ``svlight.geometry.cubemap.latlong_directions``
(φ = 2π (u + 0.5) / W).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from svlight.geometry.cubemap import latlong_directions, latlong_solid_angles
from svlight.sh.basis import lmax_of, sh_basis


@dataclass(frozen=True)
class LatlongFactors:
    """Float64 factors: T_t at column centres, per-row trig coefficients and row solid angles."""

    col_trig: np.ndarray  # [W, 2·lmax + 1]
    row_map: np.ndarray  # [H, 2·lmax + 1, K]
    row_solid_angle: np.ndarray  # [H]


def trig_basis(phi: np.ndarray, lmax: int) -> np.ndarray:
    """(1, cos φ, sin φ, …, cos lmax·φ, sin lmax·φ) at ``phi`` ``[W]``: ``[W, 2·lmax + 1]``."""
    cols = [np.ones_like(phi)]
    for m in range(1, lmax + 1):
        cols += [np.cos(m * phi), np.sin(m * phi)]
    return np.stack(cols, axis=-1)


def _column_angles(width: int) -> np.ndarray:
    return 2.0 * np.pi * (np.arange(width) + 0.5) / width


@lru_cache(maxsize=16)
def latlong_factors(height: int, width: int, lmax: int) -> LatlongFactors:
    """Build (once per size and lmax) the separable factors of the basis on a latlong grid."""
    n_t = 2 * lmax + 1
    samples = sh_basis(latlong_directions(height, n_t), lmax)  # [H, n_t, K]
    trig_samples = trig_basis(_column_angles(n_t), lmax)  # [n_t, n_t], invertible
    row_map = np.linalg.solve(trig_samples, samples)  # solve per row: [H, n_t, K]
    col_trig = trig_basis(_column_angles(width), lmax)
    for a in (col_trig, row_map):
        a.setflags(write=False)
    solid = np.ascontiguousarray(latlong_solid_angles(height, width)[:, 0])
    solid.setflags(write=False)
    return LatlongFactors(col_trig=col_trig, row_map=row_map, row_solid_angle=solid)


def project_batch(imgs: np.ndarray, lmax: int) -> np.ndarray:
    """SH coefficients ``[B, K, C]`` of latlong maps ``[B, H, W, C]`` (float32 or float64)."""
    _, h, w, _ = imgs.shape
    f = latlong_factors(h, w, lmax)
    dtype = imgs.dtype
    per_row = np.matmul(f.col_trig.T.astype(dtype), imgs)  # [B, H, t, C]
    weights = (f.row_map * f.row_solid_angle[:, None, None]).astype(dtype)  # [H, t, K]
    return np.einsum("bhtc,htk->bkc", per_row, weights, optimize=True)


def synthesize_batch(coeffs: np.ndarray, height: int, width: int) -> np.ndarray:
    """Latlong maps ``[B, H, W, C]`` of coefficients ``[B, K, C]`` (float32 or float64)."""
    lmax = lmax_of(coeffs.shape[1])
    f = latlong_factors(height, width, lmax)
    dtype = coeffs.dtype
    per_row = np.einsum("htk,bkc->bhtc", f.row_map.astype(dtype), coeffs, optimize=True)
    return np.matmul(f.col_trig.astype(dtype), per_row)
