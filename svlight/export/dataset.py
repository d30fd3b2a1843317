"""Write a dataset's probes (and their camera images) as EXR files in one of ``FORMATS``.

Layout under the output folder::

    export.json                         format, conventions, and one entry per file written
    <split>/probes/<probe_id>.exr       light as R, G, B, in the format's layout
    <split>/probes/<probe_id>_depth.exr depth in metres as channel Z, same layout (RGB-only readers
                                        such as skylibs' keep working on the light files)
    <split>/probes/<name>.meta.xml      skylibs formats only: the sidecar naming the map's format,
                                        one per EXR, so ``EnvironmentMap(path)`` needs no format
    <split>/images/<image_id>.exr       the camera image, HALF as stored
"""

from __future__ import annotations

import json
from collections import defaultdict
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
from svlight.export.skylibs_meta import write_sidecar

LAYOUTS = {
    "exr-cube": "OpenEXR cube map: faces +X, -X, +Y, -Y, +Z, -Z stacked top to bottom, [6N, N]",
    "exr-latlong": "OpenEXR latitude-longitude map [H, 2H]: row 0 = +Y, centre column = +Z, edges = -Z",
    "skylibs-latlong": "skylibs 'latlong' [H, 2H], pixel centres: row 0 nearest +Y, centre column = -Z, "
                       "three-quarter column = +X, edges = +Z",
    "skylibs-cross": "skylibs 'cube' vertical cross [4N, 3N]: +Y / -X -Z +X / -Y / +Z (+Z turned 180 deg)",
}


def probe_layout(fmt: str, light: np.ndarray, depth: np.ndarray,
                 latlong_height: int) -> tuple[np.ndarray, np.ndarray, str | None]:
    """(rgb, depth, envmap attribute) of one probe's cubemaps in the given format."""
    if fmt == "exr-cube":
        return cube_to_strip(light), cube_to_strip(depth), "cube"
    if fmt == "exr-latlong":
        return cube_to_latlong(light, latlong_height), cube_to_latlong(depth, latlong_height, linear=False), "latlong"
    if fmt == "skylibs-latlong":
        return (cube_to_latlong(light, latlong_height, convention="skylibs"),
                cube_to_latlong(depth, latlong_height, linear=False, convention="skylibs"), None)
    if fmt == "skylibs-cross":
        return cube_to_cross(light), cube_to_cross(depth), None
    raise ValueError(f"unknown export format {fmt!r} (choose from {', '.join(FORMATS)})")


def export_dataset(path: str, fmt: str, out_dir: str, split: str | None = None, limit: int | None = None,
                   latlong_height: int | None = None, log: Callable[[str], Any] = lambda _: None) -> dict[str, Any]:
    """Export the probes of ``split`` (default: every split), at most ``limit`` per split; returns export.json's content.

    The returned document also has ``written``: every file written (root-relative, export.json last),
    the figure a summary should count (an index entry of a probe stands for two or more files).
    """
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
    # Depth is a distance, not a colour: its files carry no colour-space attribute.
    depth_attrs = {"svlight_frame": PROBE_FRAME, "svlight_layout": LAYOUTS[fmt],
                   "svlight_depth": f"channel Z: distance in metres from the probe; no hit = {far} m"}
    attrs = {"svlight_colour_space": COLOUR_SPACE, "svlight_frame": PROBE_FRAME, "svlight_layout": LAYOUTS[fmt],
             "svlight_depth": f"<probe_id>_depth.exr, channel Z: distance in metres from the probe; no hit = {far} m"}
    sidecar = {"skylibs-latlong": "latlong", "skylibs-cross": "cube"}.get(fmt)
    entries: list[dict[str, Any]] = []
    written: list[str] = []

    def put(rel: str, image: np.ndarray, file_attrs: dict[str, str], envmap: str | None = None) -> None:
        write_exr(out / rel, image, envmap=envmap, attrs=file_attrs)
        written.append(rel)
        if sidecar is not None and "/probes/" in rel:
            written.append(str(write_sidecar(out / rel, sidecar).relative_to(out)))
    for s in ([split] if split else list(SPLITS)):
        probes = ds.probes(s).sort_by("index").to_pylist()
        if limit is not None:
            probes = probes[:limit]
        if not probes:
            log(f"{s}: no probes")
            continue
        ds.probe_cubes(s, [probes[0]["index"]])  # a clear error when the dataset has no cubemaps
        group = ds.group(s)
        by_index = {r["index"]: r for r in ds.images_table(s).to_pylist()}
        written_images: set[int] = set()
        per_image: dict[int, list[int]] = defaultdict(list)
        for p in probes:
            per_image[p["image_index"]].append(p["index"])
        cubes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for p in probes:
            if p["index"] not in cubes:  # read the probes of one image together (they sit side by side)
                batch = per_image[p["image_index"]]
                idx = (np.asarray(batch, np.int64),)
                light_b = group["light_cube"].get_orthogonal_selection(idx)
                depth_b = group["depth_cube"].get_orthogonal_selection(idx)
                cubes = {i: (light_b[k], depth_b[k]) for k, i in enumerate(batch)}
            light, depth = cubes[p["index"]]
            height = latlong_height or 2 * light.shape[1]
            rgb, z, envmap = probe_layout(fmt, light, depth, height)
            rel, rel_depth = f"{s}/probes/{p['probe_id']}.exr", f"{s}/probes/{p['probe_id']}_depth.exr"
            ids = {"svlight_probe_id": p["probe_id"], "svlight_image_id": p["image_id"]}
            put(rel, rgb, {**attrs, **ids}, envmap)
            put(rel_depth, z, {**depth_attrs, **ids}, envmap)
            entries.append({"kind": "probe", "file": rel, "depth_file": rel_depth, "probe_id": p["probe_id"],
                            "image_id": p["image_id"], "split": s, "u": p["u"], "v": p["v"],
                            "position": p["position"]})
            if p["image_index"] not in written_images:
                img = by_index[p["image_index"]]
                rel_img = f"{s}/images/{img['image_id']}.exr"
                put(rel_img, np.asarray(group["images"][int(img["index"])]),
                    {"svlight_colour_space": COLOUR_SPACE, "svlight_image_id": img["image_id"],
                     "svlight_fov_deg_horizontal": f"{img['fov_deg']:.6g}"})
                entries.append({"kind": "image", "file": rel_img, "image_id": img["image_id"], "split": s,
                                "fov_deg": img["fov_deg"], "camera_to_world": img["camera_to_world"]})
                written_images.add(p["image_index"])
        log(f"{s}: {len(probes)} probe(s), {len(written_images)} image(s) -> {out / s}")
    doc = {"format": fmt, "layout": LAYOUTS[fmt], "colour_space": COLOUR_SPACE, "frame": PROBE_FRAME,
           "depth_no_hit_m": far, "files": entries}
    out.mkdir(parents=True, exist_ok=True)
    (out / "export.json").write_text(json.dumps(doc, indent=1))
    return {**doc, "written": [*written, "export.json"]}
