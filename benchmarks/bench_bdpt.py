"""Equal-time comparison of ``bdpt`` and Mitsuba's ``path``, each with and without window portals.

For each scene: a high-sample ``path`` reference; the samples/s of each method (median of a
few timed renders after a warm-up that compiles the kernels); then, at equal render time,
the MSE against the reference (median over seeds). Efficiency = 1 / (MSE · time), printed
relative to plain ``path`` in the same run (> 1: better than ``path``). Portal variants
(``+portal``) run only on the window-lit scenes. Run: ``python benchmarks/bench_bdpt.py``
(``--quick`` for a shorter run with fewer scenes).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import mitsuba as mi
import numpy as np

mi.set_variant("llvm_ad_rgb")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import bdpt_scenes as scenes  # noqa: E402

from svlight.render.bdpt import register_bdpt  # noqa: E402

register_bdpt()

# name: (builder(integrator, res, portals), resolution, reference spp, window-lit)
SCENES = {
    "window_room": (lambda i, r, p: scenes.window_room(i, r, portals=p), 16, 32768, True),
    "window_probe_sky": (lambda i, r, p: scenes.window_room(i, r, portals=p, probe=True), 8, 32768, True),
    "window_probe_sun": (lambda i, r, p: scenes.window_room(i, r, env="sun", portals=p, probe=True), 8, 32768, True),
    "probe_under_table": (lambda i, r, p: scenes.probe_under_table(i, r), 12, 8192, False),
    "open_bright_room": (lambda i, r, p: scenes.open_bright_room(i, r), 16, 16384, False),
}
QUICK = ("window_probe_sky", "window_probe_sun", "probe_under_table")
METHODS = {  # label: (integrator dict, portals)
    "path": ({"type": "path", "max_depth": -1}, False),
    "path+portal": ({"type": "path", "max_depth": -1}, True),
    "bdpt": ({"type": "bdpt", "max_depth": -1}, False),
    "bdpt+portal": ({"type": "bdpt", "max_depth": -1}, True),
}
EQUAL_TIME_S = 1.0
REPEATS = 3


def _render(scene: mi.Scene, spp: int, seed: int) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    return img, time.perf_counter() - t0


def _samples_per_second(scene: mi.Scene, pixels: int, spp: int) -> float:
    _render(scene, spp, 0)  # compile
    return statistics.median(pixels * spp / _render(scene, spp, 1 + r)[1] for r in range(REPEATS))


def bench_scene(name: str) -> dict[str, dict[str, float]]:
    build, res, ref_spp, windowed = SCENES[name]
    reference, _ = _render(build(METHODS["path"][0], res, False), ref_spp, 12345)
    pixels = reference.shape[0] * reference.shape[1]
    out: dict[str, dict[str, float]] = {}
    for label, (integrator, portals) in METHODS.items():
        if portals and not windowed:
            continue
        scene = build(integrator, res, portals)
        rate = _samples_per_second(scene, pixels, 16)
        spp = max(1, round(rate * EQUAL_TIME_S / pixels))
        mses, times = [], []
        for seed in range(REPEATS):
            img, dt = _render(scene, spp, 100 + seed)
            mses.append(float(np.mean((img - reference) ** 2)))
            times.append(dt)
        out[label] = {"rate": rate, "spp": spp, "time": statistics.median(times), "mse": statistics.median(mses)}
    base = out["path"]
    for r in out.values():
        r["eff"] = (base["mse"] * base["time"]) / (r["mse"] * r["time"])
    return out


def main(argv: list[str]) -> None:
    names = QUICK if "--quick" in argv else tuple(SCENES)
    t0 = time.perf_counter()
    print(f"equal time target {EQUAL_TIME_S:.1f} s per render, medians over {REPEATS} repeats")
    print(f"{'scene':18s} {'method':12s} {'Ms/s':>7s} {'spp':>6s} {'MSE':>10s} {'eff/path':>8s}")
    for name in names:
        for label, r in bench_scene(name).items():
            print(f"{name:18s} {label:12s} {r['rate'] / 1e6:7.3f} {r['spp']:6d} {r['mse']:10.3e} {r['eff']:8.2f}")
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
