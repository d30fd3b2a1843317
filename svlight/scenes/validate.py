"""Checks a scene record before it enters the pipeline; failures are one-line ``SceneError``s.

Every message starts with the origin (file path or procedural id) and names the mesh,
so a failed ingest unit tells the user what to fix without a traceback.
"""

from __future__ import annotations

import numpy as np

from svlight.scenes.record import LABELS, SceneError, SceneRecord, Shape

MIN_EXTENT_M = 1.0
MAX_EXTENT_M = 500.0
MAX_HEIGHT_M = 50.0  # a 4 m room in centimetres stays under MAX_EXTENT_M but not under this
ZERO_AREA_M2 = 1e-12  # below this a triangle is degenerate


def one_line(text: str) -> str:
    """Collapse whitespace (newlines from library errors) so messages stay on one line."""
    return " ".join(str(text).split())


def scene_error(origin: str, message: str) -> SceneError:
    """A SceneError whose one-line message starts with the origin."""
    return SceneError(one_line(f"{origin}: {message}"))


def validate_record(record: SceneRecord, origin: str) -> None:
    """Raise SceneError on the first problem that would make the house unusable."""
    if not record.shapes:
        raise scene_error(origin, "empty scene: no meshes")
    seen: set[str] = set()
    for shape in record.shapes:
        if shape.name in seen:
            raise scene_error(origin, f"mesh '{shape.name}' appears twice: shape names must be unique")
        seen.add(shape.name)
        _check_shape(shape, origin)
    if not any(s.is_emitter or s.is_window for s in record.shapes) and not record.environment:
        raise scene_error(origin, "no light: no emitter, no window and no environment emitter")
    hint = str(record.meta.get("unit_hint", "set unit in the sidecar"))  # where this source sets its unit
    lo, hi = record.bbox()
    extent, height = float(np.max(hi - lo)), float(hi[1] - lo[1])
    if extent > MAX_EXTENT_M or height > MAX_HEIGHT_M:
        what = f"largest extent is {extent:.4g} m" if extent > MAX_EXTENT_M else f"height is {height:.4g} m"
        raise scene_error(
            origin,
            f"{what}: looks like centimetres/millimetres — {hint} "
            "(e.g. unit = 0.01 for centimetres)",
        )
    if extent < MIN_EXTENT_M:
        raise scene_error(
            origin, f"largest extent is {extent:.4g} m, too small for a house — {hint.replace('set', 'check', 1)}"
        )


def _check_shape(shape: Shape, origin: str) -> None:
    what = f"mesh '{shape.name}'"
    v, f = np.asarray(shape.vertices), np.asarray(shape.faces)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise scene_error(origin, f"{what} has vertices {v.shape} / faces {f.shape}, expected [V, 3] / [F, 3]")
    if len(f) == 0:
        raise scene_error(origin, f"{what} has no faces")
    if not np.all(np.isfinite(v)):
        bad = int(np.count_nonzero(~np.isfinite(v).all(axis=1)))
        raise scene_error(origin, f"{what} has {bad} NaN/Inf vertices")
    if f.min() < 0 or f.max() >= len(v):
        raise scene_error(
            origin, f"{what} has face indices out of range: [{f.min()}, {f.max()}] for {len(v)} vertices"
        )
    tri = v.astype(np.float64)[f]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not np.any(area > ZERO_AREA_M2):
        raise scene_error(origin, f"{what} is degenerate: all {len(f)} faces have zero area")
    if shape.label not in LABELS:
        raise scene_error(origin, f"{what} has unknown label '{shape.label}' (expected one of {', '.join(LABELS)})")
    refl, emis = np.asarray(shape.reflectance, np.float64), np.asarray(shape.emission, np.float64)
    if refl.shape != (3,) or not np.all(np.isfinite(refl)) or refl.min() < 0 or refl.max() > 1:
        raise scene_error(origin, f"{what} has reflectance {tuple(refl.tolist())} outside [0, 1]")
    if emis.shape != (3,) or not np.all(np.isfinite(emis)) or emis.min() < 0:
        raise scene_error(origin, f"{what} has invalid emission {tuple(emis.tolist())}")
