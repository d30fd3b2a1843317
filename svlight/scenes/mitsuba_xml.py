"""Houses from Mitsuba 3 XML scenes, loaded with Mitsuba itself and flattened to meshes.

- Meshes (``obj``, ``ply``, ``serialized``, ``rectangle``, ``cube``…) come from their
  vertex/face buffers, already in world space. ``sphere``, ``disk`` and ``cylinder`` are
  tessellated through their ``to_world``; any other non-mesh shape raises ``SceneError``.
- Reflectance: a diffuse (or twosided diffuse, plastic's diffuse, principled base colour)
  reflectance, constant or the mean of its texture; other BSDFs get 0.5 grey and are
  listed in ``meta["approximated_bsdfs"]``. Emission: an ``area`` emitter's radiance.
- An environment emitter (envmap, constant, sunsky…) becomes ``record.environment``:
  ``{"type", "params": its scalar Mitsuba parameters, "to_world": 4x4 in the world frame}``
  plus ``"radiance"`` (constant) or ``"scale"`` and ``"filename"`` (envmap). Point, spot,
  directional and projector lights cannot be shape emitters and raise ``SceneError``.
- Perspective sensors become viewpoints (``fov_deg`` is the horizontal field of view).
- Labels are inferred from shape ids (``svlight.scenes.labels``), "light" for unnamed
  emitters, else "other"; an id with a "window" token makes a window.

Loading switches Mitsuba to ``scalar_rgb`` and restores the caller's variant after (a
process with no variant yet is left in ``scalar_rgb``); Mitsuba's variant is process-wide,
so do not load XML while another thread of the same process renders.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from svlight.scenes.labels import infer_label
from svlight.scenes.record import SceneRecord, Shape, Viewpoint
from svlight.scenes.validate import scene_error

LOAD_VARIANT = "scalar_rgb"
_TESSELLATED = ("Sphere", "Disk", "Cylinder")
_ENVIRONMENT_TYPES = {
    "EnvironmentMapEmitter": "envmap",
    "ConstantBackgroundEmitter": "constant",
    "SunskyEmitter": "sunsky",
}
_DEFAULT_REFLECTANCE = (0.5, 0.5, 0.5)
# Z-up file frame -> +Y up world: (x, y, z) -> (x, z, -y), a -90° turn about x.
_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def load_xml_house(xml_path: str, house_id: str | None = None, up: str = "y") -> SceneRecord:
    """Load a Mitsuba 3 XML scene as it is; ``up="z"`` for scenes modelled Z-up."""
    import mitsuba as mi  # imported here: scene sources that never touch XML need no Mitsuba

    path = Path(xml_path)
    where = str(path)
    if up not in ("y", "z"):
        raise ValueError(f"up must be 'y' or 'z', not {up!r}")
    if not path.is_file():
        raise scene_error(where, "file not found")
    rot = _Z_TO_Y if up == "z" else np.eye(3)
    with _load_variant(mi):
        try:
            scene = mi.load_file(str(path), optimize=False)
        except Exception as exc:  # Mitsuba raises RuntimeError with its parser's message
            raise scene_error(where, f"Mitsuba could not load it: {exc}") from None
        shapes, approximated = _shapes(mi, scene, where, rot)
        environment = _environment(mi, scene, path, rot)
        viewpoints = _viewpoints(mi, scene, rot)
    meta = {"xml": where, "up": up, "variant": LOAD_VARIANT}
    if approximated:
        meta["approximated_bsdfs"] = approximated
    return SceneRecord(
        house_id=house_id or path.stem,
        source="mitsuba_xml",
        shapes=shapes,
        viewpoints=viewpoints,
        environment=environment,
        meta=meta,
    )


@contextmanager
def _load_variant(mi) -> Iterator[None]:
    """Switch to LOAD_VARIANT and back to the caller's variant.

    Not ``mi.variant_context``: it fails on exit when no variant was set before.
    """
    previous = mi.variant()
    mi.set_variant(LOAD_VARIANT)
    try:
        yield
    finally:
        if previous is not None:
            mi.set_variant(previous)


def referenced_files(xml_path: str | Path) -> list[Path]:
    """Existing files named by ``<string name="filename">`` in the XML (for content digests)."""
    path = Path(xml_path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return []
    found = []
    for el in root.iter("string"):
        if el.get("name") == "filename" and el.get("value"):
            ref = path.parent / el.get("value")
            if ref.is_file() and ref not in found:
                found.append(ref)
    return found


# -- shapes -----------------------------------------------------------------------


def _shapes(mi, scene, where: str, rot: np.ndarray) -> tuple[list[Shape], list[dict[str, str]]]:
    shapes: list[Shape] = []
    approximated: list[dict[str, str]] = []
    used: set[str] = set()
    for i, s in enumerate(scene.shapes()):
        kind = s.class_name()
        name = s.id() or f"{kind.lower()}_{i}"
        base, k = name, 1
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        if s.is_mesh():
            verts = np.array(s.vertex_positions_buffer(), np.float64).reshape(-1, 3)
            faces = np.array(s.faces_buffer(), np.int64).reshape(-1, 3)
            if s.has_flipped_normals():
                faces = faces[:, ::-1]
        elif kind in _TESSELLATED:
            to_world = np.array(mi.traverse(s)["to_world"].matrix, np.float64)
            verts, faces = _tessellate(kind, to_world)
        else:
            raise scene_error(where, f"shape '{name}' ({kind}) is not a mesh and cannot be tessellated")
        reflectance = _bsdf_reflectance(mi, s.bsdf())
        if reflectance is None:
            reflectance = _DEFAULT_REFLECTANCE
            bsdf = s.bsdf()
            approximated.append({"shape": name, "bsdf": bsdf.class_name() if bsdf is not None else "none"})
        emission = _emitter_radiance(mi, s.emitter()) if s.emitter() is not None else (0.0, 0.0, 0.0)
        label = infer_label(name) or ("light" if max(emission) > 0 else "other")
        shapes.append(
            Shape(
                name=name,
                label=label,
                vertices=(verts @ rot.T).astype(np.float32),
                faces=faces.astype(np.int32),
                reflectance=reflectance,
                emission=emission,
            )
        )
    for e in scene.emitters():
        if not e.is_environment() and e.class_name() != "AreaLight":
            raise scene_error(
                where, f"emitter '{e.id() or e.class_name()}' ({e.class_name()}) is not an area light or environment: "
                "it cannot be represented (use an area emitter on a shape)"
            )
    return shapes, approximated


def _tessellate(kind: str, to_world: np.ndarray, n: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of Mitsuba's unit sphere / disk (z = 0, facing +z) / cylinder (z in [0, 1]) in world space."""
    if kind == "Sphere":
        verts, faces = _unit_sphere(n // 2, n)
    elif kind == "Disk":
        verts, faces = _unit_disk(n)
    else:
        verts, faces = _unit_cylinder(n)
    lin = to_world[:3, :3]
    verts = verts @ lin.T + to_world[:3, 3]
    if np.linalg.det(lin) < 0:  # a mirroring transform turns the normals inside out
        faces = faces[:, ::-1]
    return verts, faces


def _unit_sphere(n_theta: int, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0.0, np.pi, n_theta + 1)
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    verts = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    faces = []
    for i in range(n_theta):
        for j in range(n_phi):
            a, b = i * n_phi + j, i * n_phi + (j + 1) % n_phi
            c, d = a + n_phi, b + n_phi
            # Rows run from the +z pole down; (a, c, d) winds counter-clockwise seen from outside.
            faces += [(a, c, d), (a, d, b)]
    faces = np.array(faces, np.int64)
    tri = verts[faces]
    keep = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1) > 1e-12
    return verts, faces[keep]  # drop the zero-area slivers at the poles


def _unit_disk(n: int) -> tuple[np.ndarray, np.ndarray]:
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    verts = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], -1)])
    faces = np.array([(0, 1 + j, 1 + (j + 1) % n) for j in range(n)], np.int64)
    return verts, faces


def _unit_cylinder(n: int) -> tuple[np.ndarray, np.ndarray]:
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], -1)
    verts = np.concatenate([ring, ring + [0.0, 0.0, 1.0]])
    faces = []
    for j in range(n):
        a, b = j, (j + 1) % n
        faces += [(a, b, b + n), (a, b + n, a + n)]
    return verts, np.array(faces, np.int64)


# -- materials and emitters -------------------------------------------------------


def _rgb_of(value: Any) -> tuple[float, float, float]:
    """A constant (float or colour) or a texture tensor's mean as an RGB triple."""
    arr = np.array(value, np.float64)
    if arr.ndim >= 2:  # texture data [H, W, C]
        arr = arr.reshape(-1, arr.shape[-1]).mean(axis=0)
    arr = arr.reshape(-1)
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    return tuple(float(c) for c in arr[:3])


def _find_param(params, suffixes: tuple[str, ...]):
    keys = list(params.keys())
    for suffix in suffixes:
        for key in keys:
            if key == suffix or key.endswith("." + suffix):
                return params[key]
    return None


def _bsdf_reflectance(mi, bsdf) -> tuple[float, float, float] | None:
    if bsdf is None:
        return None
    params = mi.traverse(bsdf)
    value = _find_param(
        params,
        ("reflectance.value", "reflectance.data", "diffuse_reflectance.value", "diffuse_reflectance.data",
         "base_color.value", "base_color.data"),
    )
    if value is None:
        return None
    return tuple(float(np.clip(c, 0.0, 1.0)) for c in _rgb_of(value))


def _emitter_radiance(mi, emitter) -> tuple[float, float, float]:
    value = _find_param(mi.traverse(emitter), ("radiance.value", "radiance.data"))
    return _rgb_of(value) if value is not None else (0.0, 0.0, 0.0)


def _environment(mi, scene, path: Path, rot: np.ndarray) -> dict[str, Any] | None:
    envs = [e for e in scene.emitters() if e.is_environment()]
    if not envs:
        return None
    if len(envs) > 1:
        raise scene_error(str(path), f"{len(envs)} environment emitters: at most one is supported")
    e = envs[0]
    params = mi.traverse(e)
    env: dict[str, Any] = {"type": _ENVIRONMENT_TYPES.get(e.class_name(), e.class_name()), "params": {}}
    to_world = np.eye(4)
    for key in params.keys():
        value = params[key]
        if key == "to_world":
            to_world = np.array(value.matrix, np.float64)
        elif key == "sun_direction" or key.endswith(".data") or key == "data":
            continue  # derived or bulky: the renderer rebuilds them from the rest
        else:
            env["params"][key] = _json_number(value)
    to_world[:3, :] = rot @ to_world[:3, :]  # the emitter turns with the scene
    env["to_world"] = to_world.tolist()
    if env["type"] == "constant" and "radiance.value" in env["params"]:
        env["radiance"] = list(_rgb_of(env["params"]["radiance.value"]))  # the renderer's constant spec
    if env["type"] == "envmap":
        env["scale"] = float(env["params"].get("scale", 1.0))
        filename = _envmap_filename(path)
        if filename is not None:
            env["filename"] = filename
    return env


def _json_number(value: Any) -> float | int | list[float]:
    arr = np.array(value)
    if arr.ndim == 0:
        return int(arr) if np.issubdtype(arr.dtype, np.integer) else float(arr)
    return [float(c) for c in arr.reshape(-1)]


def _envmap_filename(path: Path) -> str | None:
    """The envmap's image path from the XML text (Mitsuba does not expose it after loading)."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return None
    for el in root.iter("emitter"):
        if el.get("type") == "envmap":
            for s in el.iter("string"):
                if s.get("name") == "filename" and s.get("value") and not s.get("value").startswith("$"):
                    return str((path.parent / s.get("value")).resolve())
    return None


def _viewpoints(mi, scene, rot: np.ndarray) -> list[Viewpoint]:
    vps = []
    for sensor in scene.sensors():
        params = mi.traverse(sensor)
        if "x_fov" not in params.keys():
            continue  # not a perspective camera
        m = np.array(sensor.world_transform().matrix, np.float64)
        origin = m[:3, 3]
        forward = m[:3, :3] @ [0.0, 0.0, 1.0]  # Mitsuba cameras look along local +z
        up = m[:3, :3] @ [0.0, 1.0, 0.0]
        forward, up = forward / np.linalg.norm(forward), up / np.linalg.norm(up)
        vps.append(
            Viewpoint(
                origin=tuple(float(c) for c in rot @ origin),
                target=tuple(float(c) for c in rot @ (origin + forward)),
                up=tuple(float(c) for c in rot @ up),
                fov_deg=float(params["x_fov"]),
            )
        )
    return vps
