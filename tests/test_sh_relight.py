"""Relit test objects: normal maps, SH relighting against brute-force environment-map relighting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from svlight.sh.relight import bunny_normals, relight_envmap, relight_sh, sphere_normals, to_image
from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.sh.reconstruct import reconstruct_cubemap

from train_fixtures import random_light_sh


def test_sphere_normal_map_faces_the_camera() -> None:
    nmap = sphere_normals(64)
    n = nmap.visible
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)
    assert (n[:, 2] >= 0).all()
    assert nmap.mask.mean() == pytest.approx(math.pi / 4, abs=0.02)
    assert nmap.normals[1, 32, 1] > 0.9 and nmap.normals[32, 62, 0] > 0.9  # top is +y, right is +x


def test_bunny_is_a_closed_non_spherical_blob() -> None:
    nmap = bunny_normals(48)
    n = nmap.visible
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-9)
    assert (n[:, 2] >= 0).all() and 0.1 < nmap.mask.mean() < 0.6
    # Concavities: on a convex blob the normal turns monotonically along a scan line; dents make
    # the x-component of the normal decrease somewhere while moving right.
    row = nmap.normals[nmap.mask.sum(axis=1).argmax()]
    inside = row[np.any(row != 0, axis=-1)]
    assert (np.diff(inside[:, 0]) < -0.02).any()


@pytest.mark.parametrize("obj", ["sphere", "bunny"])
def test_sh_relighting_matches_the_environment_map(obj: str) -> None:
    nmap = sphere_normals(32) if obj == "sphere" else bunny_normals(32)
    sh = random_light_sh(np.random.default_rng(4), 1)[0].astype(np.float64)
    n = 32
    cube = reconstruct_cubemap(sh, n)  # band-limited lighting, exactly these SH
    ref = relight_envmap(cube.reshape(-1, 3), texel_directions(n).reshape(-1, 3),
                         texel_solid_angles(n).reshape(-1), nmap.visible)
    got = relight_sh(sh, nmap.visible)
    np.testing.assert_allclose(got, ref, rtol=2e-3, atol=2e-3 * np.abs(ref).max())


def test_constant_light_gives_albedo_times_radiance() -> None:
    nmap = sphere_normals(16)
    sh = np.zeros((36, 3))
    sh[0] = np.array([1.0, 2.0, 0.5]) * math.sqrt(4 * math.pi)  # L(ω) = (1, 2, 0.5) everywhere
    img = to_image(relight_sh(sh, nmap.visible, albedo=0.5), nmap)
    np.testing.assert_allclose(img[nmap.mask], np.broadcast_to([0.5, 1.0, 0.25], (nmap.mask.sum(), 3)), rtol=1e-9)
    assert (img[~nmap.mask] == 0).all()
