"""Mitsuba BSDFs -> record ``Material``s, read from the XML element and the loaded BSDF together.

The element gives the structure and what Mitsuba does not expose after loading (plugin
names, conductor presets, microfacet distributions, plastic's specular reflectance, a
bitmap's ``raw`` flag); ``mi.traverse`` of the loaded BSDF gives the values as Mitsuba
resolved them (spectra to RGB, defaults, IOR names to numbers, texture data).

Mapping: ``twosided`` -> ``two_sided`` (front BSDF kept), ``diffuse``, ``plastic`` /
``roughplastic``, ``principled``, ``conductor`` / ``roughconductor``, ``dielectric`` /
``roughdielectric``, ``thindielectric``, ``mask`` -> ``opacity``, ``null`` -> opacity 0.
Anything else becomes the nearest of those (bump / normal maps: the BSDF under them;
``blendbsdf``: the heavier one; unknown: diffuse of any reflectance found) with a note.
Bitmap textures are stored as ``Texture``s (8-bit data as Mitsuba holds it: raw uint8,
sRGB-decoded unless ``raw``); other textures (checkerboard...) become their mean colour.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from svlight.scenes.mitsuba_xml.tree import SceneTree
from svlight.scenes.record import Material, Texture

_DEFAULT_BETA = "beckmann"  # Mitsuba's default microfacet distribution


@dataclass
class MaterialInfo:
    """A shape's material as read, with its texture, the UV transform to bake and notes."""

    material: Material
    texture: Texture | None = None
    to_uv: np.ndarray | None = None  # 3x3 affine transform Mitsuba applies to UVs before the lookup
    notes: list[str] = field(default_factory=list)

    @functools.cached_property
    def reflectance(self) -> tuple[float, float, float]:
        """Mean linear albedo for summaries: base colour times the texture's mean, in [0, 1]."""
        mean = np.asarray(self.texture.linear_mean() if self.texture is not None else (1.0, 1.0, 1.0))
        rgb = np.clip(np.asarray(self.material.base_color) * mean, 0.0, 1.0)
        return tuple(float(c) for c in rgb)


class _Reader:
    """Values of one loaded BSDF's parameters, by the path of nested BSDFs."""

    def __init__(self, mi, bsdf, tree: SceneTree):
        params = mi.traverse(bsdf)
        self.values = {k: params[k] for k in params.keys()}
        self.tree = tree

    def get(self, key: str) -> Any:
        return self.values.get(key)

    def scalar(self, key: str, default: float) -> float:
        for k in (key, key + ".value"):
            if k in self.values:
                return float(np.mean(np.asarray(self.values[k], np.float64)))
        if key + ".data" in self.values:
            return float(np.mean(_linear(np.asarray(self.values[key + ".data"]), False)))
        return default


def material_of(mi, bsdf, element: ET.Element | None, tree: SceneTree, name: str = "") -> MaterialInfo:
    """The record material of a loaded BSDF and its XML element (None: Mitsuba's default diffuse)."""
    if bsdf is None or element is None:  # Mitsuba's default BSDF: a one-sided grey diffuse
        return MaterialInfo(Material("diffuse", two_sided=False, name=name))
    info = MaterialInfo(Material())
    kw: dict[str, Any] = {"name": name or element.get("id", ""), "two_sided": False}
    _walk(_Reader(mi, bsdf, tree), tree.resolve(element), "", kw, info)
    if not kw.get("name"):
        kw["name"] = name
    info.material = Material(**kw)
    return info


def _child_bsdfs(el: ET.Element, tree: SceneTree) -> list[ET.Element]:
    return [tree.resolve(c) for c in el if c.tag == "bsdf" or (c.tag == "ref" and _is_bsdf(tree, c))]


def _is_bsdf(tree: SceneTree, ref: ET.Element) -> bool:
    target = tree.ids.get(ref.get("id", ""))
    return target is not None and target.tag == "bsdf"


def _prop(el: ET.Element, name: str) -> ET.Element | None:
    for c in el:
        if c.get("name") == name:
            return c
    return None


def _xml_colour(el: ET.Element, name: str, default: float) -> float:
    """A float / rgb property's mean from the XML (for values Mitsuba does not expose)."""
    p = _prop(el, name)
    if p is None or p.get("value") is None:
        return default
    try:
        return float(np.mean([float(x) for x in p.get("value").replace(",", " ").split()]))
    except ValueError:
        return default


def _walk(r: _Reader, el: ET.Element, prefix: str, kw: dict[str, Any], info: MaterialInfo) -> None:
    kind = el.get("type", "")
    if el.get("id") and not kw.get("name"):
        kw["name"] = el.get("id")
    children = _child_bsdfs(el, r.tree)
    if kind == "twosided":
        kw["two_sided"] = True
        if len(children) > 1:
            info.notes.append("twosided with two BSDFs: the front one is used on both sides")
        if children:
            _walk(r, children[0], prefix + "brdf_0.", kw, info)
        return
    if kind == "mask":
        kw["opacity"] = _colour_or_mean(r, el, prefix, "opacity", info, default=0.5)
        if children:
            _walk(r, children[0], prefix + "nested_bsdf.", kw, info)
        return
    if kind in ("bumpmap", "normalmap"):
        info.notes.append(f"{kind} dropped: the BSDF under it is used")
        if children:
            _walk(r, children[0], prefix + "nested_bsdf.", kw, info)
        return
    if kind == "blendbsdf":
        w = r.scalar(prefix + "weight", 0.5)
        k = 1 if w >= 0.5 else 0
        info.notes.append(f"blendbsdf (weight {w:.2f}): only its heavier BSDF is used")
        if len(children) > k:
            _walk(r, children[k], prefix + f"bsdf_{k}.", kw, info)
        return
    if kind == "null":
        kw.update(kind="diffuse", opacity=0.0)
        return
    rough = kind.startswith("rough")
    if kind == "diffuse":
        kw.update(kind="diffuse", base_color=_colour(r, el, prefix, "reflectance", info, 0.5))
    elif kind in ("plastic", "roughplastic"):
        kw.update(kind="plastic", base_color=_colour(r, el, prefix, "diffuse_reflectance", info, 0.5),
                  ior=r.scalar(prefix + "eta", 1.49), specular=_xml_colour(el, "specular_reflectance", 1.0) / 2,
                  roughness=math.sqrt(max(r.scalar(prefix + "alpha", 0.1), 0.0)) if rough else 0.0)
        _distribution(el, kw, rough)
    elif kind in ("principled", "principledthin"):
        eta = r.scalar(prefix + "eta", 1.5)
        kw.update(kind="principled", base_color=_colour(r, el, prefix, "base_color", info, 0.5),
                  roughness=r.scalar(prefix + "roughness", 0.5), metallic=r.scalar(prefix + "metallic", 0.0),
                  specular=((eta - 1) / (eta + 1)) ** 2 / 0.08, ior=eta)
        extra = [k for k in ("clearcoat", "sheen", "spec_trans", "anisotropic", "spec_tint", "flatness")
                 if r.scalar(prefix + k, 0.0) > 0.0]
        if extra or kind == "principledthin":
            info.notes.append(f"{kind}: {', '.join(extra) or 'thin'} not represented")
    elif kind in ("conductor", "roughconductor"):
        _conductor(r, el, prefix, kw, info)
        kw["roughness"] = math.sqrt(max(_alpha(r, prefix), 0.0)) if rough else 0.0
        _distribution(el, kw, rough)
    elif kind in ("dielectric", "roughdielectric", "thindielectric"):
        kw.update(kind="thin_dielectric" if kind == "thindielectric" else "dielectric",
                  ior=r.scalar(prefix + "eta", 1.5046),
                  base_color=_colour(r, el, prefix, "specular_transmittance", info, 1.0),
                  roughness=math.sqrt(max(_alpha(r, prefix), 0.0)) if rough else 0.0)
        _distribution(el, kw, rough)
    else:
        for name in ("reflectance", "diffuse_reflectance", "base_color"):
            if any(k.startswith(prefix + name + ".") for k in r.values):
                kw.update(kind="diffuse", base_color=_colour(r, el, prefix, name, info, 0.5))
                break
        else:
            kw.update(kind="diffuse")
        info.notes.append(f"unsupported BSDF '{kind}': approximated as diffuse")


def _alpha(r: _Reader, prefix: str) -> float:
    if prefix + "alpha_u.value" in r.values or prefix + "alpha_u" in r.values:
        return 0.5 * (r.scalar(prefix + "alpha_u", 0.1) + r.scalar(prefix + "alpha_v", 0.1))
    return r.scalar(prefix + "alpha", 0.1)


def _distribution(el: ET.Element, kw: dict[str, Any], rough: bool) -> None:
    if rough:
        p = _prop(el, "distribution")
        kw["distribution"] = (p.get("value") if p is not None else _DEFAULT_BETA).lower()


def _conductor(r: _Reader, el: ET.Element, prefix: str, kw: dict[str, Any], info: MaterialInfo) -> None:
    tint = _colour(r, el, prefix, "specular_reflectance", info, 1.0)
    preset = _prop(el, "material")
    if preset is not None and preset.get("value", "none") != "none":
        kw.update(kind="conductor", conductor=preset.get("value"), base_color=tint)
        return
    eta, k = r.get(prefix + "eta.value"), r.get(prefix + "k.value")
    if _prop(el, "eta") is None or eta is None or k is None:
        kw.update(kind="conductor", conductor="none", base_color=tint)  # Mitsuba's default: a perfect mirror
        return
    n, kk = (np.broadcast_to(np.asarray(x, np.float64).reshape(-1), 3) for x in (eta, k))
    f0 = ((n - 1) ** 2 + kk**2) / ((n + 1) ** 2 + kk**2)  # reflectance at normal incidence
    kw.update(kind="conductor", conductor="none", base_color=tuple(float(c) for c in np.clip(f0 * tint, 0, 1)))
    info.notes.append("conductor with numeric eta/k: its normal-incidence reflectance is used")


def _texture_element(el: ET.Element, name: str, tree: SceneTree) -> ET.Element | None:
    p = _prop(el, name)
    if p is None:
        return None
    p = tree.resolve(p)
    return p if p.tag == "texture" else None


def _linear(data: np.ndarray, srgb: bool) -> np.ndarray:
    if data.dtype == np.uint8:
        return Texture.from_pixels(data, srgb=srgb).linear()
    return data.astype(np.float32)


def _colour(r: _Reader, el: ET.Element, prefix: str, name: str, info: MaterialInfo,
            default: float) -> tuple[float, float, float]:
    """A colour parameter; a bitmap texture becomes ``info.texture`` (the colour is then white)."""
    key = prefix + name
    if key + ".value" in r.values:
        v = np.asarray(r.values[key + ".value"], np.float64).reshape(-1)
        v = np.repeat(v, 3) if v.size == 1 else v[:3]
        return tuple(float(c) for c in v)
    if key + ".data" in r.values:
        tex_el = _texture_element(el, name, r.tree)
        raw_el = _prop(tex_el, "raw") if tex_el is not None else None
        raw = raw_el is not None and raw_el.get("value", "false").lower() == "true"
        data = np.asarray(r.values[key + ".data"])
        if info.texture is None:
            info.texture = Texture.from_pixels(data, srgb=not raw)
            to_uv = r.get(key + ".to_uv")
            if to_uv is not None:
                m = np.asarray(to_uv.matrix, np.float64)
                if not np.allclose(m, np.eye(3)):
                    info.to_uv = m
            return (1.0, 1.0, 1.0)
        mean = Texture.from_pixels(data, srgb=not raw).linear_mean()
        info.notes.append(f"second texture ('{name}') replaced by its mean colour")
        return mean
    sub = [k for k in r.values if k.startswith(key + ".")]
    if sub:  # a procedural texture: its colours' mean
        vals = [np.asarray(r.values[k], np.float64).reshape(-1) for k in sub if k.endswith(".value")]
        info.notes.append(f"procedural texture '{name}' replaced by its mean colour")
        if vals:
            return tuple(float(c) for c in np.mean([np.broadcast_to(v, 3) for v in vals], axis=0))
    return (default, default, default)


def _colour_or_mean(r: _Reader, el: ET.Element, prefix: str, name: str, info: MaterialInfo, default: float) -> float:
    key = prefix + name
    if key + ".data" in r.values:
        info.notes.append(f"{name} texture replaced by its mean")
    return r.scalar(key, default)
