"""SH transforms: horizontal mirror vs a cubemap flip, rotations vs resampling, windows."""

import numpy as np
import pytest

from svlight.geometry.cubemap import texel_directions
from svlight.sh.basis import n_coeffs, sh_basis
from svlight.sh.direction import dominant_direction
from svlight.sh.projection import project_cubemap
from svlight.sh.reconstruct import evaluate, reconstruct_cubemap
from svlight.sh.transforms import (
    flip_cubemap_horizontal,
    mirror_x,
    mirror_x_signs,
    rotate,
    rotate_y,
    rotation_matrix_sh,
    rotation_y,
)
from svlight.sh.windowing import apply_window, window_weights


def _coeffs(seed=0, lmax=5, c=3):
    return np.random.default_rng(seed).normal(size=(n_coeffs(lmax), c))


def _random_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_flip_cubemap_is_the_x_mirror_of_its_directions():
    dirs = texel_directions(6)  # a 3-channel cubemap holding its own directions
    assert np.abs(flip_cubemap_horizontal(dirs) - dirs * [-1.0, 1.0, 1.0]).max() < 1e-15


@pytest.mark.parametrize("dtype,tol", [(np.float64, 1e-12), (np.float32, 1e-5)])
def test_refitting_a_flipped_cubemap_equals_mirror_x(dtype, tol):
    # The flip permutes texels with equal solid angles, so this holds for any content.
    cube = np.random.default_rng(1).random((2, 6, 16, 16, 3)).astype(dtype)
    lhs = project_cubemap(flip_cubemap_horizontal(cube))
    rhs = mirror_x(project_cubemap(cube))
    assert np.abs(lhs - rhs).max() < tol * np.abs(rhs).max()


def test_mirror_x_is_the_function_at_mirrored_directions():
    c = _coeffs(2)
    dirs = np.random.default_rng(3).normal(size=(200, 3))
    assert np.abs(evaluate(mirror_x(c), dirs) - evaluate(c, dirs * [-1, 1, 1])).max() < 1e-12
    flipped_recon = flip_cubemap_horizontal(reconstruct_cubemap(c, 8))
    assert np.abs(reconstruct_cubemap(mirror_x(c), 8) - flipped_recon).max() < 1e-12
    assert np.abs(rotation_matrix_sh(np.diag([-1.0, 1, 1])) - np.diag(mirror_x_signs())).max() < 1e-12


def test_rotate_y_equals_resampling_and_refitting():
    c = _coeffs(4)
    angle = 0.7
    r = rotation_y(angle)
    dirs = texel_directions(32)
    resampled = evaluate(c, dirs @ r)  # f(R⁻¹ω) with R⁻¹ω = Rᵀω written row-wise
    refit = project_cubemap(resampled)
    assert np.abs(refit - rotate_y(c, angle)).max() < 2.0 / 32**2  # cubemap quadrature error
    # Pointwise the identity is exact.
    assert np.abs(evaluate(rotate_y(c, angle), dirs) - resampled).max() < 1e-12


def test_rotate_y_sign_convention():
    lobe_at_z = sh_basis(np.array([0.0, 0.0, 1.0]), 5)[:, None]
    d = dominant_direction(rotate_y(lobe_at_z, np.pi / 2))
    assert np.allclose(d, [1.0, 0.0, 0.0], atol=1e-12)  # +z → +x: counter-clockwise from above
    d = dominant_direction(rotate_y(sh_basis(np.array([1.0, 0.0, 0.0]), 5)[:, None], np.pi / 2))
    assert np.allclose(d, [0.0, 0.0, -1.0], atol=1e-12)


def test_general_rotations_are_orthogonal_block_diagonal_and_compose():
    r1, r2 = _random_rotation(5), _random_rotation(6)
    m1, m2 = rotation_matrix_sh(r1), rotation_matrix_sh(r2)
    assert np.abs(m1 @ m1.T - np.eye(36)).max() < 1e-12
    assert np.abs(rotation_matrix_sh(r1 @ r2) - m1 @ m2).max() < 1e-12
    assert np.abs(m1[:4, 4:]).max() == 0.0
    c = _coeffs(7, lmax=5, c=1)[:, 0]  # single channel [K]
    dirs = np.random.default_rng(8).normal(size=(100, 3))
    assert np.abs(evaluate(rotate(c, r1), dirs) - evaluate(c, dirs @ r1)).max() < 1e-12
    with pytest.raises(ValueError):
        rotation_matrix_sh(np.diag([1.0, 2.0, 1.0]))


def test_transforms_keep_layout_and_dtype():
    batch = np.random.default_rng(9).normal(size=(4, 36)).astype(np.float32)  # depth SH
    out = rotate_y(batch, 0.3, channels=False)
    assert out.shape == (4, 36) and out.dtype == np.float32
    assert np.allclose(out[2], rotate_y(batch[2], 0.3), atol=1e-6)


def test_window_weights():
    h = window_weights("hanning", 5)
    assert h[0] == 1.0 and np.all(np.diff(h) < 0) and h[-1] > 0
    assert np.allclose(window_weights("hanning", 5, width=3)[3:], 0.0)
    lz = window_weights("lanczos", 5)
    assert lz[0] == 1.0 and lz[1] == pytest.approx(np.sin(np.pi / 6) / (np.pi / 6))
    with pytest.raises(ValueError):
        window_weights("box", 5)


def test_windows_damp_ringing_and_keep_the_mean():
    lobe = sh_basis(np.array([0.0, 1.0, 0.0]), 5)  # a delta at +y, [K]
    dirs = texel_directions(32).reshape(-1, 3)
    raw = evaluate(lobe, dirs)
    for kind in ("hanning", "lanczos"):
        windowed = apply_window(lobe, kind)
        assert windowed[0] == lobe[0]
        assert evaluate(windowed, dirs).min() > 0.5 * raw.min()  # far smaller negative lobes
