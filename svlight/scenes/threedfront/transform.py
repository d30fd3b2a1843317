"""Instance transforms of 3D-FRONT room children: world = R(rot) · (scale ⊙ v) + pos.

``rot`` is a unit quaternion written (x, y, z, w), the order the published house files use
(identity = [0, 0, 0, 1]); the 3D-FRONT toolbox applies scale, then rotation, then translation.
"""

from __future__ import annotations

import numpy as np


def quaternion_matrix(q: tuple[float, float, float, float]) -> np.ndarray:
    """The 3x3 rotation of a quaternion (x, y, z, w); normalised first, identity for a zero quaternion."""
    x, y, z, w = (float(c) for c in q)
    n = x * x + y * y + z * z + w * w
    if n < 1e-12:
        return np.eye(3)
    s = 2.0 / n
    return np.array([
        [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
        [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
        [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
    ])


def place_points(points: np.ndarray, pos: np.ndarray, rot: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Model-space points -> world: scaled per axis, rotated, translated."""
    r = quaternion_matrix(tuple(rot))
    return (np.asarray(points, np.float64) * scale) @ r.T + pos


def place_normals(normals: np.ndarray, rot: np.ndarray, scale: np.ndarray) -> np.ndarray | None:
    """Normals under the same transform (inverse-transpose of the scale), unit length; None if degenerate."""
    r = quaternion_matrix(tuple(rot))
    with np.errstate(divide="ignore", invalid="ignore"):
        n = (np.asarray(normals, np.float64) / scale) @ r.T
        length = np.linalg.norm(n, axis=1, keepdims=True)
        if not np.all(length > 0) or not np.all(np.isfinite(n)):
            return None
        return n / length


def flips_winding(scale: np.ndarray) -> bool:
    """A mirroring scale (odd number of negative axes) reverses triangle winding."""
    return bool(np.prod(np.sign(scale)) < 0)
