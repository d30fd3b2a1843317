"""The normalized scene record every scene source is ingested into.

World units are metres, +Y up (docs/conventions.md). A record is a flat list of triangle
meshes ("shapes"), each with a material (default: two-sided diffuse of its reflectance),
optional shading normals and UVs, an optional emitted radiance and a semantic label, plus
the textures its materials use (by content hash), the rooms and any viewpoints the source
supplies.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

LABELS = ("wall", "floor", "ceiling", "window", "door", "furniture", "light", "other")
MATERIAL_KINDS = ("diffuse", "plastic", "principled", "conductor", "dielectric", "thin_dielectric")
MICROFACET_DISTRIBUTIONS = ("ggx", "beckmann")
TEXTURE_KEY_LENGTH = 24


class SceneError(ValueError):
    """A scene source that cannot be turned into a valid record (the message names the file)."""


@dataclass(frozen=True)
class Material:
    """What a source says about a surface's BSDF (``render.scene_builder`` maps it to Mitsuba).

    ``base_color`` (times its texture) is the diffuse albedo (diffuse, plastic), the base
    colour (principled), the specular reflectance or tint of a preset (conductor: use
    (1, 1, 1) for the bare preset) and the transmittance tint (dielectrics: (1, 1, 1) for
    clear glass). Plastic's specular reflectance is ``2 * specular`` (0.5 = Mitsuba's 1.0).
    ``roughness`` 0 selects the smooth plugin.
    """

    kind: str = "diffuse"
    base_color: tuple[float, float, float] = (0.5, 0.5, 0.5)  # linear RGB; diffuse albedo / base colour / tint
    base_color_texture: str | None = None  # key into SceneRecord.textures; multiplies base_color
    roughness: float = 0.5  # perceptual roughness in [0, 1] (GGX alpha = roughness**2)
    metallic: float = 0.0  # principled only
    specular: float = 0.5  # principled / plastic specular amount
    ior: float = 1.5  # plastic / dielectric / thin_dielectric interior IOR
    conductor: str = "none"  # Mitsuba conductor preset ("Al", "Au", ...); "none" = base_color is the reflectance
    opacity: float = 1.0  # alpha; < 1 mixes with a null BSDF (leaves, curtains)
    two_sided: bool = True
    name: str = ""  # the source's material name (labels use it)
    distribution: str = "ggx"  # microfacet distribution of rough plastic / conductor / dielectric

    def __post_init__(self) -> None:
        if self.kind not in MATERIAL_KINDS:
            raise ValueError(f"material kind '{self.kind}' is not one of {', '.join(MATERIAL_KINDS)}")
        if self.distribution not in MICROFACET_DISTRIBUTIONS:
            raise ValueError(f"microfacet distribution '{self.distribution}' is not one of "
                             f"{', '.join(MICROFACET_DISTRIBUTIONS)}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["base_color"] = [float(x) for x in self.base_color]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Material":
        d = dict(d)
        d["base_color"] = tuple(float(x) for x in d.get("base_color", (0.5, 0.5, 0.5)))
        return cls(**d)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function inverted (IEC 61966-2-1), elementwise on values in [0, 1]."""
    x = np.asarray(x, np.float64)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


@dataclass
class Texture:
    """An image a material samples, stored once per record under its content hash."""

    key: str  # sha256 hex prefix of dtype, shape and bytes (Texture.key_of)
    pixels: np.ndarray  # uint8 [H, W, C] sRGB-encoded, or float32 [H, W, C] linear; C in (1, 3, 4); row 0 = top
    srgb: bool = True  # uint8 data is sRGB-encoded (decoded when sampled); False = linear values

    @staticmethod
    def key_of(pixels: np.ndarray, srgb: bool = True) -> str:
        h = hashlib.sha256()
        h.update(f"{pixels.dtype.str}|{tuple(pixels.shape)}|{int(bool(srgb))}|".encode())
        h.update(np.ascontiguousarray(pixels).tobytes())
        return h.hexdigest()[:TEXTURE_KEY_LENGTH]

    @classmethod
    def from_pixels(cls, pixels: np.ndarray, srgb: bool = True) -> "Texture":
        """A texture from uint8 (sRGB or linear) or float (linear) pixels; [H, W] becomes [H, W, 1]."""
        px = np.asarray(pixels)
        if px.ndim == 2:
            px = px[:, :, None]
        if px.ndim != 3 or px.shape[2] not in (1, 3, 4) or px.shape[0] < 1 or px.shape[1] < 1:
            raise ValueError(f"texture pixels must be [H, W, C] with C in 1, 3, 4, got shape {px.shape}")
        if px.dtype != np.uint8:
            px = px.astype(np.float32)
            srgb = False  # float data is linear by contract
        px = np.ascontiguousarray(px)
        return cls(key=cls.key_of(px, srgb), pixels=px, srgb=bool(srgb))

    def linear(self) -> np.ndarray:
        """Linear float32 [H, W, C] values (sRGB decoded for sRGB uint8 data; alpha kept linear)."""
        if self.pixels.dtype != np.uint8:
            return self.pixels.astype(np.float32)
        n = (3 if self.pixels.shape[2] >= 3 else 1) if self.srgb else 0
        out = np.empty(self.pixels.shape, np.float32)
        out[:, :, :n] = _SRGB_LUT[self.pixels[:, :, :n]]
        out[:, :, n:] = _RAW_LUT[self.pixels[:, :, n:]]
        return out

    def linear_mean(self) -> tuple[float, float, float]:
        """Mean linear RGB over the image (a grey texture repeats its one channel)."""
        c = 3 if self.pixels.shape[2] >= 3 else 1
        if self.pixels.dtype == np.uint8:  # per-channel histograms: no float copy of a large image
            lut = _SRGB_LUT if self.srgb else _RAW_LUT
            m = [float(np.bincount(self.pixels[:, :, k].ravel(), minlength=256) @ lut.astype(np.float64))
                 / self.pixels[:, :, k].size for k in range(c)]
        else:
            m = [float(self.pixels[:, :, k].mean(dtype=np.float64)) for k in range(c)]
        return (m[0], m[0], m[0]) if c == 1 else (m[0], m[1], m[2])


def _lut(values: np.ndarray) -> np.ndarray:
    values = values.astype(np.float32)
    values.setflags(write=False)  # shared constants
    return values


_SRGB_LUT = _lut(srgb_to_linear(np.arange(256) / 255.0))
_RAW_LUT = _lut(np.arange(256) / 255.0)


@dataclass
class Shape:
    """One triangle mesh with a material, optional shading normals / UVs and an optional emitter."""

    name: str
    label: str
    vertices: np.ndarray  # float32 [V, 3], world metres, +Y up
    faces: np.ndarray  # int32 [F, 3], indices into this shape's vertices
    reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)  # mean linear RGB diffuse albedo (summaries)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)  # radiance; zero = not an emitter
    room: int = -1  # index into SceneRecord.rooms, -1 when unknown
    normals: np.ndarray | None = None  # float32 [V, 3] unit shading normals, world frame
    uvs: np.ndarray | None = None  # float32 [V, 2] texture coordinates (u right, v up)
    material: Material | None = None  # None = two-sided diffuse of `reflectance`
    emitter_two_sided: bool = False  # emits from both sides (else the side the winding / normal says)
    # The source's own BSDF as a Mitsuba plugin description (Mitsuba XML sources): what the
    # renderer builds when present; ``material`` then serves svlight's own needs only (albedo
    # targets, labels, glass detection). See svlight.scenes.mitsuba_xml.plugin_description.
    source_bsdf: dict[str, Any] | None = None

    @property
    def is_emitter(self) -> bool:
        return max(self.emission) > 0.0

    @property
    def is_window(self) -> bool:
        return self.label == "window"


@dataclass
class Room:
    index: int
    name: str
    bbox_min: tuple[float, float, float]
    bbox_max: tuple[float, float, float]


@dataclass
class Viewpoint:
    """A camera supplied by the source: used as it is by the cameras stage."""

    origin: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_deg: float = 60.0


@dataclass
class SceneRecord:
    house_id: str
    source: str  # "procedural" | "mesh" | "mitsuba_xml"
    shapes: list[Shape]
    rooms: list[Room] = field(default_factory=list)
    viewpoints: list[Viewpoint] = field(default_factory=list)
    environment: dict[str, Any] | None = None  # an environment emitter the source itself carries
    meta: dict[str, Any] = field(default_factory=dict)
    textures: dict[str, Texture] = field(default_factory=dict)  # by Texture.key

    def add_texture(self, texture: Texture) -> str:
        """Store a texture once under its content hash; returns the key."""
        self.textures.setdefault(texture.key, texture)
        return texture.key

    # -- summaries -------------------------------------------------------------
    @property
    def n_faces(self) -> int:
        return int(sum(len(s.faces) for s in self.shapes))

    @property
    def n_vertices(self) -> int:
        return int(sum(len(s.vertices) for s in self.shapes))

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of all non-window geometry."""
        pts = [s.vertices for s in self.shapes if len(s.vertices)]
        allv = np.concatenate(pts) if pts else np.zeros((1, 3), np.float32)
        return allv.min(axis=0), allv.max(axis=0)

    # -- (de)serialization to flat arrays + JSON attributes -----------------------
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Flatten to concatenated arrays (for Zarr) and JSON-able attributes."""
        vcount = np.array([len(s.vertices) for s in self.shapes], np.int64)
        fcount = np.array([len(s.faces) for s in self.shapes], np.int64)
        arrays = {
            "vertices": np.concatenate([s.vertices for s in self.shapes]).astype(np.float32)
            if self.shapes
            else np.zeros((0, 3), np.float32),
            "faces": np.concatenate([s.faces for s in self.shapes]).astype(np.int32)
            if self.shapes
            else np.zeros((0, 3), np.int32),
            "shape_vertex_count": vcount,
            "shape_face_count": fcount,
            "reflectance": np.array([s.reflectance for s in self.shapes], np.float32).reshape(-1, 3),
            "emission": np.array([s.emission for s in self.shapes], np.float32).reshape(-1, 3),
        }
        # Optional per-vertex arrays and textures are written only when present, so records
        # without them (procedural houses) serialize exactly as before.
        for name, width in (("normals", 3), ("uvs", 2)):
            per_shape = [getattr(s, name) for s in self.shapes]
            if any(a is not None for a in per_shape):
                for s, a in zip(self.shapes, per_shape):
                    if a is not None and len(a) != len(s.vertices):
                        raise ValueError(f"shape '{s.name}': {len(a)} {name} for {len(s.vertices)} vertices")
                arrays[f"shape_has_{name}"] = np.array([a is not None for a in per_shape], np.uint8)
                arrays[name] = np.concatenate(
                    [np.asarray(a, np.float32).reshape(-1, width) for a in per_shape if a is not None]
                ).astype(np.float32)
        used = {s.material.base_color_texture for s in self.shapes if s.material is not None} - {None}
        used |= {k for s in self.shapes if s.source_bsdf is not None for k in _description_textures(s.source_bsdf)}
        missing = used - set(self.textures)
        if missing:
            raise ValueError(f"materials reference textures not in the record: {', '.join(sorted(missing))}")
        for key in sorted(self.textures):
            arrays[f"texture_{key}"] = self.textures[key].pixels
        attrs = {
            "house_id": self.house_id,
            "source": self.source,
            "shapes": [_shape_attrs(s) for s in self.shapes],
            "rooms": [
                {"index": r.index, "name": r.name, "bbox_min": list(r.bbox_min), "bbox_max": list(r.bbox_max)}
                for r in self.rooms
            ],
            "viewpoints": [
                {"origin": list(v.origin), "target": list(v.target), "up": list(v.up), "fov_deg": v.fov_deg}
                for v in self.viewpoints
            ],
            "environment": self.environment,
            "meta": self.meta,
        }
        if self.textures:
            attrs["textures"] = [{"key": k, "srgb": self.textures[k].srgb} for k in sorted(self.textures)]
        json.dumps(attrs)  # fail early on anything not JSON-able
        return arrays, attrs

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> "SceneRecord":
        vcount = np.asarray(arrays["shape_vertex_count"])
        fcount = np.asarray(arrays["shape_face_count"])
        voff = np.concatenate([[0], np.cumsum(vcount)])
        foff = np.concatenate([[0], np.cumsum(fcount)])
        verts, faces = np.asarray(arrays["vertices"]), np.asarray(arrays["faces"])
        refl, emis = np.asarray(arrays["reflectance"]), np.asarray(arrays["emission"])
        per_vertex = {name: _split_optional(arrays, name, vcount) for name in ("normals", "uvs")}
        shapes = []
        for i, meta in enumerate(attrs["shapes"]):
            mat = meta.get("material")
            shapes.append(
                Shape(
                    name=meta["name"],
                    label=meta["label"],
                    room=int(meta["room"]),
                    vertices=verts[voff[i] : voff[i + 1]],
                    faces=faces[foff[i] : foff[i + 1]],
                    reflectance=tuple(float(x) for x in refl[i]),
                    emission=tuple(float(x) for x in emis[i]),
                    normals=per_vertex["normals"][i],
                    uvs=per_vertex["uvs"][i],
                    material=Material.from_dict(mat) if mat is not None else None,
                    emitter_two_sided=bool(meta.get("emitter_two_sided", False)),
                    source_bsdf=meta.get("source_bsdf"),
                )
            )
        textures = {}
        for t in attrs.get("textures", []):
            px = np.asarray(arrays[f"texture_{t['key']}"])
            textures[t["key"]] = Texture(key=t["key"], pixels=px, srgb=bool(t["srgb"]))
        rooms = [
            Room(r["index"], r["name"], tuple(r["bbox_min"]), tuple(r["bbox_max"])) for r in attrs.get("rooms", [])
        ]
        vps = [
            Viewpoint(tuple(v["origin"]), tuple(v["target"]), tuple(v["up"]), float(v["fov_deg"]))
            for v in attrs.get("viewpoints", [])
        ]
        return cls(
            house_id=attrs["house_id"],
            source=attrs["source"],
            shapes=shapes,
            rooms=rooms,
            viewpoints=vps,
            environment=attrs.get("environment"),
            meta=attrs.get("meta", {}),
            textures=textures,
        )


def _shape_attrs(s: Shape) -> dict[str, Any]:
    d: dict[str, Any] = {"name": s.name, "label": s.label, "room": s.room}
    if s.material is not None:
        d["material"] = s.material.to_dict()
    if s.emitter_two_sided:
        d["emitter_two_sided"] = True
    if s.source_bsdf is not None:  # only where a source has one: other records serialize as before
        d["source_bsdf"] = s.source_bsdf
    return d


def _description_textures(plugin: dict[str, Any]) -> set[str]:
    """Texture keys a source BSDF description references (bitmaps hold ``"texture": key``)."""
    keys: set[str] = set()
    for value in plugin.values():
        if isinstance(value, dict):
            if value.get("type") == "bitmap" and isinstance(value.get("texture"), str):
                keys.add(value["texture"])
            keys |= _description_textures(value)
    return keys


def _split_optional(arrays: dict[str, np.ndarray], name: str, vcount: np.ndarray) -> list[np.ndarray | None]:
    """Per-shape slices of a concatenated optional per-vertex array (None where a shape has none)."""
    if f"shape_has_{name}" not in arrays:
        return [None] * len(vcount)
    has = np.asarray(arrays[f"shape_has_{name}"]).astype(bool)
    data = np.asarray(arrays[name])
    out: list[np.ndarray | None] = []
    off = 0
    for n, h in zip(vcount, has):
        if h:
            out.append(data[off : off + int(n)])
            off += int(n)
        else:
            out.append(None)
    return out
