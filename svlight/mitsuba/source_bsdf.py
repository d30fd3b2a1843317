"""A shape's source BSDF (the plugin description a Mitsuba XML source carries) -> ``mi.load_dict`` dict.

The description (``svlight.scenes.mitsuba_xml.plugin_description``) is already in
``load_dict``'s shape; what changes on the way back is only what JSON cannot hold:
bitmap textures come from the record's ``Texture`` under their content hash, with the
pixels Mitsuba loaded from the file (8-bit data stays 8-bit, sRGB-decoded at lookup unless
``raw``), ``to_uv`` becomes a ``ScalarTransform3f`` and spectra become (wavelength, value)
pairs. Built textures are shared by every shape of one scene build.
"""

from __future__ import annotations

from typing import Any

import mitsuba as mi
import numpy as np

from svlight.scenes.record import Texture

_FORMATS = {1: "Y", 2: "YA", 3: "RGB", 4: "RGBA"}


def source_bsdf_dict(description: dict[str, Any], textures: dict[str, Texture],
                     cache: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``mi.load_dict`` dict of a plugin description; ``cache`` shares built textures (by JSON)."""
    cache = {} if cache is None else cache
    return _build(description, textures, cache)


def _build(d: dict[str, Any], textures: dict[str, Texture], cache: dict[str, Any]) -> Any:
    kind = d.get("type")
    if kind in ("bitmap", "checkerboard"):
        key = repr(sorted(d.items()))
        if key not in cache:
            cache[key] = mi.load_dict(_texture_dict(d, textures, cache))
        return cache[key]
    if kind == "spectrum":
        return {"type": "spectrum", "value": [(float(w), float(v)) for w, v in d["value"]]}
    if kind == "rgb":
        return {"type": "rgb", "value": [float(c) for c in d["value"]]}
    return {k: (_build(v, textures, cache) if isinstance(v, dict) else v) for k, v in d.items()}


def _texture_dict(d: dict[str, Any], textures: dict[str, Texture], cache: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "to_uv":
            out[k] = mi.ScalarTransform3f(np.asarray(v, np.float64))
        elif k == "texture" and d["type"] == "bitmap":
            out["bitmap"] = _bitmap(v, textures)
        elif isinstance(v, dict):
            out[k] = _build(v, textures, cache)
        else:
            out[k] = v
    return out


def _bitmap(key: str, textures: dict[str, Texture]) -> mi.Bitmap:
    if key not in textures:
        raise ValueError(f"source BSDF texture '{key}' is not in the record")
    texture = textures[key]
    # Writable and contiguous: mi.Bitmap refuses read-only arrays (arrays read back from Zarr are).
    px = np.require(texture.pixels, requirements=("C", "W"))
    bitmap = mi.Bitmap(px, getattr(mi.Bitmap.PixelFormat, _FORMATS[px.shape[2]]))
    bitmap.set_srgb_gamma(bool(texture.srgb) and px.dtype == np.uint8)
    return bitmap
