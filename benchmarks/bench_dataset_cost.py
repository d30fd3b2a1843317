"""What one dataset image (camera + its 4 probes) costs, and how accurate it is, at (a) the paper's
render settings and (b) the new defaults, measured in the same run against high-spp references.

(a) camera 512 spp, no denoising; probes a fixed 1,024 spp.
(b) camera ``camera_render.spp`` (default) denoised by OIDN; probes adaptive (``probes.*``).

Per image: process CPU-seconds of each setting (Dr.Jit's threads included), camera relative MSE
(``Σ(x − ref)² / Σ ref²``), probe SH relative L2 error of degrees ≤ 2 and ≤ 5 against the
reference's coefficients, and the CPU-hours extrapolated to 26,800 images. Errors are measured
against noisy references, so both settings carry the same reference-noise floor.

At reduced size (the default: 320×240 camera, 16² probe faces; ``--paper``: 640×480, 64²)
the probe tolerances are scaled by 64 / face: an SH coefficient's noise falls as
1 / sqrt(texels × spp), so a 16² probe at the scaled tolerance needs the spp a 64² probe
needs at the configured one; costs are extrapolated to paper size by pixel / texel count.

    python benchmarks/bench_dataset_cost.py [--houses 5] [--paper] [--camera-houses 3]
    python benchmarks/bench_dataset_cost.py --calibrate [--houses 3]   # the tolerance defaults

``--calibrate`` estimates, at the paper's probe size (64²), the SH error the paper's fixed 1,024
spp reaches, from the between-round variance of 8 rounds of 32 spp per probe (an unbiased
estimator: path tracing is), and prints its median over probes: the default ``tol_l2``/``tol_l5``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass

import numpy as np

from svlight.pipeline.config_schema import CameraRenderConfig, LightsConfig, ProbesConfig, ProceduralConfig
from svlight.render.camera_render import render_camera
from svlight.render.cameras import sample_viewpoints
from svlight.render.denoise import denoise
from svlight.render.panorama import sunsky_panorama
from svlight.render.probe_render import render_cubemap, render_cubemap_adaptive
from svlight.render.probe_sampling import sample_probes
from svlight.render.scene_builder import build_scene
from svlight.render.sensors import cubemap_sensor, pose_frame
from svlight.render.sh_convergence import StopRule
from svlight.render.variant import activate, choose_variant
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.sh.basis import n_coeffs
from svlight.sh.projection import project_cubemap

PAPER_IMAGES = 26_800
PAPER_W, PAPER_H, PAPER_FACE = 640, 480, 64


@dataclass
class House:
    record: object
    scale: np.ndarray
    env: dict
    pose: dict
    probes: list


def make_house(h: int) -> House | None:
    """Procedural house ``cost-<h>`` lit like a build (e ~ U[100, 500], a sunsky window), one view, its probes."""
    rng = np.random.default_rng(1000 + h)
    record = generate_house(f"cost-{h}", seed=1000 + h,
                            params=ProceduralParams(light_base_radiance=ProceduralConfig().light_base_radiance))
    scale = np.where([s.is_emitter for s in record.shapes], rng.uniform(100.0, 500.0, len(record.shapes)), 1.0)
    pano, _ = sunsky_panorama(rng, 128, 256)
    env = {"type": "latlong", "data": pano, "rotation_deg": float(rng.uniform(0, 360)),
           "scale": LightsConfig().window_scale}
    scene = build_scene(record, emission_scale=scale, environment=env)
    for room in record.rooms:
        for pose, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, 20):
            if pose is None:
                continue
            probes = [np.array(s.position) for s in sample_probes(scene, pose, PAPER_W, PAPER_H, rng)
                      if s.status == "ok"]
            if len(probes) == 4:
                return House(record, scale, env, pose, [(p, pose_frame(pose)) for p in probes])
    return None


def cpu(fn):
    """(result, process CPU seconds) of ``fn()``."""
    c0 = time.process_time()
    out = fn()
    return out, time.process_time() - c0


def rel_mse(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.sum((x.astype(np.float64) - ref) ** 2) / np.sum(ref.astype(np.float64) ** 2))


def sh_error(c: np.ndarray, ref: np.ndarray, lmax: int) -> float:
    k = n_coeffs(lmax)
    return float(np.linalg.norm(c[:k] - ref[:k]) / np.linalg.norm(ref[:k]))


def camera_part(house: House, w: int, h: int, spp_new: int, ref_spp: int, seed: int) -> dict:
    kw = dict(width=w, height=h, emission_scale=house.scale, environment=house.env)
    ref = render_camera(house.record, house.pose, spp=ref_spp, seed=seed + 7, **kw)["rgb"]
    paper, cpu_a = cpu(lambda: render_camera(house.record, house.pose, spp=512, seed=seed, **kw))

    def new():
        out = render_camera(house.record, house.pose, spp=spp_new, seed=seed + 1, **kw)
        res = denoise(out["rgb"], out["albedo"], out["normal"])
        if res.rgb is None:
            raise SystemExit(f"denoiser did not run: {res.skipped}")
        return out["rgb"], res.rgb

    (raw_b, den_b), cpu_b = cpu(new)
    return {"cpu_a": cpu_a, "cpu_b": cpu_b, "err_a": rel_mse(paper["rgb"], ref), "err_b": rel_mse(den_b, ref),
            "err_b_raw": rel_mse(raw_b, ref)}


def probe_part(house: House, face: int, rule: StopRule, ref_spp: int, seed: int) -> list[dict]:
    sensors = [cubemap_sensor(p, f, face, rule.round_spp, 0) for p, f in house.probes]
    scene = build_scene(house.record, emission_scale=house.scale, environment=house.env,
                        integrator={"type": "path", "max_depth": -1}, sensors=sensors)
    rows = []
    for i in range(len(sensors)):
        ref_rule = StopRule(round_spp=1024, min_rounds=ref_spp // 1024, max_spp=ref_spp, tol_l2=0.0, tol_l5=0.0)
        ref = render_cubemap_adaptive(scene, i, seed + 100 + i, ref_rule)
        c_ref = project_cubemap(ref.light, 5)
        paper, cpu_a = cpu(lambda: render_cubemap(scene, i, 1024, seed + i))
        adaptive, cpu_b = cpu(lambda: render_cubemap_adaptive(scene, i, seed + 50 + i, rule))
        c_a, c_b = project_cubemap(paper, 5), project_cubemap(adaptive.light, 5)
        rows.append({"cpu_a": cpu_a, "cpu_b": cpu_b, "spp_b": adaptive.spp, "converged": adaptive.converged,
                     "est_l2": adaptive.error_l2, "est_l5": adaptive.error_l5, "ref_l5": ref.error_l5,
                     "a_l2": sh_error(c_a, c_ref, 2), "a_l5": sh_error(c_a, c_ref, 5),
                     "b_l2": sh_error(c_b, c_ref, 2), "b_l5": sh_error(c_b, c_ref, 5)})
    return rows


def calibrate(houses: list[House], rounds: int = 8, round_spp: int = 32) -> None:
    e2, e5 = [], []
    for house in houses:
        sensors = [cubemap_sensor(p, f, PAPER_FACE, round_spp, 0) for p, f in house.probes]
        scene = build_scene(house.record, emission_scale=house.scale, environment=house.env,
                            integrator={"type": "path", "max_depth": -1}, sensors=sensors)
        rule = StopRule(round_spp=round_spp, min_rounds=rounds, max_spp=rounds * round_spp, tol_l2=0.0, tol_l5=0.0)
        shrink = np.sqrt(rule.max_spp / 1024)  # the error of a 1,024-spp estimate
        for i in range(len(sensors)):
            est = render_cubemap_adaptive(scene, i, 77 + i, rule)
            e2.append(est.error_l2 * shrink)
            e5.append(est.error_l5 * shrink)
            print(f"  probe {len(e5):2d}: 1,024-spp SH error l<=2 {e2[-1]:.4f}, l<=5 {e5[-1]:.4f}", flush=True)
    print(f"paper 1,024 spp at {PAPER_FACE}^2 on {len(e5)} probes: median SH relative error l<=2 "
          f"{statistics.median(e2):.4f}, l<=5 {statistics.median(e5):.4f} "
          f"(quartiles l<=5 {np.percentile(e5, 25):.4f}-{np.percentile(e5, 75):.4f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=5, help="houses (one image with 4 probes each)")
    ap.add_argument("--camera-houses", type=int, default=0, help="of which the camera is measured (0 = all)")
    ap.add_argument("--paper", action="store_true", help="640x480 camera, 64^2 probes (slow)")
    ap.add_argument("--camera-ref-spp", type=int, default=1024)
    ap.add_argument("--probe-ref-spp", type=int, default=16384)
    ap.add_argument("--calibrate", action="store_true", help="measure the default tolerances (64^2 probes)")
    args = ap.parse_args()
    activate(choose_variant())
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start", flush=True)
    houses = []
    h = 0
    while len(houses) < args.houses:
        house = make_house(h)
        h += 1
        if house is not None:
            houses.append(house)
    if args.calibrate:
        return calibrate(houses)
    w, hgt, face = (PAPER_W, PAPER_H, PAPER_FACE) if args.paper else (PAPER_W // 2, PAPER_H // 2, 16)
    cam_cfg, probe_cfg = CameraRenderConfig(), ProbesConfig()
    k = PAPER_FACE / face
    rule = StopRule(round_spp=probe_cfg.round_spp, min_rounds=probe_cfg.min_rounds, max_spp=probe_cfg.max_spp,
                    tol_l2=probe_cfg.tol_l2 * k, tol_l5=probe_cfg.tol_l5 * k, confidence=probe_cfg.confidence)
    print(f"camera {w}x{hgt}: (a) 512 spp raw, (b) {cam_cfg.spp} spp + OIDN (AOVs {cam_cfg.aov_spp} spp), "
          f"reference {args.camera_ref_spp} spp; probes 6x{face}^2: (a) 1,024 spp, (b) adaptive rounds of "
          f"{rule.round_spp}, tol l<=2 {rule.tol_l2:.4f} l<=5 {rule.tol_l5:.4f} (config x {k:g}), max "
          f"{rule.max_spp}; reference {args.probe_ref_spp} spp", flush=True)
    n_cam = args.camera_houses or len(houses)
    cams, probes = [], []
    for j, house in enumerate(houses):
        if j < n_cam:
            cams.append(camera_part(house, w, hgt, cam_cfg.spp, args.camera_ref_spp, seed=10 * j))
            c = cams[-1]
            print(f"house {j} camera: CPU (a) {c['cpu_a']:.1f} s (b) {c['cpu_b']:.1f} s; rel MSE (a) "
                  f"{c['err_a']:.5f} (b) {c['err_b']:.5f} (b undenoised {c['err_b_raw']:.5f})", flush=True)
        rows = probe_part(house, face, rule, args.probe_ref_spp, seed=1000 * j)
        probes += rows
        for r in rows:
            print(f"house {j} probe: CPU (a) {r['cpu_a']:.2f} s (b) {r['cpu_b']:.2f} s, spp (b) {r['spp_b']}; "
                  f"SH err l<=2 (a) {r['a_l2']:.4f} (b) {r['b_l2']:.4f}; l<=5 (a) {r['a_l5']:.4f} "
                  f"(b) {r['b_l5']:.4f} [estimated {r['est_l5']:.4f}, reference's own {r['ref_l5']:.4f}]",
                  flush=True)
    report(cams, probes, rule, w * hgt, face)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


def report(cams: list[dict], probes: list[dict], rule: StopRule, pixels: int, face: int) -> None:
    med = statistics.median
    cam_scale, probe_scale = PAPER_W * PAPER_H / pixels, (PAPER_FACE / face) ** 2
    per_image = {}
    for s in ("a", "b"):
        cam_s = med(c[f"cpu_{s}"] for c in cams) * cam_scale
        probe_s = 4 * med(p[f"cpu_{s}"] for p in probes) * probe_scale
        per_image[s] = (cam_s, probe_s)
    print("\nmedians per image (CPU-seconds extrapolated to 640x480 and 64^2 by pixel/texel count):")
    for s, name in (("a", "paper"), ("b", "new defaults")):
        cam_s, probe_s = per_image[s]
        print(f"  ({s}) {name:12s}: camera {cam_s:7.1f} s + 4 probes {probe_s:7.1f} s = {cam_s + probe_s:7.1f} s "
              f"-> {(cam_s + probe_s) * PAPER_IMAGES / 3600:8.0f} CPU-hours for {PAPER_IMAGES:,} images")
    total_a, total_b = sum(per_image["a"]), sum(per_image["b"])
    print(f"  cost ratio (b)/(a): {total_b / total_a:.3f} (camera {per_image['b'][0] / per_image['a'][0]:.3f}, "
          f"probes {per_image['b'][1] / per_image['a'][1]:.3f})")
    print(f"camera rel MSE, median over {len(cams)} images: (a) {med(c['err_a'] for c in cams):.5f} "
          f"(b) {med(c['err_b'] for c in cams):.5f}; (b) <= (a) in {sum(c['err_b'] <= c['err_a'] for c in cams)}"
          f"/{len(cams)}")
    for l in (2, 5):
        a, b = [p[f"a_l{l}"] for p in probes], [p[f"b_l{l}"] for p in probes]
        print(f"probe SH rel L2 l<={l}, median over {len(probes)} probes: (a) {med(a):.4f} (b) {med(b):.4f}; "
              f"mean (a) {np.mean(a):.4f} (b) {np.mean(b):.4f}")
    within = [p["b_l2"] <= rule.tol_l2 and p["b_l5"] <= rule.tol_l5 for p in probes]
    capped = [p for p in probes if not p["converged"]]
    spp = np.array([p["spp_b"] for p in probes])
    print(f"adaptive: measured error within tolerance (l<=2 {rule.tol_l2:.4f}, l<=5 {rule.tol_l5:.4f}) for "
          f"{sum(within)}/{len(probes)} probes ({100 * np.mean(within):.0f}%); {len(capped)} stopped at max_spp; "
          f"spp min {spp.min()} / quartiles {np.percentile(spp, 25):.0f} {np.median(spp):.0f} "
          f"{np.percentile(spp, 75):.0f} / max {spp.max()}; histogram {dict(zip(*np.unique(spp, return_counts=True)))}")


if __name__ == "__main__":
    main()
