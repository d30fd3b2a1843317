"""Write a dataset's probes (and their camera images) as EXR files in one of ``FORMATS``.

Layout under the output folder::

    export.json                         format, conventions, and one entry per file written
    <split>/probes/<probe_id>.exr       light as R, G, B, in the format's layout
    <split>/probes/<probe_id>_depth.exr depth in metres as channel Z, same layout (RGB-only readers
                                        such as skylibs' keep working on the light files)
    <split>/images/<image_id>.exr       the camera image, HALF as stored
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from svlight.dataset.layout import SPLITS
from svlight.dataset.metadata import COLOUR_SPACE, PROBE_FRAME
from svlight.export import FORMATS
from svlight.export.cross import cube_to_cross
from svlight.export.cube import cube_to_strip
from svlight.export.exr import write_exr
from svlight.export.latlong import cube_to_latlong

LAYOUTS = {
    "exr-cube": "OpenEXR cube map: faces +X, -X, +Y, -Y, +Z, -Z stacked top to bottom, [6N, N]",
    "exr-latlong": "OpenEXR latitude-longitude map [H, 2H]: row 0 = +Y, centre column = +Z, edges = -Z",
    "skylibs-cross": "skylibs 'cube' vertical cross [4N, 3N]: +Y / -X -Z +X / -Y / +Z (+Z turned 180 deg)",
}


def probe_layout(fmt: str, light: np.ndarray, depth: np.ndarray,
                 latlong_height: int) -> tuple[np.ndarray, np.ndarray, str | None]:
    """(rgb, depth, envmap attribute) of one probe's cubemaps in the given format."""
    if fmt == "exr-cube":
        return cube_to_strip(light), cube_to_strip(depth), "cube"
    if fmt == "exr-latlong":
        return cube_to_latlong(light, latlong_height), cube_to_latlong(depth, latlong_height, linear=False), "latlong"
    if fmt == "skylibs-cross":
        return cube_to_cross(light), cube_to_cross(depth), None
    raise ValueError(f"unknown export format {fmt!r} (choose from {', '.join(FORMATS)})")


def export_dataset(path: str, fmt: str, out_dir: str, split: str | None = None, limit: int | None = None,
                   latlong_height: int | None = None, log: Callable[[str], Any] = lambda _: None) -> dict[str, Any]:
    """Export the probes of ``split`` (default: every split), at most ``limit`` per split; returns export.json's content."""
    from svlight.dataset.reader import open_dataset

    if fmt not in FORMATS:
        raise ValueError(f"unknown export format {fmt!r} (choose from {', '.join(FORMATS)})")
    if split is not None and split not in SPLITS:
        raise ValueError(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
    if limit is not None and limit < 0:
        raise ValueError(f"--limit must be >= 0, got {limit}")
    ds = open_dataset(path)
    out = Path(out_dir)
    far = ds.card.get("conventions", {}).get("depth_no_hit_m")
    attrs = {"svlight_colour_space": COLOUR_SPACE, "svlight_frame": PROBE_FRAME, "svlight_layout": LAYOUTS[fmt],
             "svlight_depth": f"<probe_id>_depth.exr, channel Z: distance in metres from the probe; no hit = {far} m"}
    entries: list[dict[str, Any]] = []
    for s in ([split] if split else list(SPLITS)):
        probes = ds.probes(s).sort_by("index").to_pylist()
        if limit is not None:
            probes = probes[:limit]
        images = ds.images_table(s).to_pylist()
        by_index = {r["index"]: r for r in images}
        written_images: set[int] = set()
        for p in probes:
            cubes = ds.probe_cubes(s, [p["index"]])
            light, depth = cubes["light_cube"][0], cubes["depth_cube"][0]
            height = latlong_height or 2 * light.shape[1]
            rgb, z, envmap = probe_layout(fmt, light, depth, height)
            rel, rel_depth = f"{s}/probes/{p['probe_id']}.exr", f"{s}/probes/{p['probe_id']}_depth.exr"
            ids = {"svlight_probe_id": p["probe_id"], "svlight_image_id": p["image_id"]}
            write_exr(out / rel, rgb, envmap=envmap, attrs={**attrs, **ids})
            write_exr(out / rel_depth, z, envmap=envmap, attrs={**attrs, **ids})
            entries.append({"kind": "probe", "file": rel, "depth_file": rel_depth, "probe_id": p["probe_id"],
                            "image_id": p["image_id"], "split": s, "u": p["u"], "v": p["v"],
                            "position": p["position"]})
            if p["image_index"] not in written_images:
                img = by_index[p["image_index"]]
                rel_img = f"{s}/images/{img['image_id']}.exr"
                write_exr(out / rel_img, ds.images(s, [img["index"]])[0].astype(np.float16),
                          attrs={"svlight_colour_space": COLOUR_SPACE, "svlight_image_id": img["image_id"],
                                 "svlight_fov_deg_horizontal": f"{img['fov_deg']:.6g}"})
                entries.append({"kind": "image", "file": rel_img, "image_id": img["image_id"], "split": s,
                                "fov_deg": img["fov_deg"], "camera_to_world": img["camera_to_world"]})
                written_images.add(p["image_index"])
        log(f"{s}: {len(probes)} probe(s), {len(written_images)} image(s) -> {out / s}")
    doc = {"format": fmt, "layout": LAYOUTS[fmt], "colour_space": COLOUR_SPACE, "frame": PROBE_FRAME,
           "depth_no_hit_m": far, "files": entries}
    out.mkdir(parents=True, exist_ok=True)
    (out / "export.json").write_text(json.dumps(doc, indent=1))
    return doc
