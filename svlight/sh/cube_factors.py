"""Exact separable factorisation of the SH basis on cubemap texels (fast fit and synthesis).

On a face, the texel centre (a, b) ∈ (−1, 1)² (a along the face's image right, b along its
image down) looks along v/ρ with v = forward + a·right + b·down and ρ = √(1 + a² + b²).
``Y_k(v/ρ)·ρ^l`` is a solid harmonic, a polynomial of degree l in (a, b). With L the
largest degree <= lmax of the same parity as l, ``F_k = Y_k·ρ^L`` is that polynomial times
``(1 + a² + b²)^((L−l)/2)``, again a polynomial, of degree <= L. Hence, exactly,

    Σ_texels X·Δω·Y_k = Σ_face Σ_{i,j} p[k,face,i,j] · Σ_row P_j(b) · Σ_col Δω·ρ^−L·P_i(a)·X

with Legendre polynomials P_i. Per texel row only lmax + 2 weight functions (i <= L for
the two parities L) are needed instead of K = (lmax+1)². Channels are interleaved with
columns in memory, so the row step multiplies (column, channel) pairs by a Kronecker
product with the identity: for RGB that costs about the FLOPs of the dense [6N², K]
matmul (3× fewer for one channel), but as one well-shaped matmul per texel row over the
whole batch, on a view of the ``[B, 6, N, N, C]`` array (no transposed copy of it),
instead of B skinny per-probe products, which BLAS runs ~10× slower. The polynomial
coefficients p are fitted by least squares on the texel grid itself, so the factorisation
reproduces the dense basis on the grid to round-off for any N (checked when built).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre

from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.sh.basis import degrees, lmax_of, n_coeffs, sh_basis


@dataclass(frozen=True)
class CubeFactors:
    """Float64 factors of the cubemap SH basis; Q = weight functions per row, J = lmax + 1."""

    n: int
    lmax: int
    col_analysis: np.ndarray  # [N rows, N cols, Q]: Δω ρ^−L P_i(a)
    col_synthesis: np.ndarray  # [N rows, N cols, Q]: ρ^−L P_i(a)
    row_poly: np.ndarray  # [N rows, J]: P_j(b)
    moment_map: np.ndarray  # [J, 6, Q, K]: p[k, face, i, j] for the q = (L, i) of k's parity

    @property
    def n_row_functions(self) -> int:
        return self.col_analysis.shape[-1]


@dataclass(frozen=True)
class CubeKernels:
    """The factors arranged for batched matmuls on interleaved channels, in one dtype."""

    analysis: np.ndarray  # [N, N·C, Q·C]
    synthesis: np.ndarray  # [N, Q·C, N·C]
    row_poly: np.ndarray  # [N, J]
    row_poly_t: np.ndarray  # [J, N]
    moment_map: np.ndarray  # [J·6·Q, K]
    moment_map_t: np.ndarray  # [K, J·6·Q]


def _parities(lmax: int) -> list[int]:
    # Highest even and highest odd degree <= lmax.
    return sorted({lmax - (lmax % 2), lmax - 1 + (lmax % 2)} - {-1})


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@lru_cache(maxsize=16)
def cube_factors(n: int, lmax: int) -> CubeFactors:
    """Build (once per (n, lmax)) the exact separable factors of the basis on an n-cubemap."""
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0  # texel centres, as in texel_directions
    rho = np.sqrt(1.0 + c[:, None] ** 2 + c[None, :] ** 2)  # [row, col]
    d_omega = texel_solid_angles(n)[0]  # identical on every face
    basis = sh_basis(texel_directions(n), lmax)  # [6, N, N, K]
    deg = degrees(lmax)
    leg = legendre.legvander(c, lmax)  # [texel index, degree]: rows and columns share centres

    parities = _parities(lmax)
    pairs = [(big_l, i) for big_l in parities for i in range(big_l + 1)]
    q_of = {pair: q for q, pair in enumerate(pairs)}
    n_q, n_j, k = len(q_of), lmax + 1, n_coeffs(lmax)
    col_analysis = np.empty((n, n, n_q))
    col_synthesis = np.empty((n, n, n_q))
    for (big_l, i), q in q_of.items():
        col_synthesis[:, :, q] = rho ** (-big_l) * leg[None, :, i]
        col_analysis[:, :, q] = d_omega * col_synthesis[:, :, q]

    moment_map = np.zeros((n_j, 6, n_q, k))
    for big_l in parities:
        ks = np.flatnonzero((deg % 2) == (big_l % 2))
        target = basis[..., ks] * rho[None, :, :, None] ** big_l  # [6, row, col, nk]
        target = target.transpose(1, 2, 0, 3).reshape(n * n, 6 * ks.size)
        # design[(row, col), (i, j)] = P_i(a_col) P_j(b_row)
        design = np.einsum("ci,rj->rcij", leg[:, : big_l + 1], leg[:, : big_l + 1]).reshape(n * n, -1)
        coef, *_ = np.linalg.lstsq(design, target, rcond=None)
        misfit = np.abs(design @ coef - target).max()
        if misfit > 1e-9 * max(1.0, np.abs(target).max()):
            raise RuntimeError(f"cubemap SH factorisation is not exact (misfit {misfit:.2e})")
        coef = coef.reshape(big_l + 1, big_l + 1, 6, ks.size)  # [i, j, face, k]
        for i in range(big_l + 1):
            moment_map[: big_l + 1, :, q_of[(big_l, i)], ks] = coef[i]  # [j, face, k]
    return CubeFactors(
        n=n,
        lmax=lmax,
        col_analysis=_readonly(col_analysis),
        col_synthesis=_readonly(col_synthesis),
        row_poly=_readonly(leg),
        moment_map=_readonly(moment_map),
    )


@lru_cache(maxsize=16)
def cube_kernels(n: int, lmax: int, n_channels: int, dtype: str) -> CubeKernels:
    """Factors of ``cube_factors(n, lmax)`` expanded over C interleaved channels, cast to dtype.

    ``dtype`` is a NumPy dtype string (hashable cache key), e.g. ``np.dtype(np.float32).str``.
    """
    f = cube_factors(n, lmax)
    eye = np.eye(n_channels)
    n_q, c = f.n_row_functions, n_channels
    analysis = np.einsum("rnq,cd->rncqd", f.col_analysis, eye).reshape(n, n * c, n_q * c)
    synthesis = np.einsum("rnq,cd->rqcnd", f.col_synthesis, eye).reshape(n, n_q * c, n * c)
    moment = f.moment_map.reshape(-1, f.moment_map.shape[-1])
    arrays = dict(
        analysis=analysis,
        synthesis=synthesis,
        row_poly=f.row_poly,
        row_poly_t=f.row_poly.T,
        moment_map=moment,
        moment_map_t=moment.T,
    )
    return CubeKernels(**{name: _readonly(a.astype(dtype)) for name, a in arrays.items()})


def project_batch(cubes: np.ndarray, lmax: int) -> np.ndarray:
    """SH coefficients of C-contiguous ``[B, 6, N, N, C]`` cubemaps: ``[B, K, C]``, same dtype."""
    b, _, n, _, c = cubes.shape
    kern = cube_kernels(n, lmax, c, cubes.dtype.str)
    n_j, n_q = kern.row_poly.shape[1], kern.analysis.shape[-1] // c
    rows = cubes.reshape(b * 6, n, n * c).transpose(1, 0, 2)  # [row, (b, face), (col, ch)] view
    per_row = np.matmul(rows, kern.analysis)  # [row, (b, face), (q, ch)]
    moments = kern.row_poly_t @ per_row.reshape(n, -1)  # [j, (b, face, q, ch)]
    moments = moments.reshape(n_j, b, 6, n_q, c).transpose(1, 4, 0, 2, 3).reshape(b * c, -1)
    coeffs = moments @ kern.moment_map  # [(b, ch), K]
    return np.ascontiguousarray(coeffs.reshape(b, c, -1).transpose(0, 2, 1))


def synthesize_batch(coeffs: np.ndarray, n: int) -> np.ndarray:
    """Cubemaps ``[B, 6, n, n, C]`` of coefficients ``[B, K, C]`` (float32 or float64)."""
    b, k, c = coeffs.shape
    lmax = lmax_of(k)
    kern = cube_kernels(n, lmax, c, coeffs.dtype.str)
    n_j, n_q = kern.row_poly.shape[1], kern.synthesis.shape[1] // c
    moments = coeffs.transpose(0, 2, 1).reshape(b * c, k) @ kern.moment_map_t  # [(b, ch), (j, face, q)]
    moments = moments.reshape(b, c, n_j, 6, n_q).transpose(2, 0, 3, 4, 1).reshape(n_j, -1)
    per_row = (kern.row_poly @ moments).reshape(n, b * 6, n_q * c)  # [row, (b, face), (q, ch)]
    out = np.empty((b, 6, n, n, c), dtype=coeffs.dtype)
    np.matmul(per_row, kern.synthesis, out=out.reshape(b * 6, n, n * c).transpose(1, 0, 2))
    return out
