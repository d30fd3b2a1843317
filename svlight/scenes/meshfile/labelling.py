"""Labels for mesh-file shapes, and the geometry rules for glass: thin panes and windows in walls.

A shape's label is, in order: "window" when a sidecar [[windows]] glob matches; the first
matching sidecar [labels] glob; the word found in its name, then its material's name, then
the stems of its texture files (``svlight.scenes.labels``); "light" for an emitter; the
file stem's word for a file holding one shape; else "other". Globs are ``fnmatch``
patterns, matched case-insensitively against the geometry name, then the material name.

Glass (dielectric) geometry that is a single sheet (thinner than ``SHEET_M``) becomes
``thin_dielectric`` — a closed dielectric needs volume. A sheet of glass standing upright
in a wall (within ``WALL_GAP_M`` of a wall-labelled shape, or of the house's outer
bounding box) and labelled "other" or "wall" becomes a window.
"""

from __future__ import annotations

import fnmatch
from dataclasses import replace
from pathlib import PurePosixPath
from typing import Any

import numpy as np

from svlight.scenes.labels import infer_label
from svlight.scenes.record import Shape

SHEET_M = 0.002  # thickness below which glass is one sheet, not a solid
PANE_M = 0.05  # glass thinner than this (and upright) can be a window pane
WALL_GAP_M = 0.3
UPRIGHT = 0.3  # |normal . up| below this is an upright pane


def glob(pattern: str, text: str | None) -> bool:
    return text is not None and fnmatch.fnmatchcase(text.lower(), pattern.lower())


def first_match(entries: tuple[tuple[str, Any], ...], name: str, material: str | None) -> Any:
    """Value of the first (glob, value) entry matching the name, else the first matching the material."""
    for text in (name, material):
        for pattern, value in entries:
            if glob(pattern, text):
                return value
    return None


def shape_label(name: str, material: str | None, texture_names: tuple[str, ...], emissive: bool,
                window_globs: tuple[str, ...], label_globs: tuple[tuple[str, str], ...],
                file_stem: str | None) -> str:
    """The label of one shape (``file_stem`` only for files holding a single shape)."""
    if first_match(tuple((g, True) for g in window_globs), name, material):
        return "window"
    found = first_match(label_globs, name, material)
    if found:
        return found
    for text in (name, material, *(PurePosixPath(t).stem for t in texture_names)):
        found = infer_label(text)
        if found:
            return found
    if emissive:
        return "light"
    return infer_label(file_stem) or "other"


def thickness_and_normal(vertices: np.ndarray) -> tuple[float, np.ndarray]:
    """Extent along the least-spread principal axis, and that axis (the plane normal of a sheet)."""
    v = np.asarray(vertices, np.float64)
    centred = v - v.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[-1]
    d = centred @ axis
    return float(d.max() - d.min()), axis


def apply_glass_rules(shapes: list[Shape], relabel_allowed: set[str]) -> list[str]:
    """Thin-sheet glass -> thin_dielectric; upright panes in walls -> "window". Returns the new windows' names.

    ``relabel_allowed``: names whose label came from no explicit sidecar rule.
    """
    lo, hi = _bbox([s.vertices for s in shapes])
    walls = [(s.vertices.min(0), s.vertices.max(0)) for s in shapes if s.label == "wall"]
    windows: list[str] = []
    for s in shapes:
        m = s.material
        if m is None or m.kind not in ("dielectric", "thin_dielectric") or len(s.vertices) < 3:
            continue
        thickness, normal = thickness_and_normal(s.vertices)
        if m.kind == "dielectric" and thickness < SHEET_M:
            s.material = replace(m, kind="thin_dielectric")
        if s.name not in relabel_allowed or s.label not in ("other", "wall"):
            continue
        if thickness >= PANE_M or abs(normal[1]) >= UPRIGHT:
            continue
        a, b = s.vertices.min(0), s.vertices.max(0)
        in_wall = any(np.all(a <= wb + WALL_GAP_M) and np.all(b >= wa - WALL_GAP_M) for wa, wb in walls)
        on_boundary = bool(np.any(np.abs(a - lo)[[0, 2]] < WALL_GAP_M) or np.any(np.abs(hi - b)[[0, 2]] < WALL_GAP_M))
        if in_wall or on_boundary:
            s.label = "window"
            windows.append(s.name)
    return windows


def _bbox(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    pts = np.concatenate([np.asarray(a, np.float64) for a in arrays if len(a)]) if arrays else np.zeros((1, 3))
    return pts.min(axis=0), pts.max(axis=0)
