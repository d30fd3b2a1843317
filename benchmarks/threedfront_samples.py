"""Real 3D-FRONT houses, and sample houses with the real 3D-FUTURE models that the dataset's tools publish.

``scripts/fetch_3dfront_samples.sh`` copies into a folder (``--samples`` here) what public
repositories publish of the dataset: twelve real house files (``3D-FRONT-real/``), six real
``raw_model.obj`` files and the toolbox's model table (``3D-FUTURE-model/``).

``--real``: the published houses as they are. Their furniture's 3D-FUTURE models are not public
(one of the six real models is placed in them): each published entry gets the real model where
there is one, else a stand-in box of the entry's size (``3D-FUTURE-standin/``; categories from the
house files). Writes ``build-real.toml`` and prints, per house, what the loader made of it on the
default config: entries, unpublished placements (no ``valid``, or no entry at all), empty meshes,
skips, centimetre models, facing fractions, lamps below their ceiling, objects outside the house.

Without ``--real``: two houses in the house-file schema with the quirks of
``tests/threedfront_fixtures.py``, with the real models where the fixture has furniture: a 2.08 m
model where its sofa stands, the glass table (``glass_001`` group), the centimetre frame
``598194f0-...`` (no size in the toolbox table: found by its size alone), and three smaller
models in the bedroom. The toolbox publishes no textures: each real model gets a uniform grey
stand-in ``texture.png``; the lamps are the fixture's. Writes ``build.toml``.

Both configs render at CPU sizes (``--full``: the default sizes).

    scripts/fetch_3dfront_samples.sh <3D-FUTURE-ToolBox clone> <3D-FRONT-ToolBox clone> <samples> <houses clone>
    python benchmarks/threedfront_samples.py --samples <samples> --real [--full]
    python -m svlight build <samples>/build-real.toml --out ROOT --until split
    python benchmarks/threedfront_samples.py --build ROOT   # per house: images, luminance, cameras, probes
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from threedfront_fixtures import house_json, write_front_dataset, write_standin_models  # noqa: E402
from svlight.scenes.threedfront import load_front_house  # noqa: E402
from svlight.scenes.threedfront.checks import house_checks  # noqa: E402

SOFA_SIZED = "79c5f514-a006-4e6d-a66f-8d4009cdedfb"  # 2.08 x 0.83 x 0.75 m
GLASS_TABLE = "d3eb636c-fd8e-4fcb-a102-49812171f23a"  # glass_001 + solid_002
CM_FRAME = "598194f0-6b03-4e15-a76a-683b43a55f09"  # 80 x 58 x 4 cm
BEDROOM = ("1c992756-170b-4f94-aaac-788c02cfb649", "0e0c9349-3e73-4623-bee0-feb9cab75dd8",
           "84e2d46f-02fd-4503-99b4-d8abf7f6ea8b")
REAL = (SOFA_SIZED, GLASS_TABLE, CM_FRAME, *BEDROOM)


def _size(table: dict, jid: str) -> list[float] | None:
    """The toolbox table's box (cm; xLen across, zLen up, yLen deep) as a bbox in metres (x, y, z)."""
    box = (table.get(jid) or {}).get("boundingBox")
    return None if not box else [box["xLen"] / 100.0, box["zLen"] / 100.0, box["yLen"] / 100.0]


def sample_house(uid: str, table: dict, turn: bool) -> dict:
    data = house_json(uid)
    s45 = float(np.sin(np.pi / 4))
    by_uid = {f["uid"]: f for f in data["furniture"]}
    for fid, jid in (("f-sofa", SOFA_SIZED), ("f-table", GLASS_TABLE), ("f-picture", CM_FRAME)):
        entry = by_uid[fid]
        entry.update(jid=jid, category="", title=f"unknown/{jid[:8]}")
        entry.pop("bbox", None)
        if _size(table, jid):
            entry["bbox"] = _size(table, jid)
    living, bedroom = (r["children"] for r in data["scene"]["room"])
    living[:] = [c for c in living if c["ref"] != "f-sofa"] + [
        {"ref": "f-sofa", "instanceid": "furniture/0", "pos": [2.0, 0.0, 2.45],
         "rot": [0, 1, 0, 0] if turn else [0, 0, 0, 1], "scale": [1, 1, 1]}]
    bedroom[:] = [c for c in bedroom if c["ref"] != "f-sofa"]
    for i, (jid, pos) in enumerate(zip(BEDROOM, ([4.8, 0.0, 2.65], [6.3, 0.0, 0.5], [5.0, 0.0, 0.5]))):
        entry = {"uid": f"f-real-{i}", "jid": jid, "title": f"unknown/{jid[:8]}", "valid": True}
        if _size(table, jid):
            entry["bbox"] = _size(table, jid)
        data["furniture"].append(entry)
        rot = [0, s45, 0, s45] if turn and i == 1 else [0, 0, 0, 1]
        bedroom.append({"ref": entry["uid"], "instanceid": f"furniture/{10 + i}", "pos": pos, "rot": rot,
                        "scale": [1, 1, 1]})
    return data


def real_houses(root: Path, full: bool) -> None:
    """The published house files under ``root/3D-FRONT-real``: stand-in models, a build config and
    the loader's figures per house on the default config (``missing = "fail"``)."""
    houses = root / "3D-FRONT-real"
    files = sorted(houses.glob("*.json"))
    if not files:
        sys.exit(f"{houses}: no house files: run scripts/fetch_3dfront_samples.sh with the houses' clone first")
    counts = write_standin_models(houses, root / "3D-FUTURE-model", root / "3D-FUTURE-standin")
    print(f"3D-FUTURE-standin: {counts['real']} real models, {counts['boxes']} stand-in boxes (the models are "
          f"not public), {counts['unknown']} without a category")
    (root / "build-real.toml").write_text(
        '# Published 3D-FRONT houses; furniture: stand-in boxes of each entry\'s size where the\n'
        '# 3D-FUTURE model is not on disk (benchmarks/threedfront_samples.py --real).\n'
        '[scenes]\nsource = "3dfront"\npaths = ["3D-FRONT-real"]\n[scenes.threedfront]\n'
        'future_path = "3D-FUTURE-standin"\n' + ("" if full else _SMALL))
    section = {"future_path": str(root / "3D-FUTURE-standin")}
    cols = ("entries", "unpub", "no entry", "empty", "skipped", "cm", "floor up", "ceil down", "steps in",
            "walls in", "lamps", "below", "outside", "oversized")
    print(f"{'house':<9}" + "".join(f"{c:>10}" for c in cols))
    for f in files:
        rec = load_front_house(f, section)  # the default policy: a house that fails stops the script
        c, m = house_checks(rec), rec.meta
        entries = len(json.loads(f.read_text())["furniture"])
        row = (entries, m["unpublished"], len(m["unresolved_refs"]), len(m["empty_meshes"]), m["skipped_count"],
               len(m["scaled_models"]), f"{c['floor_up']:.1%}", f"{c['ceiling_down']:.1%}",
               f"{c['steps_into_room']:.1%}", f"{c['walls_into_room']:.1%}", c["lamps"], c["lamps_below_ceiling"],
               c["outside_envelope"], c["oversized"])
        print(f"{f.stem[:8]:<9}" + "".join(f"{str(x):>10}" for x in row))
    print(f"config: {root / 'build-real.toml'}")


_SMALL = ('[cameras]\nper_room = 1\n[camera_render]\nwidth = 160\nheight = 120\nspp = 16\naov_spp = 4\n'
          '[probes]\nface_size = 8\nspp = 64\n[panoramas]\ncount = 2\nwidth = 128\nheight = 64\n')


def build_figures(root: str, target: float = 0.18) -> None:
    """Per house of a build: camera images and their median luminance against the target, cameras
    kept / rejected and whether each kept one stands inside its room's box, probes kept / dropped."""
    from collections import Counter

    from svlight.scenes.record import SceneRecord
    from svlight.storage.manifest_query import current_table
    from svlight.storage.store import Store

    store = Store(root)
    ingest = {r["house_id"]: r for r in current_table(store, "ingest").to_pylist()}
    cams = current_table(store, "cameras", ok_only=False).to_pylist()
    images = current_table(store, "render_camera").to_pylist()
    probes = current_table(store, "filter", ok_only=False).to_pylist()
    print(f"{'house':<10} {'images':>6} {'median lum':>10} {'/ target':>8} {'cams ok':>7} {'rejected':>8} "
          f"{'in room':>7} {'probes ok':>9} {'dropped':>7}")
    for house, row in sorted(ingest.items()):
        rel = Store.unit_array_rel("ingest", row["unit_key"])
        rec = SceneRecord.from_arrays(store.read_arrays(rel), store.read_attrs(rel))
        mine = [c for c in cams if c["house_id"] == house]
        ok = [c for c in mine if c["status"] == "ok"]
        inside = sum(1 for c in ok if 0 <= c["room"] < len(rec.rooms) and all(
            rec.rooms[c["room"]].bbox_min[i] <= c["origin"][i] <= rec.rooms[c["room"]].bbox_max[i] for i in range(3)))
        lums = [r["median_luminance"] for r in images if r["house_id"] == house]
        ids = {r["image_id"] for r in images if r["house_id"] == house}
        pr = [p for p in probes if p["image_id"] in ids]
        med = float(np.median(lums)) if lums else float("nan")
        print(f"{house:<10} {len(lums):>6} {med:>10.3f} {med / target:>8.2f} {len(ok):>7} {len(mine) - len(ok):>8} "
              f"{inside:>7} {sum(p['status'] == 'ok' for p in pr):>9} {sum(p['status'] != 'ok' for p in pr):>7}")
        reasons = Counter(str(c["reason"]).split(" (")[0] for c in mine if c["status"] != "ok")
        print("    camera rejections:", dict(reasons.most_common(4)))
        dropped = Counter(str(p["reason"]) for p in pr if p["status"] != "ok")
        if dropped:
            print("    probes dropped:", dict(dropped))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default="", help="the folder scripts/fetch_3dfront_samples.sh wrote")
    ap.add_argument("--full", action="store_true", help="build.toml at the default render sizes")
    ap.add_argument("--build", default="", help="a build root of the sample houses: print its per-house figures")
    ap.add_argument("--real", action="store_true",
                    help="the published house files in <samples>/3D-FRONT-real: stand-in models, build-real.toml, figures")
    args = ap.parse_args()
    if args.build:
        build_figures(args.build)
        return
    if args.real:
        if not args.samples:
            ap.error("--real needs --samples")
        real_houses(Path(args.samples), args.full)
        return
    if not args.samples:
        ap.error("--samples is required (the folder scripts/fetch_3dfront_samples.sh wrote)")
    root = Path(args.samples)
    future = root / "3D-FUTURE-model"
    missing = [j for j in REAL if not (future / j / "raw_model.obj").is_file()]
    if missing:
        sys.exit(f"{future}: no raw_model.obj for {missing[0]}: run scripts/fetch_3dfront_samples.sh first")
    table_file = future / "model_info_toolbox.json"
    table = json.loads(table_file.read_text()) if table_file.is_file() else {}
    houses = {"sample-a": sample_house("sample-a", table, turn=False),
              "sample-b": sample_house("sample-b", table, turn=True)}
    write_front_dataset(root, houses)  # the fixture's lamps and floor texture beside the real models
    info = json.loads((future / "model_info.json").read_text())
    known = {e["model_id"] for e in info}
    for jid in REAL:
        Image.fromarray(np.full((4, 4, 3), 160, np.uint8)).save(future / jid / "texture.png")  # stand-in
        if jid not in known:
            cid = (table.get(jid) or {}).get("category_id", "")
            info.append({"model_id": jid, "super-category": "Unknown",
                         "category": f"toolbox category {cid[:8]}" if cid else "unknown", "style": None})
    (future / "model_info.json").write_text(json.dumps(info))
    sizes = "" if args.full else _SMALL
    (root / "build.toml").write_text(
        '# Sample 3D-FRONT houses with real 3D-FUTURE models (benchmarks/threedfront_samples.py).\n'
        '[scenes]\nsource = "3dfront"\npaths = ["3D-FRONT"]\n[scenes.threedfront]\n'
        'future_path = "3D-FUTURE-model"\ntexture_path = "3D-FRONT-texture"\n' + sizes)
    section = {"future_path": str(future), "texture_path": str(root / "3D-FRONT-texture")}
    print(f"{'house':<10} {'entries':>7} {'unpub':>5} {'skipped':>7} {'cm':>3} {'floor up':>8} {'ceil down':>9} "
          f"{'walls in':>8} {'lamps':>5} {'below':>5} {'lowered':>7} {'outside':>7} {'glass':>5}")
    for uid, data in houses.items():
        rec = load_front_house(root / "3D-FRONT" / f"{uid}.json", section)
        c = house_checks(rec)
        m = rec.meta
        lowered = sum(1 for lamp in m["lamps"] if lamp["lowered_m"] > 0)
        print(f"{uid:<10} {len(data['furniture']):>7} {m['unpublished']:>5} {m['skipped_count']:>7} "
              f"{len(m['scaled_models']):>3} {c['floor_up']:>8.1%} {c['ceiling_down']:>9.1%} "
              f"{c['walls_into_room']:>8.1%} {c['lamps']:>5} {c['lamps_below_ceiling']:>5} {lowered:>7} "
              f"{c['outside_envelope']:>7} {m['glass_parts']:>5}")
        for jid, why in m["scaled_models"]:
            print(f"    scaled {jid}: {why}")
    print(f"config: {root / 'build.toml'}")


if __name__ == "__main__":
    main()
