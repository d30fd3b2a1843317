"""``SceneRecord`` -> Mitsuba scene (in memory, no files).

Every shape becomes an ``mi.Mesh`` with a two-sided diffuse BSDF of its reflectance.
Shapes with emission > 0 (after the per-shape scale) also get an ``area`` emitter; Mitsuba
area emitters are one-sided and emit on the side the face normal points to
(counter-clockwise winding seen from the lit side). Windows are not built at all: they are
open portals onto the environment.

Mitsuba shape ids are ``shape_<record index>`` so that ray hits can be traced back to the
record (``shape_index_from_id``). Scenes load with ``optimize=False``, which keeps renders
bit-identical across processes (DESIGN.md §3).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.render.envmap import environment_emitter_dict
from svlight.render.portal_emitter import with_window_portals
from svlight.scenes.record import SceneRecord, Shape

_SHAPE_PREFIX = "shape_"


def shape_id(index: int) -> str:
    """Mitsuba id of record shape ``index``."""
    return f"{_SHAPE_PREFIX}{index:05d}"


def shape_index_from_id(mitsuba_id: str) -> int:
    """Record shape index of a Mitsuba shape id, -1 for shapes not built from a record."""
    if not mitsuba_id.startswith(_SHAPE_PREFIX):
        return -1
    try:
        return int(mitsuba_id[len(_SHAPE_PREFIX) :])
    except ValueError:
        return -1


def _rgb(value: Iterable[float]) -> dict[str, Any]:
    return {"type": "rgb", "value": [float(c) for c in value]}


def shape_mesh(index: int, shape: Shape, emission: np.ndarray) -> mi.Mesh:
    """One record shape as an ``mi.Mesh`` with its BSDF and, when ``emission`` > 0, an area emitter."""
    vertices = np.asarray(shape.vertices, np.float32).reshape(-1, 3)
    faces = np.asarray(shape.faces).reshape(-1, 3)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"shape {index} ({shape.name!r}): face indices outside its {len(vertices)} vertices")
    if not np.all(np.isfinite(vertices)):
        raise ValueError(f"shape {index} ({shape.name!r}): non-finite vertex positions")
    props = mi.Properties()
    diffuse = {"type": "diffuse", "reflectance": _rgb(shape.reflectance)}
    props["bsdf"] = mi.load_dict({"type": "twosided", "bsdf": diffuse})
    if np.max(emission) > 0.0:
        props["emitter"] = mi.load_dict({"type": "area", "radiance": _rgb(emission)})
    mesh = mi.Mesh(
        shape_id(index), len(vertices), len(faces), has_vertex_normals=False, has_vertex_texcoords=False, props=props
    )
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(vertices.ravel())
    params["faces"] = mi.UInt32(faces.astype(np.uint32).ravel())
    params.update()
    return mesh


def mitsuba_scene_dict(
    record: SceneRecord,
    *,
    emission_scale: np.ndarray | None = None,
    removed: Iterable[int] = (),
    environment: dict[str, Any] | None = None,
    integrator: dict[str, Any] | None = None,
    sensors: Sequence[dict[str, Any]] = (),
    portals: bool = False,
) -> dict[str, Any]:
    """The ``mi.load_dict`` dict of a record: meshes, emitters, environment, integrator, sensors.

    ``portals``: the environment is sampled through the record's windows
    (``svlight.render.portal_emitter``; unchanged without windows).

    ``emission_scale`` multiplies each shape's emission (length = number of shapes);
    ``removed`` shape indices are left out entirely; sensors keep their order
    (``mi.render(scene, sensor=i)`` renders ``sensors[i]``).
    """
    n = len(record.shapes)
    scale = np.ones(n) if emission_scale is None else np.asarray(emission_scale, np.float64).reshape(-1)
    if len(scale) != n:
        raise ValueError(f"emission_scale has {len(scale)} entries for {n} shapes")
    dropped = set(int(i) for i in removed)
    scene: dict[str, Any] = {"type": "scene", "integrator": integrator or {"type": "path", "max_depth": -1}}
    for i, shape in enumerate(record.shapes):
        if i in dropped or shape.is_window or len(shape.faces) == 0:
            continue
        scene[shape_id(i)] = shape_mesh(i, shape, np.asarray(shape.emission, np.float64) * scale[i])
    if environment is not None:
        scene["environment"] = environment_emitter_dict(environment)
        if portals:
            scene["environment"] = with_window_portals(scene["environment"], record, dropped)
    for j, sensor in enumerate(sensors):
        scene[f"sensor_{j:03d}"] = sensor
    return scene


def build_scene(
    record: SceneRecord,
    *,
    emission_scale: np.ndarray | None = None,
    removed: Iterable[int] = (),
    environment: dict[str, Any] | None = None,
    integrator: dict[str, Any] | None = None,
    sensors: Sequence[dict[str, Any]] = (),
    portals: bool = False,
) -> mi.Scene:
    """Load ``mitsuba_scene_dict(...)`` with ``optimize=False`` (bit-identical renders)."""
    d = mitsuba_scene_dict(
        record,
        emission_scale=emission_scale,
        removed=removed,
        environment=environment,
        integrator=integrator,
        sensors=sensors,
        portals=portals,
    )
    return mi.load_dict(d, optimize=False)
