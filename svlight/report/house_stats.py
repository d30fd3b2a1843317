"""House statistics: how furnished, varied and well-viewed a house set is, before rendering it.

Per house (``house_stats``): room count, furniture objects and categories per room (lamps and
door leaves not counted), the material of every shape (kinds and texture kinds), windows and
lamps (emitting objects), and, from the cameras stage's own view sampling (cheap ray casts, no
render), the visible-object count and largest single-surface fraction of every kept view with
the rejection reasons of the others; optionally the median luminance of a small low-spp render of
one view per house with every emitter at e = 300 (lamps only, the calibration reference).
``summary`` gives the per-source figures; ``write_page`` an HTML page with PNG histograms;
``build_stats`` the same statistics of a build root from what its stages recorded (the QA report's
house sections: views and image luminance as the build made them).
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter, defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from svlight.report.html import Picture, Row, Section, Table, page_html
from svlight.scenes.record import SceneRecord

LAMP_KINDS = ("floor_lamp", "table_lamp", "pendant", "ceiling_light", "lamp")
E_MID = 300.0


def _objects(record: SceneRecord) -> list[dict[str, Any]]:
    """Furniture objects: procedural pieces, else one per furniture-labelled shape."""
    pieces = record.meta.get("pieces") if isinstance(record.meta, dict) else None
    if pieces:
        return [{"room": p["room"], "kind": p["kind"]} for p in pieces]
    return [{"room": s.room, "kind": s.label} for s in record.shapes if s.label == "furniture"]


def _lamps(record: SceneRecord) -> int:
    """Emitting objects: procedural pieces with an emitting shape, else emitting shapes."""
    emitting = [s.name for s in record.shapes if s.is_emitter]
    pieces = record.meta.get("pieces") if isinstance(record.meta, dict) else None
    if not pieces:
        return len(emitting)
    return sum(any(n == p["name"] or n.startswith(p["name"] + "_") for n in emitting) for p in pieces)


def house_stats(record: SceneRecord, cameras: Any | None = None, rng: np.random.Generator | None = None,
                width: int = 640, height: int = 480, luminance: tuple[int, int] | None = None) -> dict[str, Any]:
    """Statistics of one house; ``cameras``: a cameras config section (None: no view sampling)."""
    objects = _objects(record)
    furniture = [o for o in objects if o["kind"] not in LAMP_KINDS]
    rooms = [r.index for r in record.rooms] or sorted({o["room"] for o in objects}) or [-1]
    per_room = Counter(o["room"] for o in furniture)
    cats = defaultdict(set)
    for o in furniture:
        cats[o["room"]].add(o["kind"])
    materials = [s.material for s in record.shapes if s.material is not None and s.label != "window"]
    out: dict[str, Any] = {
        "house_id": record.house_id, "source": record.source, "rooms": len(record.rooms),
        "objects_per_room": [per_room.get(r, 0) for r in rooms],
        "categories_per_room": [len(cats.get(r, ())) for r in rooms],
        "categories": sorted({o["kind"] for o in furniture}),
        "material_kinds": dict(Counter(m.kind for m in materials)),
        "textured_kinds": sorted({m.name for m in materials if m.base_color_texture is not None}),
        "windows": sum(s.is_window for s in record.shapes),
        "lamps": _lamps(record),
        "views": [], "rejections": {}, "median_luminance": None,
    }
    if cameras is not None:
        out.update(_views(record, cameras, rng or np.random.default_rng(0), width, height, luminance))
    return out


def _reason_kind(reason: str) -> str:
    """A rejection reason without its figures ("one surface fills N% of the view")."""
    return re.sub(r"\s+", " ", re.sub(r"\d+(\.\d+)?%?", "N", reason.split("(")[0])).strip()


def _views(record: SceneRecord, cfg: Any, rng: np.random.Generator, width: int, height: int,
           luminance: tuple[int, int] | None) -> dict[str, Any]:
    from svlight.placement.viewpoints import house_rooms, objects_in_room, sample_viewpoints, scene_objects
    from svlight.mitsuba.scene_builder import build_scene

    scene = build_scene(record)
    labels = [s.label for s in record.shapes]
    objects, see_through = scene_objects(record)
    views, reasons, poses = [], Counter(), []
    for room, region in house_rooms(scene, record, min_headroom=cfg.min_headroom_m,
                                    min_inside=cfg.min_inside_fraction, min_wall_distance=cfg.min_wall_distance,
                                    min_room_area=cfg.min_room_area_m2):
        kept = 0
        wanted = min(cfg.min_visible_objects, objects_in_room(record, objects, room))
        for _ in range(cfg.max_tries):
            (pose, v), = sample_viewpoints(
                scene, region, rng, 1, width=width, height=height, height_range=cfg.height_m,
                pitch_range=cfg.pitch_deg, fov_range=cfg.fov_deg, min_wall_distance=cfg.min_wall_distance,
                max_single_surface_fraction=cfg.max_single_surface_fraction, min_hit_fraction=cfg.min_hit_fraction,
                min_visible_objects=wanted, min_headroom=cfg.min_headroom_m, min_inside=cfg.min_inside_fraction,
                labels=labels, objects=objects, see_through=see_through)
            if pose is None:
                reasons[_reason_kind(v["reason"])] += 1
                continue
            views.append({"room": room, "visible_objects": v["visible_objects"],
                          "max_surface_fraction": v["max_surface_fraction"], "surfaces": v["surfaces"]})
            poses.append(pose)
            kept += 1
            if kept == cfg.per_room:
                break
    lum = None
    if luminance is not None and poses:
        from svlight.mitsuba.camera_render import render_camera
        from svlight.imaging.tonemap import exposure_stats
        from svlight.lighting.value import Lighting

        w, spp = luminance
        scale = np.where([s.is_emitter for s in record.shapes], E_MID, 1.0)
        rgb = render_camera(record, poses[0], width=w, height=w * 3 // 4, spp=spp,
                            lighting=Lighting(emitter_scales=scale))["rgb"]
        lum = exposure_stats(rgb)["median_luminance"]
    return {"views": views, "rejections": dict(reasons), "median_luminance": lum}


def collect(cfg: Any, luminance: tuple[int, int] | None = None, seed: int = 2019,
            limit: int = 0) -> tuple[list[dict[str, Any]], list[str]]:
    """(statistics, one-line errors) of every house a build config lists (its scenes, cameras, image size)."""
    from svlight.scenes.record import SceneError
    from svlight.scenes.sources import list_houses, load_house

    rng = np.random.default_rng(seed)
    stats, errors = [], []
    refs = list_houses(cfg.scenes)
    for ref in refs[:limit] if limit > 0 else refs:
        try:
            record = load_house(ref, cfg.scenes)
        except SceneError as e:
            errors.append(str(e))
            continue
        stats.append(house_stats(record, cfg.cameras, rng, cfg.camera_render.width, cfg.camera_render.height,
                                 luminance))
    return stats, errors


def summary(stats: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per source: the figures a house set is judged by (medians over rooms / views / houses)."""
    out: dict[str, dict[str, Any]] = {}
    for source in sorted({s["source"] for s in stats}):
        group = [s for s in stats if s["source"] == source]
        objs = [n for s in group for n in s["objects_per_room"]]
        cats = [n for s in group for n in s["categories_per_room"]]
        views = [v for s in group for v in s["views"]]
        lum = [s["median_luminance"] for s in group if s["median_luminance"] is not None]
        rejected = sum(sum(s["rejections"].values()) for s in group)
        out[source] = {
            "houses": len(group),
            "median_rooms": float(np.median([s["rooms"] for s in group])),
            "median_objects_per_room": float(np.median(objs)) if objs else 0.0,
            "median_categories_per_room": float(np.median(cats)) if cats else 0.0,
            "kept_views": len(views),
            "rejected_views": rejected,
            "median_visible_objects": float(np.median([v["visible_objects"] for v in views])) if views else 0.0,
            "views_one_surface_over_half": float(np.mean([v["max_surface_fraction"] > 0.5 for v in views]))
            if views else 0.0,
            "textured_kinds": sorted({k for s in group for k in s["textured_kinds"]}),
            "median_windows": float(np.median([s["windows"] for s in group])),
            "median_lamps": float(np.median([s["lamps"] for s in group])),
            "median_image_luminance": float(np.median(lum)) if lum else None,
        }
    return out


def _hist(values: Sequence[float], title: str, path: str, bins: Any = "auto") -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.0, 2.8), dpi=100)
    if len(values):
        ax.hist(values, bins=bins, color="#4c72b0")
    else:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return os.path.basename(path)


def _bars(counts: Counter, title: str, path: str) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.0, 2.8), dpi=100)
    keys = [k for k, _ in counts.most_common()]
    ax.barh(keys, [counts[k] for k in keys], color="#55a868")
    ax.invert_yaxis()
    ax.tick_params(labelsize=7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return os.path.basename(path)


def source_sections(stats: Sequence[dict[str, Any]], out_dir: str, prefix: str = "") -> list[Section]:
    """One report section per source: the summary table and the PNG histograms (written to ``out_dir``)."""
    os.makedirs(out_dir, exist_ok=True)
    sections = []
    for source, fig in summary(stats).items():
        group = [s for s in stats if s["source"] == source]
        p = f"{prefix}{source}_"

        def png(name: str) -> str:
            return os.path.join(out_dir, p + name + ".png")

        views = [v for s in group for v in s["views"]]
        lum = [s["median_luminance"] for s in group if s["median_luminance"] is not None]
        kinds: Counter = Counter()
        textured: Counter = Counter()
        rejections: Counter = Counter()
        categories: Counter = Counter()
        for s in group:
            kinds.update(s["material_kinds"])
            textured.update(s["textured_kinds"])
            rejections.update(s["rejections"])
            categories.update(s["categories"])
        pics = [
            Picture(_hist([s["rooms"] for s in group], "rooms per house", png("rooms"), np.arange(0.5, 10.5)), "rooms"),
            Picture(_hist([n for s in group for n in s["objects_per_room"]], "furniture objects per room",
                          png("objects"), np.arange(-0.5, 25.5)), "objects per room"),
            Picture(_bars(kinds, "material kinds (shapes)", png("materials")), "material kinds"),
            Picture(_bars(textured, "houses using each texture kind", png("textures")), "texture kinds"),
            Picture(_bars(categories, "houses with each furniture category", png("categories")), "categories"),
            Picture(_hist([v["visible_objects"] for v in views], "visible objects per image", png("visible"),
                          np.arange(-0.5, 30.5)), "visible objects"),
            Picture(_hist([v["max_surface_fraction"] for v in views], "largest single-surface fraction per image",
                          png("surface"), np.linspace(0, 1, 21)), "largest surface"),
            Picture(_hist([s["windows"] for s in group], "windows per house", png("windows"), np.arange(-0.5, 15.5)),
                    "windows"),
            Picture(_hist([s["lamps"] for s in group], "lamps per house", png("lamps"), np.arange(-0.5, 40.5)),
                    "lamps"),
            Picture(_hist(lum, "image median luminance", png("luminance")), "luminance"),
        ]
        if rejections:
            pics.append(Picture(_bars(rejections, "rejected views by reason", png("rejections")), "rejections"))
        rows = [[k, (", ".join(v) if isinstance(v, list) else v)] for k, v in fig.items()]
        sections.append(Section(title=f"Houses: {source}", anchor=f"houses-{source}",
                                intro="How furnished, varied and well viewed the houses are (docs/scenes.md).",
                                blocks=[Table("summary", ("figure", "value"), rows),
                                        *[Row(pics[i:i + 3]) for i in range(0, len(pics), 3)]]))
    return sections


def write_page(stats: Sequence[dict[str, Any]], out_dir: str, title: str = "House statistics") -> str:
    """``out_dir/index.html`` with one section per source (tables and PNG histograms); returns its path."""
    sections = source_sections(stats, out_dir)
    path = os.path.join(out_dir, "index.html")
    with open(path, "w") as f:
        f.write(page_html(title, f"{len(stats)} house(s)", sections))
    return path


def build_stats(store: Any) -> list[dict[str, Any]]:
    """House statistics of a build root from what it made: ingest records, cameras rows, image medians."""
    from svlight.storage.manifest_query import current_table
    from svlight.storage.store import Store

    ingest = current_table(store, "ingest")
    if ingest is None:
        return []
    cams = current_table(store, "cameras", ok_only=False)
    images = current_table(store, "render_camera")
    cam_rows = cams.to_pylist() if cams is not None else []
    lum_by_house: dict[str, list[float]] = defaultdict(list)
    for r in images.to_pylist() if images is not None else []:
        lum_by_house[r["house_id"]].append(float(r["median_luminance"]))
    stats = []
    for row in ingest.to_pylist():
        rel = Store.unit_array_rel("ingest", row["unit_key"])
        record = SceneRecord.from_arrays(store.read_arrays(rel), store.read_attrs(rel))
        st = house_stats(record)
        for c in (c for c in cam_rows if c["house_id"] == record.house_id and not c["supplied"]):
            if c.get("status", "ok") == "ok":
                f = json.loads(c["figures"])
                st["views"].append({"room": c["room"], "visible_objects": int(f.get("visible_objects", 0)),
                                    "max_surface_fraction": float(f.get("max_surface_fraction", 0.0)),
                                    "surfaces": int(f.get("surfaces", 0))})
            elif c.get("reason"):
                st["rejections"][_reason_kind(c["reason"])] = st["rejections"].get(_reason_kind(c["reason"]), 0) + 1
        lums = lum_by_house.get(record.house_id)
        st["median_luminance"] = float(np.median(lums)) if lums else None
        stats.append(st)
    return stats
