"""Exposure calibration of the procedural houses' lights (see docs/render_calibration.md).

Renders camera views of procedural houses (one valid view per room) with every emitter at
the paper's mid-range scale e = 300 and reports the median linear luminance of
  * lamps only (no environment),
  * daylight only (lamps off, a random sunsky panorama behind the windows, window_scale 1),
and from them the ``light_base_radiance`` that puts the lamps-only median at 0.18 (middle
grey; 0.46 after the plain gamma-2.2 curve at exposure 1), and the ``window_scale`` that
gives daylit rooms (views that see a lit window pixel's worth of daylight) the same median.

    python benchmarks/calibrate_lights.py [--houses 4] [--width 160] [--spp 64]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from svlight.mitsuba.camera_render import render_camera
from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.placement.viewpoints import sample_viewpoints
from svlight.mitsuba.panorama import sunsky_panorama
from svlight.mitsuba.scene_builder import build_scene
from svlight.imaging.tonemap import MIDDLE_GREY, exposure_stats
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.procedural import ProceduralParams, generate_house

E_MID = 300.0
DAYLIT = 1e-3  # a view whose daylight-only median is above this sees the outdoors' light


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=4)
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--spp", type=int, default=64)
    args = ap.parse_args()
    activate(choose_variant())
    base = ProceduralParams().light_base_radiance
    width, height = args.width, args.width * 3 // 4
    rng = np.random.default_rng(1234)
    lamps, daylight = [], []
    t0 = time.perf_counter()
    for h in range(args.houses):
        record = generate_house(f"calib-{h}", seed=h)
        emitter = np.array([s.is_emitter for s in record.shapes])
        scene = build_scene(record)
        pano, params = sunsky_panorama(rng, 128, 256)
        env = Environment(kind="latlong", data=pano, rotation_deg=float(rng.uniform(0, 360)))
        for room in record.rooms:
            views = [p for p, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, 10,
                                                     width=width, height=height) if p is not None]
            if not views:
                continue
            common = dict(width=width, height=height, spp=args.spp, seed=room.index)
            lamps_on, lamps_off = np.where(emitter, E_MID, 1.0), np.where(emitter, 0.0, 1.0)
            a = exposure_stats(render_camera(record, views[0], lighting=Lighting(emitter_scales=lamps_on),
                                             **common)["rgb"])
            day = render_camera(record, views[0], lighting=Lighting(emitter_scales=lamps_off, environment=env),
                                **common)
            b = exposure_stats(day["rgb"])
            lamps.append(a["median_luminance"])
            daylight.append(b["median_luminance"])
            print(f"house {h} room {room.index}: median luminance lamps {a['median_luminance']:.4f} "
                  f"(clipped {a['clipped_fraction']:.1%}), daylight {b['median_luminance']:.5f} "
                  f"(sun elevation {params['sun_elevation_deg']:.0f} deg)")
    lamps_a, day_a = np.array(lamps), np.array(daylight)
    med_lamps = float(np.median(lamps_a))
    lit = day_a > DAYLIT
    med_day = float(np.median(day_a[lit])) if lit.any() else float("nan")
    print(f"{len(lamps)} views ({int(lit.sum())} daylit), {time.perf_counter() - t0:.0f} s; "
          f"light_base_radiance {base} x e {E_MID:g}")
    print(f"median of medians: lamps only {med_lamps:.4f}; daylight only (daylit views) {med_day:.5f}")
    print(f"recommended light_base_radiance (lamps-only median {MIDDLE_GREY}): {base * MIDDLE_GREY / med_lamps:.3f}")
    print(f"recommended window_scale (daylit median {MIDDLE_GREY}): {MIDDLE_GREY / med_day:.0f}")


if __name__ == "__main__":
    main()
