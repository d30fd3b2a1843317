"""Real orthonormal spherical harmonics with the Condon–Shortley phase (docs/conventions.md).

Same basis as Dr.Jit's ``dr.sh_eval`` (Sloan 2013): index ``k = l(l+1) + m``; with
θ = acos z and φ = atan2(y, x), ``Y_l0 = N_l0 P_l^0(z)``,
``Y_lm = √2 N_lm P_l^m(z) cos(mφ)`` and ``Y_l,-m = √2 N_lm P_l^m(z) sin(mφ)`` for m > 0,
where ``P_l^m`` carries the (−1)^m phase. Degree 1 therefore reads
``Y_1,-1 = −c·y``, ``Y_10 = c·z``, ``Y_11 = −c·x`` with ``c = √(3/4π)``.
"""

from __future__ import annotations

import math

import numpy as np

SH_C1 = math.sqrt(3.0 / (4.0 * math.pi))  # |Y_1m| = SH_C1 · |axis component|


def n_coeffs(lmax: int) -> int:
    """Number of coefficients of degrees 0..lmax, ``(lmax + 1)²``."""
    if lmax < 0:
        raise ValueError(f"lmax must be >= 0, got {lmax}")
    return (lmax + 1) ** 2


def lmax_of(n: int) -> int:
    """Degree ``lmax`` such that ``n_coeffs(lmax) == n``; raises if ``n`` is not a square."""
    lmax = math.isqrt(n) - 1
    if n < 1 or (lmax + 1) ** 2 != n:
        raise ValueError(f"{n} is not a number of SH coefficients (must be (lmax+1)^2)")
    return lmax


def sh_index(l, m):
    """Flat index ``k = l(l+1) + m`` (scalars or integer arrays)."""
    return l * (l + 1) + m


def degree_of(k):
    """Degree ``l`` of flat index ``k`` (scalar or integer array)."""
    k = np.asarray(k)
    l = np.floor(np.sqrt(k)).astype(np.int64)
    # sqrt of a perfect square may round just below it; fix the off-by-one both ways.
    l = np.where((l + 1) ** 2 <= k, l + 1, l)
    l = np.where(l * l > k, l - 1, l)
    return l if l.ndim else int(l)


def order_of(k):
    """Order ``m`` of flat index ``k`` (scalar or integer array)."""
    l = degree_of(k)
    return np.asarray(k) - l * (l + 1) if np.ndim(k) else int(k - l * (l + 1))


def degrees(lmax: int) -> np.ndarray:
    """Degree of every coefficient, int array ``[(lmax+1)²]``."""
    return degree_of(np.arange(n_coeffs(lmax)))


def sh_basis(dirs: np.ndarray, lmax: int = 5) -> np.ndarray:
    """All basis functions of degree <= lmax at ``dirs`` ``[..., 3]``: float64 ``[..., (lmax+1)²]``.

    Directions are normalised first. Uses the fully normalised associated Legendre
    recurrences in z and the ``(x + iy)^m`` recurrence for ``sin^m θ · (cos mφ, sin mφ)``,
    so no trigonometric function is evaluated and the poles need no special case.
    """
    d = np.asarray(dirs, dtype=np.float64)
    if d.shape[-1] != 3:
        raise ValueError(f"directions must have a trailing axis of 3, got shape {d.shape}")
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    out = np.empty(d.shape[:-1] + (n_coeffs(lmax),), dtype=np.float64)

    cos_m, sin_m = np.ones_like(x), np.zeros_like(x)  # Re/Im of (x + iy)^m
    p_mm = 1.0 / math.sqrt(4.0 * math.pi)  # N_mm P_mm / sin^m θ, a constant per m
    for m in range(lmax + 1):
        if m > 0:
            cos_m, sin_m = x * cos_m - y * sin_m, x * sin_m + y * cos_m
            p_mm *= -math.sqrt((2 * m + 1) / (2 * m))
        p_prev2 = None
        p_prev = np.full_like(z, p_mm)
        for l in range(m, lmax + 1):
            if l == m:
                p = p_prev
            elif l == m + 1:
                p = math.sqrt(2 * m + 3) * z * p_prev
            else:
                a = math.sqrt((4 * l * l - 1) / (l * l - m * m))
                b = math.sqrt(((l - 1) ** 2 - m * m) / (4 * (l - 1) ** 2 - 1))
                p = a * (z * p_prev - b * p_prev2)
            if l > m:
                p_prev2, p_prev = p_prev, p
            if m == 0:
                out[..., l * (l + 1)] = p
            else:
                out[..., l * (l + 1) + m] = math.sqrt(2.0) * p * cos_m
                out[..., l * (l + 1) - m] = math.sqrt(2.0) * p * sin_m
    return out


def sh_basis_drjit(dirs: np.ndarray, lmax: int = 5) -> np.ndarray:
    """Reference evaluation with ``drjit.sh_eval`` (float32, lmax <= 9): float64 ``[..., (lmax+1)²]``."""
    import drjit as dr  # lazy: Dr.Jit is heavy and only needed for cross-checks

    d = np.asarray(dirs, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    flat = np.ascontiguousarray(d.reshape(-1, 3), dtype=np.float32)
    try:
        from drjit.llvm import Array3f, Float

        v = Array3f(Float(flat[:, 0]), Float(flat[:, 1]), Float(flat[:, 2]))
        # Constant terms (Y_00) come back unbroadcast, as a single value.
        cols = [np.broadcast_to(np.asarray(c, dtype=np.float64), (len(flat),)) for c in dr.sh_eval(v, lmax)]
        values = np.stack(cols, axis=-1)
    except (ImportError, RuntimeError):
        # No usable LLVM backend: fall back to the scalar backend, one direction at a time.
        from drjit.scalar import Array3f as ScalarArray3f

        values = np.array([list(dr.sh_eval(ScalarArray3f(*map(float, v)), lmax)) for v in flat])
    return values.reshape(d.shape[:-1] + (n_coeffs(lmax),))
