"""Rendering throughput on this machine (``path`` integrator, the chosen variant).

Prints medians (wall clock, and process CPU time, which other load on the machine disturbs
less) of:
  * seconds per probe, 6x64x64 at 1,024 spp (``render_probe`` on a loaded scene);
  * seconds per 640x480 camera image: the RGB pass measured at ``--camera-spp`` and
    extrapolated linearly to 512 spp (render time is linear in spp), plus the AOV pass
    (64 spp) as ``render_camera`` runs it;
  * probe throughput (samples/s) of ``render_probes`` (scene build + 4 probes + depth)
    against bare ``mi.render`` calls on the same scene, sensors and spp (256);
and, in a fresh subprocess at the paper's settings, the peak RSS of one probe render
(1,024 spp) and, with ``--camera-full``, of one camera render (512 spp, also timed; ~2 min).

    python benchmarks/bench_render_probe.py [--reps 3] [--camera-spp 32] [--no-rss] [--camera-full]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time

import mitsuba as mi
import numpy as np

from svlight.mitsuba.camera_render import DEFAULT_AOV_SPP
from svlight.placement.viewpoints import sample_viewpoints
from svlight.mitsuba.integrators import CAMERA_AOVS, integrator_dict
from svlight.mitsuba.lighting_spec import Environment, Lighting
from svlight.mitsuba.panorama import sunsky_panorama
from svlight.mitsuba.probe_render import render_probe, render_probes
from svlight.placement.probe_points import sample_probes
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import cubemap_sensor, pose_frame, pose_sensor
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.procedural import generate_house

W, H, N = 640, 480, 64


def bench_inputs():
    """A procedural house lit at e = 300 with a sunsky window, one valid camera and its 4 probes."""
    record = generate_house("bench", seed=2)
    scale = np.where([s.is_emitter for s in record.shapes], 300.0, 1.0)
    rng = np.random.default_rng(0)
    pano, _ = sunsky_panorama(rng, 256, 512)
    lighting = Lighting(emitter_scales=scale, environment=Environment(kind="latlong", data=pano, rotation_deg=40.0))
    scene = build_scene(record, lighting)
    room = record.rooms[0]
    pose = next(p for p, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, 50) if p is not None)
    probes = [np.array(s.position) for s in sample_probes(scene, pose, W, H, rng) if s.status == "ok"]
    return record, lighting, scene, pose, [(p, pose_frame(pose)) for p in probes]


def timed(fn) -> tuple[float, float]:
    """(wall, process CPU) seconds of ``fn()``."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def medians(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def rss_child(which: str) -> None:
    """Subprocess body: one render at paper settings, then print its time and peak RSS."""
    activate(choose_variant())
    record, lighting, scene, pose, probes = bench_inputs()
    if which == "probe":
        seconds, _ = timed(lambda: render_probe(scene, *probes[0], n=N, spp=1024, seed=1))
    else:
        from svlight.mitsuba.camera_render import render_camera

        seconds, _ = timed(lambda: render_camera(record, pose, width=W, height=H, spp=512, seed=1,
                                                 lighting=lighting))
    print(f"{seconds:.3f} {peak_rss_mib():.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--camera-spp", type=int, default=32)
    ap.add_argument("--no-rss", action="store_true")
    ap.add_argument("--camera-full", action="store_true", help="also measure a 512-spp camera render")
    ap.add_argument("--rss-child", choices=("probe", "camera"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.rss_child:
        return rss_child(args.rss_child)
    variant = activate(choose_variant())
    print(f"variant {variant}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start", flush=True)
    record, lighting, scene, pose, probes = bench_inputs()
    print(f"scene: {len(record.shapes)} shapes, {record.n_faces} triangles; {len(probes)} probes")
    render_probe(scene, *probes[0], n=N, spp=4, seed=0)  # JIT warm-up (kernels are cached after this)

    runs = [timed(lambda: render_probe(scene, *probes[0], n=N, spp=1024, seed=r)) for r in range(args.reps)]
    wall, cpu = medians(runs)
    print(f"probe 6x{N}x{N} @ 1024 spp: median {wall:.2f} s wall, {cpu:.2f} s CPU "
          f"({6 * N * N * 1024 / wall / 1e6:.2f} M samples/s)", flush=True)

    cam_scene = build_scene(record, lighting, integrator_dict("path", -1), [pose_sensor(pose, W, H, 1)])
    aov = mi.load_dict({"type": "aov", "aovs": CAMERA_AOVS})
    np.asarray(mi.render(cam_scene, sensor=0, spp=1, seed=0))
    wall, cpu = medians([timed(lambda: np.asarray(mi.render(cam_scene, sensor=0, spp=args.camera_spp, seed=r)))
                         for r in range(args.reps)])
    aov_wall, aov_cpu = timed(lambda: np.asarray(mi.render(cam_scene, sensor=0, integrator=aov, spp=DEFAULT_AOV_SPP)))
    k = 512 / args.camera_spp
    print(f"camera {W}x{H} RGB @ {args.camera_spp} spp: median {wall:.2f} s wall, {cpu:.2f} s CPU; AOV pass "
          f"{aov_wall:.2f} s -> {wall * k + aov_wall:.1f} s wall, {cpu * k + aov_cpu:.1f} s CPU per image at 512 spp "
          f"(linear extrapolation)", flush=True)

    spp = 256
    bare_scene = build_scene(record, lighting, integrator_dict("path", -1),
                             [cubemap_sensor(p, f, N, spp, 0) for p, f in probes])
    samples = len(probes) * 6 * N * N * spp
    ours, bare = [], []
    for r in range(args.reps):  # interleaved, so a change of machine load hits both alike
        ours.append(timed(lambda: render_probes(record, probes, n=N, spp=spp, seed=r, lighting=lighting)))
        bare.append(timed(lambda: [np.asarray(mi.render(bare_scene, sensor=i, spp=spp, seed=r + i))
                                   for i in range(len(probes))]))
    (o, oc), (b, bc) = medians(ours), medians(bare)
    print(f"{len(probes)} probes @ {spp} spp: render_probes {samples / o / 1e6:.2f} M samples/s ({o:.2f} s wall, "
          f"{oc:.2f} s CPU), bare mi.render {samples / b / 1e6:.2f} M samples/s ({b:.2f} s wall, {bc:.2f} s CPU): "
          f"overhead {100 * (o / b - 1):+.1f}% wall, {100 * (oc / bc - 1):+.1f}% CPU", flush=True)

    if not args.no_rss:
        for which in ("probe", "camera") if args.camera_full else ("probe",):
            out = subprocess.run([sys.executable, __file__, "--rss-child", which], capture_output=True, text=True,
                                 check=True).stdout.split()
            print(f"paper-setting {which} render in a fresh process: {float(out[0]):.1f} s, "
                  f"peak RSS {float(out[1]):.0f} MiB", flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
