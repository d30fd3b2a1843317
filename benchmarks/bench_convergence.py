"""Does the render error fall as 1/sqrt(spp) on sun-lit scenes with window glass? Probe SH and camera error vs spp.

Scenes, one of each source style, all lit by a sunsky panorama through their windows:

- ``boxes``: a procedural boxes-style house (open windows, no glass);
- ``homes``: a procedural homes-style house with its thin-glass panes (``procedural.glass_panes``);
- ``homes_open``: the same house, lights, views and probes with the panes left out (the issue's
  "within 1.5x of the house without panes");
- ``xml``: a Mitsuba XML window room written here (a ``thindielectric`` pane, an ``envmap`` sky with a
  sun), loaded through the XML source like any user scene.

Per scene and integrator (``volpath``, which ``auto`` picks for glazed scenes, and ``path``): probe SH relative L2
error of degrees <= 2 and <= 5 (median over ``--seeds``, with the process CPU per sample) and camera
relative MSE at each spp,
against a reference that is itself checked: two independent ``volpath`` references of
``--ref-spp`` each, whose distance is printed next to what their own between-round variance
predicts (``ref ok`` when within 3 sigma). Errors are printed raw and with the mean reference's
own noise subtracted in quadrature (the floor). The log-log slope of the floor-corrected error
vs spp is ~ -0.5 for probes (the RMS error; -1 for the camera's MSE) when the estimate converges
and ~0 when heavy-tailed fireflies dominate. "outlier" is the largest per-round SH error over
the median per-round error of ``--rounds`` rounds at the lowest spp (~1.3 for light tails; 5 and
more when one round's firefly dominates).

    python benchmarks/bench_convergence.py [--scenes boxes,homes,xml] [--face 8] [--spps 32,128,512]

Small by default (8² faces, 1 probe per scene, 80x60 camera) so that it runs in minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import mitsuba as mi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_dataset_cost import House, houses_from, rel_mse, sh_error  # noqa: E402

from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.mitsuba.integrators import integrator_dict  # noqa: E402
from svlight.mitsuba.lighting_spec import Environment, Lighting  # noqa: E402
from svlight.mitsuba.panorama import sunsky_panorama  # noqa: E402
from svlight.mitsuba.probe_render import render_cubemap  # noqa: E402
from svlight.mitsuba.scene_builder import build_scene, shape_index_from_id  # noqa: E402
from svlight.mitsuba.sensors import camera_frame, cubemap_sensor  # noqa: E402
from svlight.mitsuba.thin_glass import shadow_passing_shapes  # noqa: E402
from svlight.mitsuba.variant import activate, choose_variant  # noqa: E402
from svlight.sh.convergence import loglog_slope, round_seed  # noqa: E402
from svlight.sh.projection import project_cubemap  # noqa: E402

med = statistics.median

# The XML window room: 4 x 2.6 x 3 m, a 1 x 1 m glazed window in the +Z wall, the sun behind it.
_ROOM = (4.0, 2.6, 3.0)
_HOLE_X, _HOLE_Y = (1.5, 2.5), (1.0, 2.0)


def _rect_xml(centre, u, v, bsdf: str, name: str) -> str:
    """A Mitsuba ``rectangle`` spanning centre ± u ± v (normal u × v) as XML."""
    u, v, c = (np.asarray(a, np.float64) for a in (u, v, centre))
    n = np.cross(u, v)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = u, v, n / np.linalg.norm(n), c
    values = " ".join(f"{x:.9g}" for x in m.ravel())
    return (f'<shape type="rectangle" id="{name}"><transform name="to_world"><matrix value="{values}"/></transform>'
            f"{bsdf}</shape>")


def write_xml_window_room(folder: Path, rng: np.random.Generator) -> Path:
    """The XML scene (with ``sky.exr``: a sunsky panorama whose sun shines through the window) in ``folder``."""
    w, h, d = _ROOM
    grey = '<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf></bsdf>'
    floor = '<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.35, 0.3, 0.25"/></bsdf></bsdf>'
    glass = '<bsdf type="thindielectric"><float name="int_ior" value="1.5"/><float name="ext_ior" value="1"/></bsdf>'
    shapes = [
        _rect_xml((w / 2, 0, d / 2), (0, 0, d / 2), (w / 2, 0, 0), floor, "floor"),
        _rect_xml((w / 2, h, d / 2), (w / 2, 0, 0), (0, 0, d / 2), grey, "ceiling"),
        _rect_xml((0, h / 2, d / 2), (0, h / 2, 0), (0, 0, d / 2), grey, "wall_west"),
        _rect_xml((w, h / 2, d / 2), (0, 0, d / 2), (0, h / 2, 0), grey, "wall_east"),
        _rect_xml((w / 2, h / 2, 0), (w / 2, 0, 0), (0, h / 2, 0), grey, "wall_back"),
    ]
    (x0, x1), (y0, y1) = _HOLE_X, _HOLE_Y
    for k, ((a, b), (c, e)) in enumerate([((0, w), (y1, h)), ((0, w), (0, y0)), ((0, x0), (y0, y1)),
                                          ((x1, w), (y0, y1))]):
        shapes.append(_rect_xml(((a + b) / 2, (c + e) / 2, d), (0, (e - c) / 2, 0), ((b - a) / 2, 0, 0), grey,
                                f"wall_north_{k}"))
    shapes.append(_rect_xml(((x0 + x1) / 2, (y0 + y1) / 2, d), (0, (y1 - y0) / 2, 0), ((x1 - x0) / 2, 0, 0), glass,
                            "glass_sheet"))  # a name the labeller does not take for an open window
    # The sun toward +Z (azimuth 180 deg: column W/2 looks along +Z), 25-40 deg up: it lands on the floor.
    pano, _ = sunsky_panorama(rng, 64, 128, sun_elevation_deg=(25.0, 40.0))
    pano = _sun_toward_plus_z(pano)
    folder.mkdir(parents=True, exist_ok=True)
    mi.Bitmap(np.ascontiguousarray(pano, np.float32)).write(str(folder / "sky.exr"))
    xml = (f'<scene version="3.0.0"><integrator type="path"/>'
           f'<sensor type="perspective"><float name="fov" value="70"/><transform name="to_world">'
           f'<lookat origin="3.6, 1.4, 0.3" target="1.5, 0.8, 2.4" up="0, 1, 0"/></transform>'
           f'<film type="hdrfilm"><integer name="width" value="80"/><integer name="height" value="60"/></film></sensor>'
           f'{"".join(shapes)}<emitter type="envmap"><string name="filename" value="sky.exr"/></emitter></scene>')
    path = folder / "window_room.xml"
    path.write_text(xml)
    return path


def _sun_toward_plus_z(pano: np.ndarray) -> np.ndarray:
    """Roll the panorama's columns so that its brightest texel (the sun) sits in column W/2 (+Z)."""
    col = int(np.unravel_index(np.argmax(pano.sum(axis=-1)), pano.shape[:2])[1])
    return np.roll(pano, pano.shape[1] // 2 - col, axis=1)


def xml_house(folder: Path, rng: np.random.Generator) -> House:
    from svlight.scenes.mitsuba_xml import load_xml_house

    record = load_xml_house(str(write_xml_window_room(folder, rng)))
    env = Environment.from_spec(dict(record.environment or {"type": None}))
    if env.kind != "envmap":
        raise SystemExit(f"the XML source gave environment {env.kind!r}, expected 'envmap'")
    pose = {"origin": [3.6, 1.4, 0.3], "target": [1.5, 0.8, 2.4], "up": [0, 1, 0], "fov_deg": 70.0}
    frame = camera_frame(np.array(pose["origin"]), np.array(pose["target"]))
    return House(record, Lighting(environment=env), pose, [(np.array([0.8, 1.2, 1.5]), frame)])


SCENES = ("boxes", "homes", "homes_open", "xml")


def scene_houses(names: list[str], folder: Path, seed: int) -> dict[str, tuple[House, list[int]]]:
    """(house, shape indices left out) per scene name; ``homes_open`` is ``homes`` with its panes left out."""
    out = {}
    for name in names:
        if name == "xml":
            out[name] = (xml_house(folder / "xml", np.random.default_rng(seed)), [])
        elif name in ("boxes", "homes"):
            out[name] = (houses_from(seed, 1, style=name)[0], [])
        elif name == "homes_open":
            house = houses_from(seed, 1, style="homes")[0]
            scene = build_scene(house.record)
            panes = {shape_index_from_id(sid) for sid in shadow_passing_shapes(scene)}
            out[name] = (house, sorted(panes))
        else:
            raise SystemExit(f"unknown scene {name!r}: choose from {', '.join(SCENES)}")
    return out


def probe_coeffs(scene: mi.Scene, i: int, integrator: mi.Integrator, spp: int, seed: int) -> np.ndarray:
    return project_cubemap(render_cubemap(scene, i, spp, seed, integrator), 5)


def reference(scene: mi.Scene, i: int, integ: mi.Integrator, spp: int, seed: int, rounds: int = 8):
    """(mean coefficients, its estimated RMS l<=5 error) of ``rounds`` rounds totalling ``spp``."""
    cs = np.asarray([probe_coeffs(scene, i, integ, spp // rounds, round_seed(seed, r)) for r in range(rounds)])
    mean = cs.mean(axis=0)
    return mean, float(np.sqrt(cs[:, :36].var(axis=0, ddof=1).sum() / rounds) / np.linalg.norm(mean[:36]))


def floor_corrected(errors: list[float], floor: float) -> list[float]:
    """Errors with the reference's own error removed in quadrature (kept raw where that would not be positive)."""
    return [float(np.sqrt(e * e - floor * floor)) if e > floor else e for e in errors]


def probe_rows(house: House, removed: list[int], args, integrators: list[str]) -> list[dict]:
    spps = [int(s) for s in args.spps.split(",")]
    rows = []
    sensors = [cubemap_sensor(p, f, args.face, 32, 0) for p, f in house.probes[: args.probes]]
    scene = build_scene(house.record, replace(house.lighting, removed_shapes=frozenset(removed)), sensors=sensors)
    vol = mi.load_dict(integrator_dict("volpath"))
    for i in range(len(sensors)):
        ref_a, err_a = reference(scene, i, vol, args.ref_spp, 10_000 + i)
        ref_b, err_b = reference(scene, i, vol, args.ref_spp, 20_000 + i)
        ref = 0.5 * (ref_a + ref_b)
        gap = sh_error(ref_a, ref, 5) * 2.0  # |a - b| / |ref|
        ref_ok = gap <= 3.0 * np.hypot(err_a, err_b)
        floor = 0.5 * np.hypot(err_a, err_b)  # the mean reference's own RMS error
        for name in integrators:
            integ = mi.load_dict(integrator_dict(name))
            e2, e5 = [], []
            cpu0 = time.process_time()
            for spp in spps:
                cs = [probe_coeffs(scene, i, integ, spp, 100 * s + spp) for s in range(args.seeds)]
                e2.append(med(sh_error(c, ref, 2) for c in cs))
                e5.append(med(sh_error(c, ref, 5) for c in cs))
            cpu_us = (time.process_time() - cpu0) / (args.seeds * sum(spps) * 6 * args.face**2) * 1e6
            per_round = [sh_error(probe_coeffs(scene, i, integ, spps[0], round_seed(7 + i, r)), ref, 5)
                         for r in range(args.rounds)]
            rows.append({"probe": i, "integrator": name, "spps": spps, "l2": e2, "l5": e5, "floor": floor,
                         "slope": loglog_slope(spps, floor_corrected(e5, floor)),
                         "outlier": max(per_round) / med(per_round), "gap": gap, "ref_ok": ref_ok,
                         "cpu_us": cpu_us})
    return rows


def camera_rows(house: House, removed: list[int], args, integrators: list[str]) -> list[dict]:
    spps = [int(s) for s in args.camera_spps.split(",")]
    w, h = (int(x) for x in args.camera.split("x"))
    kw = dict(width=w, height=h, lighting=replace(house.lighting, removed_shapes=frozenset(removed)), aov_spp=1)
    ref_a = render_camera(house.record, house.pose, spp=args.camera_ref_spp, seed=901, integrator="volpath", **kw)["rgb"]
    ref_b = render_camera(house.record, house.pose, spp=args.camera_ref_spp, seed=902, integrator="volpath", **kw)["rgb"]
    ref = 0.5 * (ref_a.astype(np.float64) + ref_b)
    floor = rel_mse(ref_a, ref_b) / 4.0  # the mean reference's own relative MSE
    rows = []
    for name in integrators:
        errs = [rel_mse(render_camera(house.record, house.pose, spp=spp, seed=spp, integrator=name, **kw)["rgb"], ref)
                for spp in spps]
        corrected = [e - floor if e > floor else e for e in errs]
        rows.append({"integrator": name, "spps": spps, "mse": errs, "floor": floor,
                     "slope": loglog_slope(spps, corrected)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="boxes,homes,xml", help=f"comma-separated, of {', '.join(SCENES)}")
    ap.add_argument("--integrators", default="volpath,path")
    ap.add_argument("--seed", type=int, default=0, help="first procedural house / XML sky seed")
    ap.add_argument("--face", type=int, default=8)
    ap.add_argument("--probes", type=int, default=1, help="probes per scene (procedural views have 4)")
    ap.add_argument("--spps", default="32,128,512")
    ap.add_argument("--seeds", type=int, default=3, help="renders per spp (the median error is reported)")
    ap.add_argument("--rounds", type=int, default=12, help="rounds at the lowest spp for the outlier ratio")
    ap.add_argument("--ref-spp", type=int, default=4096, help="spp of each of the two references")
    ap.add_argument("--camera", default="80x60")
    ap.add_argument("--camera-spps", default="8,32,128")
    ap.add_argument("--camera-ref-spp", type=int, default=1024)
    ap.add_argument("--no-camera", action="store_true")
    args = ap.parse_args()
    activate(choose_variant())
    integrators = args.integrators.split(",")
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        houses = scene_houses(args.scenes.split(","), Path(tmp), args.seed)
        for name, (house, removed) in houses.items():
            panes = len(shadow_passing_shapes(build_scene(house.record, Lighting(removed_shapes=frozenset(removed)))))
            print(f"\n== {name}: {house.record.house_id}, {len(house.record.shapes) - len(removed)} shapes, {panes} "
                  f"that pass shadow rays (thin glass)", flush=True)
            for r in probe_rows(house, removed, args, integrators):
                errs = " ".join(f"{s}:{e2:.4f}/{e5:.4f}" for s, e2, e5 in zip(r["spps"], r["l2"], r["l5"]))
                print(f"  probe {r['probe']} {r['integrator']:8s} SH err l<=2/l<=5 at spp {errs}; slope l<=5 "
                      f"{r['slope']:+.2f}; outlier x{r['outlier']:.1f}; {r['cpu_us']:.2f} us CPU/sample; refs {r['gap']:.4f} apart "
                      f"({'ref ok' if r['ref_ok'] else 'REFS DISAGREE'}, floor {r['floor']:.4f})", flush=True)
            if not args.no_camera:
                for r in camera_rows(house, removed, args, integrators):
                    errs = " ".join(f"{s}:{e:.5f}" for s, e in zip(r["spps"], r["mse"]))
                    print(f"  camera  {r['integrator']:8s} rel MSE at spp {errs}; slope {r['slope']:+.2f} "
                          f"(-1 healthy); reference floor {r['floor']:.5f}", flush=True)
    print(f"\n{time.time() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
