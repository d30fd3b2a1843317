"""Exact (noise-free) ray casting against a Mitsuba scene, numpy in and out."""

from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import mitsuba as mi
import numpy as np

from svlight.mitsuba.scene_builder import shape_index_from_id
from svlight.mitsuba.variant import is_jit_variant


@dataclass
class RayHits:
    """First hits of a batch of rays; misses have ``hit`` False, ``t`` inf and ``shape_index`` -1."""

    t: np.ndarray  # float64 [N], distance along the (unit) direction
    hit: np.ndarray  # bool [N]
    shape_index: np.ndarray  # int64 [N], record shape index of the hit shape
    position: np.ndarray  # float64 [N, 3], NaN on a miss
    normal: np.ndarray  # float64 [N, 3], shading normal flipped to face the ray origin; 0 on a miss


def _registry_to_record_index(scene: mi.Scene) -> dict[int, int]:
    ids = np.asarray(dr.reinterpret_array(mi.UInt32, scene.shapes_dr())).reshape(-1)
    return {int(r): shape_index_from_id(s.id()) for r, s in zip(ids, scene.shapes())}


def _cast_jit(scene: mi.Scene, o: np.ndarray, d: np.ndarray):
    ray = mi.Ray3f(mi.Point3f(*(mi.Float(c) for c in o.T)), mi.Vector3f(*(mi.Float(c) for c in d.T)))
    si = scene.ray_intersect(ray)
    valid = np.asarray(si.is_valid(), bool).reshape(-1)
    t = np.asarray(si.t, np.float64).reshape(-1)
    n = np.asarray(si.sh_frame.n, np.float64).reshape(3, -1).T
    reg = np.asarray(dr.reinterpret_array(mi.UInt32, si.shape), np.int64).reshape(-1)
    table = _registry_to_record_index(scene)
    uniq, inverse = np.unique(reg, return_inverse=True)
    index = np.array([table.get(int(r), -1) for r in uniq], np.int64)[inverse]
    return valid, t, n, index


def _cast_scalar(scene: mi.Scene, o: np.ndarray, d: np.ndarray):
    count = len(o)
    valid, t = np.zeros(count, bool), np.full(count, np.inf)
    n, index = np.zeros((count, 3)), np.full(count, -1, np.int64)
    for i in range(count):
        si = scene.ray_intersect(mi.Ray3f(mi.ScalarPoint3f(o[i]), mi.ScalarVector3f(d[i])))
        if si.is_valid():
            valid[i], t[i] = True, float(si.t)
            n[i] = np.asarray(si.sh_frame.n, np.float64)
            index[i] = shape_index_from_id(si.shape.id())
    return valid, t, n, index


def cast_distances(scene: mi.Scene, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the first hit of each ray and whether it hit: ``(t float64 [N], hit bool [N])``, ``t`` inf on a miss.

    The same ``t`` and ``hit`` as ``cast_rays`` (directions normalised the same way), from a
    preliminary intersection only: no surface interaction, normals or shape lookup, which is
    all a depth map needs.
    """
    o, d = _normalised_rays(origins, directions)
    if len(d) == 0:
        return np.zeros(0), np.zeros(0, bool)
    if not is_jit_variant():
        valid, t, _, _ = _cast_scalar(scene, o, d)
        return np.where(valid, t, np.inf), valid
    ray = mi.Ray3f(mi.Point3f(*(mi.Float(c) for c in o.T)), mi.Vector3f(*(mi.Float(c) for c in d.T)))
    pi = scene.ray_intersect_preliminary(ray)
    valid = np.asarray(pi.is_valid(), bool).reshape(-1)
    t = np.asarray(pi.t, np.float64).reshape(-1)
    return np.where(valid, t, np.inf), valid


def _normalised_rays(origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    o = np.asarray(origins, np.float64).reshape(-1, 3)
    d = np.asarray(directions, np.float64).reshape(-1, 3)
    o = np.broadcast_to(o, d.shape) if len(o) == 1 else o
    if o.shape != d.shape:
        raise ValueError(f"{len(o)} origins for {len(d)} directions")
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def cast_rays(scene: mi.Scene, origins: np.ndarray, directions: np.ndarray) -> RayHits:
    """First hit of each ray ``origins[i] + t * directions[i]`` (directions are normalised here)."""
    o, d = _normalised_rays(origins, directions)
    if len(d) == 0:
        return RayHits(np.zeros(0), np.zeros(0, bool), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
    valid, t, n, index = (_cast_jit if is_jit_variant() else _cast_scalar)(scene, o, d)
    t = np.where(valid, t, np.inf)
    n = np.where(valid[:, None], n, 0.0)
    n = np.where((np.sum(n * d, axis=1) > 0.0)[:, None], -n, n)  # two-sided geometry: face the viewer
    position = np.where(valid[:, None], o + np.where(valid, t, 0.0)[:, None] * d, np.nan)
    return RayHits(t=t, hit=valid, shape_index=np.where(valid, index, -1), position=position, normal=n)
