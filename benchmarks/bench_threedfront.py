"""3D-FRONT houses: ingest time against one camera render, and the lamps' exposure (docs/scenes.md).

Per house (the test fixture written to a temporary folder, or real downloads with --front /
--future / --textures): the median time to load its record (house file + 3D-FUTURE models),
against the median time of one camera render of it at --width x 3/4 and --spp measured in the
same run; then the lights stage's pilot at scale 1 (its own views, emitters only) and the
normalisation factor it gives at the configured ``lamp_radiance``. ``lamp_radiance x factor``
is the radiance that would put the house at the target (median 0.18 at e = 300) without
normalisation (``lights.normalise_foreign = false``).

    python benchmarks/bench_threedfront.py [--front DIR --future DIR [--textures DIR]] [--houses 3]
                                           [--repeats 5] [--width 160] [--spp 16]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from svlight.pipeline.config_schema import ThreedFrontConfig  # noqa: E402
from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.lighting.normalisation import normalisation_factor, render_pilot, survey  # noqa: E402
from svlight.mitsuba.variant import activate, choose_variant  # noqa: E402
from svlight.scenes.threedfront import load_front_house  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--front", help="3D-FRONT folder (house JSON files); default: the test fixture house")
    ap.add_argument("--future", help="3D-FUTURE-model folder")
    ap.add_argument("--textures", default="", help="3D-FRONT-texture folder")
    ap.add_argument("--houses", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--lamp-radiance", type=float, default=ThreedFrontConfig().lamp_radiance)
    args = ap.parse_args()
    if args.front:
        front, future, textures = Path(args.front), args.future, args.textures
    else:
        from threedfront_fixtures import write_front_dataset

        d = write_front_dataset(Path(tempfile.mkdtemp(prefix="svlight-front-")))
        front, future, textures = d["front"], str(d["future"]), str(d["textures"])
    section = {"future_path": future, "texture_path": textures, "missing": "skip",
               "lamp_radiance": args.lamp_radiance}
    activate(choose_variant())
    rng = np.random.default_rng(11)
    print(f"{'house':<28} {'shapes':>6} {'lamps':>5} {'ingest s':>9} {'render s':>9} {'ratio':>6} "
          f"{'pilot median':>12} {'factor':>7} {'radiance for f=1':>16}")
    for path in sorted(front.glob("*.json"))[: args.houses]:
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            record = load_front_house(path, section)
            times.append(time.perf_counter() - t0)
        pilot = render_pilot(record, survey(record, rng), width=64, spp=16, seed=1)
        if not pilot.poses:
            print(f"{record.house_id:<28} no pilot view")
            continue
        renders = []
        for i in range(args.repeats):
            t0 = time.perf_counter()
            render_camera(record, pilot.poses[0], width=args.width, height=args.width * 3 // 4, spp=args.spp,
                          seed=i, aov_spp=1)
            renders.append(time.perf_counter() - t0)
        ingest, render = float(np.median(times)), float(np.median(renders))
        factor = normalisation_factor(pilot.median_luminance)
        print(f"{record.house_id:<28} {len(record.shapes):>6} {len(record.meta['lamps']):>5} {ingest:>9.3f} "
              f"{render:>9.3f} {ingest / render:>6.2f} {pilot.median_luminance:>12.3g} {factor:>7.3f} "
              f"{args.lamp_radiance * factor:>16.3g}")


if __name__ == "__main__":
    main()
