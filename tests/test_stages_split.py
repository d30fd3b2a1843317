"""The split stage's consolidated dataset on a 3-house build: read by third-party tools, cubemaps, EXR export."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from svlight.cli import app
from svlight.storage.manifest_query import current_table
from svlight.dataset.reader import open_dataset
from svlight.dataset.split_rule import assign_splits
from svlight.export.cross import cross_to_cube
from svlight.export.cube import strip_to_cube
from svlight.export.exr import read_exr
from svlight.pipeline.config import preset_config
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.store import Store


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> Path:
    """Three procedural houses at the smoke preset's sizes (8x8 faces, 64x48 images).

    The plain boxes style: this file tests the dataset's layout, and furnished homes take twice as long.
    Adaptive probes stop after two rounds of 4 spp (the preset's 8 to 16 rounds cost half the build,
    each round one render launch): nothing here reads the probes' noise, only where their values land.
    """
    path = tmp_path_factory.mktemp("split3")
    cfg = preset_config("smoke", {"scenes": {"source": "procedural", "n_houses": 3, "procedural": {"style": "boxes"}},
                                  "probes": {"min_rounds": 2, "max_spp": 8}})
    report = run_build(cfg, str(path), BuildOptions(cluster="sync"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    return path


# Runs in a fresh interpreter with only third-party packages: what a user without svlight can do.
THIRD_PARTY = textwrap.dedent('''
    import json, sys
    from pathlib import Path
    import duckdb, numpy as np, pandas as pd, pyarrow.parquet as pq, xarray as xr, zarr

    d = Path(sys.argv[1])
    card = json.loads((d / "card.json").read_text())
    out = {"card_counts": card["counts"], "licences": card["licences"], "fields": sorted(card["fields"])}
    out["duckdb"] = dict(duckdb.sql(f"SELECT split, count(*) FROM read_parquet('{d / 'probes.parquet'}') "
                                    "GROUP BY split").fetchall())
    out["pandas_images"] = len(pd.read_parquet(d / "images.parquet"))
    out["houses"] = pq.read_table(d / "houses.parquet").to_pylist()
    m = Path(sys.argv[2]) / "manifests"  # the build's own manifests are plain Parquet too
    out["manifest_ok_probes"] = duckdb.sql(f"SELECT count(*) FROM read_parquet('{m}/render_probes/*.parquet', "
                                           "union_by_name=true) WHERE status = 'ok'").fetchall()[0][0]
    out["manifest_split_houses"] = sorted(pd.concat([pd.read_parquet(f) for f in (m / "split").glob("*.parquet")])
                                          ["house_id"])
    out["splits"] = {}
    for split in ("train", "val"):
        ds = xr.open_zarr(d / f"{split}.zarr")
        z = zarr.open_group(str(d / f"{split}.zarr"), mode="r")
        same = all(np.array_equal(ds[v].values, z[v][...], equal_nan=True) for v in ds.data_vars)  # no fill masking
        pid = str(ds.probe_id.values[-1]) if ds.sizes.get("probe_id") else None
        out.setdefault("coords", {})[split] = {
            "probe_id": [str(x) for x in ds.probe_id.values], "image_id": [str(x) for x in ds.image_id.values],
            "face": [str(x) for x in ds.face.values],
            "sel": None if pid is None else bool(np.array_equal(ds.light_cube.sel(probe_id=pid, face="+Y").values,
                                                               z["light_cube"][-1, 2])),
            "shading_max": float(np.nanmax(ds.shading.values)) if ds.sizes.get("probe_id") else None}
        out.setdefault("sh_coords", {})[split] = [list(ds[c].dims) + ds[c].values.tolist() for c in ("sh_l", "sh_m")]
        out["splits"][split] = {
            "attrs": dict(ds.attrs), "same_as_zarr": bool(same),
            "vars": {v: {"dims": list(ds[v].dims), "shape": list(ds[v].shape), "attrs": dict(ds[v].attrs)}
                     for v in ds.data_vars}}
    out["svlight_imported"] = any(m == "svlight" or m.startswith("svlight.") for m in sys.modules)
    print(json.dumps(out, default=str))
''')


def v_attrs(split_doc: dict, name: str) -> dict:
    return split_doc["vars"][name]["attrs"]


def test_third_party_tools_read_the_dataset_without_svlight(root: Path, tmp_path: Path) -> None:
    ds_dir = Path(open_dataset(str(root)).store.path(open_dataset(str(root)).rel))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([sys.executable, "-c", THIRD_PARTY, str(ds_dir), str(root)], capture_output=True, text=True,
                         cwd=tmp_path, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert not got["svlight_imported"]
    counts = got["card_counts"]
    assert got["duckdb"] == {s: counts[f"{s}_probes"] for s in ("train", "val") if counts[f"{s}_probes"]}
    assert got["pandas_images"] == counts["train_images"] + counts["val_images"]
    assert got["manifest_ok_probes"] >= counts["train_probes"] + counts["val_probes"]
    assert got["manifest_split_houses"] == sorted(h["house_id"] for h in got["houses"])
    assert {"images.parquet", "probes.parquet", "houses.parquet", "<split>.zarr"} <= set(got["fields"])
    assert any(k.startswith("scenes/procedural") for k in got["licences"])
    l = [l for l in range(6) for _ in range(2 * l + 1)]
    m = [m for l in range(6) for m in range(-l, l + 1)]
    assert got["sh_coords"] == {s: [["sh_coeff", *l], ["sh_coeff", *m]] for s in ("train", "val")}
    for split, s in got["splits"].items():
        assert s["same_as_zarr"], split
        a = s["attrs"]
        assert a["colour_space"].startswith("linear Rec.709 RGB")
        assert a["cube_face_order"] == ["+X", "-X", "+Y", "-Y", "+Z", "-Z"]
        assert a["cube_face_orientation"][0] == "+X: looks +X, right +Z, down -Y"
        assert "Condon-Shortley" in a["sh_basis"] and a["sh_index"] == "k = l(l+1) + m" and a["sh_lmax"] == 5
        assert a["depth_far_m"] == 20.0 and "z = backward" in a["probe_frame"] and a["cube_face_size"] == 8
        assert "horizontal field of view" in a["camera_model"] and "fx_px" in v_attrs(s, "images")["camera_model"]
        v = s["vars"]
        assert v["images"]["dims"] == ["image_id", "row", "col", "channel"] and v["images"]["shape"][1:] == [48, 64, 3]
        assert v["light_sh"]["dims"] == ["probe_id", "sh_coeff", "channel"] and v["light_sh"]["shape"][1] == 36
        assert v["light_cube"]["dims"] == ["probe_id", "face", "face_row", "face_col", "channel"]
        # coordinates: the Parquet ids in row order, face labels; sel by id and label reads the same values
        c = got["coords"][split]
        ds_probes = sorted(open_dataset(str(root)).probes(split).to_pylist(), key=lambda r: r["index"])
        assert c["probe_id"] == [r["probe_id"] for r in ds_probes]
        ds_images = sorted(open_dataset(str(root)).images_table(split).to_pylist(), key=lambda r: r["index"])
        assert c["image_id"] == [r["image_id"] for r in ds_images]
        assert c["face"] == ["+X", "-X", "+Y", "-Y", "+Z", "-Z"]
        assert c["sel"] in (True, None) and (c["shading_max"] is None or c["shading_max"] <= 100.0)
        assert v["shading"]["attrs"]["valid_max"] == 100.0 and "NaN" in v["shading"]["attrs"]["masked"]
        assert v["light_cube"]["shape"][1:] == [6, 8, 8, 3] and v["depth_cube"]["shape"][1:] == [6, 8, 8]
        assert v["depth_cube"]["attrs"]["units"] == "m" and v["depth_cube"]["attrs"]["no_hit_value"] == 20.0
        assert v["depth_sh"]["attrs"]["units"] == "m"
        assert "radiance" in v["light_sh"]["attrs"]["units"] and "colour_space" in v["images"]["attrs"]
        assert all(x["attrs"].get("long_name") for x in v.values())


def test_every_build_of_several_houses_has_val_houses(root: Path) -> None:
    ds = open_dataset(str(root))
    houses = {r["house_id"]: r["split"] for r in ds._table("houses.parquet").to_pylist()}
    cfg = preset_config("smoke").split
    assert houses == assign_splits(houses, cfg.salt, cfg.val_fraction, cfg.min_val_houses)
    assert ds.card["counts"]["val_houses"] >= 1 and ds.card["counts"]["val_probes"] > 0
    assert ds.card["warnings"] == []
    assert "git_commit" in ds.card["code"] and ds.card["code"]["svlight"]


def test_probe_cubemaps_are_the_rendered_ones(root: Path) -> None:
    store = Store(str(root))
    rendered = {r["probe_id"]: r for r in current_table(store, "render_probes").to_pylist()}
    ds = open_dataset(str(root))
    for p in ds.probes().to_pylist():
        r = rendered[p["probe_id"]]
        want = store.read_arrays(r["array_path"], ["light", "depth"])
        got = ds.probe_cubes(p["split"], [p["index"]])
        assert np.array_equal(got["light_cube"][0], want["light"][r["index"]])
        assert np.array_equal(got["depth_cube"][0], want["depth"][r["index"]])
    row = next(r for r in ds.images_table().to_pylist())
    assert row["fx_px"] == pytest.approx(32.0 / np.tan(np.radians(row["fov_deg"]) / 2), rel=1e-5)
    assert (row["cx_px"], row["cy_px"]) == (32.0, 24.0)


@pytest.mark.parametrize("fmt", ["exr-cube", "skylibs-cross", "exr-latlong", "skylibs-latlong"])
def test_export_writes_exr_files_that_hold_the_dataset_values(root: Path, tmp_path: Path, fmt: str) -> None:
    out = tmp_path / fmt
    res = CliRunner().invoke(app, ["export", str(root), "--format", fmt, "--out", str(out), "--split", "val",
                                   "--limit", "2"])
    assert res.exit_code == 0, res.output
    doc = json.loads((out / "export.json").read_text())
    probes = [e for e in doc["files"] if e["kind"] == "probe"]
    assert len(probes) == 2 and all(e["split"] == "val" for e in doc["files"])
    on_disk = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert f"{len(on_disk)} file(s) written" in res.output  # every file counted, not the index entries
    sidecars = [f for f in on_disk if f.endswith(".meta.xml")]
    assert len(sidecars) == (4 if fmt.startswith("skylibs") else 0)  # one per probe EXR, light and depth
    ds = open_dataset(str(root))
    index = {r["probe_id"]: r for r in ds.probes("val").to_pylist()}
    for e in probes:
        channels, header = read_exr(out / e["file"])
        z, depth_header = read_exr(out / e["depth_file"])
        z = z["Z"]
        assert "svlight_colour_space" in header and "svlight_colour_space" not in depth_header
        cube = ds.probe_cubes("val", [index[e["probe_id"]]["index"]])
        light, depth = cube["light_cube"][0], cube["depth_cube"][0]
        if fmt == "exr-cube":
            assert np.array_equal(strip_to_cube(channels["RGB"]), light)
            assert np.array_equal(strip_to_cube(z), depth)
        elif fmt == "skylibs-cross":
            assert np.array_equal(cross_to_cube(channels["RGB"]), light)
            assert np.array_equal(cross_to_cube(z), depth)
        else:  # either latlong layout
            assert channels["RGB"].shape == (16, 32, 3) and z.shape == (16, 32)
            assert set(np.unique(z)) <= set(np.unique(depth))
        assert header["svlight_probe_id"] == e["probe_id"]
    for e in (e for e in doc["files"] if e["kind"] == "image"):
        img = ds.images("val", [next(r["index"] for r in ds.images_table("val").to_pylist()
                                     if r["image_id"] == e["image_id"])])[0]
        channels, _ = read_exr(out / e["file"])
        assert channels["RGB"].dtype == np.float16 and np.array_equal(channels["RGB"], img.astype(np.float16))


def test_export_refuses_an_unknown_format_in_one_line(root: Path, tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["export", str(root), "--format", "png", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "unknown export format 'png'" in res.stderr and len(res.stderr.strip().splitlines()) == 1
