"""Fidelity of Mitsuba XML ingest on any scene: svlight's render of the record vs Mitsuba's own load.

For each XML file: ingest it (``load_xml_house``, with its override file if any), render its
first camera from the record with svlight's camera renderer, and render the same camera
from Mitsuba's own load of the same shapes, BSDFs and emitters (the reduced XML svlight
reads, with a box-filtered film of the same size and the ``path`` integrator), svlight once
and Mitsuba twice per repeat with different seeds. Prints, per scene, the ratio of mean
radiance (svlight / Mitsuba, over all renders: per-render means of firefly-heavy scenes
scatter), the per-pixel relative RMSE of svlight vs Mitsuba and of Mitsuba vs Mitsuba (the
noise) as medians over ``--repeats``, their ratio (about 1 when the record renders as the
file does), and what ingest approximated.

    python benchmarks/xml_fidelity.py SCENE.xml [...] [--width 64] [--spp 64] [--repeats 3] [--height H]
        [--allow-outside]   # for scenes whose meshes live beside their folder (<path value="../..">)
        [--translated]      # svlight's own translation of every BSDF instead of the file's (the old renders)
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

import mitsuba as mi
import numpy as np

from svlight.lighting.value import Lighting, own_sky
from svlight.mitsuba.camera_render import render_camera
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.mitsuba_xml import is_mitsuba_plugin, load_xml_house
from svlight.scenes.mitsuba_xml.tree import read_tree, replace_unknown_bsdfs


def reference_scene(path: Path, width: int, height: int, allow_outside: bool) -> mi.Scene:
    """Mitsuba's load of the scene svlight reads: its first sensor with a box-filtered film, path tracing."""
    tree = read_tree(path, allow_outside)
    replace_unknown_bsdfs(tree, lambda name: is_mitsuba_plugin(mi, name))
    sensors = [el for el in tree.root if el.tag == "sensor"]
    for extra in sensors[1:]:
        tree.root.remove(extra)
    film = sensors[0].find("film")
    for c in list(film):
        film.remove(c)
    ET.SubElement(film, "integer", {"name": "width", "value": str(width)})
    ET.SubElement(film, "integer", {"name": "height", "value": str(height)})
    ET.SubElement(film, "rfilter", {"type": "box"})
    ET.SubElement(tree.root, "integrator", {"type": "path", "id": "reference_path"})
    ET.SubElement(sensors[0], "sampler", {"type": "independent"})
    return mi.load_string(tree.text(), optimize=False)


def film_aspect(path: Path, allow_outside: bool) -> float:
    film = next(el for el in read_tree(path, allow_outside).root if el.tag == "sensor").find("film")
    size = {c.get("name"): int(c.get("value")) for c in film if c.tag == "integer"}
    return size.get("height", 576) / size.get("width", 768)  # Mitsuba's hdrfilm defaults


def fidelity(path: Path, width: int, spp: int, repeats: int, allow_outside: bool,
             height: int | None = None, translated: bool = False) -> dict[str, float | str]:
    record = load_xml_house(str(path), allow_outside=allow_outside)
    if translated:  # svlight's own Material of every BSDF, as rendered before source BSDFs were kept
        for s in record.shapes:
            s.source_bsdf = None
    if not record.viewpoints:
        return {"scene": str(path), "error": "no perspective camera"}
    height = height or max(8, round(width * film_aspect(path, allow_outside)))
    vp = record.viewpoints[0]
    pose = {"origin": list(vp.origin), "target": list(vp.target), "up": list(vp.up), "fov_deg": vp.fov_deg}
    if record.meta.get("up") == "z" or record.meta.get("unit", 1.0) != 1.0:
        return {"scene": str(path), "error": "override turns or scales the scene: compare before overrides"}
    ref = reference_scene(path, width, height, allow_outside)
    ours_means, ref_means, errors, noises, medians, seed_medians = [], [], [], [], [], []
    for k in range(repeats):
        a = np.asarray(mi.render(ref, spp=spp, seed=2 * k + 1), np.float64)[..., :3]
        b = np.asarray(mi.render(ref, spp=spp, seed=2 * k + 2), np.float64)[..., :3]
        ours = render_camera(record, pose, width=width, height=height, spp=spp, seed=1000 + k,
                             aov_spp=1, lighting=Lighting(environment=own_sky(record)))["rgb"].astype(np.float64)
        mean = a.mean()
        ours_means.append(ours.mean())
        ref_means += [a.mean(), b.mean()]
        errors.append(np.sqrt(np.mean((ours - a) ** 2)) / mean)
        noises.append(np.sqrt(np.mean((b - a) ** 2)) / mean)
        medians.append(median_pixel_ratio(ours, a, b))
        seed_medians.append(median_pixel_ratio(b, a, b))
    error, noise = float(np.median(errors)), float(np.median(noises))
    notes = sorted({n["note"].split(":")[0] for n in record.meta.get("approximated", [])})
    replaced = sorted({f"{r['bsdf']} ({r['reason']})" for r in record.meta.get("replaced_bsdfs", [])})
    kept = sum(s.source_bsdf is not None for s in record.shapes)
    return {"scene": str(path), "bsdfs": "translated" if translated else "source", "size": f"{width}x{height}",
            "spp": spp, "shapes": len(record.shapes),
            "textures": len(record.textures), "source_bsdfs_kept": f"{kept}/{len(record.shapes)}",
            "mean_ratio": float(np.mean(ours_means) / np.mean(ref_means)),
            "median_pixel_ratio": float(np.median(medians)), "seed_median_pixel_ratio": float(np.median(seed_medians)),
            "rel_rmse": error, "noise": noise,
            "error_over_noise": error / noise if noise > 0 else float("nan"),
            "replaced": "; ".join(replaced) or "none", "approximated": "; ".join(notes) or "none"}


def median_pixel_ratio(ours: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Median over pixels of ours / reference luminance, where the reference varies with the seed.

    Pixels two reference seeds give exactly alike (sky or lamp seen directly, black) say nothing
    of the materials; a window-dominated mean hides interior surfaces, this figure does not.
    """
    lum_o, lum_a = ours.mean(axis=-1), a.mean(axis=-1)
    keep = (lum_a > 0) & np.any(a != b, axis=-1)
    return float(np.median(lum_o[keep] / lum_a[keep])) if keep.any() else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", type=Path)
    parser.add_argument("--width", type=int, default=64)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--height", type=int, default=None, help="default: the film's aspect")
    parser.add_argument("--translated", action="store_true",
                        help="render svlight's translation of every BSDF instead of the file's own (the old way)")
    parser.add_argument("--allow-outside", action="store_true")
    args = parser.parse_args()
    activate(choose_variant("auto"))
    for path in args.scenes:
        try:
            row = fidelity(path, args.width, args.spp, args.repeats, args.allow_outside, args.height, args.translated)
        except Exception as exc:  # one scene's failure is reported, the others still run
            row = {"scene": str(path), "error": " ".join(str(exc).split())}
        print("  ".join(f"{k}={v:.4f}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main()
