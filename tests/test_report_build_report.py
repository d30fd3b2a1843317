"""The QA report of the smoke build: every figure is a valid PNG, tables carry the manifests' numbers,
headless Chromium renders the page with all images loaded, and ``svlight preview`` writes one probe's PNG."""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure
from typer.testing import CliRunner

from svlight.cli import app
from svlight.storage.manifest_query import build_status, current_table, dataset_dir, rejections
from svlight.storage.store import Store
from svlight.pipeline.inputs import row_inputs
from svlight.report import ReportError, write_probe_preview, write_report
from svlight.report.build_report import sample_images
from svlight.report.contact_sheets import ImagePanel, ProbePanel, draw_image
from svlight.report.histograms import energy_fractions, reason_category
from svlight.report.html import Picture, Section, page_html

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium (/usr/bin/chromium) is not "
                                    "installed: scripts/setup.sh installs it")


def _svlight(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "svlight", *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def smoke_root(smoke_build: Path) -> str:
    """The session's smoke build (conftest.py), shared with test_stages_build: only read here."""
    return str(smoke_build)


@pytest.fixture(scope="module")
def report_index(smoke_root, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report")
    proc = _svlight("report", smoke_root, "--out", str(out), "--images", "8")
    assert proc.returncode == 0, proc.stderr[-3000:]
    index = Path(proc.stdout.strip().splitlines()[-1])
    assert index == out / "index.html" and index.exists()
    return index


def _img_srcs(index: Path) -> list[str]:
    return [html.unescape(s) for s in re.findall(r'<img src="([^"]+)"', index.read_text())]


def _chromium(url: str, tmp: Path, *mode: str) -> subprocess.CompletedProcess:
    return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={tmp / 'profile'}", *mode, url],
                          capture_output=True, text=True, timeout=90)


# -- the report's files and numbers ----------------------------------------------------
def test_every_img_src_is_a_valid_png_next_to_the_index(report_index, smoke_root):
    srcs = _img_srcs(report_index)
    store = Store(smoke_root)
    image_ids = current_table(store, "render_camera")["image_id"].to_pylist()
    # per image (the smoke build has fewer than 8) a contact sheet and a G-buffer sheet; 4 summary plots,
    # the panoramas; a gallery of rejected views and one of rejected probes when there are any; and the
    # house-statistics histograms (svlight.report.house_stats)
    views = any(r["status"] == "rejected" for r in current_table(store, "cameras", ok_only=False).to_pylist())
    probes = any(r["status"] == "rejected" for r in current_table(store, "filter", ok_only=False).to_pylist())
    # an image probe_sampling turned down whole (every quadrant rejected before any draw) has a gallery too
    sampling = current_table(store, "probe_sampling", ok_only=False).to_pylist()
    whole = any(r["status"] == "rejected" and not r["tries"] for r in sampling)
    houses = [s for s in srcs if s.startswith("houses_")]
    assert len(srcs) - len(houses) == 2 * len(image_ids) + 5 + views + probes + whole and len(houses) >= 10
    assert whole == ("rejected_images.png" in srcs)
    assert {f"images/{i}.png" for i in image_ids} <= set(srcs)
    assert {f"gbuffers/{i}.png" for i in image_ids} <= set(srcs)
    assert ("rejected_views.png" in srcs) == views and ("rejected_probes.png" in srcs) == probes
    for src in srcs:
        assert not os.path.isabs(src) and ".." not in src
        path = report_index.parent / src
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src
        img = matplotlib.image.imread(path)
        assert img.ndim == 3 and min(img.shape[:2]) >= 32, (src, img.shape)
        assert img[..., :3].std() > 0.02, f"{src} is blank"


def test_tables_carry_the_manifest_numbers(report_index, smoke_root):
    page = html.unescape(report_index.read_text())
    store = Store(smoke_root)
    for s in build_status(store):
        cells = [s.stage, s.planned, s.units.get("ok", 0), s.units.get("rejected", 0), s.units.get("failed", 0),
                 s.units.get("pending", 0), s.items.get("ok", 0), s.items.get("rejected", 0), s.stale]
        row = "".join(f"<td>{c}</td>" if isinstance(c, str) else f'<td class="num">{c}</td>' for c in cells)
        assert row in page, f"status row of {s.stage} missing"
    card = json.loads(store.read_bytes(f"{dataset_dir(store)}/card.json"))
    for k, v in card["counts"].items():
        assert f'<td>{k}</td><td class="num">{v}</td>' in page
    for stage in ("probe_sampling", "filter"):
        for summary, n in rejections(store, stage, grouped=True).items():
            assert "#" not in summary
            assert f'<td>{stage}</td><td>{summary}</td><td class="num">{n}</td>' in page
    assert page.count("<tr><td class=\"num\">") >= 6  # the energy table: one row per degree 0..5


def test_energy_warning_appears_exactly_when_rows_disagree_with_the_stored_sh(report_index, smoke_root):
    """Cross-check of the manifests' energy_per_degree against Σ c² of the stored light SH."""
    store = Store(smoke_root)
    rows = current_table(store, "sh_fit").to_pylist()
    deg = np.floor(np.sqrt(np.arange(36))).astype(int)
    worst = 0.0
    for r in rows:
        c = store.read_arrays(Store.unit_array_rel("sh_fit", r["unit_key"]), ["light_sh"])["light_sh"][r["index"]]
        e = np.array([(c[deg == l].astype(np.float64) ** 2).sum() for l in range(6)])
        worst = max(worst, np.abs(e - np.asarray(r["energy_per_degree"])).max() / e.sum())
    warned = "energy_per_degree disagree with the stored light SH" in html.unescape(report_index.read_text())
    assert warned == (worst > 1e-3), worst


# -- the page in a browser -------------------------------------------------------------
@needs_chromium
def test_chromium_screenshot_is_not_blank(report_index, tmp_path):
    shot = tmp_path / "shot.png"
    proc = _chromium(report_index.as_uri(), tmp_path, f"--screenshot={shot}", "--window-size=1280,2000")
    assert shot.exists(), proc.stderr[-2000:]
    img = matplotlib.image.imread(shot)[..., :3]
    assert img.shape[:2] == (2000, 1280)
    assert img.std() > 0.1
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 500, len(colours)


@needs_chromium
def test_chromium_loads_every_image(report_index, tmp_path):
    proc = _chromium(report_index.as_uri(), tmp_path, "--dump-dom", "--virtual-time-budget=5000")
    title = re.search(r"<title>(.*?)</title>", proc.stdout, re.S)
    assert title, proc.stderr[-2000:]
    n = len(_img_srcs(report_index))
    assert f"[images-ok {n}/{n}]" in title.group(1), title.group(1)


@needs_chromium
def test_chromium_check_reports_a_broken_image(tmp_path):
    """The in-page check can fail: a missing PNG turns the title to images-broken."""
    good = tmp_path / "good.png"
    matplotlib.image.imsave(good, np.random.default_rng(0).random((8, 8, 3)))
    page = tmp_path / "index.html"
    page.write_text(page_html("t", "", [Section("s", "s", blocks=[Picture("good.png"), Picture("missing.png")])]))
    proc = _chromium(page.as_uri(), tmp_path, "--dump-dom", "--virtual-time-budget=5000")
    assert "[images-broken 1/2]" in proc.stdout, proc.stdout[:500]


# -- preview and errors ----------------------------------------------------------------
def _cli(*args: str):
    """The CLI in this process (a subprocess costs seconds of imports per call)."""
    return CliRunner().invoke(app, list(args))


def test_preview_cli_writes_one_probe_png(smoke_root, tmp_path):
    pid = current_table(Store(smoke_root), "sh_fit")["probe_id"][0].as_py()
    out = tmp_path / "sub" / "probe.png"
    result = _cli("preview", smoke_root, "--probe", pid, "--out", str(out))
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == str(out)
    img = matplotlib.image.imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 600 and img[..., :3].std() > 0.05


def test_preview_cli_names_the_root_for_an_unknown_probe(smoke_root):
    result = _cli("preview", smoke_root, "--probe", "no-such-probe-q9")
    assert result.exit_code == 2
    assert smoke_root in result.output and "no-such-probe-q9" in result.output


def test_report_cli_names_the_root_when_there_is_no_build(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    result = _cli("report", str(empty), "--out", str(tmp_path / "rep"))
    assert result.exit_code == 2 and str(empty) in result.output and "no build" in result.output
    assert not (tmp_path / "rep").exists()


def test_preview_of_a_probe_that_was_never_placed_is_refused(tmp_path):
    """A quadrant whose probe was rejected has nothing to preview: refused, naming why. Probes 2 m off their
    surface with one draw are rejected in some views; which views depends on the keyed poses, so seeds are
    tried from 7 (the first that shows one with today's keys) until a build has such a probe."""
    from svlight.cli import smoke_config
    from svlight.pipeline.config import config_from_dict, config_to_dict
    from svlight.pipeline.runner import BuildOptions, run_build

    for seed in range(7, 7 + 16):
        root = tmp_path / f"root{seed}"
        d = config_to_dict(smoke_config(str(root)))
        d["probe_sampling"].update(offset_m=2.0, max_tries=1, max_bright_fraction=1.0)
        d["build"]["seed"] = seed
        assert run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="probe_sampling"),
                         console=None).exit_code == 0
        table = current_table(Store(str(root)), "probe_sampling", ok_only=False).to_pylist()
        unplaced = [r["item_id"] for r in table if r["status"] != "ok"]
        if unplaced:
            break
    assert unplaced, "no seed from 7 to 22 left a quadrant without a probe"
    with pytest.raises(ReportError, match="not placed"):
        write_probe_preview(str(root), unplaced[0], str(tmp_path / "x.png"))


# -- small pieces ----------------------------------------------------------------------
def test_image_sample_is_seeded_sorted_and_bounded():
    ids = [f"img{i:03d}" for i in range(50)]
    a, b = sample_images(ids, 8, seed=3), sample_images(ids[::-1], 8, seed=3)
    assert a == b == sorted(a) and len(set(a)) == 8 and set(a) <= set(ids)
    assert sample_images(ids, 8, seed=4) != a
    assert sample_images(ids[:5], 8, seed=0) == ids[:5]


def test_probe_markers_sit_on_their_pixels():
    panel = ImagePanel("img", np.full((48, 64, 3), 0.2, np.float32), (
        ProbePanel("p0", 0, "kept", u=10, v=7), ProbePanel("p3", 3, "filtered", u=50, v=40),
        ProbePanel("p1", 1, "not sampled (rejected)")))
    ax = Figure().add_subplot()
    draw_image(ax, panel, exposure=1.0)
    marks = [(line.get_xdata()[0], line.get_ydata()[0], line.get_marker()) for line in ax.lines
             if len(line.get_xdata()) == 1]
    assert marks == [(10, 7, "o"), (50, 40, "X")]
    assert sorted(t.get_text() for t in ax.texts) == ["q0", "q3"]


def test_image_sheet_draws_every_probe_state(tmp_path):
    """Kept, filtered (no SH), unrendered and unplaced probes all make a readable sheet."""
    from svlight.report.contact_sheets import image_sheet
    from svlight.sh.projection import project_cubemap

    rng = np.random.default_rng(1)
    light = rng.random((6, 8, 8, 3)).astype(np.float32)
    depth = rng.uniform(0.5, 4.0, (6, 8, 8)).astype(np.float32)
    depth[0, :2] = 20.0  # misses
    probes = (ProbePanel("p0", 0, "kept", u=5, v=5, light=light, depth=depth, light_sh=project_cubemap(light, 5),
                         far_m=20.0, mean_intensity=0.5, light_residual=0.3),
              ProbePanel("p1", 1, "filtered", u=40, v=6, light=light * 1e-3, depth=depth, far_m=20.0,
                         reason="dark / behind a surface: mean intensity 0.0005 < 0.01"),
              ProbePanel("p2", 2, "not rendered", u=6, v=40),
              ProbePanel("p3", 3, "not sampled (rejected)", reason="no hit after 10 draws"))
    out = image_sheet(ImagePanel("img", rng.random((48, 64, 3)).astype(np.float32), probes), str(tmp_path / "s.png"))
    img = matplotlib.image.imread(out)
    assert img.shape[1] == 1200 and img.shape[0] > 1000  # image row + one row per placed probe (3)
    assert img[..., :3].std() > 0.1


def test_reason_categories_and_energy_shares():
    assert reason_category("dark / behind a surface: mean intensity 0.0042 < 0.01") == \
        "dark / behind a surface: mean intensity # < #"
    assert reason_category("no hit after 10 draws") == reason_category("no hit after 3 draws")
    frac = energy_fractions(np.array([[1.0, 3.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(frac, [[0.25, 0.75, 0.0], [0.0, 0.0, 0.0]])


def test_write_report_is_deterministic_in_its_html(report_index, smoke_root, tmp_path):
    again = write_report(smoke_root, str(tmp_path / "again"), max_images=8, seed=0)
    assert Path(again).read_text() == report_index.read_text()


# -- warnings, G-buffers and targets, rejected views -------------------------------------
def test_warnings_come_first_and_name_the_empty_val_split(report_index, smoke_root):
    from svlight.dataset.reader import open_dataset

    page = html.unescape(report_index.read_text())
    first = page.index("<section")
    assert page[first:].startswith('<section id="warnings">')
    empty_val = open_dataset(smoke_root).probes("val").num_rows == 0  # the smoke build has one house
    assert ("the val split is empty" in page) == empty_val


def test_build_warnings_thresholds(smoke_root):
    from svlight.report import build_report as br

    store = Store(smoke_root)
    stages, rows = build_status(store), br.load_rows(store)
    base = br.build_warnings(store, smoke_root, stages, rows)
    assert not any("luminance" in w for w in base) or "far from the calibrated" in " ".join(base)
    dark = {k: {**r, "median_luminance": 0.18 / 2.5} for k, r in rows.images.items()}
    warned = br.build_warnings(store, smoke_root, stages, dataclasses_replace(rows, images=dark))
    assert any("median image luminance is 0.072" in w for w in warned)
    near = {k: {**r, "median_luminance": 0.18 * 1.5} for k, r in rows.images.items()}
    assert not any("luminance" in w for w in br.build_warnings(store, smoke_root, stages,
                                                                dataclasses_replace(rows, images=near)))


def dataclasses_replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)


def test_gbuffer_targets_are_the_datasets(smoke_root):
    """The 7x7 targets the report draws are the ones the consolidated dataset stores for training."""
    from svlight.dataset.reader import open_dataset
    from svlight.report import build_report as br
    from svlight.report.gbuffers import probe_targets

    store = Store(smoke_root)
    rows = br.load_rows(store)
    ds = open_dataset(smoke_root)
    probes = ds.probes("train").to_pylist()
    assert probes
    checked = 0
    for p in probes:
        img = rows.images.get(p["image_id"])
        s = next((s for s in rows.sampling.get(p["image_id"], []) if s["item_id"] == p["probe_id"]), None)
        if img is None or s is None:
            continue
        a = rows.arrays(store, "render_camera", img["unit_key"], ["rgb", "albedo"])
        [t] = probe_targets(a["rgb"][0].astype(np.float32), a["albedo"][0].astype(np.float32),
                            [(p["probe_id"], int(s["quadrant"]), int(s["u"]), int(s["v"]))])
        stored = ds.probe_arrays("train", [p["index"]], ["albedo", "shading"])
        np.testing.assert_allclose(t.albedo, stored["albedo"][0], rtol=2e-3, atol=1e-4)
        np.testing.assert_allclose(t.shading, stored["shading"][0], rtol=2e-3, atol=1e-4)
        checked += 1
    assert checked == len(probes)


def test_rejected_view_pictures_match_the_figures_the_cameras_stage_recorded(smoke_root):
    """Each ray-cast picture of a rejected view sees what the stage judged: its hit and single-surface shares."""
    from svlight.mitsuba.scene_builder import build_scene
    from svlight.mitsuba.variant import activate, choose_variant
    from svlight.report.build_report import ingest_record
    from svlight.report.galleries import view_hits

    store = Store(smoke_root)
    rejected = [r for r in current_table(store, "cameras", ok_only=False).to_pylist() if r["status"] == "rejected"]
    if not rejected:
        pytest.skip("the smoke build rejected no candidate view")
    activate(choose_variant("auto"), 0)
    scene = build_scene(ingest_record(store, row_inputs(rejected[0]).key("ingest")))
    for r in rejected[:4]:
        figures = json.loads(r["figures"])
        pose = {"origin": r["origin"], "target": r["target"], "up": r["up"], "fov_deg": r["fov_deg"]}
        hits = view_hits(scene, pose, 64, 48)
        # the stage judged a 16-wide ray grid; the picture casts every pixel: shares agree to grid accuracy
        assert abs(hits.hit_fraction - figures["hit_fraction"]) < 0.08, (r["item_id"], figures)
        assert abs(hits.max_surface_fraction - figures["max_surface_fraction"]) < 0.08, (r["item_id"], figures)


def test_rejected_probes_gallery_pictures_each_dropped_probe(smoke_root, tmp_path):
    """A probe the filter dropped appears in the gallery and the table with its reason."""
    from svlight.report import build_report as br
    from svlight.report.html import Picture as Pic, Table as Tab

    store = Store(smoke_root)
    rows = br.load_rows(store)
    pid = sorted(rows.rendered)[0]
    reason = "dark / behind a surface: mean intensity 0.0005 < 0.01"
    filtered = {**rows.filtered, pid: {**rows.filtered[pid], "status": "rejected", "reason": reason}}
    sec = br._rejected_probes_section(store, dataclasses_replace(rows, filtered=filtered), str(tmp_path))
    [pic] = [b for b in sec.blocks if isinstance(b, Pic)]
    img = matplotlib.image.imread(tmp_path / pic.src)
    assert img.ndim == 3 and img[..., :3].std() > 0.02
    [table] = [b for b in sec.blocks if isinstance(b, Tab)]
    assert [pid, "filter", reason] in [list(r) for r in table.rows]


def test_house_sections_carry_the_build_figures(report_index, smoke_root):
    from svlight.report.house_stats import build_stats, summary

    store = Store(str(smoke_root))
    stats = build_stats(store)
    (house,) = stats
    assert house["source"] == "mesh" and house["rooms"] == 2 and house["windows"] >= 1
    cams = [r for r in current_table(store, "cameras").to_pylist() if not r["supplied"]]
    assert len(house["views"]) == len(cams) >= 1
    images = current_table(store, "render_camera").to_pylist()
    assert house["median_luminance"] == pytest.approx(float(np.median([r["median_luminance"] for r in images])))
    fig = summary(stats)["mesh"]
    text = report_index.read_text()
    assert "Houses: mesh" in text and f'<td class="num">{fig["kept_views"]}</td>' in text
