"""Window portal geometry: triangles from the record, area sampling, analytic densities."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, quad, use_render_variant

mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402

from svlight.mitsuba.portals import PortalGeometry, window_triangles  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()
    if not dr.is_jit_v(mi.Float):
        pytest.skip("portal sampling runs on the JIT variants")


def _window(center, half=0.5, name="window") -> object:
    """A square window in a plane x = const (normal ±X), side 2·half."""
    return quad(center, (0, half, 0), (0, 0, half), name=name, label="window")


def test_window_triangles_come_from_window_shapes_only() -> None:
    degenerate = quad((1, 1, 1), (0, 0, 0), (0, 0, 1), name="sliver", label="window")
    room = box_room(extra=[_window((4.0, 1.5, 1.5)), _window((0.0, 1.5, 1.5), name="w2"), degenerate])
    tris = window_triangles(room)
    assert tris.shape == (4, 3, 3)  # two quads, the zero-area one dropped
    assert np.allclose(sorted(set(tris[:, :, 0].ravel())), [0.0, 4.0])
    first_window = len(room.shapes) - 3
    assert window_triangles(room, removed=[first_window]).shape == (2, 3, 3)
    assert window_triangles(box_room()).shape == (0, 3, 3)


def _square(x: float, half: float = 0.5) -> np.ndarray:
    c = np.array([x, 0.0, 0.0])
    a, b, d, e = (c + s for s in ([0, -half, -half], [0, half, -half], [0, half, half], [0, -half, half]))
    return np.array([[a, b, d], [a, d, e]])


def test_densities_of_a_ray_through_one_and_two_windows() -> None:
    geo = PortalGeometry(np.concatenate([_square(2.0), _square(5.0)]))  # total area 2 m²
    o = mi.Point3f([0.0, 0.0, 0.0], [0.2, 0.2, 0.2], [-0.1, -0.1, -0.1])  # off the triangles' shared edge
    d = mi.Vector3f([1.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0])  # both, behind, parallel
    solid, line = geo.densities(o, d)
    # Through both: Σ t² / (A cos) = (4 + 25) / 2; line density Σ 1 / (A cos) = 2 / 2.
    assert np.allclose(np.array(solid), [29.0 / 2.0, 0.0, 0.0], rtol=1e-5)
    assert np.allclose(np.array(line), [1.0, 0.0, 0.0], rtol=1e-5)
    # Oblique: longer distances and the 1/cos factor.
    s2, l2 = geo.densities(mi.Point3f(0.0, 0.0, 0.0), dr.normalize(mi.Vector3f(2.0, 0.1, 0.05)))
    t = np.sqrt(2.0**2 + 0.1**2 + 0.05**2)
    cos = 2.0 / t
    assert np.allclose(np.array(s2), [t * t / (2.0 * cos) + (2.5 * t) ** 2 / (2.0 * cos)], rtol=1e-4)
    assert np.allclose(np.array(l2), [2.0 / (2.0 * cos)], rtol=1e-4)


def test_samples_are_uniform_on_the_windows_and_the_density_integrates_to_one() -> None:
    geo = PortalGeometry(np.concatenate([_square(2.0), _square(-3.0, half=0.25)]))  # areas 1 and 0.25
    n = 200_000
    rng = np.random.default_rng(1)
    u = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
    p, normal = geo.sample(u)
    x = np.array(p.x)
    assert np.isclose(np.mean(x > 0), 1.0 / 1.25, atol=0.005)
    assert np.all(np.abs(np.array(normal.x)) > 0.999)
    assert np.all(np.abs(np.array(p.y))[x > 0] <= 0.5 + 1e-6)
    # ∫ p(ω) dω over the sphere = 1 (uniform-sphere Monte Carlo estimate of the solid-angle density).
    d = mi.warp.square_to_uniform_sphere(mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32)))
    solid, _ = geo.densities(mi.Point3f(0.3, 0.1, -0.1), d)
    values = np.array(solid) * 4.0 * np.pi
    assert abs(values.mean() - 1.0) <= 4.0 * values.std() / np.sqrt(n), values.mean()


def test_no_window_area_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="portals"):
        PortalGeometry(np.zeros((1, 3, 3)))


def test_points_in_a_room_aim_at_its_own_windows() -> None:
    # Room 0: x in [0, 4], window at x = 4.5 (outside its box, as walls have thickness);
    # room 1: x in [5, 9] with a window at x = 9; a window of unknown room at x = -1.
    tris = np.concatenate([_square(4.0), _square(9.0), _square(-1.0)])
    owner = np.array([0, 0, 1, 1, -1, -1])
    rooms = np.array([[[0, -2, -2], [4, 2, 2]], [[5, -2, -2], [9, 2, 2]]], float)
    geo = PortalGeometry(tris, rooms, owner)
    n = 50_000
    rng = np.random.default_rng(2)
    u = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
    x = np.array(geo.sample_from(mi.Point3f(2.0, 0.1, 0.2), u).x)
    assert set(np.unique(x)) == {4.0, -1.0}  # its own window and the one of unknown room
    assert np.isclose(np.mean(x == 4.0), 0.5, atol=0.01)
    # Outside every room: all windows.
    x_out = np.array(geo.sample_from(mi.Point3f(20.0, 0.0, 0.0), u).x)
    assert set(np.unique(x_out)) == {4.0, 9.0, -1.0}
    # The density integrates to one and ignores the other room's window.
    d = mi.warp.square_to_uniform_sphere(mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32)))
    values = np.array(geo.solid_angle_from(mi.Point3f(2.0, 0.1, 0.2), d)) * 4.0 * np.pi
    assert abs(values.mean() - 1.0) <= 4.0 * values.std() / np.sqrt(n), values.mean()
    through_room1 = geo.solid_angle_from(mi.Point3f(6.0, 0.1, 0.2), mi.Vector3f(-1.0, 0.0, 0.0))
    # Only the window of unknown room counts (t = 7, room 1's eligible area 2 m²), not room 0's (t = 2).
    assert np.isclose(np.array(through_room1)[0], 49.0 / 2.0, rtol=1e-5)
