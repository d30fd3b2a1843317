"""Irradiance from radiance SH against clamped-cosine references (Ramamoorthi–Hanrahan)."""

import numpy as np
import pytest
from numpy.polynomial import legendre

from svlight.sh.basis import sh_basis
from svlight.sh.irradiance import clamped_cosine_factor, irradiance, irradiance_coeffs, shade_diffuse
from svlight.sh.projection import project_cubemap


def _dirs(n, seed):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_clamped_cosine_factors_match_funk_hecke_integrals():
    t, w = legendre.leggauss(40)
    t, w = 0.5 * (t + 1), 0.5 * w  # Gauss–Legendre on [0, 1]
    for l in range(9):
        p_l = legendre.legval(t, [0] * l + [1])
        assert clamped_cosine_factor(l) == pytest.approx(2 * np.pi * np.sum(w * t * p_l), abs=1e-13)
    assert clamped_cosine_factor(2) == pytest.approx(np.pi / 4)


def test_constant_environment_gives_pi_times_radiance():
    radiance = np.array([0.5, 1.0, 2.0])
    coeffs = np.zeros((36, 3))
    coeffs[0] = radiance * np.sqrt(4 * np.pi)  # L = Σ c_k Y_k with Y_00 = 1/√(4π)
    normals = _dirs(50, 0)
    assert np.abs(irradiance(coeffs, normals) - np.pi * radiance).max() < 1e-12
    # White furnace: albedo 1 under unit radiance reflects unit radiance.
    assert np.allclose(shade_diffuse(coeffs / radiance, normals, 1.0), 1.0, atol=1e-12)
    assert np.allclose(shade_diffuse(coeffs, normals, np.array([0.2, 0.4, 0.8])), radiance * [0.2, 0.4, 0.8])
    # Fitted from a cubemap, the constant leaks into l = 4 through the cubemap quadrature
    # (|c_4m| ~ 1e-3 at N = 16), which Â_4 passes on to E.
    fitted = project_cubemap(np.broadcast_to(radiance, (6, 16, 16, 3)))
    assert np.abs(irradiance(fitted, normals) / (np.pi * radiance) - 1).max() < 1e-3


@pytest.mark.parametrize(
    "max_degree,bound",
    # max |E_sh − max(0, cos)| of the truncated kernel: 3/32 at cos = 0 for l <= 2,
    # 0.0586 for l <= 4 (Â_3 = Â_5 = 0); both measured on a fine grid of cos.
    [(2, 3 / 32), (None, 0.0587)],
)
def test_delta_light_gives_clamped_cosine_within_truncation_error(max_degree, bound):
    omega0 = _dirs(1, 1)[0]
    coeffs = sh_basis(omega0, 5)  # a unit-power delta light at omega0, one channel [K]
    normals = _dirs(4000, 2)
    e_sh = irradiance(coeffs, normals, max_degree=max_degree)
    cos = normals @ omega0
    # Exact truncated kernel via the addition theorem Σ_m Y_lm(a) Y_lm(b) = (2l+1)/4π P_l(a·b).
    top = 5 if max_degree is None else max_degree
    kernel = sum(clamped_cosine_factor(l) * (2 * l + 1) / (4 * np.pi) * legendre.legval(cos, [0] * l + [1])
                 for l in range(top + 1))
    assert np.abs(e_sh - kernel).max() < 1e-12
    err = np.abs(e_sh - np.maximum(0.0, cos))
    assert err.max() <= bound
    assert err.max() > 0.9 * bound  # the bound is tight, so the test can fail


def test_irradiance_coeffs_scale_bands_and_truncate():
    c = np.random.default_rng(3).normal(size=(2, 36, 3))
    e = irradiance_coeffs(c, max_degree=2)
    assert np.allclose(e[:, 0], np.pi * c[:, 0])
    assert np.allclose(e[:, 1:4], 2 * np.pi / 3 * c[:, 1:4])
    assert np.allclose(e[:, 4:9], np.pi / 4 * c[:, 4:9])
    assert np.all(e[:, 9:] == 0)
    assert irradiance(c, _dirs(7, 4)).shape == (2, 7, 3)
