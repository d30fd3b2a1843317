"""The real stages end to end on the smoke house: contracts, recorded reasons, determinism."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline_helpers import cli_here
from svlight.cli import smoke_config
from svlight.storage.manifest_query import current_table, rejections
from svlight.dataset.reader import open_dataset
from svlight.pipeline.config import config_from_dict, config_to_dict
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.store import Store
from svlight.pipeline.verify import verify

STAGES = ("ingest", "panoramas", "lights", "cameras", "render_camera", "probe_sampling", "render_probes",
          "filter", "sh_fit", "split")


def _cfg(root: Path, **overrides):
    d = config_to_dict(smoke_config(str(root)))
    for dotted, value in overrides.items():
        section, key = dotted.split(".")
        d[section][key] = value
    return config_from_dict(d)


@pytest.fixture(scope="module")
def smoke_root(smoke_build: Path) -> Path:
    """The session's smoke build (conftest.py; the config ``_cfg`` gives): read, or copied before a re-build."""
    return smoke_build


def _copy(smoke_root: Path, tmp_path: Path) -> Path:
    """A private copy of the smoke build: a test that changes a setting re-runs only the stages it keys.

    The units upstream of the change are the ones the copy already holds (same keys), so the test
    pays only for what it checks; the copy keeps the session's build untouched for the other tests.
    """
    root = tmp_path / "copy"
    shutil.copytree(smoke_root, root)
    return root


def test_every_stage_runs_and_verifies(smoke_root: Path) -> None:
    store = Store(str(smoke_root))
    for stage in STAGES:
        t = current_table(store, stage)
        assert t is not None and t.num_rows > 0, stage
    rep = verify(store)
    assert rep.clean, rep.problems


def test_images_and_probes_are_physical(smoke_root: Path) -> None:
    store = Store(str(smoke_root))
    img = current_table(store, "render_camera").to_pylist()[0]
    arr = store.read_arrays(img["array_path"])
    assert arr["rgb"].dtype == np.float16 and arr["rgb"].shape == (1, 48, 64, 3)
    assert np.isfinite(arr["rgb"].astype(np.float32)).all() and float(arr["rgb"].max()) > 0
    probes = current_table(store, "render_probes").to_pylist()
    light = store.read_arrays(probes[0]["array_path"])["light"]
    depth = store.read_arrays(probes[0]["array_path"])["depth"]
    assert light.shape[1:] == (6, 8, 8, 3) and depth.shape[1:] == (6, 8, 8)
    assert (depth > 0).all()
    # Probes sit inside a house a few metres across: every depth is bounded by the house.
    ingest = current_table(store, "ingest").to_pylist()[0]
    extent = np.linalg.norm(np.subtract(ingest["bbox_max"], ingest["bbox_min"]))
    assert (depth[depth < 20.0] <= extent + 1e-3).all()


def test_camera_images_are_denoised_with_the_raw_image_kept(smoke_root: Path) -> None:
    store = Store(str(smoke_root))
    for img in current_table(store, "render_camera").to_pylist():
        assert img["denoiser"].startswith("oidn 2.5") and img["denoise_skipped"] == "" and img["raw_stored"]
        arr = store.read_arrays(img["array_path"])
        assert arr["rgb_raw"].shape == arr["rgb"].shape and not np.array_equal(arr["rgb_raw"], arr["rgb"])


def test_adaptive_probes_record_their_spp_and_error(smoke_root: Path) -> None:
    cfg = _cfg(smoke_root).probes
    for p in current_table(Store(str(smoke_root)), "render_probes").to_pylist():
        assert p["sampling"] == "adaptive" and p["spp"] % cfg.round_spp == 0
        assert cfg.min_rounds * cfg.round_spp <= p["spp"] <= cfg.max_spp
        assert np.isfinite(p["sh_error_l2"]) and np.isfinite(p["sh_error_l5"])
        if p["converged"]:
            assert p["sh_error_l2"] <= cfg.tol_l2 and p["sh_error_l5"] <= cfg.tol_l5
        else:
            assert p["spp"] == cfg.max_spp


def test_a_denoiser_that_cannot_load_is_recorded_and_the_build_goes_on(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyoidn", None)  # `import pyoidn` fails in this (sync) build
    root = tmp_path / "root"
    report = run_build(_cfg(root), str(root), BuildOptions(cluster="sync", until="render_camera"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    store = Store(str(root))
    for img in current_table(store, "render_camera").to_pylist():
        assert img["denoiser"] == "" and img["denoise_skipped"].startswith("pyoidn unavailable:")
        assert not img["raw_stored"] and "rgb_raw" not in store.read_arrays(img["array_path"])


def test_probe_positions_follow_the_camera_facing_normal(smoke_root: Path) -> None:
    store = Store(str(smoke_root))
    for row in current_table(store, "probe_sampling").to_pylist():
        offset = np.subtract(row["position"], row["hit_point"])
        assert np.linalg.norm(offset) == pytest.approx(0.10, abs=1e-5)
        assert np.allclose(offset / np.linalg.norm(offset), row["normal"], atol=1e-5)


def test_dataset_is_consolidated(smoke_root: Path) -> None:
    ds = open_dataset(str(smoke_root))
    counts = ds.card["counts"]
    probes = ds.probes()
    assert counts["train_probes"] + counts["val_probes"] == probes.num_rows > 0
    row = probes.to_pylist()[0]
    arrays = ds.probe_arrays(row["split"], [row["index"]])
    assert arrays["light_sh"].shape == (1, 36, 3) and arrays["depth_sh"].shape == (1, 36)
    assert arrays["albedo"].shape == (1, 7, 7, 3) and arrays["shading"].shape == (1, 7, 7)
    # Depth SH of a positive distance field has a positive DC term: 4π-mean · Y00.
    assert arrays["depth_sh"][0, 0] > 0
    img = ds.images(row["split"], [row["image_index"]])
    assert img.shape == (1, 48, 64, 3)


def test_bad_panorama_file_fails_only_itself(tmp_path: Path) -> None:
    hdri = tmp_path / "hdri"
    hdri.mkdir()
    (hdri / "not_hdr.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 64)
    root = tmp_path / "root"
    cfg = _cfg(root, **{"panoramas.hdri_dir": str(hdri)})
    report = run_build(cfg, str(root), BuildOptions(cluster="sync"))
    pano = next(s for s in report.stages if s.name == "panoramas")
    assert pano.counts["failed"] == 1 and pano.counts["ok"] == 2
    assert any("not_hdr.png" in line for line in pano.failures)
    assert report.exit_code == 1
    assert next(s for s in report.stages if s.name == "split").counts["ok"] == 1  # the build went on


def test_house_with_no_valid_camera_is_rejected_with_reason(smoke_root: Path, tmp_path: Path) -> None:
    root = _copy(smoke_root, tmp_path)
    cfg = _cfg(root, **{"cameras.max_single_surface_fraction": 0.0, "cameras.max_tries": 3})
    report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="cameras"))
    cams = next(s for s in report.stages if s.name == "cameras")
    assert cams.submitted == 1 and cams.counts["rejected"] == 1  # re-run on the copy, and rejected
    reasons = rejections(Store(str(root)), "cameras")
    assert any("no valid view" in r and "one surface fills" in r for r in reasons), reasons


def test_dark_probes_are_rejected_not_failed(smoke_root: Path, tmp_path: Path) -> None:
    root = _copy(smoke_root, tmp_path)
    cfg = _cfg(root, **{"filter.min_mean_intensity": 1e6})
    report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="filter"))
    filt = next(s for s in report.stages if s.name == "filter")
    assert filt.submitted == filt.planned  # every filter unit ran under the new threshold
    assert filt.counts["rejected"] == filt.planned > 0 and not filt.counts.get("failed")
    reasons = rejections(Store(str(root)), "filter")
    assert all(r.startswith("dark / behind a surface") for r in reasons)


def test_probe_that_never_hits_is_rejected_with_reason(tmp_path: Path) -> None:
    # An offset of 2 m crosses a wall or furniture from some hits in a 2-room house, or the pixel ray
    # hits nothing. Which views show such a probe depends on the keyed poses (any change to a key moves
    # them: 4 of the first 16 seeds show one), so try up to 16 seeds, from the first that shows one with
    # today's keys (7): at least one must, and every rejection must carry its reason.
    found: list[str] = []
    for seed in range(7, 7 + 16):
        root = tmp_path / f"root{seed}"
        cfg = _cfg(root, **{"probe_sampling.offset_m": 2.0, "probe_sampling.max_tries": 1, "build.seed": seed,
                          "probe_sampling.max_bright_fraction": 1.0})  # the image rule is tested elsewhere
        report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="probe_sampling"))
        assert report.exit_code == 0
        reasons = rejections(Store(str(root)), "probe_sampling")
        assert all(any(why in r for why in ("offset crosses a surface", "no hit", "below the floor")) for r in reasons), \
            reasons
        found += list(reasons)
        if found:
            break
    assert found


def test_two_processes_give_bit_identical_builds(smoke_root: Path, tmp_path: Path) -> None:
    """``svlight smoke`` in a fresh process gives the digest of the module's build made in this one.

    Two processes: this one (which has run other renders before) and a fresh interpreter; the
    digest covers every unit's key and the checksums of its arrays as read back.
    """
    root = tmp_path / "fresh"
    proc = subprocess.run([sys.executable, "-m", "svlight", "smoke", "--out", str(root), "--workers", "0"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    fresh, here = verify(Store(str(root))), verify(Store(str(smoke_root)))
    assert fresh.clean and here.clean, fresh.problems + here.problems
    assert fresh.digest == here.digest


def test_changing_probe_spp_reruns_only_downstream(smoke_root: Path, tmp_path: Path) -> None:
    root = _copy(smoke_root, tmp_path)
    cfg = _cfg(root, **{"probes.spp": 8, "probes.sampling": "fixed"})
    report = run_build(cfg, str(root), BuildOptions(cluster="sync"))
    ran = {s.name: s.submitted for s in report.stages}
    probes = current_table(Store(str(root)), "render_probes").to_pylist()
    assert all(p["sampling"] == "fixed" and p["spp"] == 8 and p["sh_error_l5"] is None for p in probes)
    for upstream in ("ingest", "panoramas", "lights", "cameras", "render_camera", "probe_sampling"):
        assert ran[upstream] == 0, (upstream, ran)
    for downstream in ("render_probes", "filter", "sh_fit", "split"):
        assert ran[downstream] > 0, (downstream, ran)
    res = cli_here("status", str(root), "--json")
    assert res.returncode == 0, res.stderr
    status = json.loads(res.stdout)
    assert status["render_probes"]["stale"] > 0  # the old probes stay for gc --stale


def test_window_portals_are_selectable_for_probes(smoke_root: Path, tmp_path: Path) -> None:
    """probes.portals reaches the renderer: same expectation as without portals (loosely, at 8 spp)."""
    means = []
    for portals in (False, True):
        root = _copy(smoke_root, tmp_path / f"portals{portals}")
        cfg = _cfg(root, **{"probes.portals": portals, "probes.spp": 8})
        report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="render_probes"))
        assert report.exit_code == 0, [s.failures for s in report.stages]
        assert next(s for s in report.stages if s.name == "render_probes").submitted > 0
        store = Store(str(root))
        rows = current_table(store, "render_probes").to_pylist()
        light = np.stack([store.read_arrays(r["array_path"])["light"] for r in rows])
        assert np.isfinite(light).all()
        means.append(float(light.mean()))
    assert means[1] == pytest.approx(means[0], rel=0.35), means


def test_bdpt_is_selectable_for_probes_and_cameras(smoke_root: Path, tmp_path: Path) -> None:
    root = _copy(smoke_root, tmp_path)
    cfg = _cfg(root, **{"probes.integrator": "bdpt", "camera_render.integrator": "bdpt"})
    report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="render_probes"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    store = Store(str(root))
    rows = current_table(store, "render_probes").to_pylist()
    assert rows and all(r["integrator"] == "bdpt" for r in rows)
    light = store.read_arrays(rows[0]["array_path"])["light"]
    assert np.isfinite(light).all() and light.mean() > 0
