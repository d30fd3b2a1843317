"""SH basis: orthonormality, the scipy relation of docs/conventions.md, Dr.Jit agreement, index helpers."""

import math

import numpy as np
import pytest
from scipy.special import sph_harm_y

from svlight.sh.basis import (
    SH_C1,
    degree_of,
    degrees,
    lmax_of,
    n_coeffs,
    order_of,
    sh_basis,
    sh_basis_drjit,
    sh_index,
)


def _random_dirs(n, seed=0):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _sphere_quadrature(n_z, n_phi):
    z, wz = np.polynomial.legendre.leggauss(n_z)
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    s = np.sqrt(1 - zz**2)
    dirs = np.stack([s * np.cos(pp), s * np.sin(pp), zz], -1).reshape(-1, 3)
    return dirs, np.repeat(wz * 2 * np.pi / n_phi, n_phi)


def _scipy_basis(dirs, lmax):
    theta = np.arccos(np.clip(dirs[:, 2], -1, 1))
    phi = np.arctan2(dirs[:, 1], dirs[:, 0])
    cols = []
    for l in range(lmax + 1):
        for m in range(-l, l + 1):
            y = sph_harm_y(l, abs(m), theta, phi)
            cols.append(y.real if m == 0 else math.sqrt(2) * (y.real if m > 0 else y.imag))
    return np.stack(cols, -1)


@pytest.mark.parametrize("lmax", [5, 8])
def test_basis_is_orthonormal_on_the_sphere(lmax):
    dirs, w = _sphere_quadrature(lmax + 2, 2 * lmax + 3)  # exact for degree <= 2 lmax
    y = sh_basis(dirs, lmax)
    gram = (y * w[:, None]).T @ y
    assert np.abs(gram - np.eye(n_coeffs(lmax))).max() < 1e-10


def test_basis_matches_scipy_relation_of_design_notes():
    dirs = _random_dirs(500)
    ours = sh_basis(dirs, 5)
    assert ours.shape == (500, 36)
    assert np.abs(ours - _scipy_basis(dirs, 5)).max() < 1e-10


def test_basis_at_poles_and_axes_is_finite_and_matches_scipy():
    dirs = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0], [1e-12, 0, 1.0]])
    ours = sh_basis(dirs, 6)
    assert np.isfinite(ours).all()
    assert np.abs(ours - _scipy_basis(dirs / np.linalg.norm(dirs, axis=-1, keepdims=True), 6)).max() < 1e-10


def test_basis_normalises_directions_and_keeps_leading_shape():
    dirs = _random_dirs(12).reshape(3, 4, 3)
    assert sh_basis(dirs * 7.5, 3).shape == (3, 4, 16)
    assert np.allclose(sh_basis(dirs * 7.5, 3), sh_basis(dirs, 3), atol=1e-14)


def test_degree_one_carries_the_condon_shortley_signs():
    x, y, z = _random_dirs(50).T
    basis = sh_basis(np.stack([x, y, z], -1), 1)
    assert np.allclose(basis[:, 1], -SH_C1 * y, atol=1e-14)
    assert np.allclose(basis[:, 2], SH_C1 * z, atol=1e-14)
    assert np.allclose(basis[:, 3], -SH_C1 * x, atol=1e-14)


@pytest.mark.parametrize("lmax", [5, 9])
def test_basis_matches_drjit_sh_eval(lmax):
    pytest.importorskip("drjit")
    dirs = _random_dirs(300, seed=3)
    assert np.abs(sh_basis(dirs, lmax) - sh_basis_drjit(dirs, lmax)).max() < 1e-5


def test_index_helpers_round_trip():
    k = np.arange(n_coeffs(12))
    l, m = degree_of(k), order_of(k)
    assert (np.abs(m) <= l).all()
    assert (sh_index(l, m) == k).all()
    assert degree_of(35) == 5 and order_of(35) == 5 and order_of(25) == -5
    assert (degrees(2) == [0, 1, 1, 1, 2, 2, 2, 2, 2]).all()
    assert n_coeffs(5) == 36 and lmax_of(36) == 5
    with pytest.raises(ValueError):
        lmax_of(35)
