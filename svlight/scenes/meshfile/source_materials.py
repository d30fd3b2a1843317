"""Source materials -> record materials: MTL statements and glTF metallic-roughness PBR.

MTL (``mtl_material``), in order:
- ``Pr`` / ``Pm`` given (PBR extension): principled, base ``Kd``, roughness ``Pr``, metallic ``Pm``;
- ``illum`` 4, 6, 7 or 9 (refraction): glass — dielectric with ``Ni`` as IOR (1.5 when
  ``Ni`` <= 1); ``thin_dielectric`` for a flat pane (decided by the loader from the geometry);
- ``illum`` 3, 5 or 8 (mirror reflection) with ``Ks`` brighter than ``Kd``: conductor with
  ``Ks`` as its reflectance;
- any ``Ks`` > 0: rough plastic, diffuse ``Kd``, specular amount max(``Ks``);
- else diffuse ``Kd``.
The Phong exponent ``Ns`` gives the roughness (Beckmann alpha = sqrt(2 / (Ns + 2)),
perceptual roughness = sqrt(alpha)). ``map_Kd`` multiplies ``Kd`` (``Kd`` absent = 1);
``d`` < 1 (or ``Tr`` > 0) on a non-glass material is its opacity. ``Ke`` (times the mean of
``map_Ke``; ``Ke`` absent = 1 when only ``map_Ke`` is given) is the emitted radiance.

glTF (``pbr_material``): principled with ``baseColorFactor`` x ``baseColorTexture``,
``metallicFactor`` / ``roughnessFactor`` (glTF defaults 1 and 1), ``doubleSided``;
``KHR_materials_transmission`` >= 0.5 makes glass (IOR from ``KHR_materials_ior``);
``alphaMode`` BLEND makes the base alpha the opacity. Emission = ``emissiveFactor`` x
``KHR_materials_emissive_strength`` x the mean of ``emissiveTexture``. Metallic-roughness,
normal and occlusion textures are not carried (their factors are).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, UnidentifiedImageError

from svlight.scenes.meshfile.mtl import MtlMaterial
from svlight.scenes.record import Material, Texture, srgb_to_linear
from svlight.scenes.validate import scene_error

GLASS_ILLUM = (4, 6, 7, 9)
MIRROR_ILLUM = (3, 5, 8)


@dataclass
class Converted:
    """A record material plus what the shape needs besides it."""

    material: Material
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    texture_names: tuple[str, ...] = ()  # file names the material uses (labels read their stems)
    notes: list[str] = field(default_factory=list)  # what was approximated or dropped
    emitter_two_sided: bool = False  # glTF: a double-sided material emits from both sides
    ambient_light: tuple[float, float, float] | None = None  # MTL Ka > 1 without Ke: a light marked the old way

    @property
    def is_glass(self) -> bool:
        return self.material.kind in ("dielectric", "thin_dielectric")


def load_texture(path: Path, textures: dict[str, Texture]) -> Texture:
    """Decode an image file into a Texture (stored once in ``textures``); SceneError naming the file."""
    try:
        with Image.open(path) as img:
            img.load()
            return add_texture(_pixels(img), textures)
    except FileNotFoundError:
        raise scene_error(str(path), "texture file not found") from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise scene_error(str(path), f"unreadable texture image ({type(exc).__name__}: {exc})") from None


def add_texture(pixels: np.ndarray, textures: dict[str, Texture]) -> Texture:
    tex = Texture.from_pixels(pixels, srgb=pixels.dtype == np.uint8)
    return textures.setdefault(tex.key, tex)


def pil_texture(image: Any, textures: dict[str, Texture]) -> Texture:
    """A Texture from a decoded PIL image (glTF textures trimesh read)."""
    return add_texture(_pixels(image), textures)


def _pixels(img: Any) -> np.ndarray:
    """uint8 [H, W, C] sRGB (C 1, 3 or 4) or float32 linear for HDR / 16-bit images."""
    if img.mode in ("L", "RGB", "RGBA"):
        return np.asarray(img, np.uint8)
    if img.mode in ("LA",):
        return np.asarray(img.convert("RGBA"), np.uint8)
    if img.mode in ("I;16", "I;16B", "I;16L", "I"):
        # 16-bit greyscale: assume sRGB-encoded like 8-bit data, decode to linear float.
        arr = np.asarray(img, np.float64) / (65535.0 if img.mode.startswith("I;16") else max(np.max(img), 1))
        return srgb_to_linear(np.clip(arr, 0.0, 1.0)).astype(np.float32)
    if img.mode == "F":
        return np.asarray(img, np.float32)
    return np.asarray(img.convert("RGBA" if "A" in img.getbands() or "transparency" in img.info else "RGB"),
                      np.uint8)


def roughness_from_phong(ns: float) -> float:
    """Perceptual roughness for a Phong exponent (Beckmann alpha = sqrt(2 / (Ns + 2)))."""
    alpha = np.sqrt(2.0 / (max(float(ns), 0.0) + 2.0))
    return float(np.clip(np.sqrt(alpha), 0.0, 1.0))


def mtl_material(m: MtlMaterial, folder: Path, textures: dict[str, Texture],
                 default_reflectance: tuple[float, float, float]) -> Converted:
    """The record material of one MTL entry (texture paths relative to ``folder``)."""
    notes = [f"{m.name}: {what} ignored" for what in sorted(set(m.ignored) - {"map_Ka"})]
    names: list[str] = []
    tex_key = None
    kd = m.colour("Kd")
    if "map_Kd" in m.maps:
        tex = load_texture(folder / m.maps["map_Kd"], textures)
        tex_key, kd = tex.key, kd if kd is not None else (1.0, 1.0, 1.0)
        names.append(m.maps["map_Kd"])
    base = _clip(kd if kd is not None else default_reflectance)
    ks = m.colour("Ks") or (0.0, 0.0, 0.0)
    illum = int(m.scalar("illum")) if m.scalar("illum") is not None else None
    ns = m.scalar("Ns")
    roughness = roughness_from_phong(ns) if ns is not None else 0.5
    ni = m.scalar("Ni")
    ior = float(ni) if ni is not None and ni > 1.0 else 1.5
    common = dict(name=m.name, base_color=base, base_color_texture=tex_key)
    if m.scalar("Pr") is not None or m.scalar("Pm") is not None:
        material = Material(kind="principled", roughness=_unit(m.scalar("Pr"), 0.5),
                            metallic=_unit(m.scalar("Pm"), 0.0), ior=ior, **common)
    elif illum in GLASS_ILLUM:
        tint = _clip(m.colour("Tf") or (1.0, 1.0, 1.0))
        material = Material(kind="dielectric", name=m.name, base_color=tint, ior=ior,
                            roughness=0.0 if ns is None or ns >= 1000 else roughness)
    elif illum in MIRROR_ILLUM and max(ks) > max(base):
        material = Material(kind="conductor", name=m.name, base_color=_clip(ks), roughness=roughness)
    elif max(ks) > 0.0:
        material = Material(kind="plastic", specular=float(np.clip(max(ks), 0.0, 1.0)), roughness=roughness,
                            ior=ior, **common)
    else:
        material = Material(kind="diffuse", **common)
    if m.opacity < 1.0 and material.kind not in ("dielectric", "thin_dielectric"):
        material = replace(material, opacity=float(np.clip(m.opacity, 0.0, 1.0)))
    emission = m.colour("Ke")
    if "map_Ke" in m.maps:
        tex = load_texture(folder / m.maps["map_Ke"], textures)
        mean = np.asarray(tex.linear_mean())
        emission = tuple(float(x) for x in np.asarray(emission or (1.0, 1.0, 1.0)) * mean)
        names.append(m.maps["map_Ke"])
        notes.append(f"{m.name}: map_Ke reduced to its mean (emitters carry one radiance)")
    emission = tuple(float(max(x, 0.0)) for x in (emission or (0.0, 0.0, 0.0)))
    ka = m.colour("Ka")
    ambient = ka if ka is not None and max(ka) > 1.0 and max(emission) == 0.0 else None
    return Converted(material, emission, tuple(names), notes, ambient_light=ambient)  # type: ignore[arg-type]


def pbr_material(gltf: dict[str, Any] | None, trimesh_material: Any, textures: dict[str, Texture],
                 default_reflectance: tuple[float, float, float]) -> Converted:
    """The record material of one glTF material (``gltf``: its JSON entry when found by name)."""
    mat = trimesh_material
    name = str(getattr(mat, "name", None) or (gltf or {}).get("name") or "")
    pbr = (gltf or {}).get("pbrMetallicRoughness", {})
    ext = (gltf or {}).get("extensions", {})
    notes: list[str] = []
    # The JSON holds the exact factors; trimesh keeps colours as 8-bit values.
    factor = pbr.get("baseColorFactor")
    if factor is None and getattr(mat, "baseColorFactor", None) is not None:
        factor = np.asarray(mat.baseColorFactor, np.float64) / 255.0
    factor = np.asarray(factor if factor is not None else (1.0, 1.0, 1.0, 1.0), np.float64).reshape(-1)
    base = _clip(factor[:3])
    alpha = float(factor[3]) if factor.size > 3 else 1.0
    tex_key = None
    image = getattr(mat, "baseColorTexture", None)
    if image is not None:
        tex_key = pil_texture(image, textures).key
    metallic = _unit(pbr.get("metallicFactor", getattr(mat, "metallicFactor", None)), 1.0)
    roughness = _unit(pbr.get("roughnessFactor", getattr(mat, "roughnessFactor", None)), 1.0)
    two_sided = bool((gltf or {}).get("doubleSided", getattr(mat, "doubleSided", False) or False))
    transmission = float(ext.get("KHR_materials_transmission", {}).get("transmissionFactor", 0.0))
    ior = float(ext.get("KHR_materials_ior", {}).get("ior", 1.5))
    if transmission >= 0.5:
        material = Material(kind="dielectric", name=name, base_color=base, ior=ior if ior > 1.0 else 1.5,
                            roughness=roughness, two_sided=True)
    else:
        material = Material(kind="principled", name=name, base_color=base, base_color_texture=tex_key,
                            metallic=metallic, roughness=roughness, two_sided=two_sided)
        alpha_mode = str((gltf or {}).get("alphaMode", getattr(mat, "alphaMode", None) or "OPAQUE")).upper()
        if alpha_mode == "BLEND" and alpha < 1.0:
            material = replace(material, opacity=float(np.clip(alpha, 0.0, 1.0)))
        elif alpha_mode == "MASK":
            notes.append(f"{name}: alpha mask ignored (opaque)")
    emissive = (gltf or {}).get("emissiveFactor")
    if emissive is None and getattr(mat, "emissiveFactor", None) is not None:
        emissive = np.asarray(mat.emissiveFactor, np.float64).reshape(-1)[:3]
        emissive = emissive / 255.0 if emissive.max() > 1.0 else emissive
    emission = np.asarray(emissive if emissive is not None else (0.0, 0.0, 0.0), np.float64).reshape(-1)[:3]
    emission = emission * float(ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0))
    e_image = getattr(mat, "emissiveTexture", None)
    if e_image is not None and emission.max() > 0:
        emission = emission * np.asarray(pil_texture(e_image, textures).linear_mean())
        notes.append(f"{name}: emissive texture reduced to its mean (emitters carry one radiance)")
    names = tuple(n for n in (gltf or {}).get("_image_names", ()) if n)
    return Converted(material, tuple(float(max(x, 0.0)) for x in emission), names, notes,  # type: ignore[arg-type]
                     emitter_two_sided=two_sided)


def mean_albedo(material: Material, textures: dict[str, Texture]) -> tuple[float, float, float]:
    """The record's summary reflectance: base colour x texture mean (metals too; 0 for glass)."""
    if material.kind in ("dielectric", "thin_dielectric"):
        return (0.0, 0.0, 0.0)
    colour = np.asarray(material.base_color, np.float64)
    if material.base_color_texture is not None:
        colour = colour * np.asarray(textures[material.base_color_texture].linear_mean())
    return _clip(colour)


def _clip(value: Any) -> tuple[float, float, float]:
    arr = np.clip(np.asarray(value, np.float64).reshape(-1)[:3], 0.0, 1.0)
    return tuple(float(x) for x in arr)  # type: ignore[return-value]


def _unit(value: Any, default: float) -> float:
    if value is None:
        return default
    return float(np.clip(float(value), 0.0, 1.0))
