"""CUDA against LLVM: the same images and probes (means within noise), and images + probes per hour on each.

One command for a machine with an NVIDIA GPU:

    python benchmarks/bench_gpu.py [--houses 1] [--width 320 --height 240 --spp 128] [--face 32 --probe-spp 1024]

Each variant runs in its own process (``--worker VARIANT``; a process keeps one Mitsuba variant and
one Dr.Jit backend), on the same procedural homes houses (panes, a sunsky window, lamps at
e ~ U[100, 500]; ``bench_dataset_cost.make_house``), with the configured integrator. Per variant:
the camera RGB (then OIDN on the variant's device: ``cuda`` for ``cuda_ad_rgb``) and 4 probes,
``--repeats`` times with distinct seeds, wall seconds of each (the first repeat, which compiles the
kernels, is reported apart). CUDA and LLVM draw different random numbers, so their images differ
by noise; the check is that the image mean luminance and each probe's SH DC term agree within
4 standard errors of the repeats (the z-scores are printed). Throughput is 3,600 / (camera +
4 probes) at the measured size, and extrapolated to the paper's 640×480 / 6×64² by pixel and
texel count. Without a working ``cuda_ad_rgb`` it says so and measures LLVM alone.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

LLVM, CUDA = "llvm_ad_rgb", "cuda_ad_rgb"


def worker(args) -> dict:
    """Render in ``args.worker``'s variant; the result as JSON-able numbers."""
    from bench_dataset_cost import houses_from

    from svlight.geometry.cubemap import texel_solid_angles
    from svlight.imaging.tonemap import luminance
    from svlight.mitsuba.camera_render import render_camera
    from svlight.mitsuba.denoise import denoise, device_for_variant
    from svlight.mitsuba.probe_render import render_probes
    from svlight.mitsuba.variant import activate
    from svlight.pipeline.config_schema import ProbesConfig

    variant = activate(args.worker)
    out = {"variant": variant, "houses": []}
    for house in houses_from(args.first_house, args.houses):
        row = {"camera_s": [], "probe_s": [], "luminance": [], "dc": [], "denoiser": ""}
        for r in range(args.repeats):
            t0 = time.perf_counter()
            cam = render_camera(house.record, house.pose, width=args.width, height=args.height, spp=args.spp,
                                seed=100 + r, lighting=house.lighting)
            res = denoise(cam["rgb"], cam["albedo"], cam["normal"], device=device_for_variant(variant))
            t1 = time.perf_counter()
            probes = render_probes(house.record, house.probes, n=args.face, spp=args.probe_spp, seed=200 + 10 * r,
                                   integrator=ProbesConfig().integrator, lighting=house.lighting)
            t2 = time.perf_counter()
            row["camera_s"].append(t1 - t0)
            row["probe_s"].append((t2 - t1) / len(probes))
            row["luminance"].append(float(np.mean(luminance(cam["rgb"]))))
            # The SH DC term of each probe is its mean radiance over the sphere (solid-angle weighted).
            w = texel_solid_angles(args.face)[..., None]
            row["dc"].append([float((light * w).sum() / (w.sum() * 3)) for light, _ in probes])
            row["denoiser"] = res.denoiser if res.rgb is not None else f"denoiser skipped: {res.skipped}"
        out["houses"].append(row)
    return out


def run_worker(variant: str, args) -> dict | None:
    cmd = [sys.executable, __file__, "--worker", variant] + [a for a in sys.argv[1:] if a != "--worker"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ})
    if proc.returncode != 0:
        print(f"{variant}: failed\n{proc.stderr[-2000:]}")
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


def z_score(a: list[float], b: list[float]) -> float:
    a, b = np.asarray(a), np.asarray(b)
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    return float(abs(a.mean() - b.mean()) / se) if se > 0 else (0.0 if a.mean() == b.mean() else float("inf"))


def summary(name: str, res: dict, args) -> None:
    scale_cam = 640 * 480 / (args.width * args.height)
    scale_probe = (64 / args.face) ** 2
    for j, h in enumerate(res["houses"]):
        cam, probe = np.median(h["camera_s"][1:] or h["camera_s"]), np.median(h["probe_s"][1:] or h["probe_s"])
        per_image = cam + 4 * probe
        paper = cam * scale_cam + 4 * probe * scale_probe
        print(f"{name} house {j}: camera {cam:.2f} s ({args.width}x{args.height}, {args.spp} spp + "
              f"{h['denoiser']}), probe {probe:.2f} s (6x{args.face}^2, {args.probe_spp} spp); first repeat (compile) "
              f"{h['camera_s'][0]:.2f} + {h['probe_s'][0]:.2f} s; {3600 / per_image:.0f} images+4 probes per hour "
              f"here, ~{3600 / paper:.0f} at 640x480 / 6x64^2")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=1)
    ap.add_argument("--first-house", type=int, default=0)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--face", type=int, default=32)
    ap.add_argument("--probe-spp", type=int, default=1024)
    ap.add_argument("--repeats", type=int, default=4, help="renders per variant (distinct seeds); >= 3")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args)))
        return
    from svlight.mitsuba.variant import choose_variant, variant_works

    print(f"variant = 'auto' chooses {choose_variant('auto')}", flush=True)
    results = {}
    for variant in (CUDA, LLVM):
        if not variant_works(variant):
            print(f"{variant}: does not run here" + (" (no usable NVIDIA GPU / driver): this run has not "
                                                     "measured a GPU" if variant == CUDA else ""), flush=True)
            continue
        results[variant] = run_worker(variant, args)
    for name, res in results.items():
        if res is not None:
            summary(name, res, args)
    if results.get(CUDA) and results.get(LLVM):
        for j, (c, l) in enumerate(zip(results[CUDA]["houses"], results[LLVM]["houses"])):
            z_lum = z_score(c["luminance"], l["luminance"])
            z_dc = [z_score([d[i] for d in c["dc"]], [d[i] for d in l["dc"]]) for i in range(len(c["dc"][0]))]
            ok = z_lum < 4 and max(z_dc) < 4
            speed = (np.median(l["camera_s"][1:]) + 4 * np.median(l["probe_s"][1:])) / (
                np.median(c["camera_s"][1:]) + 4 * np.median(c["probe_s"][1:]))
            print(f"house {j}: CUDA vs LLVM image mean z = {z_lum:.1f}, probe DC z = "
                  f"{', '.join(f'{z:.1f}' for z in z_dc)} -> {'agree within noise' if ok else 'DISAGREE'}; "
                  f"CUDA {speed:.1f}x LLVM's throughput")


if __name__ == "__main__":
    main()
