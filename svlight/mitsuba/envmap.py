"""Environment emitters from latlong panoramas (windows look out onto these).

A latlong panorama ``[H, W, 3]`` follows ``svlight.geometry.cubemap.latlong_directions``:
pixel (row j, column k) holds the radiance seen along θ = π (j + 0.5)/H from +Y,
φ = 2π (k + 0.5)/W (column 0 looks along -Z, column W/4 along +X).

Mitsuba 3.9's ``envmap`` samples φ at texel centres too but puts row j at θ = π j/(H - 1)
(rows pinned to the poles; measured, and so in its source). Loading a panorama as it is would
stretch it vertically by up to half a pixel, so ``mitsuba_rows`` re-grids it onto 2H + 1
rows at θ = π i/(2H): odd rows are the original pixels, even rows the midpoints between
them. Mitsuba's bilinear lookup then returns every pixel exactly at its centre direction.

Rotation: an ``Environment``'s ``rotation_deg`` turns the panorama about +Y by the right-hand
rule (seen from above, counter-clockwise): what the panorama shows along direction d appears in
the world along R_y(rotation_deg) d, e.g. +X moves to -Z for 90°.
"""

from __future__ import annotations

from typing import Any

import mitsuba as mi
import numpy as np

from svlight.mitsuba.lighting_spec import Environment
from svlight.mitsuba.panorama import read_hdr


def mitsuba_rows(latlong: np.ndarray) -> np.ndarray:
    """Re-grid a pixel-centred latlong ``[H, W, C]`` onto Mitsuba's pole-pinned ``[2H+1, W, C]`` rows."""
    lat = np.asarray(latlong, np.float32)
    h = lat.shape[0]
    out = np.empty((2 * h + 1, *lat.shape[1:]), np.float32)
    out[1::2] = lat
    out[2:-1:2] = 0.5 * (lat[:-1] + lat[1:])
    out[0], out[-1] = lat[0], lat[-1]  # no data at the poles: hold the first/last row
    return out


def rotation_about_up(rotation_deg: float) -> mi.ScalarTransform4f:
    """Rotation about +Y by ``rotation_deg`` (right-hand rule)."""
    return mi.ScalarTransform4f().rotate([0.0, 1.0, 0.0], float(rotation_deg))


def _to_world(environment: Environment) -> mi.ScalarTransform4f:
    """The sky's ``to_world`` 4x4 (world frame, from an ingested source) or its ``rotation_deg``."""
    if environment.to_world is not None:
        return mi.ScalarTransform4f(np.asarray(environment.to_world, np.float64).reshape(4, 4))
    return rotation_about_up(environment.rotation_deg)


def _latlong_emitter(data: np.ndarray, scale: float, to_world: mi.ScalarTransform4f) -> dict[str, Any]:
    data = np.asarray(data, np.float32)
    if data.ndim != 3 or data.shape[2] != 3 or data.shape[0] < 2:
        raise ValueError(f"latlong environment must be [H, W, 3] with H >= 2, got {data.shape}")
    if not np.all(np.isfinite(data)) or data.min() < 0.0:
        raise ValueError("latlong environment holds negative or non-finite radiance")
    return {
        "type": "envmap",
        "bitmap": mi.Bitmap(np.ascontiguousarray(mitsuba_rows(data))),
        "scale": float(scale),
        "to_world": to_world,
    }


def environment_emitter_dict(environment: Environment) -> dict[str, Any]:
    """Mitsuba emitter dict for a sky (``svlight.mitsuba.lighting_spec.Environment``).

    Kinds: ``latlong`` (``data`` [H, W, 3] float, ``rotation_deg`` or ``to_world``, ``scale``);
    ``envmap`` (``path`` to an EXR/HDR file; ``rows == "mitsuba"``: the file's rows are Mitsuba's
    pole-pinned ones, as a Mitsuba XML source's envmap is authored, so it is handed to Mitsuba's
    ``envmap`` as it is; else it is a pixel-centred latlong, re-gridded) and ``constant``
    (``radiance`` times ``scale``), as ingested from Mitsuba XML sources.
    """
    kind = environment.kind
    if kind == "constant":
        if environment.radiance is None:
            raise ValueError("constant environment without a radiance")
        value = [float(c) * environment.scale for c in environment.radiance]
        return {"type": "constant", "radiance": {"type": "rgb", "value": value}}
    if kind == "latlong" and environment.data is not None:
        return _latlong_emitter(environment.data, environment.scale, _to_world(environment))
    if kind == "envmap" and environment.path:
        data = read_hdr(environment.path)
        if environment.rows == "mitsuba":  # a source's own file, read as Mitsuba's envmap reads it
            return {"type": "envmap", "bitmap": mi.Bitmap(np.ascontiguousarray(data)),
                    "scale": float(environment.scale), "to_world": _to_world(environment)}
        return _latlong_emitter(data, environment.scale, _to_world(environment))
    raise ValueError(
        f"unsupported environment {kind!r}: expected 'latlong' (data), 'envmap' (filename) or 'constant' (radiance)"
    )
