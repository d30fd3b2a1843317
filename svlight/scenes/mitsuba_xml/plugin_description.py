"""A shape's BSDF exactly as the author wrote it: a Mitsuba plugin description for the record.

The description is a canonical JSON-able nested dict, the shape ``mi.load_dict`` takes::

    {"type": "twosided", "bsdf_0": {"type": "roughplastic", "alpha": 0.15, "distribution": "ggx",
     "int_ior": 1.5, "nonlinear": true,
     "diffuse_reflectance": {"type": "bitmap", "texture": "<record texture key>", "raw": false,
                             "filter_type": "bilinear", "to_uv": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}}

Values: ``<float>`` / ``<integer>`` / ``<boolean>`` / ``<string>`` as numbers, booleans and
strings; ``<rgb>`` as ``{"type": "rgb", "value": [r, g, b]}``; ``<spectrum>`` as a float
(one value) or ``{"type": "spectrum", "value": [[wavelength, value], ...]}``; nested BSDFs
under ``bsdf_<i>`` in file order (``twosided``, ``blendbsdf`` and ``mask`` read them in that
order). Bitmap textures are the pixels Mitsuba loaded (``mi.traverse``), stored as record
``Texture``s by content hash; their ``to_uv`` is the 3x3 Mitsuba applies, made relative to
the transform already baked into the record's UVs (``baked_to_uv``), so the lookup is the
file's. ``svlight.mitsuba.source_bsdf`` builds the description back into Mitsuba.

Only plugins with a fixture test (tests/test_scenes_mitsuba_xml_bsdf_kinds.py: svlight's
render of a tiny scene against ``mi.load_file``'s) are described; anything else is refused
with the reason (``Refused``) and the caller falls back to svlight's own translation, with a
note the QA report lists.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from svlight.scenes.mitsuba_xml.tree import SceneTree
from svlight.scenes.record import Texture

# Plugins whose description renders as Mitsuba renders the file (each has a fixture test).
DESCRIBED_BSDFS = ("diffuse", "plastic", "roughplastic", "conductor", "roughconductor", "dielectric",
                   "roughdielectric", "thindielectric", "principled", "twosided", "mask", "blendbsdf",
                   "bumpmap", "normalmap", "null")
DESCRIBED_TEXTURES = ("bitmap", "checkerboard")
_VALUE_TAGS = ("float", "integer", "boolean", "string", "rgb", "spectrum")
_BITMAP_FROM_LOAD = ("filename",)  # bitmap properties the stored pixels replace
_TO_UV = "to_uv"


class Refused(ValueError):
    """A BSDF the description cannot hold exactly (the message says which part and why)."""


@dataclass
class Description:
    """A BSDF's plugin description and the textures it references."""

    plugin: dict[str, Any]
    textures: list[Texture] = field(default_factory=list)


def describe_bsdf(mi, element: ET.Element | None, tree: SceneTree,
                  baked_to_uv: np.ndarray | None = None) -> Description:
    """The description of a shape's BSDF element (None: Mitsuba's default, a one-sided diffuse).

    Raises ``Refused`` naming the plugin or property that has no exact description.
    """
    out = Description({"type": "diffuse"})
    if element is None:
        return out
    inverse = np.linalg.inv(baked_to_uv) if baked_to_uv is not None else None
    out.plugin = _object(mi, tree.resolve(element), tree, out, inverse)
    return out


def plugin_types(plugin: dict[str, Any]) -> list[str]:
    """Every plugin type in a description, outermost first (``twosided``, ``roughplastic``, ``bitmap``)."""
    found = [str(plugin.get("type"))]
    for value in plugin.values():
        if isinstance(value, dict) and "type" in value and value["type"] not in ("rgb", "spectrum"):
            found += plugin_types(value)
    return found


def uses_uvs(plugin: dict[str, Any]) -> bool:
    """Whether a description looks anything up by UV (any texture: bitmap, checkerboard)."""
    return any(t in DESCRIBED_TEXTURES for t in plugin_types(plugin))


def _object(mi, el: ET.Element, tree: SceneTree, out: Description, inverse: np.ndarray | None) -> dict[str, Any]:
    kind = el.get("type", "")
    allowed = {"bsdf": DESCRIBED_BSDFS, "texture": DESCRIBED_TEXTURES}.get(el.tag)
    if allowed is None:
        raise Refused(f"<{el.tag}> inside a BSDF")
    if kind not in allowed:
        raise Refused(f"{el.tag} plugin '{kind}' has no fixture test")
    if el.tag == "texture":
        return _texture(mi, el, tree, out, inverse)
    d: dict[str, Any] = {"type": kind}
    nested = 0
    for child in el:
        if child.tag in ("bsdf", "texture", "ref"):
            target = tree.resolve(child)
            name = child.get("name") or target.get("name")
            if not name:  # unnamed nested objects (twosided's, blendbsdf's BSDFs, bumpmap's texture): in file order
                name, nested = f"{target.tag}_{nested}", nested + 1
            d[name] = _object(mi, target, tree, out, inverse)
        elif child.tag in _VALUE_TAGS:
            d[_name(child, kind)] = _value(child, kind)
        else:
            raise Refused(f"<{child.tag} name='{child.get('name')}'> in {kind}")
    return d


def _name(child: ET.Element, kind: str) -> str:
    name = child.get("name")
    if not name:
        raise Refused(f"unnamed <{child.tag}> in {kind}")
    return name


def _value(child: ET.Element, kind: str) -> Any:
    tag, text = child.tag, child.get("value")
    if text is None:
        raise Refused(f"<{tag} name='{child.get('name')}'> in {kind} has no value (a file?)")
    try:
        if tag == "float":
            return float(text)
        if tag == "integer":
            return int(text)
        if tag == "boolean":
            if text.strip().lower() not in ("true", "false"):
                raise ValueError(text)
            return text.strip().lower() == "true"
        if tag == "string":
            return text
        numbers = text.replace(",", " ").split()
        if tag == "rgb":
            rgb = [float(x) for x in numbers]
            if len(rgb) == 1:
                rgb *= 3
            if len(rgb) != 3:
                raise ValueError(text)
            return {"type": "rgb", "value": rgb}
        # spectrum: one value (uniform) or wavelength:value pairs
        if len(numbers) == 1 and ":" not in numbers[0]:
            return float(numbers[0])
        pairs = [[float(a) for a in p.split(":")] for p in numbers]
        if not pairs or any(len(p) != 2 for p in pairs):
            raise ValueError(text)
        return {"type": "spectrum", "value": pairs}
    except ValueError:
        raise Refused(f"<{tag} name='{child.get('name')}' value='{text}'> in {kind} cannot be read") from None


def _texture(mi, el: ET.Element, tree: SceneTree, out: Description, inverse: np.ndarray | None) -> dict[str, Any]:
    """A texture element: its own properties, ``to_uv`` as Mitsuba resolved it, bitmap pixels by hash."""
    kind = el.get("type", "")
    d: dict[str, Any] = {"type": kind}
    for child in el:
        name = child.get("name", "")
        if child.tag == "transform" and name == _TO_UV:
            continue  # read below from the loaded texture: Mitsuba composes its children
        if kind == "bitmap" and name in _BITMAP_FROM_LOAD:
            continue
        if child.tag in ("texture", "ref", "bsdf") or child.tag not in _VALUE_TAGS:
            raise Refused(f"<{child.tag} name='{name}'> in texture '{kind}'")
        d[_name(child, kind)] = _value(child, kind)
    loaded = _load_texture(mi, el, kind)
    params = mi.traverse(loaded)
    to_uv = np.asarray(params[_TO_UV].matrix, np.float64) if _TO_UV in params.keys() else np.eye(3)
    if inverse is not None:
        to_uv = to_uv @ inverse  # the record's UVs are already baked_to_uv applied to Mitsuba's
    if not np.allclose(to_uv, np.eye(3), atol=1e-12):
        d[_TO_UV] = [[float(x) for x in row] for row in to_uv]
    if kind == "bitmap":
        data = np.asarray(params["data"])
        raw = bool(d.get("raw", False))
        try:
            texture = Texture.from_pixels(data, srgb=not raw)
        except ValueError as exc:  # e.g. grey + alpha: two channels, which record textures do not hold
            raise Refused(f"bitmap pixels of shape {data.shape}: {exc}") from None
        if all(t.key != texture.key for t in out.textures):
            out.textures.append(texture)
        d["texture"] = texture.key
    return d


def _load_texture(mi, el: ET.Element, kind: str):
    """The texture element loaded on its own by Mitsuba (its filenames are absolute already)."""
    standalone = ET.Element("texture", {k: v for k, v in el.attrib.items() if k != "id"})
    standalone.set("version", "3.0.0")
    standalone.extend(list(el))
    try:
        return mi.load_string(ET.tostring(standalone, encoding="unicode"))
    except Exception as exc:  # Mitsuba raises RuntimeError with its parser's message
        raise Refused(f"texture '{kind}' could not be loaded on its own: {' '.join(str(exc).split())[:200]}") from None
