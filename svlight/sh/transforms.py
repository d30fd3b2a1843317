"""Linear transforms of SH coefficients: horizontal mirror and rotations (exact, per band).

Sign convention: a transform T of directions maps lighting f to ``f∘T⁻¹`` (the light
that came from ω now comes from Tω); its SH matrix M gives ``c' = M c`` for the
coefficients of ``f(T⁻¹ω)``. ``rotate_y(c, α)`` with α > 0 turns the lighting
counter-clockwise seen from above (+y towards the viewer): +z → +x → −z → −x.
"""

from __future__ import annotations

import math

import numpy as np

from svlight.sh.basis import degrees, n_coeffs, order_of, sh_basis
from svlight.sh.layout import apply_coeff_matrix, coeff_layout, cube_layout, scale_per_coeff


def mirror_x_signs(lmax: int = 5) -> np.ndarray:
    """Per-coefficient signs of the x → −x mirror: ``[K]`` of ±1.

    x → −x is φ → π − φ: cos mφ picks up (−1)^m and sin mφ picks up (−1)^(m+1), so
    ``Y_lm`` (m > 0) → (−1)^m, ``Y_l,−m`` → (−1)^(m+1) and ``Y_l0`` is unchanged.
    """
    m = order_of(np.arange(n_coeffs(lmax)))
    return np.where(m >= 0, (-1.0) ** np.abs(m), (-1.0) ** (np.abs(m) + 1))


def mirror_x(coeffs: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Coefficients of the horizontally flipped image, ``f(−x, y, z)``; same layout as the input.

    In the probe frame x is image right, so this is the SH side of a horizontal image
    flip (training augmentation). On a cubemap it is ``flip_cubemap_horizontal``: faces
    +X and −X swap and every face is mirrored left-right; fitting the flipped cubemap
    gives exactly ``mirror_x`` of the original fit, texel for texel.
    """
    _, _, lmax = coeff_layout(coeffs, channels)
    return scale_per_coeff(coeffs, mirror_x_signs(lmax), channels)


def flip_cubemap_horizontal(cube: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """The cubemap of ``f(−x, y, z)``: swap faces +X/−X and mirror every face left-right.

    Why: the mirror maps +X's axes (forward +X, right +Z, down −Y) to (−X, +Z, −Y), which
    is face −X (forward −X, right −Z, down −Y) seen with its right axis reversed; the
    ±Y and ±Z faces map to themselves with their right axis (±X) reversed.
    """
    batched, layout, _ = cube_layout(cube, channels)
    flipped = batched[:, [1, 0, 2, 3, 4, 5], :, ::-1, :]
    return layout.restore(np.ascontiguousarray(flipped))


def rotation_y(angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` radians about +y, right-handed (counter-clockwise from above)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _sphere_quadrature(lmax: int) -> tuple[np.ndarray, np.ndarray]:
    # Gauss–Legendre in z × uniform in φ: exact for products of two functions of degree <= lmax.
    z, wz = np.polynomial.legendre.leggauss(lmax + 1)
    n_phi = 2 * lmax + 1
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    s = np.sqrt(1.0 - zz**2)
    dirs = np.stack([s * np.cos(pp), s * np.sin(pp), zz], axis=-1).reshape(-1, 3)
    weights = np.repeat(wz * (2.0 * np.pi / n_phi), n_phi)
    return dirs, weights


def rotation_matrix_sh(transform: np.ndarray, lmax: int = 5) -> np.ndarray:
    """SH matrix ``[K, K]`` of an orthogonal 3×3 ``transform`` (rotation or reflection).

    ``M[j, k] = ∫ Y_j(ω) Y_k(T⁻¹ω) dω``, computed with a quadrature that is exact for
    these integrands, so ``M c`` are the coefficients of ``f(T⁻¹ω)`` to round-off. It is
    block diagonal (bands do not mix; the off-band round-off is zeroed) and orthogonal.
    """
    t = np.asarray(transform, dtype=np.float64)
    if t.shape != (3, 3) or not np.allclose(t @ t.T, np.eye(3), atol=1e-9):
        raise ValueError("transform must be an orthogonal 3x3 matrix")
    dirs, weights = _sphere_quadrature(lmax)
    y = sh_basis(dirs, lmax)
    y_moved = sh_basis(dirs @ t, lmax)  # rows are T⁻¹ω = Tᵀω, written as ω·T
    m = (y * weights[:, None]).T @ y_moved
    deg = degrees(lmax)
    return np.where(deg[:, None] == deg[None, :], m, 0.0)


def rotate(coeffs: np.ndarray, transform: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Coefficients of ``f(T⁻¹ω)`` for an orthogonal 3×3 ``transform``; same layout as the input."""
    _, _, lmax = coeff_layout(coeffs, channels)
    return apply_coeff_matrix(coeffs, rotation_matrix_sh(transform, lmax), channels)


def rotate_y(coeffs: np.ndarray, angle: float, channels: bool | None = None) -> np.ndarray:
    """Lighting turned by ``angle`` radians about +y (counter-clockwise from above, see module doc)."""
    return rotate(coeffs, rotation_y(angle), channels)
