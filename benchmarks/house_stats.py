"""House statistics of the houses a config lists, without a full render (docs/scenes.md).

Lists and ingests the houses as the ingest stage does (any source; by default N procedural houses
of a preset), samples the cameras stage's views per room with the config's camera rules (ray casts
only) and, unless ``--no-luminance``, renders one small low-spp view per house (lamps at e = 300)
for the median image luminance. Prints the per-source figures and writes an HTML page with PNG
histograms.

    python benchmarks/house_stats.py [--houses 50] [--preset paper | --config build.toml] [--out house_stats]
                                     [--beside-procedural N]

``--beside-procedural N`` (with ``--config``): also N procedural houses of ``--preset``, so the
config's houses (e.g. real 3D-FRONT ones) and the procedural homes sit in the same report.
"""

from __future__ import annotations

import argparse
import json
import time

from svlight.pipeline.config import load_config, preset_config
from svlight.mitsuba.variant import activate, choose_variant
from svlight.report.house_stats import collect, summary, write_page


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=50, help="procedural houses (preset), or at most this many")
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--config", default="", help="a build config: its own scene source instead of the preset")
    ap.add_argument("--out", default="house_stats")
    ap.add_argument("--no-luminance", action="store_true")
    ap.add_argument("--luminance-width", type=int, default=48)
    ap.add_argument("--luminance-spp", type=int, default=16)
    ap.add_argument("--beside-procedural", type=int, default=0, help="with --config: N procedural houses too")
    args = ap.parse_args()
    if args.config:
        cfg = load_config(args.config)
    else:
        cfg = preset_config(args.preset, {"scenes": {"source": "procedural", "n_houses": args.houses}})
    activate(choose_variant())
    lum = None if args.no_luminance else (args.luminance_width, args.luminance_spp)
    t0 = time.perf_counter()
    stats, errors = collect(cfg, lum, limit=args.houses)
    if args.config and args.beside_procedural:
        homes = preset_config(args.preset, {"scenes": {"source": "procedural", "n_houses": args.beside_procedural}})
        more, more_errors = collect(homes, lum, limit=args.beside_procedural)
        stats, errors = stats + more, errors + more_errors
    print(f"{len(stats)} houses in {time.perf_counter() - t0:.0f} s; {len(errors)} failed to load")
    for e in errors:
        print("  ", e)
    for source, fig in summary(stats).items():
        print(source, json.dumps(fig, indent=1))
    print("page:", write_page(stats, args.out))


if __name__ == "__main__":
    main()
