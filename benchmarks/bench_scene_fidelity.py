"""Fidelity of svlight on public third-party scenes: issue 9's must-hold figures, one block per scene.

    python benchmarks/bench_scene_fidelity.py SCENE [SCENE ...] [--work DIR] [--width 64] [--spp 64]

SCENE is a Mitsuba XML file, a mesh file (OBJ, GLB, ...) or a mesh sidecar (.toml); the scenes
are not in the repository (docs/public_scenes.md says where to get the ones we measured). Each
scene is built by the real pipeline (``svlight build --until probe_sampling``, one house, e = 300
for every light, small images) in ``--work``, then measured:

- ingest: ok, or the failed unit's one-line reason;
- xml camera (XML scenes with a sensor): the ingested record rendered by svlight from the file's
  own camera before any rescaling (with the file's own environment), against ``mi.load_file`` of
  the same file rendered from that camera at the same size and spp with a box pixel filter
  (svlight's; the file's own filter would blur the reference; a file Mitsuba 3 refuses as it is,
  such as a 0.6-era film property, is loaded as svlight reads it, less its render settings:
  ``xml_fidelity.reference_scene``): ratio of mean radiance, median
  pixel ratio (``xml_fidelity.median_pixel_ratio``; a mean is dominated by windows), per-pixel
  relative RMSE, and the same RMSE and median between two Mitsuba renders of different seeds
  (the noise floor), how many shapes render the file's own BSDF and how many were replaced;
- albedo: for each planar textured shape, the camera albedo AOV's mean over it (seen head-on,
  everything else removed) over the texture's mean sampled uniformly over its area x base colour;
- emitters: how many emit into open space (a ray from the emitting side travels >= 5 cm; for
  one-sided emitters the back is not counted);
- luminance: median over the pipeline's camera images of their median luminance, over 0.18;
- placement: cameras and kept probes below the floor (a ray straight down, passing through
  the slanted or vertical surfaces it grazes, meets no upward-facing surface) or outside
  (nothing straight above, or fewer than 70 % for cameras / 50 % for probes of 256 rays in all
  directions hit geometry), and kept probes within 5 cm of an emitter — ray casts made here,
  independent of the stages' own rules. Probes sit 10 cm off the surfaces a camera sees, beside
  windows and open fronts: a probe inside an open-front box near its opening sees up to half the
  sphere open (docs/public_scenes.md), hence the lower share for them. Cameras the source
  supplies are reported apart from sampled ones.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
# benchmarks/ is the script's folder, first on sys.path
from xml_fidelity import film_aspect, median_pixel_ratio, reference_scene

MIDDLE_GREY = 0.18
INSIDE_MIN = 0.7  # cameras
PROBE_INSIDE_MIN = 0.5
INSIDE_RAYS = 256
EMITTER_CLEARANCE_M = 0.05
ON_EMITTER_M = 0.05
MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off", ".toml")


def scene_config(scene: Path, args: argparse.Namespace) -> str:
    source = "mitsuba_xml" if scene.suffix.lower() == ".xml" else "mesh"
    return "\n".join([
        "[build]", f"seed = {args.seed}",
        "[scenes]", f'source = "{source}"', f"paths = [{json.dumps(str(scene))}]",
        "[panoramas]", "count = 2", "height = 32", "width = 64",
        "[lights]", "scale_range = [300.0, 300.0]", f"pilot_spp = {args.spp}", f'source_sky = "{args.source_sky}"',
        "[cameras]", f"per_room = {args.per_room}", f"min_headroom_m = {args.min_headroom}",
        f"min_room_area_m2 = {args.min_room_area}",
        "[camera_render]", f"width = {args.width}", f"height = {args.width * 3 // 4}", f"spp = {args.spp}",
    ]) + "\n"


def build(scene: Path, work: Path, args: argparse.Namespace) -> tuple[Path, str]:
    work.mkdir(parents=True, exist_ok=True)
    cfg = work / "config.toml"
    cfg.write_text(scene_config(scene, args))
    root = work / "root"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    res = subprocess.run([sys.executable, "-m", "svlight", "build", str(cfg), "--out", str(root), "--workers", "0",
                          "--until", "probe_sampling"], capture_output=True, text=True, env=env, timeout=3600)
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith(("error:", "FAILED"))]
    return root, f"exit {res.returncode}" + (f" ({errors[0]})" if errors else "")


def rows(root: Path, stage: str, ok_only: bool = True) -> list[dict[str, Any]]:
    from svlight.storage.manifest_query import current_table
    from svlight.storage.store import Store

    if not root.exists():
        return []
    table = current_table(Store(str(root)), stage, ok_only=ok_only)
    return [] if table is None else table.to_pylist()


def load_record(root: Path, row: dict[str, Any]):
    from svlight.storage.store import Store
    from svlight.scenes.record import SceneRecord

    store, rel = Store(str(root)), Store.unit_array_rel("ingest", row["unit_key"])
    return SceneRecord.from_arrays(store.read_arrays(rel), store.read_attrs(rel))


def xml_camera(scene: Path, record, args: argparse.Namespace) -> dict[str, float] | None:
    """svlight's render of the file's first sensor vs Mitsuba's own load of the file."""
    import mitsuba as mi

    from svlight.lighting.value import Lighting, own_sky
    from svlight.mitsuba.camera_render import render_camera

    if scene.suffix.lower() != ".xml" or not record.viewpoints:
        return None
    vp = record.viewpoints[0]
    width, height = args.width, args.width
    wanted = {"res": str(width), "resx": str(width), "resy": str(height), "spp": str(args.xml_spp)}
    declared = set(re.findall(r'<default\s+name="(\w+)"', scene.read_text(errors="replace")))
    params = {k: v for k, v in wanted.items() if k in declared}  # else the file's own film size

    try:
        loaded, source = mi.load_file(str(scene), optimize=False, **params), "load_file"
    except RuntimeError as exc:  # e.g. a 0.6-era film property Mitsuba 3 refuses ("high_quality_edges")
        # Mitsuba's own load of what svlight reads: the file less its render settings, 0.6 names upgraded.
        fw = args.xml_width or args.width
        fh = max(8, round(fw * film_aspect(scene, False)))
        loaded, source = reference_scene(scene, fw, fh, allow_outside=False), f"reduced file ({str(exc)[:60]}...)"
    sensor = _box_filtered(mi, loaded.sensors()[0], args.xml_width)

    def reference(seed: int) -> np.ndarray:
        return np.asarray(mi.render(loaded, sensor=sensor, spp=args.xml_spp, seed=seed), np.float64)[..., :3]

    ref_a, ref_b = reference(1), reference(2)
    h, w = ref_a.shape[:2]
    pose = {"origin": list(vp.origin), "target": list(vp.target), "up": list(vp.up), "fov_deg": vp.fov_deg}
    ours = render_camera(record, pose, width=w, height=h, spp=args.xml_spp, seed=3, aov_spp=1,
                         lighting=Lighting(environment=own_sky(record)))["rgb"]
    ours = np.asarray(ours, np.float64)
    mean = ref_a.mean()
    return {"mean_ratio": float(ours.mean() / mean), "median_pixel_ratio": median_pixel_ratio(ours, ref_a, ref_b),
            "seed_median_pixel_ratio": median_pixel_ratio(ref_b, ref_a, ref_b),
            "rel_rmse": float(np.sqrt(np.mean((ours - ref_a) ** 2)) / mean),
            "noise_rel_rmse": float(np.sqrt(np.mean((ref_b - ref_a) ** 2)) / mean), "size": f"{w}x{h}",
            "reference": source,
            "source_bsdfs_kept": sum(s.source_bsdf is not None for s in record.shapes),
            "replaced_bsdfs": len(record.meta.get("replaced_bsdfs", []))}


def _box_filtered(mi, sensor, width: int | None = None):
    """The file's camera (pose, field of view, film size) with a box pixel filter, as svlight renders.

    A file's own reconstruction filter (cbox: gaussian) spreads each sample over neighbouring
    pixels: it blurs the luminaire's edges and smooths the noise, so against svlight's box-filtered
    renders it would count as a per-pixel error (rel. RMSE 1.4 on cbox at 64x64) what is only the filter.
    """
    params = mi.traverse(sensor)
    w, h = (int(x) for x in sensor.film().size())
    if width:  # the file's film at another size, same aspect (a 1280x720 film is minutes per render on a CPU)
        w, h = int(width), max(8, round(int(width) * h / w))
    to_world = np.array(params["to_world"].matrix, np.float64).reshape(4, 4)
    return mi.load_dict({
        "type": "perspective", "fov_axis": "x", "fov": float(np.ravel(params["x_fov"])[0]),
        "near_clip": float(sensor.near_clip()), "far_clip": float(sensor.far_clip()),
        "to_world": mi.ScalarTransform4f(to_world.tolist()),
        "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
    })


def textured_albedo(record) -> list[tuple[str, float]]:
    """Albedo AOV mean / area-sampled texture mean for planar textured shapes (head-on view)."""
    from svlight.mitsuba.camera_render import render_camera
    from svlight.mitsuba.lighting_spec import Environment, Lighting

    out = []
    for i, s in enumerate(record.shapes):
        m = s.material
        if m is None or m.base_color_texture is None or s.uvs is None:
            continue
        v = s.vertices.astype(np.float64)
        centred = v - v.mean(0)
        _, sv, vt = np.linalg.svd(centred, full_matrices=False)
        if sv[-1] > 1e-3 * sv[0]:
            continue  # not planar: no single head-on view
        normal, extent = vt[-1], float(np.ptp(centred @ vt[0]) + np.ptp(centred @ vt[1]))
        centre = v.mean(0)
        up = vt[0] if abs(vt[0][1]) < 0.9 else vt[1]
        pose = {"origin": list(centre + normal * 4 * extent), "target": list(centre), "up": list(up),
                "fov_deg": 20.0}
        others = [j for j in range(len(record.shapes)) if j != i]
        sky_only = Lighting(removed_shapes=others, environment=Environment(kind="constant", radiance=(1.0, 1.0, 1.0)))
        aov = render_camera(record, pose, width=64, height=64, spp=1, aov_spp=16, lighting=sky_only)["albedo"]
        aov = np.asarray(aov, np.float64).reshape(64, 64, 3)
        covered = aov.sum(-1) > 0
        inner = covered[1:-1, 1:-1] & covered[:-2, 1:-1] & covered[2:, 1:-1] & covered[1:-1, :-2] & covered[1:-1, 2:]
        if inner.sum() < 16:
            continue
        measured = aov[1:-1, 1:-1][inner].mean(0)
        expected = np.asarray(m.base_color) * _area_texture_mean(s, record.textures[m.base_color_texture])
        out.append((s.name, float(np.mean(measured / np.maximum(expected, 1e-9)))))
    return out


def _area_texture_mean(shape, texture, samples: int = 20000) -> np.ndarray:
    rng = np.random.default_rng(0)
    tri = shape.vertices.astype(np.float64)[shape.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    f = rng.choice(len(area), samples, p=area / area.sum())
    r1, r2 = rng.random(samples), rng.random(samples)
    a = 1 - np.sqrt(r1)
    b = np.sqrt(r1) * (1 - r2)
    uv = shape.uvs.astype(np.float64)[shape.faces[f]]
    st = a[:, None] * uv[:, 0] + b[:, None] * uv[:, 1] + (1 - a - b)[:, None] * uv[:, 2]
    lin = texture.linear()
    h, w = lin.shape[:2]
    x = np.floor((st[:, 0] % 1.0) * w).astype(int).clip(0, w - 1)
    y = np.floor((1.0 - st[:, 1] % 1.0) * h).astype(int).clip(0, h - 1)  # v up, row 0 = top
    px = lin[y, x]
    return px[:, :3].mean(0) if px.shape[1] >= 3 else np.repeat(px[:, :1].mean(0), 3)


def emitters_into_open_space(scene_mi, record) -> tuple[int, int]:
    from svlight.mitsuba.raycast import cast_rays
    from svlight.scenes.procedural.walls import face_normals

    good = total = 0
    for s in record.shapes:
        if not s.is_emitter:
            continue
        total += 1
        tri = s.vertices.astype(np.float64)[s.faces]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        n = face_normals(s.vertices, s.faces)
        centres = tri.mean(1)
        sides = [1.0, -1.0] if s.emitter_two_sided else [1.0]
        free = np.zeros(len(tri))
        for side in sides:
            hits = cast_rays(scene_mi, centres + side * 1e-4 * n, side * n)
            free = np.maximum(free, np.where(hits.hit, hits.t, np.inf) >= EMITTER_CLEARANCE_M)
        good += int(np.sum(area * free) >= 0.5 * area.sum())
    return good, total


def placement(scene_mi, record, points: np.ndarray, inside_min: float = INSIDE_MIN) -> dict[str, int]:
    """Points with no upward-facing floor under them, outside the house, or within 5 cm of an emitter."""
    from svlight.mitsuba.raycast import cast_rays

    if len(points) == 0:
        return {"below_floor": 0, "outside": 0, "on_emitter": 0}
    dirs = _sphere(INSIDE_RAYS)
    below = outside = on_emitter = 0
    least_inside = 1.0
    emitters = {i for i, s in enumerate(record.shapes) if s.is_emitter}
    for p in points:
        below += int(not _floor_below(scene_mi, p))
        hits = cast_rays(scene_mi, np.repeat(p[None], len(dirs), 0), dirs)
        above = cast_rays(scene_mi, p[None], np.array([[0.0, 1.0, 0.0]]))
        outside += int(hits.hit.mean() < inside_min or not above.hit[0])
        least_inside = min(least_inside, float(hits.hit.mean()))
        near = hits.hit & (hits.t < ON_EMITTER_M) & np.isin(hits.shape_index, list(emitters))
        on_emitter += int(near.any())
    return {"below_floor": below, "outside": outside, "on_emitter": on_emitter, "least_inside": least_inside}


def _floor_below(scene_mi, point: np.ndarray, max_crossings: int = 8) -> bool:
    """Whether a ray straight down meets an upward-facing surface (through walls it grazes)."""
    from svlight.mitsuba.raycast import cast_rays

    o = np.asarray(point, np.float64).copy()
    for _ in range(max_crossings):
        hit = cast_rays(scene_mi, o[None], np.array([[0.0, -1.0, 0.0]]))
        if not hit.hit[0]:
            return False
        if hit.normal[0][1] > 0.5:  # the shading normal is flipped to face the ray: the top of a surface
            return True
        o = hit.position[0] - np.array([0.0, 1e-4, 0.0])
    return False


def _sphere(count: int) -> np.ndarray:
    i = np.arange(count) + 0.5
    z = 1 - 2 * i / count
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), z, r * np.sin(phi)], axis=1)


def measure(scene: Path, work: Path, args: argparse.Namespace) -> dict[str, Any]:
    from svlight.mitsuba.scene_builder import build_scene

    root, outcome = build(scene, work, args)
    result: dict[str, Any] = {"scene": str(scene), "build": outcome}
    ingest = rows(root, "ingest", ok_only=False)
    if not ingest or ingest[0]["status"] != "ok":
        result["ingest"] = "failed: " + (ingest[0]["error_message"] if ingest else outcome)
        return result
    row = ingest[0]
    record = load_record(root, row)
    result["ingest"] = (f"ok ({row['n_shapes']} shapes, {row['n_emitters']} emitters, {row['n_windows']} windows, "
                        f"{len(record.textures)} textures)")
    result["xml_camera"] = xml_camera(scene, record, args)
    result["albedo"] = textured_albedo(record)
    scene_mi = build_scene(record)
    result["emitters_into_room"] = emitters_into_open_space(scene_mi, record)
    lights = rows(root, "lights")
    if lights:
        result["normalisation"] = lights[0]["normalisation"]
        result["sky"] = lights[0]["sky"]
    images = rows(root, "render_camera")
    if images:
        medians = np.array([r["median_luminance"] for r in images])
        result["median_luminance_over_target"] = float(np.median(medians) / MIDDLE_GREY)
        result["images"] = len(images)
    cams = rows(root, "cameras")
    sampled = [c for c in cams if not c.get("supplied")]
    supplied = [c for c in cams if c.get("supplied")]
    result["cameras"] = {"n": len(sampled), **placement(scene_mi, record, np.array([c["origin"] for c in sampled]))}
    if supplied:
        result["source_cameras"] = {"n": len(supplied),
                                    **placement(scene_mi, record, np.array([c["origin"] for c in supplied]))}
    refused = [c for c in rows(root, "cameras", ok_only=False) if c.get("supplied") and c.get("status") != "ok"]
    if refused:
        result["source_cameras_rejected"] = dict(Counter(str(c.get("reason")) for c in refused))
    samples = [r for r in rows(root, "probe_sampling", ok_only=False) if r.get("probe_id")]
    probes = [r for r in samples if r.get("status") == "ok"]
    result["kept_probes"] = {"n": len(probes),
                             **placement(scene_mi, record, np.array([p["position"] for p in probes]),
                                         PROBE_INSIDE_MIN)}
    reasons = Counter(re.sub(r"[\d.]+", "#", str(r.get("reason"))) for r in samples if r.get("status") != "ok")
    result["rejected_probes"] = dict(reasons)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", type=Path)
    parser.add_argument("--work", type=Path, default=Path("bench_scene_fidelity_work"))
    parser.add_argument("--width", type=int, default=64, help="camera image width (4:3)")
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--xml-spp", type=int, default=256, help="spp of the XML-camera comparison renders")
    parser.add_argument("--xml-width", type=int, default=None,
                        help="width of the XML-camera comparison (default: the file's film, or --width via $res)")
    parser.add_argument("--per-room", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0, help="build.seed: other views, other panoramas, other pilot")
    parser.add_argument("--source-sky", choices=("replace", "keep"), default="replace",
                        help="lights.source_sky (a scene's own sky: replaced through openings, or kept)")
    parser.add_argument("--min-headroom", type=float, default=2.0,
                        help="cameras.min_headroom_m (a Cornell box is 1.99 m high: give 1.5)")
    parser.add_argument("--min-room-area", type=float, default=1.0,
                        help="cameras.min_room_area_m2 (a Cornell box's free floor is under 1 m2: give 0.2)")
    args = parser.parse_args()

    from svlight.mitsuba.variant import activate, choose_variant

    activate(choose_variant("auto"))
    for i, scene in enumerate(args.scenes):
        result = measure(scene.resolve(), args.work / f"{i:02d}_{scene.stem}", args)
        print(json.dumps(result, default=float))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
