"""The visual QA report of a build root (``svlight report``) and the single-probe preview (``svlight preview``).

Everything is read from the root's manifests (current plan only) and the stages' arrays;
nothing is re-rendered (rejected camera views, which have no render, are ray cast from their
recorded pose). The report folder is self-contained: ``index.html`` and its PNGs. Warnings come
first: an empty val split, a median image luminance far from the calibrated 0.18, many
rejections, failed units.
"""

from __future__ import annotations

import os
import re
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from svlight.storage.manifest_query import build_status, current_table, failures, rejections, snapshot, summarise_reasons
from svlight.storage.store import Store
from svlight.pipeline.inputs import row_inputs
from svlight.imaging.tonemap import median_exposure, tonemap
from svlight.report import histograms
from svlight.report.contact_sheets import ImagePanel, ProbePanel, image_sheet, panorama_sheet, probe_sheet
from svlight.report.galleries import GalleryItem, gallery_sheet, probe_picture, view_hits, view_picture
from svlight.report.gbuffers import gbuffer_sheet, probe_targets
from svlight.report.html import Heading, Picture, Row, Section, Table, page_html

MAX_PANORAMAS = 8
MAX_GALLERY = 12  # rejected views / probes pictured (all are listed in the tables)
VIEW_PREVIEW_WIDTH = 160  # pixels across a rejected view's ray cast
# Warnings: the calibrated median image luminance (docs/render_calibration.md) and how far off is "far".
TARGET_MEDIAN_LUMINANCE = 0.18
LUMINANCE_FACTOR = 2.0  # warn when the median over images is off by more than this factor (one stop)
MANY_REJECTED = 0.5  # warn when more than this share of a stage's items were rejected
CANDIDATE_STAGES = ("cameras",)  # stages that reject candidates by design until enough pass
ENERGY_RTOL = 1e-3  # manifest energy_per_degree vs the stored light SH: float32 round-off only


class ReportError(Exception):
    """No build at the root, or a probe id the build does not know."""


@dataclass
class BuildRows:
    """The current rows of the stages the report reads, keyed by item id (image or probe id)."""

    images: dict[str, dict[str, Any]]  # render_camera, ok rows
    sampling: dict[str, list[dict[str, Any]]]  # probe_sampling rows (all statuses) per image id
    rendered: dict[str, dict[str, Any]]  # render_probes ok rows per probe id
    filtered: dict[str, dict[str, Any]]  # filter rows (all statuses) per probe id
    sh: dict[str, dict[str, Any]]  # sh_fit ok rows per probe id
    far_m: float | None
    threshold: float | None
    _arrays: dict[tuple[str, str], dict[str, np.ndarray]] = field(default_factory=dict)

    def arrays(self, store: Store, stage: str, key: str, names: list[str]) -> dict[str, np.ndarray]:
        """A unit's arrays, each read once per report."""
        have = self._arrays.setdefault((stage, key), {})
        missing = [n for n in names if n not in have]
        if missing:
            have.update(store.read_arrays(Store.unit_array_rel(stage, key), missing))
        return have


def _rows(store: Store, stage: str, ok_only: bool) -> list[dict[str, Any]]:
    table = current_table(store, stage, ok_only=ok_only)
    return [] if table is None else table.drop_columns(["traceback"]).to_pylist()


def _config_value(store: Store, section: str, key: str) -> Any:
    snap = snapshot(store) or {}
    return snap.get("config", {}).get(section, {}).get(key)


def load_rows(store: Store) -> BuildRows:
    sampling: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in _rows(store, "probe_sampling", ok_only=False):
        sampling[r["unit_id"]].append(r)
    filtered = {r["item_id"]: r for r in _rows(store, "filter", ok_only=False)}
    thresholds = [r["threshold"] for r in filtered.values() if r.get("threshold") is not None]
    threshold = thresholds[0] if thresholds else _config_value(store, "filter", "min_mean_intensity")
    return BuildRows(
        images={r["item_id"]: r for r in _rows(store, "render_camera", ok_only=True)},
        sampling=dict(sampling),
        rendered={r["item_id"]: r for r in _rows(store, "render_probes", ok_only=True)},
        filtered=filtered,
        sh={r["item_id"]: r for r in _rows(store, "sh_fit", ok_only=True)},
        far_m=_config_value(store, "probes", "far_m"),
        threshold=threshold,
    )


def _probe_panel(store: Store, rows: BuildRows, s: dict[str, Any]) -> ProbePanel:
    pid = s["item_id"]
    base = {"probe_id": pid, "quadrant": int(s["quadrant"]) if s.get("quadrant") is not None else 0}
    if s["status"] != "ok":
        return ProbePanel(**base, status=f"not sampled ({s['status']})", reason=s.get("reason"))
    base.update(u=s["u"], v=s["v"], far_m=rows.far_m)
    r = rows.rendered.get(pid)
    if r is None:
        return ProbePanel(**base, status="not rendered")
    probe = rows.arrays(store, "render_probes", r["unit_key"], ["light", "depth"])
    base.update(light=probe["light"][r["index"]], depth=probe["depth"][r["index"]],
                mean_intensity=r["mean_intensity"])
    f = rows.filtered.get(pid)
    if f is None:
        return ProbePanel(**base, status="not filtered yet")
    if f["status"] != "ok":
        return ProbePanel(**base, status="filtered", reason=f.get("reason") or f.get("error_message"))
    sh = rows.sh.get(pid)
    if sh is None:
        return ProbePanel(**base, status="kept", reason="no SH fit yet")
    coeffs = rows.arrays(store, "sh_fit", sh["unit_key"], ["light_sh"])["light_sh"][sh["index"]]
    return ProbePanel(**base, status="kept", light_sh=coeffs, light_residual=sh["light_residual"])


def image_panel(store: Store, rows: BuildRows, image_id: str) -> ImagePanel:
    img = rows.images[image_id]
    rgb = rows.arrays(store, "render_camera", img["unit_key"], ["rgb"])["rgb"][0].astype(np.float32)
    probes = tuple(_probe_panel(store, rows, s) for s in sorted(rows.sampling.get(image_id, []),
                                                                  key=lambda s: s["item_id"]))
    return ImagePanel(image_id=image_id, rgb=rgb, probes=probes)


def sample_images(image_ids: list[str], max_images: int, seed: int) -> list[str]:
    """Up to ``max_images`` ids drawn without replacement by a seeded generator, in sorted order."""
    ids = sorted(image_ids)
    if len(ids) <= max_images:
        return ids
    pick = np.random.default_rng(seed).choice(len(ids), size=max(max_images, 0), replace=False)
    return [ids[i] for i in sorted(pick)]


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text)


def _require_build(store: Store, root: str) -> list:
    stages = build_status(store)
    if not stages:
        raise ReportError(f"{root}: no build found (no manifests or plans)")
    return stages


# -- sections --------------------------------------------------------------------------
def _overview_section(store: Store, stages: list, rows: BuildRows) -> Section:
    by_stage = {s.stage: s for s in stages}

    def items(stage: str, status: str) -> int:
        return by_stage[stage].items.get(status, 0) if stage in by_stage else 0

    failed_units = sum(s.units.get("failed", 0) for s in stages)
    pending_units = sum(s.units.get("pending", 0) for s in stages)
    key = [["houses ingested", items("ingest", "ok")], ["camera images rendered", len(rows.images)],
           ["probes placed", items("probe_sampling", "ok")], ["probes rendered", len(rows.rendered)],
           ["probes kept by the filter", items("filter", "ok")], ["probes with an SH fit", len(rows.sh)],
           ["failed units", failed_units], ["pending units", pending_units]]
    table, bad = [], set()
    for i, s in enumerate(stages):
        u = s.units
        if u.get("failed") or u.get("pending"):
            bad.add(i)
        table.append([s.stage, s.planned, u.get("ok", 0), u.get("rejected", 0), u.get("failed", 0),
                      u.get("pending", 0), s.items.get("ok", 0), s.items.get("rejected", 0), s.stale])
    bad_key = frozenset(i for i, (_, v) in enumerate(key) if i >= 6 and v)
    sec = Section("Build status", "status", "Units of the current plan per stage (a unit is a house, a camera, "
                  "an image's probes, ...); items are the manifest rows (images, probes) they committed.",
                  blocks=[Row([Table("key figures", ["figure", "value"], key, bad_key),
                               Table("per-stage status", ["stage", "planned", "ok", "rejected", "failed",
                                                          "pending", "items ok", "items rejected", "stale units"],
                                     table, frozenset(bad))])])
    fails = [[s.stage, f["unit_id"], f["error_class"], f["error_message"]]
             for s in stages for f in failures(store, s.stage)[:20]]
    if fails:
        sec.blocks.append(Table("failed units (first 20 per stage)", ["stage", "unit", "error", "message"], fails,
                                frozenset(range(len(fails)))))
    return sec


def _rejection_section(store: Store, stages: list, out_dir: str) -> Section:
    reasons = {s.stage: rejections(store, s.stage) for s in stages}
    reasons = {k: v for k, v in reasons.items() if v}
    rows = []
    for stage, counts in reasons.items():
        rows += [[stage, summary, n] for summary, n in summarise_reasons(counts).most_common()]
    histograms.rejection_bars(reasons, os.path.join(out_dir, "rejections.png"))
    return Section("Rejections", "rejections", "Expected outcomes with a reason (no valid view, dark probe, ...); "
                   "reasons that differ only in their figures are grouped, each figure shown as the range "
                   "observed (the rule's threshold, the same in every reason of a group, as it is).",
                   blocks=[Row([Picture("rejections.png", "rejected items per stage and reason"),
                                Table("rejected items per stage and reason", ["stage", "reason", "count"],
                                      rows)])])


def _dataset_section(root: str) -> Section:
    from svlight.dataset.reader import open_dataset

    try:
        card = open_dataset(root).card
    except FileNotFoundError:
        return Section("Dataset", "dataset", warnings=["no consolidated dataset yet (the split stage has not run)"])
    counts = [[k, v] for k, v in card.get("counts", {}).items()]
    versions = [[k, v] for k, v in card.get("versions", {}).items()]
    stage_versions = [[k, v] for k, v in card.get("stage_versions", {}).items()]
    return Section("Dataset", "dataset", f"The dataset card of '{card.get('name', '?')}' (split by house).",
                   blocks=[Row([Table("dataset card counts", ["count", "value"], counts),
                                Table("package versions", ["package", "version"], versions),
                                Table("stage versions", ["stage", "version"], stage_versions)])])


def _probe_section(rows: BuildRows, out_dir: str) -> Section:
    values = np.array([r["mean_intensity"] for r in rows.rendered.values()], np.float64)
    histograms.intensity_histogram(values, rows.threshold, os.path.join(out_dir, "probe_intensity.png"))
    below = int(np.count_nonzero(values < rows.threshold)) if rows.threshold is not None and values.size else 0
    kept = sum(1 for f in rows.filtered.values() if f["status"] == "ok")
    stats = [["rendered probes", int(values.size)], ["kept by the filter", kept],
             ["below the threshold", below], ["threshold", rows.threshold]]
    if values.size:
        stats += [["min mean intensity", float(values.min())], ["median", float(np.median(values))],
                  ["max", float(values.max())]]
    return Section("Probe intensity", "probes", "The filter drops probes whose mean intensity is below the "
                   "threshold: they sit behind a surface or in the dark (paper §3.2).",
                   blocks=[Row([Picture("probe_intensity.png", "mean intensity of every rendered probe (log x)"),
                                Table("rendered probes", ["figure", "value"], stats)])])


def _energy_check(store: Store, rows: BuildRows, energy: np.ndarray) -> list[str]:
    """The manifests' energy_per_degree recomputed from the stored light SH: they must agree."""
    from svlight.sh.basis import degrees, lmax_of

    if not len(energy):
        return []
    worst, where = 0.0, ""
    for (pid, r), e_row in zip(rows.sh.items(), energy):
        c = rows.arrays(store, "sh_fit", r["unit_key"], ["light_sh"])["light_sh"][r["index"]].astype(np.float64)
        deg = degrees(lmax_of(c.shape[0]))
        e = np.array([(c[deg == l] ** 2).sum() for l in range(deg.max() + 1)])
        if e.shape != e_row.shape:
            return [f"sh_fit rows store {e_row.size} degrees of energy, the light SH have {e.size}"]
        err = float(np.abs(e - e_row).max() / max(e.sum(), 1e-30))
        if err > worst:
            worst, where = err, pid
    if worst > ENERGY_RTOL:
        return [f"sh_fit rows' energy_per_degree disagree with the stored light SH (worst: probe {where}, "
                f"off by {worst:.3g} of its total energy); the plot and table show the rows as stored."]
    return []


def _sh_section(store: Store, rows: BuildRows, out_dir: str) -> Section:
    sh_rows = list(rows.sh.values())
    energy = np.array([r["energy_per_degree"] for r in sh_rows], np.float64) if sh_rows else np.zeros((0, 0))
    histograms.energy_per_degree_plot(energy, os.path.join(out_dir, "sh_energy.png"))
    light_res = [r["light_residual"] for r in sh_rows]
    depth_res = [r["depth_residual"] for r in sh_rows]
    histograms.residual_histograms(light_res, depth_res, os.path.join(out_dir, "sh_residuals.png"))
    energy_rows = []
    if energy.size:
        frac = histograms.energy_fractions(energy)
        energy_rows = [[l, float(energy[:, l].mean()), float(np.median(energy[:, l])), float(frac[:, l].mean())]
                       for l in range(energy.shape[1])]
    res_rows = [[name, len(v), float(np.mean(v)), float(np.median(v)), float(np.max(v))]
                for name, v in (("light", light_res), ("depth", depth_res)) if v]
    return Section("Spherical harmonics", "sh", "Light energy per degree l is the sum over m and RGB of c_lm², "
                   "from the sh_fit rows; residuals are the relative L2 error of each cubemap against its "
                   "degree ≤ lmax fit (a small bright lamp alone makes it large).",
                   warnings=_energy_check(store, rows, energy),
                   blocks=[Row([Picture("sh_energy.png", "share of light energy per SH degree"),
                                Table("light SH energy per degree", ["degree", "mean energy", "median energy",
                                                                     "mean share of total"], energy_rows)]),
                           Row([Picture("sh_residuals.png", "SH fit residuals"),
                                Table("SH fit residuals", ["cubemap", "probes", "mean", "median", "max"],
                                      res_rows)])])


def _images_section(store: Store, rows: BuildRows, picked: list[str], out_dir: str) -> Section:
    os.makedirs(os.path.join(out_dir, "images"), exist_ok=True)
    sec = Section("Images and probes", "images",
                  f"{len(picked)} of {len(rows.images)} rendered images (a seeded sample). Each sheet shows the "
                  "image with its probes numbered by quadrant (q0 top-left, q1 top-right, q2 bottom-left, "
                  "q3 bottom-right), then per probe its light cubemap, the SH reconstruction at the same "
                  "exposure and the depth cubemap. Cubemaps are horizontal crosses: -X, -Z (the camera's "
                  "view), +X, +Z across, +Y above and -Y below -Z.")
    for image_id in picked:
        panel = image_panel(store, rows, image_id)
        rel = f"images/{_safe_name(image_id)}.png"
        image_sheet(panel, os.path.join(out_dir, rel))
        table, bad = [], set()
        for p in sorted(panel.probes, key=lambda p: p.quadrant):
            sh = rows.sh.get(p.probe_id, {})
            if p.status != "kept":
                bad.add(len(table))
            table.append([p.probe_id, p.quadrant, p.status, p.u, p.v, p.mean_intensity,
                          sh.get("light_residual"), sh.get("depth_residual"), p.reason])
        sec.blocks += [Heading(image_id),
                       Table("probes", ["probe", "quadrant", "status", "u", "v", "mean intensity", "light residual",
                                        "depth residual", "reason"], table, frozenset(bad)),
                       Picture(rel, alt=f"contact sheet of {image_id}")]
    return sec


def _panorama_section(store: Store, out_dir: str) -> Section | None:
    pano = sorted(_rows(store, "panoramas", ok_only=True), key=lambda r: r["item_id"])
    if not pano:
        return None
    shown = pano[:MAX_PANORAMAS]
    # tonemapped here from the stored latlongs, so the sheet shares the report's exposure rule
    images = [(r["item_id"], store.read_arrays(Store.unit_array_rel("panoramas", r["unit_key"]),
                                               ["latlong"])["latlong"].astype(np.float32)) for r in shown]
    panorama_sheet(images, os.path.join(out_dir, "panoramas.png"))
    table = [[r["item_id"], r["kind"], f"{r['width']}×{r['height']}", r["mean_radiance"], r["max_radiance"]]
             for r in pano]
    return Section("Outdoor panoramas", "panoramas", f"The first {len(shown)} of {len(pano)} panoramas of the "
                   "window pool (latlong, +Y up; row 0 is the zenith).",
                   blocks=[Table("panoramas", ["id", "kind", "size", "mean radiance", "max radiance"], table),
                           Picture("panoramas.png", "panoramas, each at its median exposure")])


def _gbuffer_section(store: Store, rows: BuildRows, picked: list[str], out_dir: str) -> Section:
    os.makedirs(os.path.join(out_dir, "gbuffers"), exist_ok=True)
    sec = Section("G-buffers and training targets", "gbuffers",
                  "Per sampled image: the albedo, world-normal and depth AOVs rendered with it, and for each "
                  "placed probe the 7×7 albedo and shading targets of its local patch (the outlined square; "
                  "shading = luminance of the image / luminance of the albedo), as the dataset stores them.")
    for image_id in picked:
        img = rows.images[image_id]
        a = rows.arrays(store, "render_camera", img["unit_key"], ["rgb", "albedo", "normal", "depth"])
        rgb, albedo = a["rgb"][0].astype(np.float32), a["albedo"][0].astype(np.float32)
        placed = [(s["item_id"], int(s["quadrant"]), int(s["u"]), int(s["v"]))
                  for s in sorted(rows.sampling.get(image_id, []), key=lambda s: s["item_id"])
                  if s["status"] == "ok" and s.get("u") is not None]
        targets = probe_targets(rgb, albedo, placed)
        rel = f"gbuffers/{_safe_name(image_id)}.png"
        gbuffer_sheet(image_id, rgb, albedo, a["normal"][0], a["depth"][0], targets, os.path.join(out_dir, rel))
        table = [[t.probe_id, t.quadrant, t.u, t.v, float(t.albedo.mean()), float(t.shading.mean()),
                  float(t.shading.min()), float(t.shading.max())] for t in targets]
        sec.blocks += [Heading(image_id),
                       Row([Picture(rel, alt=f"G-buffers of {image_id}"),
                            Table("7×7 targets", ["probe", "quadrant", "u", "v", "mean albedo", "mean shading",
                                                  "min shading", "max shading"], table)])]
    return sec


def ingest_record(store: Store, ingest_key: str):
    """The scene record an ingest unit stored."""
    from svlight.scenes.record import SceneRecord

    rel = Store.unit_array_rel("ingest", ingest_key)
    return SceneRecord.from_arrays(store.read_arrays(rel), store.read_attrs(rel))


def _rejected_views_section(store: Store, out_dir: str) -> Section:
    rejected = [r for r in _rows(store, "cameras", ok_only=False) if r["status"] == "rejected" and r.get("origin")]
    sec = Section("Rejected camera views", "rejected-views",
                  f"{len(rejected)} candidate views were rejected by the cameras stage. The first "
                  f"{min(len(rejected), MAX_GALLERY)} are ray cast from their recorded pose (one colour per "
                  "shape, light blue where rays leave the house) with the recorded reason.")
    if not rejected:
        return sec
    width = int(_config_value(store, "camera_render", "width") or 320)
    height = int(_config_value(store, "camera_render", "height") or 240)
    pw = min(width, VIEW_PREVIEW_WIDTH)
    ph = max(1, round(pw * height / width))
    shown = sorted(rejected, key=lambda r: r["item_id"])[:MAX_GALLERY]
    items: list[GalleryItem] = []
    warnings: list[str] = []
    try:
        from svlight.mitsuba.scene_builder import build_scene
        from svlight.mitsuba.variant import activate, choose_variant

        activate(choose_variant(str(_config_value(store, "render", "variant") or "auto")), 0)
        scenes: dict[str, Any] = {}
        for r in shown:
            ingest_key = row_inputs(r).key("ingest")
            if ingest_key not in scenes:
                scenes[ingest_key] = build_scene(ingest_record(store, ingest_key))
            pose = {"origin": r["origin"], "target": r["target"], "up": r["up"], "fov_deg": r["fov_deg"]}
            picture = view_picture(view_hits(scenes[ingest_key], pose, pw, ph))
            items.append(GalleryItem(r["item_id"], r.get("reason") or "", picture))
    except (ImportError, RuntimeError, KeyError, ValueError) as exc:  # Mitsuba unusable here: keep the table
        warnings.append(f"rejected views could not be ray cast ({type(exc).__name__}: {exc}); the table lists them")
    if items:
        gallery_sheet(items, os.path.join(out_dir, "rejected_views.png"), "rejected camera views", len(rejected))
        sec.blocks.append(Picture("rejected_views.png", "rejected candidate views, ray cast, with their reasons"))
    sec.warnings += warnings
    sec.blocks.append(Table("rejected views", ["view", "house", "room", "reason"],
                            [[r["item_id"], r.get("house_id"), r.get("room"), r.get("reason")]
                             for r in sorted(rejected, key=lambda r: r["item_id"])]))
    return sec


def _rejected_images_section(store: Store, rows: BuildRows, out_dir: str) -> Section:
    """Rendered images probe_sampling turned down whole (black, blown out, light-dominated), as rendered."""
    rejected = {}
    for image_id, samples in rows.sampling.items():
        reasons = {s.get("reason") for s in samples}
        if samples and all(s["status"] == "rejected" and not s.get("tries") for s in samples) and len(reasons) == 1:
            rejected[image_id] = reasons.pop() or ""  # an image-level rule: every quadrant, no draw made
    sec = Section("Rejected images", "rejected-images",
                  f"{len(rejected)} rendered images were turned down whole by probe_sampling (black, blown out, or "
                  "light-dominated: too many pixels over the configured multiple of the median), shown at the "
                  "exposure that maps their median to middle grey, with the recorded reason.")
    shown = sorted(rejected)[:MAX_GALLERY]
    items = []
    for image_id in shown:
        img = rows.images.get(image_id)
        if img is None:
            continue
        rgb = rows.arrays(store, "render_camera", img["unit_key"], ["rgb"])["rgb"][0].astype(np.float32)
        picture = tonemap(rgb, median_exposure(rgb)).astype(np.float32) / 255.0
        items.append(GalleryItem(image_id, rejected[image_id], picture))
    if items:
        gallery_sheet(items, os.path.join(out_dir, "rejected_images.png"), "images rejected whole", len(rejected))
        sec.blocks.append(Picture("rejected_images.png", "rejected images as rendered, with their reasons"))
    if rejected:
        sec.blocks.append(Table("rejected images", ["image", "reason"], [[k, rejected[k]] for k in sorted(rejected)]))
    return sec


def _rejected_probes_section(store: Store, rows: BuildRows, out_dir: str) -> Section:
    filtered = sorted((f for f in rows.filtered.values() if f["status"] == "rejected"), key=lambda f: f["item_id"])
    unplaced = sorted((s for ss in rows.sampling.values() for s in ss if s["status"] != "ok"),
                      key=lambda s: s["item_id"])
    sec = Section("Rejected probes", "rejected-probes",
                  f"{len(filtered)} rendered probes were dropped by the filter (pictured: their light cubemap at "
                  f"the exposure of their image, so a dark probe looks dark) and {len(unplaced)} probe places "
                  "found no position.")
    items = []
    for f in filtered[:MAX_GALLERY]:
        r = rows.rendered.get(f["item_id"])
        img = rows.images.get(f.get("image_id") or "")
        if r is None:
            continue
        light = rows.arrays(store, "render_probes", r["unit_key"], ["light", "depth"])["light"][r["index"]]
        exposure = 1.0
        if img is not None:
            rgb = rows.arrays(store, "render_camera", img["unit_key"], ["rgb"])["rgb"][0].astype(np.float32)
            exposure = median_exposure(rgb)
        items.append(GalleryItem(f["item_id"], f.get("reason") or "", probe_picture(np.asarray(light, np.float32),
                                                                                     exposure)))
    if items:
        gallery_sheet(items, os.path.join(out_dir, "rejected_probes.png"), "probes dropped by the filter",
                      len(filtered))
        sec.blocks.append(Picture("rejected_probes.png", "rejected probes' light cubemaps with their reasons"))
    sec.blocks.append(Table("rejected probes", ["probe", "stage", "reason"],
                            [[f["item_id"], "filter", f.get("reason")] for f in filtered]
                            + [[s["item_id"], "probe_sampling", s.get("reason")] for s in unplaced]))
    return sec


def build_warnings(store: Store, root: str, stages: list, rows: BuildRows) -> list[str]:
    """What a reader should look at first: empty val split, luminance off target, many rejections, failures."""
    out: list[str] = []
    by_stage = {s.stage: s for s in stages}
    if "split" in by_stage:
        from svlight.dataset.reader import open_dataset

        try:
            ds = open_dataset(root)
        except FileNotFoundError:
            ds = None
        if ds is not None:
            n_val, n_train = ds.probes("val").num_rows, ds.probes("train").num_rows
            if n_val == 0:
                out.append(f"the val split is empty ({n_train} train probes): 'svlight evaluate' has nothing to "
                           "score and training reports no val loss; build more houses or raise split.val_fraction")
            if n_train == 0:
                out.append("the train split is empty: there is nothing to train on")
    lum = np.array([r["median_luminance"] for r in rows.images.values() if r.get("median_luminance") is not None])
    if lum.size:
        med = float(np.median(lum))
        if not TARGET_MEDIAN_LUMINANCE / LUMINANCE_FACTOR <= med <= TARGET_MEDIAN_LUMINANCE * LUMINANCE_FACTOR:
            out.append(f"the median image luminance is {med:.3g}, far from the calibrated {TARGET_MEDIAN_LUMINANCE} "
                       f"(more than {LUMINANCE_FACTOR:g}x off): check the light scales "
                       "(scenes.procedural.light_base_radiance, lights.*)")
    for s in stages:
        total = sum(s.items.values())
        rejected = s.items.get("rejected", 0)
        if s.stage in CANDIDATE_STAGES:  # its items are candidates drawn until enough pass: judge its units
            if s.units.get("rejected"):
                out.append(f"{s.stage}: {s.units['rejected']} of {sum(s.units.values())} scene variant(s) got no "
                           "valid view (see Rejections)")
            continue
        if total and rejected / total > MANY_REJECTED:
            top = rejections(store, s.stage, grouped=True).most_common(1)
            cause = f"; most often ({top[0][1]}x) '{top[0][0]}'" if top else ""
            out.append(f"{s.stage}: {rejected} of {total} items rejected ({100 * rejected / total:.0f}%){cause}")
        if s.units.get("failed"):
            out.append(f"{s.stage}: {s.units['failed']} unit(s) failed (see Build status)")
    return out


def _warnings_section(warnings: list[str]) -> Section:
    return Section("Warnings", "warnings", "" if warnings else "No warnings: the val split has probes, the median "
                   f"image luminance is within {LUMINANCE_FACTOR:g}x of {TARGET_MEDIAN_LUMINANCE}, no stage rejected "
                   f"more than {100 * MANY_REJECTED:.0f}% of its items and no unit failed.", warnings=list(warnings))


# -- entry points ----------------------------------------------------------------------
def write_report(root: str, out_dir: str, max_images: int = 8, seed: int = 0) -> str:
    """Write ``out_dir/index.html`` and its PNGs for the build at ``root``; returns the index path."""
    store = Store(root)
    stages = _require_build(store, root)
    os.makedirs(out_dir, exist_ok=True)
    rows = load_rows(store)
    picked = sample_images(list(rows.images), max_images, seed)
    sections = [_warnings_section(build_warnings(store, root, stages, rows)),
                _overview_section(store, stages, rows), _images_section(store, rows, picked, out_dir),
                _gbuffer_section(store, rows, picked, out_dir),
                _probe_section(rows, out_dir), _sh_section(store, rows, out_dir),
                _rejection_section(store, stages, out_dir), _rejected_views_section(store, out_dir),
                _rejected_images_section(store, rows, out_dir), _rejected_probes_section(store, rows, out_dir),
                _dataset_section(root)]
    pano = _panorama_section(store, out_dir)
    if pano is not None:
        sections.append(pano)
    from svlight.report.house_stats import build_stats, source_sections  # house statistics (docs/scenes.md)

    sections += source_sections(build_stats(store), out_dir, prefix="houses_")
    from svlight.report.source_labels import source_label_sections  # file-based houses: names -> labels

    sections += source_label_sections(store)
    snap = snapshot(store) or {}
    name = snap.get("config", {}).get("build", {}).get("name", "build")
    subtitle = (f"root {store.url} · svlight {snap.get('svlight_version', '?')} · "
                f"{len(picked)} sampled images (seed {seed})")
    index = os.path.join(out_dir, "index.html")
    with open(index, "w", encoding="utf-8") as fh:
        fh.write(page_html(f"svlight QA report: {name}", subtitle, sections))
    return index


def write_probe_preview(root: str, probe_id: str, out_png: str) -> str:
    """One PNG for one probe: its cubemap cross, SH reconstruction, depth, and the image with it marked."""
    store = Store(root)
    _require_build(store, root)
    rows = load_rows(store)
    owner = next((img for img, probes in rows.sampling.items() if any(p["item_id"] == probe_id for p in probes)),
                 None)
    if owner is None:
        known = sorted(p["item_id"] for probes in rows.sampling.values() for p in probes)
        hint = f" (e.g. {', '.join(known[:3])})" if known else " (no probes sampled yet)"
        raise ReportError(f"{root}: unknown probe id {probe_id!r}{hint}")
    if owner not in rows.images:
        raise ReportError(f"{root}: the image {owner!r} of probe {probe_id!r} has no render")
    panel = image_panel(store, rows, owner)
    probe = next(p for p in panel.probes if p.probe_id == probe_id)
    if probe.u is None:
        raise ReportError(f"{root}: probe {probe_id!r} was not placed ({probe.status}: {probe.reason})")
    parent = os.path.dirname(os.path.abspath(out_png))
    os.makedirs(parent, exist_ok=True)
    return probe_sheet(panel, probe_id, out_png)

