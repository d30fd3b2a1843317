"""What one dataset image (camera + its 4 probes) costs, and how accurate it is, at (a) the paper's
render settings and (b) the new defaults, measured in the same run against high-spp references.

(a) camera 512 spp, no denoising; probes a fixed 1,024 spp.
(b) the config defaults: camera ``camera_render.spp`` denoised by OIDN; probes ``probes.sampling``
    (fixed ``probes.spp``, or adaptive with ``probes.tol_*``).

Per image: process CPU-seconds of each setting (Dr.Jit's and OIDN's threads included), camera
relative MSE (``Σ(x − ref)² / Σ ref²``), probe SH relative L2 error of degrees ≤ 2 and ≤ 5
against the reference's coefficients, and the CPU-hours extrapolated to 26,800 images. Errors are
measured against noisy references, so both settings carry the same reference-noise floor. The
camera is also denoised at the ``--sweep`` spp, to show which spp matches the paper's error.

At reduced size (the default: 320×240 camera, 16² probe faces; ``--paper``: 640×480, 64²)
costs are extrapolated to paper size by pixel / texel count, and probe tolerances are scaled by
64 / face: an SH coefficient's noise falls as 1 / sqrt(texels × spp), so a 16² probe at the
scaled tolerance needs the spp a 64² probe needs at the configured one.

    python benchmarks/bench_dataset_cost.py [--houses 3] [--paper]
    python benchmarks/bench_dataset_cost.py --adaptive-check [--houses 6] [--tol-l5 0.01 --tol-l2 0.005]
    python benchmarks/bench_dataset_cost.py --calibrate [--houses 4]
    python benchmarks/bench_dataset_cost.py --budget [--houses 4]

``--adaptive-check``: adaptive probes against references on every probe of the houses: the share
whose measured error is within the tolerance, and the spp they chose.
``--calibrate``: at the paper's probe size (64²), the SH error the paper's fixed 1,024 spp reaches,
from the between-round variance of 8 rounds of 32 spp per probe (unbiased: path tracing is); its
median over probes is the default ``probes.tol_l2`` / ``tol_l5``.
``--budget``: the paper network's SH MAE (degree 0, 1, 2-5) relative to these probes' coefficients,
and how far below it the label-noise budget (``BUDGET_L5``, l <= 5 relative L2) lies.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass

import numpy as np

from svlight.pipeline.config_schema import CameraRenderConfig, LightsConfig, ProbesConfig, ProceduralConfig
from svlight.mitsuba.camera_render import render_camera
from svlight.placement.viewpoints import sample_viewpoints
from svlight.mitsuba.denoise import denoise
from svlight.lighting.value import Environment, Lighting, window_sky_scale
from svlight.mitsuba.integrators import integrator_dict, resolve_integrator
from svlight.mitsuba.panorama import sunsky_panorama
from svlight.mitsuba.probe_render import render_cubemap, render_cubemap_adaptive
from svlight.placement.probe_points import sample_probes
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import cubemap_sensor, pose_frame
from svlight.sh.convergence import StopRule
from svlight.mitsuba.variant import activate, choose_variant
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.sh.basis import n_coeffs
from svlight.sh.projection import project_cubemap

PAPER_IMAGES = 26_800
PAPER_W, PAPER_H, PAPER_FACE = 640, 480, 64
# The paper's best network (Garon et al. 2019, loss-ablation table): SH MAE per degree group on its coefficients.
PAPER_NETWORK_MAE = {"0": 0.449, "1": 0.336, "2-5": 0.146}
BUDGET_L5 = 0.01  # the label-noise budget: l <= 5 relative L2 error on 95% of probes (docs/render_calibration.md)
med = statistics.median


@dataclass
class House:
    record: object
    lighting: Lighting
    pose: dict
    probes: list


def make_house(h: int, style: str = "homes", glass_panes: bool = True) -> House | None:
    """Procedural house ``cost-<h>`` lit like a build (e ~ U[100, 500], a sunsky window), one view, 4 probes."""
    rng = np.random.default_rng(1000 + h)
    record = generate_house(f"cost-{h}", seed=1000 + h,
                            params=ProceduralParams(light_base_radiance=ProceduralConfig().light_base_radiance,
                                                    style=style, glass_panes=glass_panes))
    scale = np.where([s.is_emitter for s in record.shapes], rng.uniform(100.0, 500.0, len(record.shapes)), 1.0)
    pano, _ = sunsky_panorama(rng, 128, 256)
    env = Environment(kind="latlong", data=pano, rotation_deg=float(rng.uniform(0, 360)),
                      scale=window_sky_scale(LightsConfig().window_scale))  # a procedural house: factor 1
    lighting = Lighting(emitter_scales=scale, environment=env)
    scene = build_scene(record, lighting)
    for room in record.rooms:
        for pose, _ in sample_viewpoints(scene, (room.bbox_min, room.bbox_max), rng, 20):
            if pose is None:
                continue
            probes = [np.array(s.position) for s in sample_probes(scene, pose, PAPER_W, PAPER_H, rng)
                      if s.status == "ok"]
            if len(probes) == 4:
                return House(record, lighting, pose, [(p, pose_frame(pose)) for p in probes])
    return None


def houses_from(first: int, count: int, style: str = "homes", glass_panes: bool = True) -> list[House]:
    out, h = [], first
    while len(out) < count:
        house = make_house(h, style, glass_panes)
        h += 1
        if house is not None:
            out.append(house)
    return out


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


def camera_part(house: House, w: int, h: int, spps: list[int], aov_spp: int, ref_spp: int, seed: int,
                ref: np.ndarray | None = None) -> dict:
    """Reference; (a) 512 spp raw; denoised renders at each of ``spps``: CPU-seconds and relative MSE.

    ``ref``: a reference rendered by the caller (then ``ref_spp`` is unused).
    """
    kw = dict(width=w, height=h, lighting=house.lighting)
    if ref is None:
        ref = render_camera(house.record, house.pose, spp=ref_spp, seed=seed + 7, **kw)["rgb"]
    paper, cpu_a = cpu(lambda: render_camera(house.record, house.pose, spp=512, seed=seed, **kw))
    row = {"cpu_a": cpu_a, "err_a": rel_mse(paper["rgb"], ref), "denoised": {}}
    for spp in spps:
        def new():
            out = render_camera(house.record, house.pose, spp=spp, seed=seed + 1 + spp, aov_spp=aov_spp, **kw)
            res = denoise(out["rgb"], out["albedo"], out["normal"])
            if res.rgb is None:
                raise SystemExit(f"denoiser did not run: {res.skipped}")
            return out["rgb"], res.rgb

        (raw, den), seconds = cpu(new)
        row["denoised"][spp] = {"cpu": seconds, "err": rel_mse(den, ref), "err_raw": rel_mse(raw, ref)}
    return row


def probe_scene(house: House, face: int, integrator: str | None = None):
    """The house's probes as sensors of one scene, rendered with ``integrator`` (default: the configured one)."""
    sensors = [cubemap_sensor(p, f, face, 32, 0) for p, f in house.probes]
    chosen = resolve_integrator(integrator or ProbesConfig().integrator, house.record)
    return build_scene(house.record, house.lighting, integrator_dict(chosen, -1), sensors), len(sensors)


def reference(scene, i: int, ref_spp: int, seed: int):
    """High-spp reference in rounds of 1,024: (coefficients, its own estimated l<=5 error)."""
    rule = StopRule(round_spp=1024, min_rounds=ref_spp // 1024, max_spp=ref_spp, tol_l2=0.0, tol_l5=0.0)
    ref = render_cubemap_adaptive(scene, i, seed, rule)
    return project_cubemap(ref.light, 5), ref.error_l5


def render_b(scene, i: int, cfg: ProbesConfig, rule: StopRule, seed: int):
    """The new default's probe light and the spp it used."""
    if cfg.sampling == "adaptive":
        got = render_cubemap_adaptive(scene, i, seed, rule)
        return got.light, got.spp, got.converged
    return render_cubemap(scene, i, cfg.spp, seed), cfg.spp, True


def probe_part(house: House, face: int, cfg: ProbesConfig, rule: StopRule, ref_spp: int, seed: int,
               sweep: tuple[int, ...] = ()) -> list[dict]:
    scene, n = probe_scene(house, face)
    rows = []
    for i in range(n):
        c_ref, ref_err = reference(scene, i, ref_spp, seed + 100 + i)
        paper, cpu_a = cpu(lambda: render_cubemap(scene, i, 1024, seed + i))
        (light_b, spp_b, _), cpu_b = cpu(lambda: render_b(scene, i, cfg, rule, seed + 50 + i))
        c_a, c_b = project_cubemap(paper, 5), project_cubemap(light_b, 5)
        row = {"cpu_a": cpu_a, "cpu_b": cpu_b, "spp_b": spp_b, "ref_l5": ref_err,
               "a_l2": sh_error(c_a, c_ref, 2), "a_l5": sh_error(c_a, c_ref, 5),
               "b_l2": sh_error(c_b, c_ref, 2), "b_l5": sh_error(c_b, c_ref, 5), "sweep": {}}
        for spp in sweep:  # other fixed spp, for choosing the default
            light, seconds = cpu(lambda: render_cubemap(scene, i, spp, seed + 70 + i + spp))
            row["sweep"][spp] = {"cpu": seconds, "l5": sh_error(project_cubemap(light, 5), c_ref, 5)}
        rows.append(row)
    return rows


def cost(args, w: int, hgt: int, face: int, rule: StopRule) -> None:
    cam_cfg, probe_cfg = CameraRenderConfig(), ProbesConfig()
    spps = sorted({cam_cfg.spp, *(int(x) for x in args.sweep.split(",") if x)})
    probe_b = (f"adaptive (rounds of {rule.round_spp}, tol l<=2 {rule.tol_l2:.4f} l<=5 {rule.tol_l5:.4f})"
               if probe_cfg.sampling == "adaptive" else f"fixed {probe_cfg.spp} spp")
    print(f"camera {w}x{hgt}: (a) 512 spp raw, (b) {cam_cfg.spp} spp + OIDN (AOVs {cam_cfg.aov_spp} spp; also "
          f"denoised at {spps}), reference {args.camera_ref_spp} spp; probes 6x{face}^2: (a) 1,024 spp, "
          f"(b) {probe_b}, reference {args.probe_ref_spp} spp", flush=True)
    cams, probes = [], []
    for j, house in enumerate(houses_from(args.first_house, args.houses)):
        c = camera_part(house, w, hgt, spps, cam_cfg.aov_spp, args.camera_ref_spp, seed=10 * j)
        cams.append(c)
        print(f"house {j} camera: (a) CPU {c['cpu_a']:.1f} s rel MSE {c['err_a']:.5f}; denoised: " + ", ".join(
            f"{s} spp CPU {d['cpu']:.1f} s rel MSE {d['err']:.5f} (raw {d['err_raw']:.5f})"
            for s, d in c["denoised"].items()), flush=True)
        rows = probe_part(house, face, probe_cfg, rule, args.probe_ref_spp, seed=1000 * j,
                          sweep=tuple(int(x) for x in args.probe_sweep.split(",") if x))
        probes += rows
        for r in rows:
            print(f"house {j} probe: CPU (a) {r['cpu_a']:.2f} s (b) {r['cpu_b']:.2f} s at {r['spp_b']} spp; SH err "
                  f"l<=2 (a) {r['a_l2']:.4f} (b) {r['b_l2']:.4f}; l<=5 (a) {r['a_l5']:.4f} (b) {r['b_l5']:.4f} "
                  f"[reference's own l<=5 {r['ref_l5']:.4f}]", flush=True)
    cam_scale, probe_scale = PAPER_W * PAPER_H / (w * hgt), (PAPER_FACE / face) ** 2
    probe_a, probe_b_s = (4 * med(p[k] for p in probes) * probe_scale for k in ("cpu_a", "cpu_b"))
    cam_a = med(c["cpu_a"] for c in cams) * cam_scale
    print(f"\nmedian CPU-seconds per image extrapolated to {PAPER_W}x{PAPER_H} and {PAPER_FACE}^2 "
          f"(x{cam_scale:g} pixels, x{probe_scale:g} texels); camera rel MSE and probe SH errors are medians:")
    print(f"  (a) paper: camera {cam_a:6.1f} s + 4 probes {probe_a:6.1f} s = {cam_a + probe_a:6.1f} s -> "
          f"{(cam_a + probe_a) * PAPER_IMAGES / 3600:7.0f} CPU-hours for {PAPER_IMAGES:,} images; camera rel MSE "
          f"{med(c['err_a'] for c in cams):.5f}")
    for spp in spps:
        cam_b = med(c["denoised"][spp]["cpu"] for c in cams) * cam_scale
        errs = [c["denoised"][spp]["err"] for c in cams]
        tag = "(b)" if spp == cam_cfg.spp else "   "
        print(f"  {tag} {spp:4d} spp + OIDN: camera {cam_b:6.1f} s + 4 probes {probe_b_s:6.1f} s = "
              f"{cam_b + probe_b_s:6.1f} s -> {(cam_b + probe_b_s) * PAPER_IMAGES / 3600:7.0f} CPU-hours; ratio to (a) "
              f"{(cam_b + probe_b_s) / (cam_a + probe_a):.3f} (camera alone {cam_b / cam_a:.3f}); camera rel MSE "
              f"{med(errs):.5f}, <= (a) in {sum(e <= c['err_a'] for e, c in zip(errs, cams))}/{len(cams)}")
    for l in (2, 5):
        a, b = [p[f"a_l{l}"] for p in probes], [p[f"b_l{l}"] for p in probes]
        print(f"  probe SH rel L2 l<={l} over {len(probes)} probes: median (a) {med(a):.4f} (b) {med(b):.4f}, "
              f"mean (a) {np.mean(a):.4f} (b) {np.mean(b):.4f}")
    # The budget is for 64^2 probes; a coefficient's noise falls as 1 / sqrt(texels x spp), so at this face size
    # the same spp meets BUDGET_L5 * 64 / face. The measured error includes the reference's own.
    limit = BUDGET_L5 * PAPER_FACE / face
    for k in ("a", "b"):
        within = [p[f"{k}_l5"] <= limit for p in probes]
        print(f"  ({k}) probes within the label-noise budget (l<=5 {BUDGET_L5:.0%} at {PAPER_FACE}^2 = {limit:.3f} at "
              f"{face}^2, measured against the references): {sum(within)}/{len(probes)} ({np.mean(within):.0%}); "
              f"95th percentile l<=5 {np.percentile([p[f'{k}_l5'] for p in probes], 95):.4f}; references' own l<=5 "
              f"median {med(p['ref_l5'] for p in probes):.4f}")
    for spp in probes[0]["sweep"] if probes else ():
        errs = [p["sweep"][spp]["l5"] for p in probes]
        within = [e <= limit for e in errs]
        print(f"  fixed {spp:4d} spp probes: 4 probes {4 * med(p['sweep'][spp]['cpu'] for p in probes) * probe_scale:6.1f} "
              f"s; within the budget {sum(within)}/{len(probes)} ({np.mean(within):.0%}); 95th percentile l<=5 "
              f"{np.percentile(errs, 95):.4f}, median {med(errs):.4f}")


def adaptive_check(args, face: int, rule: StopRule) -> None:
    print(f"adaptive probes 6x{face}^2: rounds of {rule.round_spp}, min {rule.min_rounds}, max {rule.max_spp} spp, "
          f"tol l<=2 {rule.tol_l2:.4f} l<=5 {rule.tol_l5:.4f}, confidence {rule.confidence}; reference "
          f"{args.probe_ref_spp} spp", flush=True)
    rows = []
    for j, house in enumerate(houses_from(args.first_house, args.houses)):
        scene, n = probe_scene(house, face)
        for i in range(n):
            c_ref, ref_err = reference(scene, i, args.probe_ref_spp, 5000 * j + 100 + i)
            got, seconds = cpu(lambda: render_cubemap_adaptive(scene, i, 5000 * j + i, rule))
            c = project_cubemap(got.light, 5)
            rows.append({"spp": got.spp, "converged": got.converged, "cpu": seconds,
                         "l2": sh_error(c, c_ref, 2), "l5": sh_error(c, c_ref, 5), "ref_l5": ref_err})
            r = rows[-1]
            print(f"house {j} probe {i}: {r['spp']} spp, {r['cpu']:.2f} s CPU, measured l<=2 {r['l2']:.4f} l<=5 "
                  f"{r['l5']:.4f} (estimated {got.error_l2:.4f} {got.error_l5:.4f}; reference's own l<=5 "
                  f"{ref_err:.4f}){'' if got.converged else ' stopped at max_spp'}", flush=True)
    within = [r["l2"] <= rule.tol_l2 and r["l5"] <= rule.tol_l5 for r in rows]
    spp = np.array([r["spp"] for r in rows])
    print(f"\nwithin tolerance (measured against the references): {sum(within)}/{len(rows)} "
          f"({100 * np.mean(within):.0f}%); {sum(not r['converged'] for r in rows)} stopped at max_spp")
    print(f"spp chosen: min {spp.min()}, quartiles {np.percentile(spp, 25):.0f} / {np.median(spp):.0f} / "
          f"{np.percentile(spp, 75):.0f}, max {spp.max()}, mean {spp.mean():.0f}; counts "
          f"{ {int(k): int(v) for k, v in zip(*np.unique(spp, return_counts=True))} }")


def calibrate(houses: list[House], rounds: int = 8, round_spp: int = 32) -> None:
    e2, e5 = [], []
    rule = StopRule(round_spp=round_spp, min_rounds=rounds, max_spp=rounds * round_spp, tol_l2=0.0, tol_l5=0.0)
    shrink = np.sqrt(rule.max_spp / 1024)  # the error of a 1,024-spp estimate
    for house in houses:
        scene, n = probe_scene(house, PAPER_FACE)
        for i in range(n):
            est = render_cubemap_adaptive(scene, i, 77 + i, rule)
            e2.append(est.error_l2 * shrink)
            e5.append(est.error_l5 * shrink)
            print(f"  probe {len(e5):2d}: 1,024-spp SH error l<=2 {e2[-1]:.4f}, l<=5 {e5[-1]:.4f}", flush=True)
    print(f"paper 1,024 spp at {PAPER_FACE}^2 on {len(e5)} probes: median SH relative error l<=2 "
          f"{med(e2):.4f}, l<=5 {med(e5):.4f} (quartiles l<=5 {np.percentile(e5, 25):.4f}-{np.percentile(e5, 75):.4f})")


def budget(houses: list[House], face: int = 16, spp: int = 256) -> None:
    """The paper network's error relative to this project's probe coefficients, and the budget's margin under it.

    Per probe: the mean |c| of each degree group (over its coefficients and RGB, as the MAE is taken);
    the network's relative MAE = its MAE / that; its l <= 5 relative L2 error, reading the MAE as
    a Gaussian error's (RMS = MAE * sqrt(pi / 2)) on each coefficient of the group.
    """
    from svlight.evaluate.metrics import DEGREE_GROUPS
    from svlight.sh.basis import degrees

    deg = degrees(5)
    groups = {g: np.isin(deg, d) for g, d in DEGREE_GROUPS.items()}
    rel_mae = {g: [] for g in groups}
    rel_l2 = []
    for house in houses:
        scene, n = probe_scene(house, face)
        for i in range(n):
            c = project_cubemap(render_cubemap(scene, i, spp, 31 + i), 5).astype(np.float64)
            sq = 0.0
            for g, mask in groups.items():
                rel_mae[g].append(PAPER_NETWORK_MAE[g] / float(np.abs(c[mask]).mean()))
                sq += mask.sum() * c.shape[1] * (PAPER_NETWORK_MAE[g] * np.sqrt(np.pi / 2)) ** 2
            rel_l2.append(float(np.sqrt(sq) / np.linalg.norm(c)))
    print(f"{len(rel_l2)} probes (6x{face}^2, {spp} spp, {ProbesConfig().integrator}); the paper network's error "
          f"relative to their coefficients:")
    for g in groups:
        v = np.asarray(rel_mae[g])
        print(f"  degree {g}: MAE {PAPER_NETWORK_MAE[g]} / mean |c| = median {np.median(v):.2f} "
              f"(5th percentile {np.percentile(v, 5):.2f}, 95th {np.percentile(v, 95):.2f})")
    v = np.asarray(rel_l2)
    print(f"  l <= 5 relative L2 (Gaussian reading): median {np.median(v):.2f}, 5th percentile "
          f"{np.percentile(v, 5):.2f}; budget {BUDGET_L5} is {np.percentile(v, 5) / BUDGET_L5:.0f}x below the "
          f"5th percentile, {np.median(v) / BUDGET_L5:.0f}x below the median")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=3, help="houses (one image with 4 probes each)")
    ap.add_argument("--first-house", type=int, default=0)
    ap.add_argument("--paper", action="store_true", help="640x480 camera, 64^2 probes (slow)")
    ap.add_argument("--camera-div", type=int, default=2, help="camera at 640x480 / this (without --paper)")
    ap.add_argument("--face", type=int, default=16, help="probe face size (without --paper)")
    ap.add_argument("--camera-ref-spp", type=int, default=1024)
    ap.add_argument("--probe-ref-spp", type=int, default=8192)
    ap.add_argument("--sweep", default="32,128", help="camera spp also measured denoised (comma-separated)")
    ap.add_argument("--probe-sweep", default="", help="fixed probe spp also measured (comma-separated)")
    ap.add_argument("--adaptive-check", action="store_true", help="adaptive probes vs references")
    ap.add_argument("--tol-l2", type=float, default=None, help="adaptive tolerance at 64^2 (default: config)")
    ap.add_argument("--tol-l5", type=float, default=None)
    ap.add_argument("--calibrate", action="store_true", help="measure the default tolerances (64^2 probes)")
    ap.add_argument("--budget", action="store_true", help="the paper network's SH error relative to these probes")
    args = ap.parse_args()
    activate(choose_variant())
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start", flush=True)
    if args.calibrate:
        return calibrate(houses_from(args.first_house, args.houses))
    if args.budget:
        return budget(houses_from(args.first_house, args.houses))
    w, hgt, face = ((PAPER_W, PAPER_H, PAPER_FACE) if args.paper else
                    (PAPER_W // args.camera_div, PAPER_H // args.camera_div, args.face))
    cfg, k = ProbesConfig(), PAPER_FACE / face
    rule = StopRule(round_spp=cfg.round_spp, min_rounds=cfg.min_rounds, max_spp=cfg.max_spp,
                    tol_l2=(args.tol_l2 or cfg.tol_l2) * k, tol_l5=(args.tol_l5 or cfg.tol_l5) * k,
                    confidence=cfg.confidence)
    adaptive_check(args, face, rule) if args.adaptive_check else cost(args, w, hgt, face, rule)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
