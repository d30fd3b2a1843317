"""Camera render cost of the homes style vs the boxes style at a preset's size (default: demo).

For each of N seeds, one house of each style (the preset's procedural params; the boxes style with
its former 1-4 pieces a room, as the demo built it before the homes style), one
valid view of its first room (the cameras rules of the preset), rendered with scene build
included; styles interleaved so machine load hits both alike. Prints medians and their ratio.

    python benchmarks/bench_homes_render.py [--houses 3] [--preset demo]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from svlight.pipeline.config import preset_config
from svlight.mitsuba.camera_render import render_camera
from svlight.placement.viewpoints import objects_in_room, sample_viewpoints, scene_objects
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.procedural import generate_house
from svlight.scenes.sources import procedural_params


def _view(record, cams, rng, width, height):
    scene = build_scene(record)
    objects, clear = scene_objects(record)
    room = record.rooms[0]
    for pose, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, cams.max_tries, width=width,
                                     height=height, max_single_surface_fraction=cams.max_single_surface_fraction,
                                     min_visible_objects=min(cams.min_visible_objects,
                                                             objects_in_room(record, objects, 0)),
                                     objects=objects, see_through=clear):
        if pose is not None:
            return pose
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=3)
    ap.add_argument("--preset", default="demo")
    args = ap.parse_args()
    cfg = preset_config(args.preset)
    rc = cfg.camera_render
    activate(choose_variant())
    params = procedural_params(cfg.scenes.procedural)
    times: dict[str, list[float]] = {"boxes": [], "homes": []}
    rng = np.random.default_rng(0)
    for seed in range(args.houses):
        for style in ("boxes", "homes"):
            p = params if style == "homes" else dataclasses.replace(params, style="boxes", furniture_per_room=(1, 4))
            record = generate_house(f"{style}{seed}", seed, p)
            pose = _view(record, cfg.cameras, rng, rc.width, rc.height)
            if pose is None:
                print(f"{style} seed {seed}: no valid view in room 0")
                continue
            t0 = time.perf_counter()
            render_camera(record, pose, width=rc.width, height=rc.height, spp=rc.spp, seed=seed)
            times[style].append(time.perf_counter() - t0)
            print(f"{style} seed {seed}: {len(record.shapes)} shapes, render {times[style][-1]:.2f} s")
    mb, mh = float(np.median(times["boxes"])), float(np.median(times["homes"]))
    print(f"median render {rc.width}x{rc.height} {rc.spp} spp: boxes {mb:.2f} s, homes {mh:.2f} s, "
          f"homes / boxes = {mh / mb:.2f}")


if __name__ == "__main__":
    main()
