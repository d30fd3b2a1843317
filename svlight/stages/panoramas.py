"""panoramas — one unit per pool entry: a sunsky latlong, or a user EXR/HDR file."""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from typing import Any, Iterable

import numpy as np

from svlight.pipeline.config import ConfigError
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.render import PANORAMAS_FIELDS


def _file_digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# Image files of the folder are taken (an 8-bit PNG among them fails visibly); others (README) are not.
IMAGE_SUFFIXES = (".exr", ".hdr", ".pic", ".rgbe", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


def user_files(hdri_dir: str, exclude: list[str]) -> list[str]:
    """Image files of the configured folder, minus the ``exclude`` globs; none when ``hdri_dir`` is empty.

    A folder that is set but missing, or holds no image file, is a config error: silently building a
    sunsky-only pool from a typo'd path is the failure this refuses.
    """
    if not hdri_dir:
        return []
    if not os.path.isdir(hdri_dir):
        raise ConfigError(f"config key 'panoramas.hdri_dir' = {hdri_dir!r}: folder not found")
    names = sorted(n for n in os.listdir(hdri_dir) if not n.startswith(".")
                   and n.lower().endswith(IMAGE_SUFFIXES) and os.path.isfile(os.path.join(hdri_dir, n)))
    if not names:
        raise ConfigError(f"config key 'panoramas.hdri_dir' = {hdri_dir!r}: no panorama files "
                          f"({', '.join(IMAGE_SUFFIXES)}) in the folder")
    return [os.path.join(hdri_dir, n) for n in names if not any(fnmatch.fnmatch(n, pat) for pat in exclude)]


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    cfg = ctx.config.panoramas
    for i in range(cfg.count):
        yield UnitSpec(unit_id=f"sunsky-{i:04d}", params={"kind": "sunsky"})
    for path in user_files(cfg.hdri_dir, cfg.exclude):
        stem = os.path.splitext(os.path.basename(path))[0]
        yield UnitSpec(unit_id=f"file-{stem}", inputs={"file": _file_digest(path)}, params={"kind": "file", "path": path})


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.mitsuba.panorama import read_hdr, resample_latlong, sunsky_panorama
    from svlight.imaging.preview import png_bytes

    cfg = ctx.config.panoramas
    if ctx.params["kind"] == "sunsky":
        latlong, params = sunsky_panorama(
            ctx.rng, height=cfg.height, width=cfg.width, sun_elevation_deg=cfg.sun_elevation_deg,
            turbidity=cfg.turbidity, ground_albedo=cfg.ground_albedo, sun_scale=cfg.sun_scale,
            sky_scale=cfg.sky_scale)
        location = "sunsky"
    else:
        location = ctx.params["path"]
        latlong = resample_latlong(read_hdr(location), cfg.height, cfg.width)
        params = {"file": os.path.basename(location)}
    latlong = np.asarray(latlong, np.float32)
    # float32, not float16: the sun is ~1e5x the sky and would overflow half floats.
    ctx.write_arrays({"latlong": latlong}, {"params": params}, item_arrays=())
    ctx.put_output("preview.png", png_bytes(latlong))
    return [{
        "panorama_id": ctx.unit_id,
        "kind": ctx.params["kind"],
        "location": location,
        "params": json.dumps(params, sort_keys=True),
        "height": int(latlong.shape[0]),
        "width": int(latlong.shape[1]),
        "mean_radiance": float(latlong.mean()),
        "max_radiance": float(latlong.max()),
    }]


STAGE = Stage(
    name="panoramas",
    version=1,
    inputs=(),
    config=("panoramas",),
    unit="pool entry",
    schema=PANORAMAS_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="outdoor HDR latlong panoramas (Mitsuba sunsky + user EXR/HDR files)",
)
