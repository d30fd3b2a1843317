"""House statistics of N procedural houses of a preset, without a full render (docs/scenes.md).

Lists and ingests the houses as the ingest stage does, samples the cameras stage's views per room
with the preset's camera rules (ray casts only) and, unless ``--no-luminance``, renders one small
low-spp view per house (lamps at e = 300) for the median image luminance. Prints the per-source
figures and writes an HTML page with PNG histograms.

    python benchmarks/house_stats.py [--houses 50] [--preset paper] [--out house_stats]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from svlight.pipeline.config import preset_config
from svlight.render.variant import activate, choose_variant
from svlight.report.house_stats import house_stats, summary, write_page
from svlight.scenes.sources import list_houses, load_house


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=50)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--out", default="house_stats")
    ap.add_argument("--no-luminance", action="store_true")
    ap.add_argument("--luminance-width", type=int, default=48)
    ap.add_argument("--luminance-spp", type=int, default=16)
    args = ap.parse_args()
    cfg = preset_config(args.preset, {"scenes": {"source": "procedural", "n_houses": args.houses}})
    activate(choose_variant())
    rng = np.random.default_rng(2019)
    lum = None if args.no_luminance else (args.luminance_width, args.luminance_spp)
    stats, t0 = [], time.perf_counter()
    for ref in list_houses(cfg.scenes):
        record = load_house(ref, cfg.scenes)
        stats.append(house_stats(record, cfg.cameras, rng, cfg.camera_render.width, cfg.camera_render.height, lum))
    print(f"{len(stats)} houses in {time.perf_counter() - t0:.0f} s")
    for source, fig in summary(stats).items():
        print(source, json.dumps(fig, indent=1))
    print("page:", write_page(stats, args.out))


if __name__ == "__main__":
    main()
