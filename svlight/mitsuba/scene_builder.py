"""``SceneRecord`` -> Mitsuba scene (in memory, no files).

Every shape becomes an ``mi.Mesh`` (with the record's shading normals and UVs when it has
them) and a BSDF: the source's own when the shape carries one (``source_bsdf``, Mitsuba XML
sources: ``svlight.mitsuba.source_bsdf``), else from its ``Material`` (``material_bsdf_dict``),
else a two-sided diffuse of its reflectance. Shapes with emission > 0 (after the per-shape scale)
also get an ``area`` emitter. Mitsuba area emitters are one-sided: they emit on the side
of the shading normal, which is the face normal (counter-clockwise winding seen from the
lit side) unless the mesh has vertex normals. A shape with ``emitter_two_sided`` gets a
second, reversed copy ``BACK_OFFSET_M`` behind it that emits the other way (Mitsuba has no
two-sided area emitter). Windows are not built: they are open portals onto the environment,
except a window whose material shadow rays pass (thin glass: ``integrators.is_glazing``), which
is the pane in the opening and is rendered as the source modelled it.

BSDFs are built once per scene and distinct description (``BsdfCache``): shapes that share a
material share one Mitsuba BSDF (BSDF plugin loads are most of a scene build: a rough plastic
precomputes its Fresnel tables, ~37 ms on the 2-core machine).
Textures are built once per scene as ``bitmap`` textures: uint8 sRGB data stays uint8
with sRGB decoding at lookup (as Mitsuba stores 8-bit image files), float data is linear.
Record UVs have v up (OBJ); Mitsuba's buffers have v down (row 0 at v = 0), so v is
flipped here.

Mitsuba shape ids are ``shape_<record index>`` (``..._back`` for the reversed copy) so
that ray hits can be traced back to the record (``shape_index_from_id``). Scenes load with
``optimize=False``, which keeps renders bit-identical across processes (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.mitsuba.envmap import environment_emitter_dict
from svlight.mitsuba.integrators import is_glazing
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.portal_emitter import with_window_portals
from svlight.mitsuba.source_bsdf import source_bsdf_dict
from svlight.scenes.record import Material, SceneRecord, Shape, Texture

_SHAPE_PREFIX = "shape_"
_BACK_SUFFIX = "_back"
BACK_OFFSET_M = 1e-3  # well above Mitsuba's ray epsilon at house scale, far below a pixel
NO_CHANGE = Lighting()  # the record's emitters at scale 1, nothing removed, no sky


def shape_id(index: int) -> str:
    """Mitsuba id of record shape ``index``."""
    return f"{_SHAPE_PREFIX}{index:05d}"


def shape_index_from_id(mitsuba_id: str) -> int:
    """Record shape index of a Mitsuba shape id, -1 for shapes not built from a record."""
    if not mitsuba_id.startswith(_SHAPE_PREFIX):
        return -1
    digits = mitsuba_id[len(_SHAPE_PREFIX) :].removesuffix(_BACK_SUFFIX)
    try:
        return int(digits)
    except ValueError:
        return -1


def _rgb(value: Iterable[float]) -> dict[str, Any]:
    return {"type": "rgb", "value": [float(c) for c in value]}


class TextureCache:
    """Mitsuba ``bitmap`` textures of one scene build, made once per (texture, tint)."""

    def __init__(self, textures: dict[str, Texture]):
        self.textures = textures
        self._built: dict[tuple[str, tuple[float, float, float]], Any] = {}
        self.source_cache: dict[str, Any] = {}  # textures of source BSDFs (svlight.mitsuba.source_bsdf)

    def get(self, key: str, tint: tuple[float, float, float]) -> Any:
        tint = tuple(float(c) for c in tint)
        if (key, tint) not in self._built:
            if key not in self.textures:
                raise ValueError(f"texture '{key}' is not in the record")
            self._built[(key, tint)] = mi.load_dict(_bitmap_dict(self.textures[key], tint))
        return self._built[(key, tint)]


class BsdfCache:
    """Mitsuba BSDFs of one scene build, loaded once per distinct ``load_dict`` description.

    A BSDF is a pure function of its parameters, so shapes with equal descriptions can share
    one instance (as references in a Mitsuba XML file do). Objects inside a description
    (built textures, transforms) are keyed by identity: the ``TextureCache`` of the same build
    hands out one object per texture. Each cached description is kept, so no object it holds
    is freed and its identity reused by another while the cache lives.
    """

    def __init__(self) -> None:
        self._built: dict[Any, tuple[Any, dict[str, Any]]] = {}

    def get(self, description: dict[str, Any]) -> Any:
        key = _frozen(description)
        if key not in self._built:
            self._built[key] = (mi.load_dict(description), description)
        return self._built[key][0]


def _frozen(value: Any) -> Any:
    """A hashable key equal for equal descriptions: plain values by value, other objects by identity."""
    if isinstance(value, dict):
        return ("dict", tuple(sorted((str(k), _frozen(v)) for k, v in value.items())))
    if isinstance(value, (list, tuple)):
        return ("seq", tuple(_frozen(v) for v in value))
    if value is None or isinstance(value, (bool, int, float, str)):
        return (type(value).__name__, value)
    return ("object", id(value))


def _bitmap_dict(texture: Texture, tint: tuple[float, float, float]) -> dict[str, Any]:
    px = texture.pixels
    colour = px[:, :, :3] if px.shape[2] >= 3 else px[:, :, :1]  # alpha is not colour
    if px.dtype == np.uint8 and tint == (1.0, 1.0, 1.0):
        fmt = mi.Bitmap.PixelFormat.RGB if colour.shape[2] == 3 else mi.Bitmap.PixelFormat.Y
        # Writable too: mi.Bitmap refuses read-only arrays (PIL-decoded images are read-only).
        bitmap = mi.Bitmap(np.require(colour, requirements=("C", "W")), fmt)
        bitmap.set_srgb_gamma(bool(texture.srgb))
        return {"type": "bitmap", "bitmap": bitmap, "raw": not texture.srgb}
    # A tinted or float texture: the product in linear space, which Mitsuba samples as it is.
    lin = texture.linear()[:, :, : colour.shape[2]]
    if tint != (1.0, 1.0, 1.0):
        lin = np.broadcast_to(lin, (*lin.shape[:2], 3)) * np.asarray(tint, np.float32)
    return {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(lin, np.float32)), "raw": True}


def _colour(material: Material, textures: TextureCache | None) -> Any:
    """``base_color`` times its texture as a Mitsuba texture spec."""
    if material.base_color_texture is None:
        return _rgb(material.base_color)
    if textures is None:
        raise ValueError(f"material '{material.name}' has a texture but the scene has no textures")
    return textures.get(material.base_color_texture, material.base_color)


def material_bsdf_dict(material: Material, textures: TextureCache | None = None) -> dict[str, Any]:
    """The ``mi.load_dict`` dict of a record material (see ``Material`` for the parameter mapping)."""
    colour = _colour(material, textures)
    alpha = float(material.roughness) ** 2
    rough = material.roughness > 0.0
    micro = {"alpha": alpha, "distribution": material.distribution} if rough else {}
    kind = material.kind
    if kind == "diffuse":
        bsdf: dict[str, Any] = {"type": "diffuse", "reflectance": colour}
    elif kind == "plastic":
        bsdf = {"type": "roughplastic" if rough else "plastic", "diffuse_reflectance": colour,
                "int_ior": float(material.ior), "ext_ior": 1.0,
                "specular_reflectance": 2.0 * float(material.specular), **micro}
    elif kind == "principled":
        bsdf = {"type": "principled", "base_color": colour, "roughness": float(material.roughness),
                "metallic": float(material.metallic), "specular": float(material.specular)}
    elif kind == "conductor":
        bsdf = {"type": "roughconductor" if rough else "conductor", "material": material.conductor,
                "specular_reflectance": colour, **micro}
    elif kind == "dielectric":
        bsdf = {"type": "roughdielectric" if rough else "dielectric", "int_ior": float(material.ior),
                "ext_ior": 1.0, "specular_transmittance": colour, **micro}
    else:  # thin_dielectric
        bsdf = {"type": "thindielectric", "int_ior": float(material.ior), "ext_ior": 1.0,
                "specular_transmittance": colour}
    if material.two_sided and kind not in ("dielectric", "thin_dielectric"):  # glass is two-sided already
        bsdf = {"type": "twosided", "bsdf": bsdf}
    if material.opacity < 1.0:
        bsdf = {"type": "mask", "opacity": float(max(material.opacity, 0.0)), "bsdf": bsdf}
    return bsdf


def _shape_bsdf(shape: Shape, textures: TextureCache | None) -> dict[str, Any]:
    if shape.source_bsdf is not None:  # the source's own BSDF, built as the source describes it
        return source_bsdf_dict(shape.source_bsdf, textures.textures if textures else {},
                                textures.source_cache if textures else None)
    if shape.material is None:
        return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": _rgb(shape.reflectance)}}
    return material_bsdf_dict(shape.material, textures)


def shape_mesh(index: int, shape: Shape, emission: np.ndarray, textures: TextureCache | None = None,
               back: bool = False, bsdfs: BsdfCache | None = None) -> mi.Mesh:
    """One record shape as an ``mi.Mesh`` with its BSDF and, when ``emission`` > 0, an area emitter.

    ``back``: the reversed copy of a two-sided emitter, ``BACK_OFFSET_M`` behind the shape.
    ``bsdfs``: the scene build's shared BSDFs (else the shape gets a BSDF of its own).
    """
    vertices = np.asarray(shape.vertices, np.float32).reshape(-1, 3)
    faces = np.asarray(shape.faces).reshape(-1, 3)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"shape {index} ({shape.name!r}): face indices outside its {len(vertices)} vertices")
    if not np.all(np.isfinite(vertices)):
        raise ValueError(f"shape {index} ({shape.name!r}): non-finite vertex positions")
    normals = None if shape.normals is None else np.asarray(shape.normals, np.float32).reshape(-1, 3)
    uvs = None if shape.uvs is None else np.asarray(shape.uvs, np.float32).reshape(-1, 2)
    for name, arr in (("normals", normals), ("uvs", uvs)):
        if arr is not None and (len(arr) != len(vertices) or not np.all(np.isfinite(arr))):
            raise ValueError(f"shape {index} ({shape.name!r}): {name} must be finite, one per vertex")
    if back:
        offset_dir = normals if normals is not None else _vertex_normals(vertices, faces)
        vertices = (vertices - BACK_OFFSET_M * offset_dir).astype(np.float32)
        faces = faces[:, ::-1]
        normals = None if normals is None else -normals
    props = mi.Properties()
    description = _shape_bsdf(shape, textures)
    props["bsdf"] = bsdfs.get(description) if bsdfs is not None else mi.load_dict(description)
    if np.max(emission) > 0.0:
        props["emitter"] = mi.load_dict({"type": "area", "radiance": _rgb(emission)})
    mesh = mi.Mesh(
        shape_id(index) + (_BACK_SUFFIX if back else ""), len(vertices), len(faces),
        has_vertex_normals=normals is not None, has_vertex_texcoords=uvs is not None, props=props,
    )
    params = mi.traverse(mesh)
    # Each buffer is built with the type the variant gives it (mi.Float under the JIT variants,
    # drjit.scalar.ArrayXf under scalar_rgb, where mi.Float is a Python float).
    def put(name: str, values: np.ndarray) -> None:
        params[name] = type(params[name])(values)

    put("vertex_positions", vertices.ravel())
    put("faces", faces.astype(np.uint32).ravel())
    if normals is not None:
        put("vertex_normals", normals.ravel())
    if uvs is not None:
        put("vertex_texcoords", np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=1).astype(np.float32).ravel())
    params.update()
    return mesh


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals from the winding (zero for unused vertices)."""
    v = vertices.astype(np.float64)
    fn = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    acc = np.zeros_like(v)
    for k in range(3):
        np.add.at(acc, faces[:, k], fn)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.where(length > 0, acc / np.maximum(length, 1e-30), 0.0).astype(np.float32)


def mitsuba_scene_dict(
    record: SceneRecord,
    lighting: Lighting = NO_CHANGE,
    integrator: dict[str, Any] | None = None,
    sensors: Sequence[dict[str, Any]] = (),
) -> dict[str, Any]:
    """The ``mi.load_dict`` dict of a record lit by ``lighting``: meshes, emitters, environment,
    integrator, sensors.

    ``lighting`` (``svlight.mitsuba.lighting_spec.Lighting``): its emitter scales multiply each
    shape's emission, removed emitters emit nothing, removed shapes are left out entirely, its
    environment (if any) is the sky, sampled through the record's windows with ``portals``
    (``svlight.mitsuba.portal_emitter``; unchanged without windows). Sensors keep their order
    (``mi.render(scene, sensor=i)`` renders ``sensors[i]``).
    """
    scale = lighting.shape_scales(len(record.shapes))
    dropped = lighting.removed_shapes
    scene: dict[str, Any] = {"type": "scene", "integrator": integrator or {"type": "path", "max_depth": -1}}
    textures = TextureCache(record.textures) if record.textures else None
    bsdfs = BsdfCache()
    for i, shape in enumerate(record.shapes):
        # A window is an opening left out of the render, unless it is the pane in it (thin glass).
        if i in dropped or (shape.is_window and not is_glazing(shape)) or len(shape.faces) == 0:
            continue
        emission = np.asarray(shape.emission, np.float64) * scale[i]
        scene[shape_id(i)] = shape_mesh(i, shape, emission, textures, bsdfs=bsdfs)
        if shape.emitter_two_sided and np.max(emission) > 0.0:
            scene[shape_id(i) + _BACK_SUFFIX] = shape_mesh(i, shape, emission, textures, back=True, bsdfs=bsdfs)
    if lighting.environment is not None:
        scene["environment"] = environment_emitter_dict(lighting.environment)
        if lighting.portals:
            scene["environment"] = with_window_portals(scene["environment"], record, dropped,
                                                       lighting.portal_env_fraction)
    for j, sensor in enumerate(sensors):
        scene[f"sensor_{j:03d}"] = sensor
    return scene


def build_scene(
    record: SceneRecord,
    lighting: Lighting = NO_CHANGE,
    integrator: dict[str, Any] | None = None,
    sensors: Sequence[dict[str, Any]] = (),
) -> mi.Scene:
    """Load ``mitsuba_scene_dict(...)`` with ``optimize=False`` (bit-identical renders).

    ``build_scene(record)`` is the record's geometry with its emitters at scale 1 and no sky (ray
    casting, placement).
    """
    return mi.load_dict(mitsuba_scene_dict(record, lighting, integrator, sensors), optimize=False)
