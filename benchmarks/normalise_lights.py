"""Per-scene light normalisation on foreign copies of procedural houses (docs/render_calibration.md).

Each procedural house (the exposure reference, factor 1) is copied as a foreign source: rooms
dropped (found again by ray casting) and every emitter's radiance multiplied by an absurd unit
factor (x1000, x0.01). The pilot gives each copy a normalisation factor; the same camera views are
then rendered with every emitter at factor x e = 300. Printed per house and unit: the pilot's
factor, the median luminance and its ratio to the target 0.18 (within a factor of 2 is the
requirement), beside the procedural house's own ratio, and the pilot's time against one view's.

    python benchmarks/normalise_lights.py [--houses 3] [--width 80] [--spp 32]
"""

from __future__ import annotations

import argparse
import copy
import time

import numpy as np

from svlight.mitsuba.camera_render import render_camera
from svlight.lighting.value import Lighting
from svlight.placement.viewpoints import sample_viewpoints
from svlight.lighting.normalisation import normalisation_factor, render_pilot, survey
from svlight.mitsuba.scene_builder import build_scene
from svlight.imaging.tonemap import MIDDLE_GREY, exposure_stats
from svlight.mitsuba.variant import activate, choose_variant
from svlight.pipeline.config_schema import ProceduralConfig
from svlight.scenes.procedural import ProceduralParams, generate_house

E_MID = 300.0
UNITS = (1000.0, 0.01)


def _median(record, views, factor, width, spp) -> tuple[float, float]:
    emitter = np.array([s.is_emitter for s in record.shapes])
    t0 = time.perf_counter()
    lighting = Lighting(emitter_scales=np.where(emitter, factor * E_MID, 1.0))
    meds = [exposure_stats(render_camera(record, v, width=width, height=width * 3 // 4, spp=spp, seed=i, aov_spp=1,
                                         lighting=lighting)["rgb"])["median_luminance"] for i, v in enumerate(views)]
    return float(np.median(meds)), (time.perf_counter() - t0) / max(1, len(views))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=3)
    ap.add_argument("--width", type=int, default=80)
    ap.add_argument("--spp", type=int, default=32)
    args = ap.parse_args()
    activate(choose_variant())
    rng = np.random.default_rng(7)
    base = ProceduralConfig().light_base_radiance
    ratios, own, pilot_s, view_s = [], [], [], []
    for h in range(args.houses):
        # The pipeline's procedural houses: the configured base radiance (the generator's own default is 0.05).
        house = generate_house(f"calib-{h}", seed=h, params=ProceduralParams(light_base_radiance=base))
        scene = build_scene(house)
        views = []
        for room in house.rooms:
            views += [p for p, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, 10,
                                                      width=args.width, height=args.width * 3 // 4) if p][:1]
        reference, seconds = _median(house, views, 1.0, args.width, args.spp)
        view_s.append(seconds)
        own.append(reference / MIDDLE_GREY)
        print(f"house {h}: {len(views)} views, procedural median {reference:.4f} at e={E_MID:g} "
              f"(target {MIDDLE_GREY})")
        for unit in UNITS:
            foreign = copy.deepcopy(house)
            foreign.rooms, foreign.source = [], "mesh"
            for s in foreign.shapes:
                s.emission = tuple(c * unit for c in s.emission)
            t0 = time.perf_counter()
            pilot = render_pilot(foreign, survey(foreign, np.random.default_rng(h), 4), width=64, spp=16, seed=h)
            pilot_s.append(time.perf_counter() - t0)
            factor = normalisation_factor(pilot.median_luminance)
            median, _ = _median(foreign, views, factor, args.width, args.spp)
            ratios.append(median / MIDDLE_GREY)
            print(f"  x{unit:g}: factor {factor:.4g} ({len(pilot.poses)} pilot views, {pilot_s[-1]:.2f} s), "
                  f"median {median:.4f}, ratio to target {median / MIDDLE_GREY:.2f}")
    print(f"ratio to target, normalised foreign copies: median {np.median(ratios):.2f}, "
          f"range {min(ratios):.2f}-{max(ratios):.2f}; procedural houses themselves: median {np.median(own):.2f}, "
          f"range {min(own):.2f}-{max(own):.2f}")
    print(f"pilot time / one {args.width}px {args.spp}-spp view: {np.median(pilot_s) / np.median(view_s):.2f} "
          f"(medians {np.median(pilot_s):.2f} s / {np.median(view_s):.2f} s)")


if __name__ == "__main__":
    main()
