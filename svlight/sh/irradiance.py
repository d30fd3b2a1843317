"""Diffuse irradiance from radiance SH (Ramamoorthi & Hanrahan 2001).

E(n) = ∫ L(ω) max(0, n·ω) dω = Σ_lm Â_l L_lm Y_lm(n), with the clamped-cosine factors
Â_0 = π, Â_1 = 2π/3, Â_l = 0 for odd l > 1 and, for even l >= 2,
Â_l = 2π (−1)^(l/2 − 1) / ((l + 2)(l − 1)) · l! / (2^l ((l/2)!)²)  (Â_2 = π/4, Â_4 = −π/24).
By default every band present is used; ``max_degree=2`` gives the classic 9-term version.
"""

from __future__ import annotations

import math

import numpy as np

from svlight.sh.basis import degrees
from svlight.sh.layout import coeff_layout, scale_per_coeff
from svlight.sh.reconstruct import evaluate


def clamped_cosine_factor(l: int) -> float:
    """Â_l of the clamped cosine kernel max(0, cos θ)."""
    if l == 0:
        return math.pi
    if l == 1:
        return 2.0 * math.pi / 3.0
    if l % 2:
        return 0.0
    half = l // 2
    return (
        2.0 * math.pi * (-1.0) ** (half - 1) / ((l + 2) * (l - 1))
        * math.factorial(l) / (2.0**l * math.factorial(half) ** 2)
    )


def irradiance_coeffs(
    radiance_coeffs: np.ndarray, channels: bool | None = None, max_degree: int | None = None
) -> np.ndarray:
    """SH of the irradiance E(n): band l scaled by Â_l, bands above ``max_degree`` zeroed."""
    _, _, lmax = coeff_layout(radiance_coeffs, channels)
    top = lmax if max_degree is None else max_degree
    factors = np.array([clamped_cosine_factor(l) if l <= top else 0.0 for l in range(lmax + 1)])
    return scale_per_coeff(radiance_coeffs, factors[degrees(lmax)], channels)


def irradiance(
    radiance_coeffs: np.ndarray, normals: np.ndarray, channels: bool | None = None, max_degree: int | None = None
) -> np.ndarray:
    """Irradiance at unit normals ``[*D, 3]``: ``[..., *D, C]`` (see ``evaluate`` for shapes)."""
    return evaluate(irradiance_coeffs(radiance_coeffs, channels, max_degree), normals, channels)


def shade_diffuse(
    radiance_coeffs: np.ndarray,
    normals: np.ndarray,
    albedo: np.ndarray | float,
    channels: bool | None = None,
    max_degree: int | None = None,
) -> np.ndarray:
    """Outgoing radiance of a Lambertian surface, albedo / π · E(n); albedo broadcasts against E."""
    return np.asarray(albedo) / math.pi * irradiance(radiance_coeffs, normals, channels, max_degree)
