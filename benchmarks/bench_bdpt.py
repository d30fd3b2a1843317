"""Equal-time comparison of the ``bdpt`` integrator with Mitsuba's ``path``.

For each scene: a high-sample ``path`` reference; the samples/s of both integrators
(median of a few timed renders after a warm-up that compiles the kernels); then, at equal
render time, the MSE of each against the reference (median over seeds). Prints the MSE
ratio path / bdpt (> 1: BDPT wins at equal time). Run: ``python benchmarks/bench_bdpt.py``.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import mitsuba as mi

mi.set_variant("llvm_ad_rgb")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import bdpt_scenes as scenes  # noqa: E402

from svlight.render.bdpt import register_bdpt  # noqa: E402

register_bdpt()

SCENES = {  # name: (builder, resolution, reference spp)
    "window_room": (scenes.window_room, 16, 32768),
    "probe_under_table": (scenes.probe_under_table, 12, 8192),
    "open_bright_room": (scenes.open_bright_room, 16, 16384),
}
INTEGRATORS = {"path": {"type": "path", "max_depth": -1}, "bdpt": {"type": "bdpt", "max_depth": -1}}
EQUAL_TIME_S = 1.0
REPEATS = 3


def _render(scene: mi.Scene, spp: int, seed: int) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    return img, time.perf_counter() - t0


def _samples_per_second(scene: mi.Scene, pixels: int, spp: int) -> float:
    _render(scene, spp, 0)  # compile
    return statistics.median(pixels * spp / _render(scene, spp, 1 + r)[1] for r in range(REPEATS))


def bench_scene(name: str) -> dict[str, float]:
    build, res, ref_spp = SCENES[name]
    reference, ref_time = _render(build(INTEGRATORS["path"], res), ref_spp, 12345)
    pixels = reference.shape[0] * reference.shape[1]
    out: dict[str, float] = {"reference_s": ref_time}
    for label, integrator in INTEGRATORS.items():
        scene = build(integrator, res)
        rate = _samples_per_second(scene, pixels, 16)
        spp = max(1, round(rate * EQUAL_TIME_S / pixels))
        mses, times = [], []
        for seed in range(REPEATS):
            img, dt = _render(scene, spp, 100 + seed)
            mses.append(float(np.mean((img - reference) ** 2)))
            times.append(dt)
        out[f"{label}_samples_per_s"] = rate
        out[f"{label}_spp"] = spp
        out[f"{label}_time_s"] = statistics.median(times)
        out[f"{label}_mse"] = statistics.median(mses)
    out["mse_ratio_path_over_bdpt"] = out["path_mse"] / out["bdpt_mse"]
    # Efficiency = 1 / (MSE · time): corrects for the equal-time target not being hit exactly.
    out["efficiency_ratio_bdpt_over_path"] = (out["path_mse"] * out["path_time_s"]) / (
        out["bdpt_mse"] * out["bdpt_time_s"]
    )
    return out


def main() -> None:
    t0 = time.perf_counter()
    print(f"equal time target {EQUAL_TIME_S:.1f} s per render, medians over {REPEATS} repeats")
    header = f"{'scene':18s} {'path Ms/s':>9s} {'bdpt Ms/s':>9s} {'path spp':>8s} {'bdpt spp':>8s} {'path MSE':>10s} {'bdpt MSE':>10s} {'MSE p/b':>8s} {'eff b/p':>8s}"
    print(header)
    for name in SCENES:
        r = bench_scene(name)
        print(
            f"{name:18s} {r['path_samples_per_s'] / 1e6:9.3f} {r['bdpt_samples_per_s'] / 1e6:9.3f} "
            f"{r['path_spp']:8d} {r['bdpt_spp']:8d} {r['path_mse']:10.3e} {r['bdpt_mse']:10.3e} "
            f"{r['mse_ratio_path_over_bdpt']:8.2f} {r['efficiency_ratio_bdpt_over_path']:8.2f}"
        )
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
