"""The horizontal cross joins the docs/conventions.md faces seamlessly.

Neighbours across every seam of the cross are neighbours on the sphere.
"""

from __future__ import annotations

import numpy as np
import pytest

from svlight.geometry.cubemap import FACE_NAMES, texel_directions
from svlight.report.cubemap_layout import (
    CROSS_CELLS,
    cross_mask,
    cross_shape,
    cubemap_to_cross,
    face_label_positions,
)

N = 16


def _face_ids(n: int) -> np.ndarray:
    ids = np.broadcast_to(np.arange(6, dtype=float)[:, None, None], (6, n, n))
    return cubemap_to_cross(ids, fill=-1.0).astype(int)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip((a * b).sum(-1), -1.0, 1.0))


def _neighbour_pairs(img: np.ndarray, faces: np.ndarray, wrap: bool) -> dict[tuple[int, int], list]:
    """Adjacent texel pairs (right and down neighbours) grouped by (face, face); same-face key (f, f)."""
    pairs: dict[tuple[int, int], list] = {}
    h, w = faces.shape
    for dy, dx in ((0, 1), (1, 0)):
        for y in range(h - dy):
            for x in range(w - dx + (dx if wrap else 0)):
                y2, x2 = y + dy, (x + dx) % w
                fa, fb = faces[y, x], faces[y2, x2]
                if fa < 0 or fb < 0:
                    continue
                pairs.setdefault((fa, fb), []).append((img[y, x], img[y2, x2]))
    return pairs


def _seam_angles(cube_dirs: np.ndarray) -> tuple[dict, float]:
    img = cubemap_to_cross(cube_dirs)
    pairs = _neighbour_pairs(img, _face_ids(cube_dirs.shape[1]), wrap=True)
    within = max(_angle(np.array([a for a, _ in p]), np.array([b for _, b in p])).max()
                 for (fa, fb), p in pairs.items() if fa == fb)
    seams = {k: _angle(np.array([a for a, _ in p]), np.array([b for _, b in p])).max()
             for k, p in pairs.items() if k[0] != k[1]}
    return seams, within


def test_cross_places_each_face_once_in_a_3x4_grid():
    cube = np.arange(6 * N * N * 2, dtype=np.float32).reshape(6, N, N, 2)
    img = cubemap_to_cross(cube)
    assert img.shape == (*cross_shape(N), 2) == (3 * N, 4 * N, 2)
    assert len(set(CROSS_CELLS)) == 6
    for f, (r, c) in enumerate(CROSS_CELLS):
        np.testing.assert_array_equal(img[r * N:(r + 1) * N, c * N:(c + 1) * N], cube[f])
    mask = cross_mask(N)
    assert mask.sum() == 6 * N * N
    assert np.isnan(img[~mask]).all() and not np.isnan(img[mask]).any()
    names = [name for name, _, _ in face_label_positions(N)]
    assert names == list(FACE_NAMES)


def test_every_seam_in_the_cross_joins_neighbouring_directions():
    seams, within = _seam_angles(texel_directions(N))
    # 4 faces in the band (3 seams + the wrap-around) and +Y / -Y above and below -Z.
    expected = {("-X", "-Z"), ("-Z", "+X"), ("+X", "+Z"), ("+Z", "-X"), ("+Y", "-Z"), ("-Z", "-Y")}
    found = {(FACE_NAMES[a], FACE_NAMES[b]) for a, b in seams}
    assert found == expected
    for (a, b), ang in seams.items():
        # across a seam two texels sit half a texel either side of the edge: never farther apart
        # than two neighbours inside a face (largest at the face centre, about 2/N rad)
        assert ang <= within * 1.0001, f"seam {FACE_NAMES[a]}|{FACE_NAMES[b]}: {np.degrees(ang):.2f} deg"
    assert within < 2.5 / N


def test_smooth_function_is_continuous_across_the_seams():
    d = texel_directions(N)
    a = np.array([0.3, -0.8, 0.5])
    f = np.exp(1.5 * d @ a) + 0.5 * d[..., 0] * d[..., 1]  # smooth, nowhere symmetric about a seam
    img = cubemap_to_cross(f)
    pairs = _neighbour_pairs(img, _face_ids(N), wrap=True)
    jump = {k: max(abs(x - y) for x, y in p) for k, p in pairs.items()}
    within = max(v for (fa, fb), v in jump.items() if fa == fb)
    across = max(v for (fa, fb), v in jump.items() if fa != fb)
    assert across <= within
    assert across > 0  # the function does vary across the seams


@pytest.mark.parametrize("face", range(6))
def test_a_mis_oriented_face_breaks_a_seam(face):
    """The seam check can fail: rotate or mirror one face and some seam tears open."""
    for broken in (np.rot90(texel_directions(N)[face], 1, axes=(0, 1)), texel_directions(N)[face][:, ::-1]):
        cube = texel_directions(N).copy()
        cube[face] = broken
        seams, within = _seam_angles(cube)
        assert max(seams.values()) > 5 * within


def test_cubemap_to_cross_rejects_non_cubemaps():
    with pytest.raises(ValueError, match="cubemap"):
        cubemap_to_cross(np.zeros((5, 4, 4)))
    with pytest.raises(ValueError, match="cubemap"):
        cubemap_to_cross(np.zeros((6, 4, 3)))
