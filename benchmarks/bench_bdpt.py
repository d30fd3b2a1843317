"""Equal-time comparison of ``bdpt`` with Mitsuba's unidirectional tracers, with and without window portals.

For each scene: a high-sample reference; the samples/s of each method (median of a few timed
renders after a warm-up that compiles the kernels); then, at equal render time, the MSE
against the reference (median over seeds). Efficiency = 1 / (MSE · time), printed relative to
the integrator ``auto`` picks for the scene, in the same run (> 1: better): ``path``, or
``volpath`` where thin glass is in the scene (its shadow rays pass the pane; ``path``'s do not,
so behind glass ``path`` is also run but is no baseline, and the reference is ``volpath``'s).
By pixel MSE, by the median over pixels of the squared error (a sun seen directly makes the
MSE mostly pixel noise that no light sampling changes) and, for probes, by the RMS relative
error of the six face means (what low-order SH keep). Portal variants (``+portal``) run only
on the window-lit scenes. Run: ``python benchmarks/bench_bdpt.py`` (``--quick`` for a shorter
run with fewer scenes, or name the scenes to run; ``--seconds S`` and ``--repeats N`` set the
equal render time and the number of seeds, default 1 s and 5).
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

from svlight.mitsuba.bdpt import register_bdpt  # noqa: E402
from svlight.mitsuba.bdpt.null_surfaces import scene_has_straight_passes  # noqa: E402

register_bdpt()

def house_probe(integrator: dict, res: int, portals: bool, lamps: bool = True) -> mi.Scene:
    """A procedural house under a sunsky panorama (daylight scale 30 as the pipeline's default),
    probe at 1.2 m in the middle of a room with a window; ``lamps`` False: daylight only."""
    from svlight.mitsuba.panorama import sunsky_panorama
    from svlight.mitsuba.lighting_spec import Environment, Lighting
    from svlight.mitsuba.scene_builder import build_scene
    from svlight.mitsuba.sensors import cubemap_sensor
    from svlight.scenes.procedural import generate_house

    record = generate_house("bench_house", seed=3)
    pano, _ = sunsky_panorama(np.random.default_rng(3), 64, 128)
    room = record.rooms[next(s.room for s in record.shapes if s.is_window and s.room >= 0)]
    lo, hi = np.asarray(room.bbox_min), np.asarray(room.bbox_max)
    position = np.array([(lo[0] + hi[0]) / 2, 1.2, (lo[2] + hi[2]) / 2])
    lighting = Lighting(emitter_scales=None if lamps else np.zeros(len(record.shapes)),
                        environment=Environment(kind="latlong", data=pano, scale=30.0), portals=portals)
    return build_scene(record, lighting, integrator, [cubemap_sensor(position, np.eye(3), res, 16)])


# name: (builder(integrator, res, portals), resolution, reference spp, window-lit)
SCENES = {
    "window_room": (lambda i, r, p: scenes.window_room(i, r, portals=p), 16, 32768, True),
    "window_probe_sky": (lambda i, r, p: scenes.window_room(i, r, portals=p, probe=True), 8, 32768, True),
    "window_probe_sun": (lambda i, r, p: scenes.window_room(i, r, env="sun", portals=p, probe=True), 8, 32768, True),
    "pane_probe_sun": (lambda i, r, p: scenes.window_room(i, r, env="sun", pane=True, portals=p, probe=True), 8, 32768,
                       True),
    "house_daylight": (lambda i, r, p: house_probe(i, r, p, lamps=False), 8, 8192, True),
    "house_lamps_day": (house_probe, 8, 8192, True),
    "probe_under_table": (lambda i, r, p: scenes.probe_under_table(i, r), 12, 8192, False),
    "open_bright_room": (lambda i, r, p: scenes.open_bright_room(i, r), 16, 16384, False),
}
QUICK = ("window_probe_sun", "pane_probe_sun", "house_daylight")
METHODS = {  # label: (integrator dict, portals)
    "path": ({"type": "path", "max_depth": -1}, False),
    "volpath": ({"type": "volpath", "max_depth": -1}, False),  # only where the scene has thin glass
    "path+portal": ({"type": "path", "max_depth": -1}, True),
    "bdpt": ({"type": "bdpt", "max_depth": -1}, False),
    "bdpt+portal": ({"type": "bdpt", "max_depth": -1}, True),
}
EQUAL_TIME_S = 1.0
REPEATS = 5


def _render(scene: mi.Scene, spp: int, seed: int) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    return img, time.perf_counter() - t0


def _samples_per_second(scene: mi.Scene, pixels: int, spp: int) -> float:
    _render(scene, spp, 0)  # compile
    return statistics.median(pixels * spp / _render(scene, spp, 1 + r)[1] for r in range(REPEATS))


def _face_error(img: np.ndarray, reference: np.ndarray) -> float:
    """RMS relative error of the 6 face means of a cubemap film (the low-order SH a probe keeps)."""
    def faces(a: np.ndarray) -> np.ndarray:
        n = a.shape[0]
        return a[..., :3].reshape(n, 6, n, 3).mean(axis=(0, 2, 3))

    ref = faces(reference)
    return float(np.sqrt(np.mean(((faces(img) - ref) / ref) ** 2)))


def bench_scene(name: str, seconds: float = EQUAL_TIME_S, repeats: int = REPEATS) -> dict[str, dict[str, float]]:
    build, res, ref_spp, windowed = SCENES[name]
    glass = scene_has_straight_passes(build(METHODS["path"][0], res, False))
    baseline = "volpath" if glass else "path"  # what integrator "auto" renders the scene with
    reference, _ = _render(build(METHODS[baseline][0], res, False), ref_spp, 12345)
    pixels = reference.shape[0] * reference.shape[1]
    cubemap = reference.shape[1] == 6 * reference.shape[0]
    out: dict[str, dict[str, float]] = {}
    for label, (integrator, portals) in METHODS.items():
        if (portals and not windowed) or (label == "volpath" and not glass):
            continue
        scene = build(integrator, res, portals)
        rate = _samples_per_second(scene, pixels, 64)  # 16 spp renders were mostly fixed cost: rates off by up to 10x
        spp = max(1, round(rate * seconds / pixels))
        mses, meds, face2, times = [], [], [], []
        for seed in range(repeats):
            img, dt = _render(scene, spp, 100 + seed)
            mses.append(float(np.mean((img - reference) ** 2)))
            meds.append(float(np.median((img - reference) ** 2)))
            face2.append(_face_error(img, reference) ** 2 if cubemap else float("nan"))
            times.append(dt)
        out[label] = {
            "rate": rate,
            "spp": spp,
            "time": statistics.median(times),
            "mse": statistics.median(mses),
            "med": statistics.median(meds),
            "face": float(np.sqrt(np.mean(face2))),
        }
    base = out[baseline]
    for r in out.values():
        r["eff"] = (base["mse"] * base["time"]) / (r["mse"] * r["time"])
        r["eff_med"] = (base["med"] * base["time"]) / (r["med"] * r["time"])
        r["eff_face"] = (base["face"] ** 2 * base["time"]) / (r["face"] ** 2 * r["time"])
    return out


def _option(argv: list[str], name: str, default: float) -> float:
    return float(argv[argv.index(name) + 1]) if name in argv else default


def main(argv: list[str]) -> None:
    chosen = [a for a in argv if a in SCENES]
    names = chosen or (QUICK if "--quick" in argv else tuple(SCENES))
    seconds, repeats = _option(argv, "--seconds", EQUAL_TIME_S), int(_option(argv, "--repeats", REPEATS))
    t0 = time.perf_counter()
    print(f"equal time target {seconds:.1f} s per render, medians over {repeats} repeats")
    print("eff: equal-time efficiency relative to auto's integrator (path; volpath behind glass), by pixel MSE, by the")
    print("median pixel squared error")
    print("(robust to a sun seen directly, whose pixel noise no light sampling changes) and by the face-mean error")
    columns = ("Ms/s", 7), ("spp", 6), ("MSE", 10), ("eff", 6), ("eff med", 7), ("face err", 8), ("eff", 6)
    print(f"{'scene':18s} {'method':12s} " + " ".join(f"{c:>{w}s}" for c, w in columns))
    for name in names:
        for label, r in bench_scene(name, seconds, repeats).items():
            print(
                f"{name:18s} {label:12s} {r['rate'] / 1e6:7.3f} {r['spp']:6d} {r['mse']:10.3e} {r['eff']:6.2f} "
                f"{r['eff_med']:7.2f} {r['face']:8.4f} {r['eff_face']:6.2f}",
                flush=True,
            )
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
