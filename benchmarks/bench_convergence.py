"""Does the render error fall as 1/sqrt(spp) on sun-lit scenes with window glass? Probe SH and camera error vs spp.

Scenes, one of each source style, all lit by a sunsky panorama through their windows:

- ``boxes``: a procedural boxes-style house (open windows, no glass);
- ``homes``: a procedural homes-style house with its thin-glass panes (``procedural.glass_panes``);
- ``homes_open``: the same house, lights, views and probes with the panes left out (the issue's
  "within 1.5x of the house without panes");
- ``xml``: a Mitsuba XML window room written here (a ``thindielectric`` pane, an ``envmap`` sky with a
  sun), loaded through the XML source like any user scene.

Per scene and integrator (``--integrators``: ``volpath``, which ``auto`` picks for glazed scenes, and ``path``;
``bdpt`` too, and ``NAME+portals`` with the sky sampled through the windows): probe SH relative L2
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

``--many``: the issue's must-hold on every probe of ``--houses`` homes houses, each rendered with its panes
and without them (same lights, views, probes; ``volpath`` both), and the probe spp the label-noise budget
needs. Per probe and scene, ``--ref-rounds`` (``--open-rounds`` without panes) independent rounds of
``--round-spp``: the even and the odd rounds are two independent references, checked against each other
(their distance vs what their variance predicts); the reference is the mean of all, its own error the floor.
Per probe it prints the floor-corrected l <= 5 error at each ``--spps`` (median of ``--seeds`` renders), the
slope, the ratio with / without panes at the last spp, the sky share (1 - DC luminance with the sky removed /
with it: "sun-lit" when >= ``--sky-min``) and, for each 64²-equivalent spp of ``--budget-spps`` (a 64² probe
of s spp has the SH noise of a face² probe of s * (64 / face)² spp), the error of blocks of rounds against
the rest of the rounds (the reference multiple is printed; >= 16x is "converged"). The summary gives the
share of sun-lit probes passing each must-hold and of all probes within the budget, measured and, for
``--predict-spps``, scaled by 1/sqrt(spp) from the largest spp measured against a >= 16x reference.
``--jsonl`` appends per-probe records; ``--summarise a.jsonl,b.jsonl`` prints the summary of runs so saved.

    python benchmarks/bench_convergence.py --many --seed 0 --houses 1 --probes 4 --ref-rounds 34 \
        --spps 64,128,256,512,1024 --budget-spps 16,32,64 --jsonl probes.jsonl

``--camera-check``: per homes view of ``--houses`` houses from ``--seed``, the camera relative MSE of (a)
512 spp raw and of each ``--camera-spps`` denoised by OIDN against two checked ``--camera-ref-spp``
references, with the process CPU of each: which denoised spp matches the paper's setting.

    python benchmarks/bench_convergence.py --camera-check --houses 3 --camera 160x120 --camera-spps 16,32,64,128
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import mitsuba as mi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_dataset_cost import House, camera_part, houses_from, rel_mse, sh_error  # noqa: E402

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
PORTALS = "+portals"  # an integrator name with this suffix renders the probe with window portals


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
            base, portals = name.removesuffix(PORTALS), name.endswith(PORTALS)
            integ = mi.load_dict(integrator_dict(base))
            # "+portals": the same probe with the sky sampled through the windows; the reference stays without.
            with_portals = build_scene(house.record, replace(house.lighting, removed_shapes=frozenset(removed),
                                                             portals=True), sensors=sensors) if portals else scene
            e2, e5 = [], []
            cpu0 = time.process_time()
            for spp in spps:
                cs = [probe_coeffs(with_portals, i, integ, spp, 100 * s + spp) for s in range(args.seeds)]
                e2.append(med(sh_error(c, ref, 2) for c in cs))
                e5.append(med(sh_error(c, ref, 5) for c in cs))
            cpu_us = (time.process_time() - cpu0) / (args.seeds * sum(spps) * 6 * args.face**2) * 1e6
            per_round = [sh_error(probe_coeffs(with_portals, i, integ, spps[0], round_seed(7 + i, r)), ref, 5)
                         for r in range(args.rounds)]
            rows.append({"probe": i, "integrator": name, "spps": spps, "l2": e2, "l5": e5, "floor": floor,
                         "slope": loglog_slope(spps, floor_corrected(e5, floor)),
                         "outlier": max(per_round) / med(per_round), "gap": gap, "ref_ok": ref_ok,
                         "cpu_us": cpu_us})
    return rows


def equal_cpu_efficiency(row: dict, rows: list[dict]) -> float:
    """1 / (error² · CPU per sample) at the last spp relative to the first integrator's on the same probe (> 1:
    better); the error is floor-corrected l <= 5."""
    base = next(r for r in rows if r["probe"] == row["probe"])

    def cost(r: dict) -> float:
        return floor_corrected(r["l5"], r["floor"])[-1] ** 2 * r["cpu_us"]

    return cost(base) / cost(row)


def camera_rows(house: House, removed: list[int], args, integrators: list[str]) -> list[dict]:
    spps = [int(s) for s in args.camera_spps.split(",")]
    w, h = (int(x) for x in args.camera.split("x"))
    kw = dict(width=w, height=h, lighting=replace(house.lighting, removed_shapes=frozenset(removed)), aov_spp=1)
    ref, apart = camera_references(house, args.camera_ref_spp, integrator="volpath", **kw)
    floor = apart / 4.0  # the mean reference's own relative MSE
    rows = []
    for name in integrators:
        base, portals = name.removesuffix(PORTALS), name.endswith(PORTALS)
        view = dict(kw, lighting=replace(kw["lighting"], portals=True)) if portals else kw
        errs = [rel_mse(render_camera(house.record, house.pose, spp=spp, seed=spp, integrator=base, **view)["rgb"], ref)
                for spp in spps]
        corrected = [e - floor if e > floor else e for e in errs]
        rows.append({"integrator": name, "spps": spps, "mse": errs, "floor": floor,
                     "slope": loglog_slope(spps, corrected)})
    return rows


def camera_references(house: House, spp: int, **kw) -> tuple[np.ndarray, float]:
    """(mean of two independent ``spp`` renders of the house's view, their distance as relative MSE).

    The mean's own relative MSE is a quarter of the distance; ``kw`` goes to ``render_camera``.
    """
    a, b = (render_camera(house.record, house.pose, spp=spp, seed=s, **kw)["rgb"] for s in (901, 902))
    return 0.5 * (a.astype(np.float64) + b), rel_mse(a, b)


def camera_check(args) -> None:
    """--camera-check: per homes view, (a) 512 spp raw and OIDN-denoised spp against a checked reference.

    Two independent ``--camera-ref-spp`` references (their distance is printed: it should be ~2x
    their floor); the errors are relative MSE against their mean with the mean's own error (the
    floor, a quarter of the distance) subtracted; CPU is the process's (Dr.Jit's and OIDN's threads).
    The settings are ``bench_dataset_cost.camera_part``'s, AOVs at 1 spp.
    """
    w, h = (int(x) for x in args.camera.split("x"))
    spps = [int(x) for x in args.camera_spps.split(",")]
    for house in houses_from(args.seed, args.houses, style="homes"):
        ref, apart = camera_references(house, args.camera_ref_spp, width=w, height=h, lighting=house.lighting,
                                       aov_spp=1)
        floor = apart / 4.0
        c = camera_part(house, w, h, spps, aov_spp=1, ref_spp=args.camera_ref_spp, seed=5, ref=ref)
        print(f"{house.record.house_id} {w}x{h}: references of {args.camera_ref_spp} spp {apart:.5f} apart (floor "
              f"{floor:.5f}); (a) 512 raw {c['err_a'] - floor:.5f} ({c['cpu_a']:.1f} s CPU)", flush=True)
        for spp, d in c["denoised"].items():
            print(f"    {spp:5d} spp denoised {d['err'] - floor:.5f} (raw {d['err_raw'] - floor:.5f}); "
                  f"{d['cpu']:.1f} s CPU", flush=True)


# --many: the must-hold on many probes of homes houses, and the probe spp default by the budget.
SLOPE_RANGE = (-0.6, -0.4)  # "falls ~ 1/sqrt(spp)": the must-hold's slope window, 64 to 1,024 spp
PANES_RATIO = 1.5  # with panes within 1.5x of the same house without panes at 1,024 spp
BUDGET_L5 = 0.01  # the label-noise budget at 64^2 faces (bench_dataset_cost.BUDGET_L5, docs/render_calibration.md)


def _sky_share(scene_dark: mi.Scene, i: int, integ: mi.Integrator, spp: int, dc_lit: np.ndarray) -> float:
    """Share of the probe's DC luminance that comes from the sky: 1 - DC(sky removed) / DC(with sky)."""
    dark = probe_coeffs(scene_dark, i, integ, spp, 4242 + i)[0]
    lum = np.array([0.2126, 0.7152, 0.0722])
    return float(1.0 - float(dark @ lum) / float(dc_lit @ lum))


def _rounds(scene: mi.Scene, i: int, integ: mi.Integrator, n: int, round_spp: int, seed: int) -> np.ndarray:
    """``n`` independent rounds' SH coefficients ``[n, 36, 3]`` (float64)."""
    return np.asarray([probe_coeffs(scene, i, integ, round_spp, round_seed(seed, r)) for r in range(n)], np.float64)


def _mean_and_floor(cs: np.ndarray) -> tuple[np.ndarray, float]:
    """(mean of the rounds, its own RMS l<=5 relative error from the rounds' variance)."""
    mean = cs.mean(axis=0)
    return mean, float(np.sqrt(cs[:, :36].var(axis=0, ddof=1).sum() / len(cs)) / np.linalg.norm(mean[:36]))


def checked_reference(cs: np.ndarray) -> dict:
    """Two independent references (even / odd rounds), their distance against their own predicted noise, the mean.

    ``gap`` = |A - B| / |ref|; ``predicted`` = what the rounds' variance says that distance should be
    (the RMS of A - B); ``ok`` when gap <= 3 predicted. ``floor`` = the mean reference's own RMS error.
    """
    a, err_a = _mean_and_floor(cs[0::2])
    b, err_b = _mean_and_floor(cs[1::2])
    ref, floor = _mean_and_floor(cs)
    gap = float(np.linalg.norm(a[:36] - b[:36]) / np.linalg.norm(ref[:36]))
    predicted = float(np.hypot(err_a, err_b))
    return {"ref": ref, "floor": floor, "gap": gap, "predicted": predicted, "ok": gap <= 3.0 * predicted}


def sweep_errors(scene, i, integ, spps, seeds, ref, floor, seed0) -> tuple[list[float], list[float]]:
    """(raw, floor-corrected) median l<=5 error over ``seeds`` renders at each spp (seeds apart from the rounds')."""
    raw = [med(sh_error(probe_coeffs(scene, i, integ, spp, seed0 + 97 * s + spp), ref, 5) for s in range(seeds))
           for spp in spps]
    return raw, floor_corrected(raw, floor)


def budget_errors(cs: np.ndarray, eq_spps: list[int], face: int, round_spp: int, blocks: int) -> dict:
    """Per 64^2-equivalent spp: l<=5 error of the mean of m rounds against the mean of all the other rounds.

    A 64^2 probe of s spp has the SH noise of a face^2 probe of s * (64 / face)^2 spp (the same samples over
    the sphere), i.e. m = that / round_spp rounds. The median over ``blocks`` disjoint blocks of m rounds is
    taken, each against the rest (disjoint samples: an independent reference ``ref_x`` times the tested
    samples); floor-corrected by the rest's own error.
    """
    out = {}
    for eq in eq_spps:
        m = eq * (64 // face) ** 2 // round_spp
        if m < 1 or (blocks + 1) * m > len(cs):
            continue
        raw, corr = [], []
        for k in range(blocks):
            test = cs[k * m:(k + 1) * m].mean(axis=0)
            rest, floor = _mean_and_floor(np.concatenate([cs[: k * m], cs[(k + 1) * m:]]))
            e = sh_error(test, rest, 5)
            raw.append(e)
            corr.append(floor_corrected([e], floor)[0])
        out[eq] = {"raw": med(raw), "corr": med(corr), "ref_x": (len(cs) - m) / m, "face_spp": m * round_spp}
    return out


def many_probe_rows(house: House, args) -> Iterator[dict]:
    """Every probe of one homes house, with its panes (volpath) and without them: the must-hold and the budget.

    Yields one record per probe as it is measured (a long run that is stopped keeps the probes it finished).
    """
    spps = [int(s) for s in args.spps.split(",")]
    eq_spps = [int(s) for s in args.budget_spps.split(",")]
    sensors = [cubemap_sensor(p, f, args.face, 32, 0) for p, f in house.probes[: args.probes]]
    panes = sorted({shape_index_from_id(sid) for sid in shadow_passing_shapes(build_scene(house.record))})
    lit = house.lighting
    scenes = {"panes": build_scene(house.record, lit, sensors=sensors),
              "open": build_scene(house.record, replace(lit, removed_shapes=frozenset(panes)), sensors=sensors)}
    dark = build_scene(house.record, replace(lit, environment=None), sensors=sensors)
    vol = mi.load_dict(integrator_dict("volpath"))
    for i in range(args.first_probe, len(sensors)):
        row = {"house": house.record.house_id, "probe": i, "panes": len(panes), "spps": spps}
        cpu0 = time.process_time()
        for name, n_rounds in (("panes", args.ref_rounds), ("open", args.open_rounds)):
            t0 = time.time()
            cs = _rounds(scenes[name], i, vol, n_rounds, args.round_spp, 10_000 * (name == "open") + 1000 * i + 7)
            chk = checked_reference(cs)
            t1 = time.time()
            raw, corr = sweep_errors(scenes[name], i, vol, spps, args.seeds, chk["ref"], chk["floor"], 500 + i)
            print(f"    ({house.record.house_id} probe {i} {name}: references {t1 - t0:.0f} s, sweep "
                  f"{time.time() - t1:.0f} s wall)", file=sys.stderr, flush=True)
            row[name] = {"ref_spp": n_rounds * args.round_spp, "gap": chk["gap"], "predicted": chk["predicted"],
                         "ref_ok": bool(chk["ok"]), "floor": chk["floor"], "raw": raw, "corr": corr,
                         "slope": loglog_slope(spps, corr)}
            if name == "panes":
                row["sky_share"] = _sky_share(dark, i, vol, args.round_spp, chk["ref"][0])
                row["budget"] = {str(k): v for k, v in
                                 budget_errors(cs, eq_spps, args.face, args.round_spp, args.seeds).items()}
        row["ratio"] = row["panes"]["corr"][-1] / row["open"]["corr"][-1]
        row["cpu_s"] = time.process_time() - cpu0
        yield row


def print_many_row(r: dict) -> None:
    s = r["spps"]
    for name in ("panes", "open"):
        p = r[name]
        errs = " ".join(f"{a}:{e:.4f}" for a, e in zip(s, p["corr"]))
        print(f"  {r['house']} probe {r['probe']} {name:5s} l<=5 (floor-corrected) {errs}; slope {p['slope']:+.2f}; "
              f"refs {p['ref_spp']} spp: {p['gap']:.4f} apart vs predicted {p['predicted']:.4f} "
              f"({'ref ok' if p['ref_ok'] else 'REFS DISAGREE'}), floor {p['floor']:.4f}", flush=True)
    b = " ".join(f"{k}:{v['corr']:.4f}(ref {v['ref_x']:.0f}x)" for k, v in r["budget"].items())
    print(f"  {r['house']} probe {r['probe']} sky share {r['sky_share']:.2f}; ratio panes/open at {s[-1]} spp "
          f"{r['ratio']:.2f}; budget l<=5 at 64^2-equivalent spp {b}; {r['cpu_s']:.0f} s CPU", flush=True)


def summarise_many(rows: list[dict], sky_min: float, face: int, predict: tuple[int, ...] = ()) -> None:
    """The share of sun-lit probes passing each must-hold, and of probes within the budget per spp."""
    lit = [r for r in rows if r["sky_share"] >= sky_min]
    s = rows[0]["spps"] if rows else []
    eq = (64 / face) ** 2
    print(f"\n{len(rows)} probes, {len(lit)} sun-lit (sky share of DC luminance >= {sky_min:.2f}); {face}^2 faces, "
          f"so {s[0] if s else '?'}-{s[-1] if s else '?'} spp here = {s[0] / eq if s else 0:g}-{s[-1] / eq if s else 0:g} "
          f"spp at 64^2 (same samples over the sphere)")
    for label, group in (("sun-lit", lit), ("all", rows)):
        if group:
            print(f"  {label} probes:")
            _must_hold_shares(group, s)
    budget_shares(rows, face, predict)


def _must_hold_shares(lit: list[dict], s: list[int]) -> None:
    ratio_ok = [r["ratio"] <= PANES_RATIO for r in lit]
    slope_ok = [SLOPE_RANGE[0] <= r["panes"]["slope"] <= SLOPE_RANGE[1] for r in lit]
    open_ok = [SLOPE_RANGE[0] <= r["open"]["slope"] <= SLOPE_RANGE[1] for r in lit]
    both = [a and b for a, b in zip(ratio_ok, slope_ok)]
    refs = [r["panes"]["ref_ok"] and r["open"]["ref_ok"] for r in lit]
    n = len(lit)
    print(f"  panes/open l<=5 ratio at {s[-1]} spp <= {PANES_RATIO}: {sum(ratio_ok)}/{n} ({np.mean(ratio_ok):.0%}); "
          f"median {med(r['ratio'] for r in lit):.2f}, max {max(r['ratio'] for r in lit):.2f}")
    print(f"  slope with panes in [{SLOPE_RANGE[0]}, {SLOPE_RANGE[1]}]: {sum(slope_ok)}/{n} ({np.mean(slope_ok):.0%}); "
          f"median {med(r['panes']['slope'] for r in lit):+.2f}, range {min(r['panes']['slope'] for r in lit):+.2f} "
          f"... {max(r['panes']['slope'] for r in lit):+.2f} (without panes: {sum(open_ok)}/{n}, median "
          f"{med(r['open']['slope'] for r in lit):+.2f})")
    print(f"  both must-holds: {sum(both)}/{n} ({np.mean(both):.0%}); references agreeing (both scenes): "
          f"{sum(refs)}/{n}")


def budget_shares(rows: list[dict], face: int, predict: tuple[int, ...]) -> None:
    """Share of probes within the budget per 64^2-equivalent spp: measured, then extrapolated."""
    print(f"  budget (l<=5 <= {BUDGET_L5:.0%} at 64^2), all {len(rows)} probes, floor-corrected (raw):")
    for k in rows[0]["budget"]:
        corr = [r["budget"][k]["corr"] for r in rows]
        raw = [r["budget"][k]["raw"] for r in rows]
        within, within_raw = [e <= BUDGET_L5 for e in corr], [e <= BUDGET_L5 for e in raw]
        ref_x = min(r["budget"][k]["ref_x"] for r in rows)
        print(f"    {int(k):5d} spp at 64^2 ({rows[0]['budget'][k]['face_spp']} at {face}^2, reference >= {ref_x:.0f}x the "
              f"tested samples): within {sum(within)}/{len(rows)} ({np.mean(within):.0%}) ({sum(within_raw)}/{len(rows)} "
              f"raw); median {med(corr):.4f}, 95th percentile {np.percentile(corr, 95):.4f}")
    # Beyond what the references allow measuring: the largest spp measured against a reference >= 16x its
    # samples, scaled by 1/sqrt(spp) (the slope the must-hold checks on the same probes).
    base = max((k for k in rows[0]["budget"] if all(r["budget"][k]["ref_x"] >= 16 for r in rows)), key=int, default=None)
    if base is None:
        return
    need = [int(base) * (r["budget"][base]["corr"] / BUDGET_L5) ** 2 for r in rows]
    # The same with each probe's own measured slope (shallower than -0.5 where a tail is left: more spp).
    own = [int(base) * (r["budget"][base]["corr"] / BUDGET_L5) ** (-1.0 / min(r["panes"]["slope"], -0.1)) for r in rows]
    for label, n_spp in (("x sqrt(base / spp)", need), ("x (spp / base)^slope, each probe's slope", own)):
        print(f"  spp each probe needs for the budget at 64^2, from its error at {base} spp {label}: median "
              f"{med(n_spp):.0f}, 95th percentile {np.percentile(n_spp, 95):.0f}, max {max(n_spp):.0f}")
    for c in predict:
        ok, ok_own = [n <= c for n in need], [n <= c for n in own]
        print(f"    {c:5d} spp at 64^2 (extrapolated): within {sum(ok)}/{len(rows)} ({np.mean(ok):.0%}); with each "
              f"probe's slope {sum(ok_own)}/{len(rows)} ({np.mean(ok_own):.0%})")


def many(args) -> None:
    import json

    rows = []
    predict = tuple(int(x) for x in args.predict_spps.split(",") if x)
    if args.summarise:
        rows = [json.loads(line) for path in args.summarise.split(",") for line in Path(path).read_text().splitlines()
                if line.strip()]
        rows = list({(r["house"], r["probe"]): r for r in rows}.values())  # a house run twice counts once
        return summarise_many(rows, args.sky_min, rows[0]["face"] if rows else args.face, predict)
    print(f"homes houses {args.seed}..: {args.probes} probes each, {args.face}^2 faces, volpath; panes references "
          f"{args.ref_rounds} x {args.round_spp} spp, without panes {args.open_rounds} x {args.round_spp}; "
          f"spp {args.spps}, {args.seeds} seeds", flush=True)
    for house in houses_from(args.seed, args.houses, style="homes"):
        for r in many_probe_rows(house, args):
            r["face"] = args.face
            print_many_row(r)
            rows.append(r)
            if args.jsonl:
                with open(args.jsonl, "a") as f:
                    f.write(json.dumps(r) + "\n")
    summarise_many(rows, args.sky_min, args.face, predict)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="boxes,homes,xml", help=f"comma-separated, of {', '.join(SCENES)}")
    ap.add_argument("--integrators", default="volpath,path",
                    help="comma-separated integrator names; NAME+portals samples the sky through the windows")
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
    ap.add_argument("--many", action="store_true",
                    help="homes houses with and without panes, every probe: the must-hold shares and the budget spp")
    ap.add_argument("--houses", type=int, default=1, help="--many: homes houses from --seed")
    ap.add_argument("--first-probe", type=int, default=0, help="--many: start at this probe of each house")
    ap.add_argument("--round-spp", type=int, default=1024, help="--many: spp per reference round")
    ap.add_argument("--ref-rounds", type=int, default=68, help="--many: rounds of the reference with panes")
    ap.add_argument("--open-rounds", type=int, default=16, help="--many: rounds of the reference without panes")
    ap.add_argument("--budget-spps", default="16,32,64", help="--many: 64^2-equivalent spp tested against the budget")
    ap.add_argument("--sky-min", type=float, default=0.25, help="--many: sun-lit = sky share of DC luminance >= this")
    ap.add_argument("--predict-spps", default="64,128,256,512,1024",
                    help="--many: 64^2-equivalent spp judged against the budget by 1/sqrt(spp) from the largest measured")
    ap.add_argument("--jsonl", default="", help="--many: append per-probe records here")
    ap.add_argument("--camera-check", action="store_true",
                    help="homes views from --seed (--houses): (a) 512 raw vs --camera-spps denoised, checked reference")
    ap.add_argument("--summarise", default="", help="--many: summarise these comma-separated jsonl files, no render")
    args = ap.parse_args()
    if args.many and args.summarise:
        return many(args)
    activate(choose_variant())
    if args.many:
        return many(args)
    if args.camera_check:
        return camera_check(args)
    integrators = args.integrators.split(",")
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        houses = scene_houses(args.scenes.split(","), Path(tmp), args.seed)
        for name, (house, removed) in houses.items():
            panes = len(shadow_passing_shapes(build_scene(house.record, Lighting(removed_shapes=frozenset(removed)))))
            print(f"\n== {name}: {house.record.house_id}, {len(house.record.shapes) - len(removed)} shapes, {panes} "
                  f"that pass shadow rays (thin glass)", flush=True)
            rows = probe_rows(house, removed, args, integrators)
            for r in rows:
                errs = " ".join(f"{s}:{e2:.4f}/{e5:.4f}" for s, e2, e5 in zip(r["spps"], r["l2"], r["l5"]))
                print(f"  probe {r['probe']} {r['integrator']:8s} SH err l<=2/l<=5 at spp {errs}; slope l<=5 "
                      f"{r['slope']:+.2f}; outlier x{r['outlier']:.1f}; {r['cpu_us']:.2f} us CPU/sample; "
                      f"eff {equal_cpu_efficiency(r, rows):.2f}; refs {r['gap']:.4f} apart "
                      f"({'ref ok' if r['ref_ok'] else 'REFS DISAGREE'}, floor {r['floor']:.4f})", flush=True)
            if not args.no_camera:
                for r in camera_rows(house, removed, args, integrators):
                    errs = " ".join(f"{s}:{e:.5f}" for s, e in zip(r["spps"], r["mse"]))
                    print(f"  camera  {r['integrator']:8s} rel MSE at spp {errs}; slope {r['slope']:+.2f} "
                          f"(-1 healthy); reference floor {r['floor']:.5f}", flush=True)
    print(f"\n{time.time() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
