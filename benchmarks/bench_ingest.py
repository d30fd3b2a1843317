"""Ingest of a procedural house vs one camera render (the ingest stage's work, in this process).

Ingest = generate the house from its seed, validate it, flatten it (``to_arrays``) and write its
Zarr arrays, as the ingest stage does. It is compared with one camera render of the same house
(the cameras stage's first kept view; scene build included) at a preset's camera resolution and
spp (default: the demo preset's 320x240 at 64 spp; the paper's 640x480 at 512 spp costs ~20x
more). Prints medians over the houses and their ratio, both measured in this run.

    python benchmarks/bench_ingest.py [--houses 5] [--preset demo]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from svlight.pipeline.config import preset_config
from svlight.storage.store import Store
from svlight.mitsuba.camera_render import render_camera
from svlight.placement.viewpoints import objects_in_room, sample_viewpoints, scene_objects
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.sources import list_houses, load_house
from svlight.scenes.validate import validate_record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=5)
    ap.add_argument("--preset", default="demo", help="camera resolution and spp of the render compared with")
    args = ap.parse_args()
    paper = preset_config("paper", {"scenes": {"n_houses": args.houses}})
    rcfg = preset_config(args.preset).camera_render
    activate(choose_variant())
    ingest, render, sizes = [], [], []
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as root:
        store = Store(root)
        for i, ref in enumerate(list_houses(paper.scenes)):
            t0 = time.perf_counter()
            record = load_house(ref, paper.scenes)
            validate_record(record, ref.house_id)
            arrays, attrs = record.to_arrays()
            store.write_arrays(f"ingest/{i}", arrays, attrs, item_arrays=())  # as the ingest stage
            ingest.append(time.perf_counter() - t0)
            sizes.append(sum(a.nbytes for a in arrays.values()))
            t0 = time.perf_counter()
            scene = build_scene(record)
            objects, clear = scene_objects(record)
            room = record.rooms[0]
            poses = [p for p, _ in sample_viewpoints(
                scene, (room.bbox_min, room.bbox_max), rng, 20, width=rcfg.width, height=rcfg.height,
                max_single_surface_fraction=paper.cameras.max_single_surface_fraction,
                min_visible_objects=min(paper.cameras.min_visible_objects, objects_in_room(record, objects, 0)),
                objects=objects, see_through=clear) if p is not None]
            t1 = time.perf_counter()
            render_camera(record, poses[0], width=rcfg.width, height=rcfg.height, spp=rcfg.spp)
            render.append(time.perf_counter() - t1)
            print(f"{ref.house_id}: ingest {ingest[-1]:.2f} s ({sizes[-1] / 1e6:.1f} MB, {len(record.shapes)} shapes, "
                  f"{len(record.textures)} textures), view sampling {t1 - t0:.2f} s, render {render[-1]:.2f} s")
    mi, mr = float(np.median(ingest)), float(np.median(render))
    print(f"median ingest {mi:.2f} s, median render ({rcfg.width}x{rcfg.height}, {rcfg.spp} spp) {mr:.2f} s: "
          f"ingest / render = {mi / mr:.3f}")


if __name__ == "__main__":
    main()
