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

    python benchmarks/xml_fidelity.py SCENE.xml [...] [--width 64] [--spp 64] [--repeats 3]
        [--allow-outside]   # for scenes whose meshes live beside their folder (<path value="../..">)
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


def fidelity(path: Path, width: int, spp: int, repeats: int, allow_outside: bool) -> dict[str, float | str]:
    record = load_xml_house(str(path), allow_outside=allow_outside)
    if not record.viewpoints:
        return {"scene": str(path), "error": "no perspective camera"}
    height = max(8, round(width * film_aspect(path, allow_outside)))
    vp = record.viewpoints[0]
    pose = {"origin": list(vp.origin), "target": list(vp.target), "up": list(vp.up), "fov_deg": vp.fov_deg}
    if record.meta.get("up") == "z" or record.meta.get("unit", 1.0) != 1.0:
        return {"scene": str(path), "error": "override turns or scales the scene: compare before overrides"}
    ref = reference_scene(path, width, height, allow_outside)
    ours_means, ref_means, errors, noises = [], [], [], []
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
    error, noise = float(np.median(errors)), float(np.median(noises))
    notes = sorted({n["note"].split(":")[0] for n in record.meta.get("approximated", [])})
    return {"scene": str(path), "shapes": len(record.shapes), "textures": len(record.textures),
            "mean_ratio": float(np.mean(ours_means) / np.mean(ref_means)), "rel_rmse": error, "noise": noise,
            "error_over_noise": error / noise if noise > 0 else float("nan"), "approximated": "; ".join(notes)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", type=Path)
    parser.add_argument("--width", type=int, default=64)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--allow-outside", action="store_true")
    args = parser.parse_args()
    activate(choose_variant("auto"))
    for path in args.scenes:
        try:
            row = fidelity(path, args.width, args.spp, args.repeats, args.allow_outside)
        except Exception as exc:  # one scene's failure is reported, the others still run
            row = {"scene": str(path), "error": " ".join(str(exc).split())}
        print("  ".join(f"{k}={v:.4f}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main()
